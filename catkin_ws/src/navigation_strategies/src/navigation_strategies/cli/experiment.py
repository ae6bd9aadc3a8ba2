"""``experiment``: headless runs (docs/timing.md); ``experiment sweep`` / ``sweep``: parameter grids.

Usage::

    experiment [--gating G] [--trials N] [--seed S] [--seeds K] [--alpha A] [--beta B] [--gamma C]
               [--world W] [--timing ros|lockstep] [--bump-reward tick|onset]
               [--wall-follower original|fixed] [--start-heading uniform|original]
               [--terminal tutorial|textbook] [--reward tutorial|distance] [--goal-radius R]
               [--max-trial-duration T] [--out DIR] [--bag] [--jobs J | --scheduler ADDRESS] [--quiet]
    experiment sweep [the same options, each taking a comma-separated list of values] [--no-plots] [--run-csvs]
    sweep ...                                   (the same as ``experiment sweep``)

Also, without sourcing ROS: ``.venv/bin/python -m navigation_strategies.cli.experiment ...``.

``experiment`` runs seeds S .. S+K-1 (``--seeds K``, default 1), in ``--jobs``
processes, and writes for each run into DIR (default ``results``) the
tutorial's CSVs (docs/outputs.md) with the run id ``<gating>[-<variants>]-s<seed>`` (variants:
the non-default settings among timing, bump reward, wall follower, start
heading, terminal, reward, goal radius, e.g. ``qlearning-lockstep-fixed-s3``),
plus ``<id>_TrialDetails_<gating>_<p>.csv`` (timeouts and stalls per trial),
and with ``--bag`` the bag ``<id>_<gating>.bag`` of the live topics, which
``analyze_bag`` reads (same topics and types as a recording of the graph,
stamped with sim time: odometry and bumpers at every step, laser scan and
radar at the steps the nodes read (10 Hz), the channels, speeds, choices,
Q updates, trials and run_info; no /tf, no /clock). Defaults: the run
defaults (``core.contract.RUN_DEFAULTS``, shown by ``--help``), the entonnoir
world, and its goal radius.

``sweep`` runs the product of the value lists and the seeds into DIR (default
``sweep``): ``runs/<key>.json`` per finished run (an interrupted sweep
resumes: runs already done by the same code on the same world content are
skipped), ``sweep.csv`` (one row per run and
trial), ``summary.csv`` / ``summary.md`` (per combination: average duration
and bumps, mean and spread across seeds) and ``boxplots.png``. ``--jobs``
defaults to the number of cores there.

``--scheduler tcp://HOST:PORT`` (or the ``DASK_SCHEDULER_ADDRESS``
environment variable) runs every run as a task on that Dask distributed
cluster instead of local processes (not with ``--jobs`` or ``--bag``): the
workers return the results and this process writes every file, so the tables
are the same as a local run's (docs/dask.md).

Exit status: 0 done; 2 bad input (one line on stderr: unknown option or
value, alpha outside (0, 1], gamma outside [0, 1), zero trials, a world that
does not load, a grid with no runs, a scheduler address that is malformed or
does not answer, workers that cannot run the project's code); 130 interrupted
by Ctrl-C (the CSVs of the completed trials are written, and a sweep's
finished runs kept); 1 when the outputs cannot be written (an output directory
that cannot be created or written, or whose disk is nearly full, is found
before the first run) or a run fails (the finished runs are kept).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from navigation_strategies.core.contract import GATING_TYPES, OUTPUT_DIR, RUN_DEFAULTS, TIMING_MODELS, VARIANTS
from navigation_strategies.core.settings import RunConfigError, check_setting
from navigation_strategies.experiments.cluster import SCHEDULER_ENV, ClusterError, scheduler_address
from navigation_strategies.io.output_dir import prepare_output_dir
from navigation_strategies.engine.run import HeadlessError, RunResult
from navigation_strategies.experiments.specs import SPEC_DEFAULTS, RunSpec, check_world
from navigation_strategies.io import results_csv as results
from navstrat_sim.world import DEFAULT_WORLD, WorldError

PROG = 'experiment'
SWEEP_PROG = 'sweep'
SWEEP_OUTPUT_DIR = 'sweep'  # the sweep's default output directory


class UsageError(Exception):
    """A bad command line; the message is the one line shown."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and no traceback."""

    def error(self, message: str):
        raise UsageError(message)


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


def _setting_type(option: RunOption, sweep: bool):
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


