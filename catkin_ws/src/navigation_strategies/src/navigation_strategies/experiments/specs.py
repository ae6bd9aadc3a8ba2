"""Run specs: everything that determines a headless run, its id, and the files a finished run writes.

Pure. A :class:`RunSpec` names a run (``<gating>[-<variants>]-s<seed>``) and
gives its :class:`~navigation_strategies.core.records.RunInfo`;
:func:`run_spec` runs it with :mod:`.headless`; :func:`write_outputs` writes
the tutorial's CSVs and the ``TrialDetails`` file.

What a run's result depends on, besides its spec: the content of its world
(:func:`world_digest`) and the code that runs it (:func:`sources_digest`, over
:data:`RUN_SOURCES` and the numpy / pybullet versions). Stored sweep records
are keyed on both, so an edit of the world or of the code never serves a stale run.
"""

from __future__ import annotations

import functools
import hashlib
from contextlib import ExitStack
from dataclasses import dataclass, fields, replace
from pathlib import Path

from navigation_strategies.core.contract import RUN_DEFAULTS, VARIANTS
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.settings import RunConfigError, check_setting, parse_start  # noqa: F401 - RunConfigError: raised
from navigation_strategies.core.trials import validate_run
from navigation_strategies.engine.run import BatchSetupError, HeadlessBatch, HeadlessError, RunResult, check_starts
from navigation_strategies.io import results_csv as results

D = RUN_DEFAULTS
#: Settings whose non-default values name a run (run ids, sweep combinations).
VARIANT_KEYS = ('timing', *VARIANTS, 'goal_radius')
#: Variant values that more than one variant has (``original``): a run id names them with their variant.
_SHARED_VALUES = {v for name, values in VARIANTS.items() for v in values
                  if sum(v in other for other in VARIANTS.values()) > 1}


@dataclass(frozen=True)
class RunSpec:
    """Everything that determines a headless run (results depend on nothing else).

    Every default is the tutorial's choice, from :data:`~navigation_strategies.core.contract.RUN_DEFAULTS`.
    """

    gating: str = D.gating_type
    alpha: float = D.alpha
    beta: float = D.beta
    gamma: float = D.gamma
    timing: str = D.timing
    bump_reward: str = D.bump_reward
    wall_follower: str = D.wall_follower
    start_heading: str = D.start_heading
    terminal: str = D.terminal
    reward: str = D.reward
    bumper_reading: str = D.bumper_reading
    choice_timer: str = D.choice_timer
    side_beams: str = D.side_beams
    wall_rules: str = D.wall_rules
    guidance_rules: str = D.guidance_rules
    goal_radius: float = D.goal_radius
    start: str = D.start  # 'X,Y': the later trials' start ('': the world's)
    max_trial_duration: float = D.max_trial_duration
    trials: int = D.nb_trials
    world: str = ''  # '' = the default world
    seed: int = D.seed

    def __post_init__(self) -> None:
        for name in ('alpha', 'beta', 'gamma', 'goal_radius', 'max_trial_duration'):
            value = getattr(self, name)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                object.__setattr__(self, name, float(value))

    def variant_tag(self) -> str:
        """The non-default variant settings, e.g. ``lockstep-fixed-r50`` ('' for the tutorial's).

        A value several variants have is named with its variant: ``start_heading_original``.
        """
        parts = []
        for key in VARIANT_KEYS:
            value = getattr(self, key)
            if value != SPEC_DEFAULTS[key]:
                parts.append(f'r{value:g}' if key == 'goal_radius' else
                             f'{key}_{value}' if value in _SHARED_VALUES else str(value))
        return '-'.join(parts)

    @property
    def run_id(self) -> str:
        """``<gating>[-<variants>]-s<seed>``, e.g. ``qlearning-s3``, ``qlearning-lockstep-fixed-s3``.

        The file names add the alpha/beta/gamma tag (docs/outputs.md).
        """
        tag = self.variant_tag()
        return f'{self.gating}-{tag}-s{self.seed}' if tag else f'{self.gating}-s{self.seed}'

    def run_info(self) -> RunInfo:
        """The RunInfo of this run: the shared fields by name, plus the few RunInfo names differently."""
        shared = {f.name: getattr(self, f.name) for f in fields(RunInfo) if f.name in _SPEC_FIELDS}
        return RunInfo(**shared, run_id=self.run_id, gating_type=self.gating,
                       nb_trials=int(self.trials), seed=int(self.seed))

    def validate(self) -> None:
        """Raises RunConfigError for a bad setting (not the world: see :func:`check_world`)."""
        check_setting('timing', self.timing)
        validate_run(self.run_info())

    def with_(self, **changes) -> RunSpec:
        return replace(self, **changes)


