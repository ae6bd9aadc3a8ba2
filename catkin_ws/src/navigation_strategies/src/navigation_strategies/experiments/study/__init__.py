"""``make study``: the tutorial's whole analysis, reproduced headless over many seeds, into ``study/REPORT.md``.

Usage::

    python -m navigation_strategies.experiments.study [--out study] [--cache results/study-cache] [--jobs N | --scheduler ADDRESS]
                                          [--seeds 20] [--grid-seeds 6] [--max-trial-duration 300]

Every run is a headless run (:mod:`navigation_strategies.engine.run`) stored as a sweep record in the
cache, so a second ``make study`` only regenerates the report (and an interrupted one resumes). The modules:

* :mod:`.plan`: which runs (the main comparison on two worlds, timing, parameter and variant grids, the combination
  search), grouped one run per seed;
* :mod:`.reference`: the tutorial's tables and the original system's recorded runs, set beside ours;
* :mod:`.findings`: the numbers the report's headline, sections and agreement list share, computed once;
* :mod:`.contacts`: where the immobile contact episodes happen;
* :mod:`.report`: the sections; :mod:`.figures`: the PNGs; ``__main__``: the command line.

Nothing here is tuned to the tutorial's numbers: the report states what the runs give, beside what the tutorial and
the original system report.
"""