def _parser(prog: str, sweep: bool) -> _Parser:
    parser = _Parser(prog=prog, description=__doc__.split('\n\n')[0], add_help=True)
    for option in RUN_OPTIONS:
        parser.add_argument(option.flag, dest=option.field, default=None, type=_setting_type(option, sweep),
                            metavar='LIST' if sweep else _metavar(option),
                            help=f'{option.help}{"; comma-separated values" if sweep else ""}')
    parser.add_argument('--seed', default=RUN_DEFAULTS.seed, type=_count_type('--seed', 0),
                        help=f'first seed (default {RUN_DEFAULTS.seed})')
    parser.add_argument('--seeds', default=1, type=_count_type('--seeds', 0 if sweep else 1),
                        help='number of seeds: S .. S+K-1 (default 1)')
    parser.add_argument('--world', default='', help=f'world file or name (default {DEFAULT_WORLD.stem})')
    parser.add_argument('--out', default=None,
                        help=f'output directory (default {SWEEP_OUTPUT_DIR if sweep else OUTPUT_DIR})')
    parser.add_argument('--jobs', default=None, type=_count_type('--jobs', 1),
                        help=f'parallel processes (default {"the number of cores" if sweep else 1})')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help=f'run on the Dask scheduler at ADDRESS (tcp://HOST:PORT; default ${SCHEDULER_ENV} if set) '
                             'instead of local processes')
    parser.add_argument('--quiet', action='store_true', help='no progress bar, no summary')
    if sweep:
        parser.add_argument('--no-plots', action='store_true', help='no boxplots.png')
        parser.add_argument('--run-csvs', action='store_true', help="also each run's CSVs (docs/outputs.md) under runs/")
    else:
        parser.add_argument('--bag', action='store_true', help='also write <id>_<gating>.bag (the live topics)')
    return parser


def _values(args, option: RunOption, sweep: bool) -> list:
    value = getattr(args, option.field)
    if value is None:
        return [SPEC_DEFAULTS[option.field]]
    return value if sweep else [value]


def _specs(args, sweep: bool) -> tuple[dict, list[int]]:
    axes = {option.field: _values(args, option, sweep) for option in RUN_OPTIONS}
    axes['world'] = [args.world]
    return axes, list(range(args.seed, args.seed + args.seeds))


def _validate(specs: Sequence[RunSpec]) -> None:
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
    for world in {s.world for s in specs}:
        try:
            check_world(world)
        except (HeadlessError, WorldError) as err:
            raise UsageError(str(err)) from None


def _jobs(args, default: int) -> int:
    return default if args.jobs is None else args.jobs


def _scheduler(args) -> str | None:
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


def _connect(address: str | None):
    """A context giving the connected cluster (None: the local pool); UsageError if it cannot be used."""
    if address is None:
        return contextlib.nullcontext()
    from navigation_strategies.experiments.cluster import connect  # noqa: PLC0415

    try:
        return connect(address)
    except ClusterError as err:
        raise UsageError(str(err)) from None


def _summary_line(result: RunResult) -> str:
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
        parts.append(f'{len(timeouts)} timed out' + (f' ({_list(timeouts)})' if timeouts else ''))
        stalled = [f'{t.trial}' + (f'x{t.stalls}' if t.stalls > 1 else '') for t in trials if t.stalls]
        parts.append(f'stalls in {len(stalled)} trials' + (f' ({_list(stalled)})' if stalled else ''))
    parts.append(f'{result.sim_time:.0f} s simulated in {result.wall_time:.1f} s ({result.speed:.0f}x)')
    if result.interrupted:
        parts.append('INTERRUPTED')
    return ', '.join(parts)


def _list(items, limit: int = 12) -> str:
    items = [str(i) for i in items]
    return ' '.join(items[:limit]) + (' ...' if len(items) > limit else '')


def _output_dir(prog: str, path: str) -> Path | None:
    """The output directory, created and checked (writable, room on its disk); None (after one line) if not."""
    try:
        out = prepare_output_dir(path)
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # OutputDirError, or a directory that vanished or filled up since the check
        print(f'{prog}: {err}', file=sys.stderr)
        return None
    return out


