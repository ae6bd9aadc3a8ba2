"""Experiments on the tick engine (:mod:`navigation_strategies.engine`): run specs, the local pool, the Dask cluster, sweeps and the study."""