_SPEC_FIELDS = {f.name for f in fields(RunSpec)} - {'seed'}
#: The settings of a run that the CLI and the sweeps vary, with their defaults.
SPEC_DEFAULTS = {f.name: f.default for f in fields(RunSpec)}


#: Every source file a headless run's result depends on (what :func:`run_spec` imports), per package, relative to
#: the package's folder (tests/navigation_strategies/test_experiment_cli.py checks it against a run's imports).
RUN_SOURCES = {
    'navigation_strategies': ('__init__.py', 'core/__init__.py', 'core/contract.py', 'core/gating.py',
                              'core/records.py', 'core/sensing.py', 'core/settings.py', 'core/strategies.py', 'core/trials.py',
                              'engine/__init__.py', 'engine/run.py', 'engine/timing.py', 'experiments/__init__.py',
                              'experiments/specs.py',
                              'io/__init__.py', 'io/results_csv.py'),
    'navstrat_sim': ('__init__.py', 'contract.py', 'simulator.py', 'world/__init__.py', 'world/fastsim_xml.py',
                     'world/loader.py', 'world/model.py', 'world/pbm.py', 'world/yaml_format.py'),
}
#: Libraries whose version can change a run's numbers (the generators' streams, the physics).
RUN_LIBRARIES = ('numpy', 'pybullet')


def package_folders() -> dict[str, Path]:
    """The source folder of each package of :data:`RUN_SOURCES` (the same in devel, install and venv set-ups)."""
    import navstrat_sim.contract  # noqa: PLC0415

    return {'navigation_strategies': Path(__file__).resolve().parents[1],
            'navstrat_sim': Path(navstrat_sim.contract.__file__).resolve().parent}


@functools.lru_cache(maxsize=1)
def sources_digest() -> str:
    """A hash of the code a run depends on: :data:`RUN_SOURCES`' contents and :data:`RUN_LIBRARIES`' versions."""
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    digest = hashlib.sha256()
    folders = package_folders()
    for package, names in RUN_SOURCES.items():
        for name in names:
            digest.update(f'{package}/{name}\0'.encode())
            digest.update((folders[package] / name).read_bytes())
    for library in RUN_LIBRARIES:
        try:
            digest.update(f'{library}=={version(library)}\0'.encode())
        except PackageNotFoundError:
            digest.update(f'{library} (no metadata)\0'.encode())
    return digest.hexdigest()[:16]


def world_digest(world: str) -> str:
    """A hash of what the world is (walls, goal, start, size), not of where its file lies."""
    from navstrat_sim.world import load_world  # noqa: PLC0415

    loaded = load_world(world)
    return hashlib.sha256(repr(replace(loaded, source='')).encode()).hexdigest()[:16]


def check_world(world: str, start: str = D.start) -> None:
    """Loads the world (WorldError) and places the robot at its start once, and at the later trials' start
    (``start``, else the world's) if there is one (HeadlessError if it cannot be)."""
    from navstrat_sim.world import load_world  # noqa: PLC0415

    loaded = load_world(world)
    check_starts(loaded, parse_start(check_setting('start', start, HeadlessError)) or loaded.later_start)