def experiment_main(argv: Sequence[str]) -> int:
    from navigation_strategies.experiments.pool import Interrupted, Progress, RunFailed, Task, run_many  # noqa: PLC0415

    args = _parser(PROG, sweep=False).parse_args(argv)
    axes, seeds = _specs(args, sweep=False)
    base = RunSpec(**{name: values[0] for name, values in axes.items()})
    specs = [base.with_(seed=seed) for seed in seeds]
    _validate(specs)
    address = _scheduler(args)
    jobs = _jobs(args, 1)
    with _connect(address) as cluster:
        out = _output_dir(PROG, args.out or OUTPUT_DIR)
        if out is None:
            return 1
        if cluster is not None and not args.quiet:
            print(f'{PROG}: {cluster.describe()}', file=sys.stderr, flush=True)
        tasks = [Task(i, spec, out_dir=out,
                      bag_path=results.bag_path(out, spec.run_id, spec.gating) if args.bag else None)
                 for i, spec in enumerate(specs)]
        progress = Progress(sum(s.trials for s in specs), len(specs), enabled=not args.quiet, label=f'{PROG}: ')
        status, failed = 0, None
        try:
            done = run_many(tasks, jobs, progress, cluster=cluster)
        except Interrupted as stop:
            done, status = stop.results, 130
        except RunFailed as failure:
            done, status, failed = failure.results, 1, failure
        except KeyboardInterrupt:
            done, status = [], 130
        finally:
            progress.close()
    if failed is not None:
        print(f'{PROG}: {failed}', file=sys.stderr)
    if not args.quiet:
        for result in done:
            print(_summary_line(result), flush=True)
        print(f'{PROG}: outputs in {out}', flush=True)
    if status == 130:
        where = '; the runs in flight on the cluster were cancelled' if cluster is not None else ''
        print(f'{PROG}: interrupted; the CSVs of the completed trials are written in {out}{where}', file=sys.stderr)
    return status


def sweep_main(argv: Sequence[str], prog: str = f'{PROG} sweep') -> int:
    from navigation_strategies.experiments.sweep import (  # noqa: PLC0415
        Interrupted, RunFailed, SweepError, SweepPlan, run_sweep, write_sweep_outputs)

    args = _parser(prog, sweep=True).parse_args(argv)
    axes, seeds = _specs(args, sweep=True)
    try:
        plan = SweepPlan.grid(dict(axes), seeds)
    except SweepError as err:
        raise UsageError(str(err)) from None
    if not plan.specs:
        raise UsageError('the grid yields no runs')
    _validate(plan.specs)
    address = _scheduler(args)
    jobs = _jobs(args, os.cpu_count() or 1)
    with _connect(address) as cluster:
        out = _output_dir(prog, args.out or SWEEP_OUTPUT_DIR)
        if out is None:
            return 1
        if not args.quiet:
            where = f'on the Dask scheduler {address}' if cluster is not None else f'{jobs} jobs'
            print(f'{prog}: {len(plan)} runs ({len(plan) // max(1, len(seeds))} combinations x {len(seeds)} seeds), '
                  f'{where}, into {out}', flush=True)
            if cluster is not None:
                print(f'{prog}: {cluster.describe()}', file=sys.stderr, flush=True)
        try:
            done = run_sweep(plan, out, jobs=jobs, progress=not args.quiet, run_csvs=args.run_csvs, scheduler=cluster)
        except (Interrupted, KeyboardInterrupt):
            print(f'{prog}: interrupted; the finished runs are kept in {out / "runs"} (run the same command to resume)',
                  file=sys.stderr)
            return 130
        except RunFailed as failure:
            print(f'{prog}: {failure}; the finished runs are kept in {out / "runs"}', file=sys.stderr)
            return 1
    try:
        written = write_sweep_outputs(out, done, plots_too=not args.no_plots)
    except OSError as err:
        print(f'{prog}: cannot write the sweep outputs in {out}: {err.strerror or err}', file=sys.stderr)
        return 1
    if not args.quiet:
        print((out / 'summary.md').read_text(), end='', flush=True)
        print(f'{prog}: wrote ' + ', '.join(str(p) for p in written), flush=True)
    return 0


def _run(function, argv: Sequence[str], prog: str) -> int:
    try:
        return function(argv)
    except UsageError as err:
        print(f'{prog}: error: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'{prog}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == 'sweep':
        code = _run(lambda a: sweep_main(a), argv[1:], f'{PROG} sweep')
    else:
        code = _run(experiment_main, argv, PROG)
    raise SystemExit(code)


def main_sweep(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    raise SystemExit(_run(lambda a: sweep_main(a, SWEEP_PROG), argv, SWEEP_PROG))


if __name__ == '__main__':
    main()
