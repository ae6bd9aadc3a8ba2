"""``import navstrat``: the practical from Python, without ROS (notebooks, scripts). docs/python.md lists every name.

A thin facade: each name is the project's own function or class, re-exported, or a few lines that put two of them
together (:func:`run_experiment`, :func:`sweep`, the ``plot_*`` helpers). Importing it also registers the
Gymnasium environments ``navstrat/Gating-v0`` and ``navstrat/Wheels-v0`` when gymnasium is installed
(``pip install 'navstrat[gym]'``)::

    import navstrat

    run = navstrat.run_experiment('qlearning', trials=50, seed=0, out_dir='results')   # the tutorial's CSVs too
    print(navstrat.duration_stats_rows([t.duration for t in run.trials]))
    navstrat.plot_learning_curve(run)
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from navigation_strategies import __version__
from navigation_strategies.analysis.comparison import LabelledRun, load_runs
from navigation_strategies.core.contract import (
    GATING_ENV_ID,
    GATING_TYPES,
    GUIDANCE,
    PINNED_STATES,
    RUN_DEFAULTS,
    STRATEGY_NAMES,
    TIMING_MODELS,
    VARIANTS,
    WALL_FOLLOWER,
    WHEELS_ENV_ID,
    install_hint,
)
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.engine.run import RunResult
from navigation_strategies.experiments.specs import RunSpec, check_world, run_spec, summary_line
from navigation_strategies.io.results_csv import (
    ResultsRun,
    bump_stats_rows,
    duration_stats_rows,
    q_value_rows,
    read_results_dir,
    write_run_outputs,
)
from navigation_strategies.io.run_assembly import BagAnalysis, RunRecording, Trajectory, analyse_bags, summary_lines
from navstrat_sim.world import World, builtin_worlds, load_world

if importlib.util.find_spec('gymnasium') is not None:
    import navigation_strategies.envs  # noqa: F401 - registers the environments


# --------------------------------------------------------------------------- runs


def run_experiment(gating: str = RUN_DEFAULTS.gating_type, *, trials: int = RUN_DEFAULTS.nb_trials,
                   seed: int = RUN_DEFAULTS.seed, world: str | Path | None = None, out_dir: str | Path | None = None,
                   bag: bool | str | Path = False, **settings) -> RunResult:
    """One headless run, as ``navstrat experiment`` does it (the same trials for the same arguments).

    ``settings``: alpha, beta, gamma, timing, bump_reward, wall_follower, start_heading, terminal, reward,
    bumper_reading, choice_timer, side_beams, wall_rules, guidance_rules, goal_radius, max_trial_duration (the run
    defaults otherwise). ``world``: a world file or a built-in name
    (default: the tutorial's). ``out_dir``: the tutorial's CSVs and the TrialDetails file are written there;
    ``bag``: also a bag of the live topics (True: ``<out_dir>/<id>_<gating>.bag``; or a path). Returns the
    :class:`RunResult`: ``.trials`` (:class:`TrialRecord` list), ``.q_values`` (state -> (wall follower, guidance)),
    ``.info``. A bad setting or world raises ``ValueError`` (:class:`~navigation_strategies.core.settings.RunConfigError`,
    ``WorldError``) before anything runs.
    """
    from navigation_strategies.io.output_dir import prepare_output_dir  # noqa: PLC0415
    from navigation_strategies.io.results_csv import bag_path  # noqa: PLC0415

    spec = RunSpec(gating=gating, trials=trials, seed=seed, world=str(world or ''), **settings)
    spec.validate()
    check_world(spec.world)
    if bag is True and out_dir is None:
        msg = 'bag=True writes the bag into out_dir: give out_dir (or a bag path)'
        raise ValueError(msg)
    for folder in (out_dir, Path(bag).parent if bag and bag is not True else None):
        if folder is not None:  # checked as the CLI checks it (writable, room on its disk): OutputDirError if not
            prepare_output_dir(folder).mkdir(parents=True, exist_ok=True)
    if bag is True:
        bag = bag_path(out_dir, spec.run_id, spec.gating)
    return run_spec(spec, out_dir=out_dir, bag_path=Path(bag) if bag else None)


def sweep(out_dir: str | Path, *, seeds: Iterable[int] = (0,), jobs: int | None = None, progress: bool = False,
          batch: int | None = None, **axes: Sequence) -> list[RunResult]:
    """The runs of a grid (every combination of the ``axes`` values, e.g. ``alpha=[0.4, 0.8]``, times the seeds), in
    ``jobs`` processes (default: the cores), as ``navstrat sweep`` runs them: records in ``out_dir/runs`` (a second
    call with the same runs reads them back instead of running them again). ``batch``: runs advancing together in
    each process (default: ``navstrat sweep``'s; the results do not depend on it). Returns the results in grid
    order; a bad axis or batch raises ``ValueError`` before anything runs."""
    import os  # noqa: PLC0415

    from navigation_strategies.experiments.pool import DEFAULT_BATCH  # noqa: PLC0415
    from navigation_strategies.experiments.sweep import SweepPlan, run_sweep  # noqa: PLC0415

    batch = DEFAULT_BATCH if batch is None else batch
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        msg = f'batch must be a whole number of runs, at least 1 (got {batch!r})'
        raise ValueError(msg)
    plan = SweepPlan.grid({name: list(values) for name, values in axes.items()}, list(seeds))
    for spec in {s.with_(seed=0) for s in plan.specs}:
        spec.validate()
    return run_sweep(plan, out_dir, jobs=jobs or os.cpu_count() or 1, progress=progress, batch=batch)


# --------------------------------------------------------------------------- reading results


def load_results(directory: str | Path) -> list[ResultsRun]:
    """The runs whose CSVs lie in ``directory`` (``navstrat experiment --out``, the gating node's ``output_dir``):
    info from the file names, trials (with timeouts and stalls when the TrialDetails file is there), Q-values."""
    return read_results_dir(directory)


def load_bag(*paths: str | Path) -> BagAnalysis:
    """The runs recorded in the bags (in recording order): ``.runs`` (:class:`RunRecording`: trials, Q-values,
    ``trajectory(k)``) and ``.problems`` (what could not be read, one line each)."""
    return analyse_bags(paths)


def trials_of(run) -> list[TrialRecord]:
    """The trials of a run result, a recording, a results run, a labelled run, or a list of trials."""
    trials = getattr(run, 'trials', run)
    return list(trials)


# --------------------------------------------------------------------------- pictures


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt  # noqa: PLC0415 - only for callers who give no Axes

        ax = plt.figure(layout='constrained').add_subplot()
    return ax


def plot_learning_curve(run, ax=None, quantity: str = 'duration', **style):
    """A run's duration (or ``quantity='bumps'``) per trial onto ``ax`` (default: a new pyplot figure); the Axes."""
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    ax = _axes(ax)
    plots.draw_learning_curve(ax, trials_of(run), quantity, **style)
    return ax


def plot_trajectory(trajectory: Trajectory, ax=None, world: str | Path | World | None = None, title: str = ''):
    """A recorded trial's path (``load_bag(...).runs[0].trajectory(k)``) on the field of ``world`` (default: the
    tutorial's), coloured by the active strategy; the Axes."""
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    ax = _axes(ax)
    plots.draw_trajectory(ax, plots.field_from_world(load_world(world)), trajectory, title)
    return ax


def plot_comparison(runs: Mapping[str, object] | Sequence[tuple[str, object]], ax=None, quantity: str = 'duration'):
    """One box per run (``{label: run}`` or ``[(label, run), ...]``; a run as :func:`trials_of` takes it) of its
    durations (or ``quantity='bumps'``) onto ``ax``; the Axes."""
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    items = runs.items() if isinstance(runs, Mapping) else runs
    ax = _axes(ax)
    plots.draw_boxes(ax, [(label, trials_of(run)) for label, run in items], quantity)
    return ax


def animate_trajectory(trajectory: Trajectory, path: str | Path, world: str | Path | World | None = None,
                       title: str = '') -> Path:
    """An animated GIF of a recorded trial at ``path`` (the robot driving, its path coloured by strategy)."""
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    return plots.animate_trajectory(plots.field_from_world(load_world(world)), trajectory, path, title=title)


# --------------------------------------------------------------------------- Gymnasium


def _require_gymnasium(what: str) -> None:
    if importlib.util.find_spec('gymnasium') is None:
        msg = f'{what} needs gymnasium: {install_hint("gym")}'
        raise ImportError(msg)


def make_env(env_id: str = GATING_ENV_ID, **kwargs):
    """``gymnasium.make(env_id, **kwargs)`` for a navstrat environment; without gymnasium, an ImportError that
    says what to install."""
    _require_gymnasium(env_id)
    import gymnasium  # noqa: PLC0415

    return gymnasium.make(env_id, **kwargs)


def __getattr__(name: str):
    """``navstrat.TutorialQLearning``: the tutorial's agent for ``Gating-v0`` (loaded when first used)."""
    if name == 'TutorialQLearning':
        _require_gymnasium(name)
        from navigation_strategies.envs.agents import TutorialQLearning  # noqa: PLC0415

        return TutorialQLearning
    msg = f'module {__name__!r} has no attribute {name!r}'
    raise AttributeError(msg)


__all__ = [
    'GATING_ENV_ID', 'GATING_TYPES', 'GUIDANCE', 'PINNED_STATES', 'RUN_DEFAULTS', 'STRATEGY_NAMES', 'TIMING_MODELS',
    'VARIANTS', 'WALL_FOLLOWER', 'WHEELS_ENV_ID', 'BagAnalysis', 'LabelledRun', 'ResultsRun', 'RunInfo',
    'RunRecording', 'RunResult', 'RunSpec', 'TrialRecord', 'Trajectory', 'TutorialQLearning', 'World', '__version__',
    'animate_trajectory', 'builtin_worlds', 'bump_stats_rows', 'duration_stats_rows', 'load_bag', 'load_results',
    'load_runs', 'load_world', 'make_env', 'plot_comparison', 'plot_learning_curve', 'plot_trajectory',
    'q_value_rows', 'run_experiment', 'summary_line', 'summary_lines', 'sweep', 'trials_of', 'write_run_outputs',
]