def run_spec(spec: RunSpec, *, out_dir=None, bag_path=None, on_trial=None, should_stop=None,
             world=None) -> RunResult:
    """Runs one spec; with ``out_dir`` writes its section 6 CSVs (also when interrupted); ``bag_path``: a bag too.

    ``world``: the spec's loaded world (default: loaded from ``spec.world``). A run refused at start (a bad setting,
    world or start pose) raises before anything is written.
    """
    try:
        (result,) = run_specs([spec], worlds=[world], bag_paths=[bag_path],
                              on_trial=None if on_trial is None else lambda _, trial: on_trial(trial),
                              should_stop=should_stop)
    except BatchSetupError as err:
        raise err.error from None  # a run alone: its own error
    if out_dir is not None:
        write_outputs(out_dir, result)
    return result


def run_specs(specs, *, worlds=None, bag_paths=None, on_trial=None, should_stop=None) -> list[RunResult]:
    """Runs the specs together, tick by tick in one batch (:class:`~navigation_strategies.engine.run.HeadlessBatch`:
    their worlds of one geometry); each result as that run alone gives it.

    ``worlds``: each spec's loaded world (None: loaded from the spec); ``bag_paths``: a bag per run (None: none);
    ``on_trial(i, trial)``: run i finished a trial. A batch refused at start (a bad setting, world or start pose, worlds
    of other geometries) raises :class:`~navigation_strategies.engine.run.BatchSetupError` before anything is written.
    """
    bag_paths = bag_paths or [None] * len(specs)
    batch = HeadlessBatch.of([spec.run_info() for spec in specs], [spec.timing for spec in specs], worlds=worlds,
                             on_trial=on_trial, should_stop=should_stop)
    with batch, ExitStack() as bags:
        for run, bag_path in zip(batch.runs, bag_paths):
            if bag_path is not None:
                from navigation_strategies.io.bag_writer import RunBagWriter  # noqa: PLC0415

                # Closed with its index when the run ends, also after an interrupt (the run catches Ctrl-C).
                run.bag = bags.enter_context(RunBagWriter(bag_path))
        return batch.run()


def write_outputs(out_dir, result: RunResult) -> list:
    """The tutorial's CSVs of the run, plus ``<id>_TrialDetails_<gating>_<p>.csv`` (timeouts and stalls per trial)."""
    paths = results.write_run_outputs(out_dir, result.info, result.trials, result.q_values)
    return [*paths, results.write_trial_details(out_dir, result.info, result.trials)]


def summary_line(result: RunResult) -> str:
    """One line on a finished run: trials, median duration (first and last blocks), bumps, timeouts, stalls, speed."""
    trials = result.trials
    durations = [t.duration for t in trials]
    parts = [f'{result.info.run_id} ({result.info.gating_type}, {result.info.params_tag}, {result.timing} timing): '
             f'{len(trials)}/{result.info.nb_trials} trials']
    if trials:
        rows = {r.trials: r for r in results.duration_stats_rows(durations)}
        bumps = {r.trials: r for r in results.bump_stats_rows([t.bumps for t in trials])}
        text = f'median {rows["All"].median} s'
        blocks = [block.label for block in results.trial_blocks(len(trials))[1:]]  # first and last TRIAL_BLOCK
        if blocks:
            text += ' (' + ', '.join(f'{label}: {rows[label].median}' for label in blocks) + ')'
        parts.append(text)
        parts.append(f'bumps avg {bumps["All"].average}')
        timeouts = [t.trial for t in trials if t.timed_out]
        parts.append(f'{len(timeouts)} timed out' + (f' ({_short_list(timeouts)})' if timeouts else ''))
        stalled = [f'{t.trial}' + (f'x{t.stalls}' if t.stalls > 1 else '') for t in trials if t.stalls]
        parts.append(f'stalls in {len(stalled)} trials' + (f' ({_short_list(stalled)})' if stalled else ''))
    parts.append(f'{result.sim_time:.0f} s simulated in {result.wall_time:.1f} s ({result.speed:.0f}x)')
    if result.interrupted:
        parts.append('INTERRUPTED')
    return ', '.join(parts)


def _short_list(items, limit: int = 12) -> str:
    items = [str(i) for i in items]
    return ' '.join(items[:limit]) + (' ...' if len(items) > limit else '')
