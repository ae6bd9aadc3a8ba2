"""Run specs: everything that determines a headless run, its id, and the files a finished run writes.

Pure. A :class:`RunSpec` names a run (``<gating>[-<variants>]-s<seed>``) and
gives its :class:`~navigation_strategies.core.records.RunInfo`;
:func:`run_spec` runs it with :mod:`.headless`; :func:`write_outputs` writes
the tutorial's CSVs and the ``TrialDetails`` file.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from navigation_strategies.core.contract import RUN_DEFAULTS
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.trials import RunConfigError, validate_run
from navigation_strategies.experiments.headless import HeadlessError, HeadlessRun, RunResult, check_timing, import_simulator
from navigation_strategies.io import results_csv as results

D = RUN_DEFAULTS
#: Settings whose non-default values name a run (run ids, sweep combinations).
VARIANT_KEYS = ('timing', 'bump_reward', 'wall_follower', 'start_heading', 'terminal', 'reward', 'goal_radius')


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
    goal_radius: float = D.goal_radius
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
        """The non-default variant settings, e.g. ``lockstep-fixed-r50`` ('' for the tutorial's)."""
        parts = []
        for key in VARIANT_KEYS:
            value = getattr(self, key)
            if value != SPEC_DEFAULTS[key]:
                parts.append(f'r{value:g}' if key == 'goal_radius' else str(value))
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
        """Raises RunConfigError / HeadlessError for a bad setting (not the world: see :func:`check_world`)."""
        check_timing(self.timing, RunConfigError)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            msg = f'seed must be an integer >= 0, got {self.seed!r}'
            raise RunConfigError(msg)
        validate_run(self.run_info())

    def with_(self, **changes) -> RunSpec:
        return replace(self, **changes)


_SPEC_FIELDS = {f.name for f in fields(RunSpec)} - {'seed'}
#: The settings of a run that the CLI and the sweeps vary, with their defaults.
SPEC_DEFAULTS = {f.name: f.default for f in fields(RunSpec)}


def check_world(world: str) -> None:
    """Loads the world (and places the robot at its start) once; HeadlessError with the loader's message."""
    from navstrat_sim.world import DEFAULT_WORLD, WorldError, load_world  # noqa: PLC0415

    try:
        loaded = load_world(world or DEFAULT_WORLD)
    except WorldError as err:
        raise HeadlessError(str(err)) from err
    simulator = import_simulator()
    try:
        simulator.Simulator(loaded).close()
    except simulator.SimulatorError as err:
        raise HeadlessError(str(err)) from err


def run_spec(spec: RunSpec, *, out_dir=None, bag_path=None, on_trial=None, should_stop=None) -> RunResult:
    """Runs one spec; with ``out_dir`` writes its CSVs (docs/outputs.md) (also when interrupted); ``bag_path``: a bag too."""
    info = spec.run_info()
    bag = None
    if bag_path is not None:
        from navigation_strategies.io.bag_writer import RunBagWriter  # noqa: PLC0415

        bag = RunBagWriter(bag_path)
        bag.__enter__()
    run = HeadlessRun(info, spec.timing, bag=bag, on_trial=on_trial, should_stop=should_stop)
    try:
        result = run.run()
    finally:
        run.close()
        if bag is not None:
            bag.writer.close()  # a properly closed (indexed) bag, also after an interrupt
    if out_dir is not None:
        write_outputs(out_dir, result)
    return result


TRIAL_DETAILS_HEADER = ('Trial', 'Duration', 'Number of bumps into walls', 'Timed out', 'Stalls')


def trial_details_path(out_dir, info: RunInfo):
    return Path(out_dir) / f'{info.run_id}_TrialDetails_{info.gating_type}_{info.params_tag}.csv'


def write_outputs(out_dir, result: RunResult) -> list:
    """The tutorial's CSVs of the run, plus ``<id>_TrialDetails_<gating>_<p>.csv`` (timeouts and stalls per trial)."""
    paths = results.write_run_outputs(out_dir, result.info, result.trials, result.q_values)
    details = trial_details_path(out_dir, result.info)
    with details.open('w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(TRIAL_DETAILS_HEADER)
        for t in result.trials:
            writer.writerow([t.trial, results.truncate(t.duration), t.bumps, int(t.timed_out), t.stalls])
    return [*paths, details]


