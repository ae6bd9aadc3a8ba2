"""The run settings' flags of ``experiment`` and ``sweep`` (one declaration for both), and the checks both make.

Every run setting's flag, default and allowed values come from the contract
(:data:`~navigation_strategies.core.contract.RUN_DEFAULTS`, ``VARIANTS``) and are checked as the node and the
launch files check them (:func:`~navigation_strategies.core.settings.check_setting`). In a sweep each takes a
comma-separated list of values.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from navigation_strategies.cli.program import UsageError
from navigation_strategies.core.contract import (
    DEFAULT_PROFILE,
    GATING_TYPES,
    OUTPUT_DIR,
    PROFILES,
    RUN_DEFAULTS,
    TIMING_MODELS,
    VARIANTS,
)
from navigation_strategies.core.settings import RunConfigError, check_setting
from navigation_strategies.engine.run import HeadlessError
from navigation_strategies.experiments.cluster import SCHEDULER_ENV, ClusterError, scheduler_address
from navigation_strategies.experiments.pool import BATCH_HELP, DEFAULT_BATCH
from navigation_strategies.experiments.specs import SPEC_DEFAULTS, RunSpec, check_world
from navigation_strategies.io.output_dir import prepare_output_dir
from navstrat_sim.world import DEFAULT_WORLD, WorldError


class RunOption(NamedTuple):
    """A run setting's option: its flag, its RunSpec field, the run setting it is, its value type, its help."""

    flag: str
    field: str
    setting: str
    kind: type
    help: str


def _choices(setting: str) -> str:
    valid = _VALID[setting]
    return f'{", ".join(valid[:-1])} or {valid[-1]}' if len(valid) > 1 else valid[0]


_VALID = {'gating_type': GATING_TYPES, 'timing': TIMING_MODELS, **VARIANTS}
SWEEP_OUTPUT_DIR = 'sweep'  # the sweep's default output directory
D = RUN_DEFAULTS
#: Every run setting the CLIs take; defaults and allowed values from the contract.
RUN_OPTIONS = (
    RunOption('--gating', 'gating', 'gating_type', str, f'{_choices("gating_type")} (default {D.gating_type})'),
    RunOption('--alpha', 'alpha', 'alpha', float, f'learning rate in (0, 1] (default {D.alpha:g})'),
    RunOption('--beta', 'beta', 'beta', float, f'softmax inverse temperature >= 0 (default {D.beta:g})'),
    RunOption('--gamma', 'gamma', 'gamma', float, f'discount factor in [0, 1) (default {D.gamma:g})'),
    RunOption('--timing', 'timing', 'timing', str, f'timing model: {_choices("timing")} (default {D.timing})'),
    *(RunOption(f'--{name.replace("_", "-")}', name, name, str,
                f'{_choices(name)} (default {getattr(D, name)})') for name in VARIANTS),
    RunOption('--goal-radius', 'goal_radius', 'goal_radius', float,
              "goal reward radius, world units (default: the world file's goal.radius)"),
    RunOption('--max-trial-duration', 'max_trial_duration', 'max_trial_duration', float,
              f's of sim time before a trial times out (default {D.max_trial_duration:g})'),
    RunOption('--trials', 'trials', 'nb_trials', int, f'number of trials per run (default {D.nb_trials})'),
)


def _number(kind: type, text: str):
    """``text`` as an int or a finite float; ArgumentTypeError (argparse names the flag) otherwise."""
    try:
        value = kind(text)
    except ValueError:
        msg = f'not {"an integer" if kind is int else "a number"}: {text!r}'
        raise argparse.ArgumentTypeError(msg) from None
    if kind is float and not math.isfinite(value):
        msg = f'not a finite number: {text!r}'
        raise argparse.ArgumentTypeError(msg)
    return value


def setting_type(option: RunOption, sweep: bool):
    """The argparse ``type=`` of a run option: parsed, then checked as the node and the launch files check it.

    In a sweep the value is a comma-separated list (empty items dropped); it gives a list.
    """
    def convert(text: str):
        parts = [p.strip() for p in text.split(',')] if sweep else [text.strip()]
        values = []
        for part in parts:
            if sweep and not part:
                continue
            value = part if option.kind is str else _number(option.kind, part)
            values.append(check_setting(option.setting, value, argparse.ArgumentTypeError))
        return values if sweep else values[0]

    convert.__name__ = option.setting  # argparse's "invalid <name> value" fallback
    return convert


def _count_type(flag: str, minimum: int):
    def convert(text: str) -> int:
        value = _number(int, text)
        if value < minimum:
            msg = f'{flag} must be >= {minimum}, got {value}'
            raise argparse.ArgumentTypeError(msg)
        return value

    convert.__name__ = 'integer'
    return convert


def _metavar(option: RunOption) -> str:
    valid = _VALID.get(option.setting)
    return '{' + ','.join(valid) + '}' if valid else option.field.upper()


def add_run_arguments(parser: argparse.ArgumentParser, sweep: bool) -> None:
    """The flags ``experiment`` (``sweep=False``) and ``sweep`` share."""
    for option in RUN_OPTIONS:
        parser.add_argument(option.flag, dest=option.field, default=None, type=setting_type(option, sweep),
                            metavar='LIST' if sweep else _metavar(option),
                            help=f'{option.help}{"; comma-separated values" if sweep else ""}')
    parser.add_argument('--profile', default=DEFAULT_PROFILE, choices=tuple(PROFILES),
                        help=f'{" or ".join(PROFILES)} (default {DEFAULT_PROFILE}): original sets every variant not '
                             "given to the original system's value (docs/fidelity.md)")
    parser.add_argument('--seed', default=RUN_DEFAULTS.seed, type=_count_type('--seed', 0),
                        help=f'first seed (default {RUN_DEFAULTS.seed})')
    parser.add_argument('--seeds', default=1, type=_count_type('--seeds', 0 if sweep else 1),
                        help='number of seeds: S .. S+K-1 (default 1)')
    parser.add_argument('--world', default='', help=f'world file or name (default {DEFAULT_WORLD.stem})')
    parser.add_argument('--start', default=RUN_DEFAULTS.start, metavar='X,Y',
                        type=lambda text: check_setting('start', text, argparse.ArgumentTypeError),
                        help="where the trials after the first start, world units (default: the world's; a fastsim "
                             "world's sidecar, else its start); the first starts at the world's start")
    parser.add_argument('--out', default=None,
                        help=f'output directory (default {SWEEP_OUTPUT_DIR if sweep else OUTPUT_DIR})')
    parser.add_argument('--jobs', default=None, type=_count_type('--jobs', 1),
                        help=f'parallel processes (default {"the number of cores" if sweep else 1})')
    parser.add_argument('--batch', default=DEFAULT_BATCH, metavar='K', type=_count_type('--batch', 1), help=BATCH_HELP)
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help=f'run on the Dask scheduler at ADDRESS (tcp://HOST:PORT; default ${SCHEDULER_ENV} if set) '
                             'instead of local processes')
    parser.add_argument('--quiet', action='store_true', help='no progress bar, no summary')


def axes_and_seeds(args, sweep: bool) -> tuple[dict, list[int]]:
    """The values of every RunSpec field the command line gives (the defaults for the others), and the seeds."""
    def values(option: RunOption) -> list:
        value = getattr(args, option.field)
        if value is None:
            return [PROFILES[args.profile].get(option.field, SPEC_DEFAULTS[option.field])]
        return value if sweep else [value]

    axes = {option.field: values(option) for option in RUN_OPTIONS}
    axes['world'] = [args.world]
    axes['start'] = [args.start]
    return axes, list(range(args.seed, args.seed + args.seeds))


def validate(specs: Sequence[RunSpec]) -> None:
    """UsageError for the first spec with a bad setting, or a world that does not load or place the robot."""
    checked = set()
    for spec in specs:
        key = spec.with_(seed=0)
        if key in checked:
            continue
        checked.add(key)
        try:
            spec.validate()
        except (RunConfigError, HeadlessError) as err:
            raise UsageError(str(err)) from None
    for world, start in {(s.world, s.start) for s in specs}:
        try:
            check_world(world, start)
        except (HeadlessError, WorldError) as err:
            raise UsageError(str(err)) from None


def scheduler(args) -> str | None:
    """The Dask scheduler's address (``--scheduler`` or the environment), checked against ``--jobs`` / ``--bag``."""
    try:
        address = scheduler_address(args.scheduler)
    except ClusterError as err:
        raise UsageError(str(err)) from None
    if address is None:
        return None
    given = '--scheduler' if args.scheduler is not None else f'{SCHEDULER_ENV}={address}'
    if args.jobs is not None:
        msg = (f'--jobs and {given} exclude each other (the cluster\'s workers are the parallelism)'
               + ('' if args.scheduler is not None else f'; unset {SCHEDULER_ENV} to run locally'))
        raise UsageError(msg)
    if getattr(args, 'bag', False):
        msg = f'--bag writes the bag where the run runs: not with {given}'
        raise UsageError(msg)
    return address


def connect(address: str | None):
    """A context giving the connected cluster (None: the local pool); UsageError if it cannot be used."""
    if address is None:
        return contextlib.nullcontext()
    from navigation_strategies.experiments.cluster import connect as connect_cluster  # noqa: PLC0415

    try:
        return connect_cluster(address)
    except ClusterError as err:
        raise UsageError(str(err)) from None


def output_dir(prog: str, path: str) -> Path | None:
    """The output directory, created and checked (writable, room on its disk); None (after one line) if not."""
    try:
        out = prepare_output_dir(path)
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # OutputDirError, or a directory that vanished or filled up since the check
        print(f'{prog}: {err}', file=sys.stderr)
        return None
    return out
