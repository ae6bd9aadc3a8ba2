"""``experiment``: headless runs (docs/timing.md); ``experiment sweep`` / ``sweep``: parameter grids.

Usage::

    experiment [--gating G] [--trials N] [--seed S] [--seeds K] [--alpha A] [--beta B] [--gamma C]
               [--world W] [--timing ros|lockstep] [--bump-reward tick|onset]
               [--wall-follower original|fixed] [--start-heading uniform|original]
               [--terminal tutorial|textbook] [--reward tutorial|distance] [--goal-radius R]
               [--max-trial-duration T] [--out DIR] [--bag] [--jobs J] [--quiet]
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
Q updates, trials and run_info; no /tf, no /clock). Defaults: qlearning, 50 trials, seed 0, alpha 0.4,
beta 8, gamma 0.9, the entonnoir world, ``ros`` timing, the tutorial's
variants, goal radius 30, max trial duration 600 s.

``sweep`` runs the product of the value lists and the seeds into DIR (default
``sweep``): ``runs/<key>.json`` per finished run (an interrupted sweep
resumes: runs already done are skipped), ``sweep.csv`` (one row per run and
trial), ``summary.csv`` / ``summary.md`` (per combination: average duration
and bumps, mean and spread across seeds) and ``boxplots.png``. ``--jobs``
defaults to the number of cores there.

Exit status: 0 done; 2 bad input (one line on stderr: unknown option or
value, alpha outside (0, 1], gamma outside [0, 1), zero trials, a world that
does not load, a grid with no runs); 130 interrupted by Ctrl-C (the CSVs of
the completed trials are written, and a sweep's finished runs kept); 1 when
the outputs cannot be written.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from navigation_strategies.io import results_csv as results
from navigation_strategies.experiments.specs import SPEC_DEFAULTS, RunSpec, check_world
from navigation_strategies.core.contract import TIMING_MODELS, TRIAL_BLOCK
from navigation_strategies.experiments.headless import HeadlessError, RunResult
from navigation_strategies.core.trials import RunConfigError

PROG = 'experiment'
SWEEP_PROG = 'sweep'


class UsageError(Exception):
    """A bad command line; the message is the one line shown."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and no traceback."""

    def error(self, message: str):
        raise UsageError(message)


#: (flag, RunSpec field, type, help)
RUN_OPTIONS = (
    ('--gating', 'gating', str, 'random, randomPersist, wallFollower, guidance or qlearning (default qlearning)'),
    ('--alpha', 'alpha', float, 'learning rate in (0, 1] (default 0.4)'),
    ('--beta', 'beta', float, 'softmax inverse temperature >= 0 (default 8)'),
    ('--gamma', 'gamma', float, 'discount factor in [0, 1) (default 0.9)'),
    ('--timing', 'timing', str, f'timing model: {" or ".join(TIMING_MODELS)} (default ros)'),
    ('--bump-reward', 'bump_reward', str, 'tick (default) or onset'),
    ('--wall-follower', 'wall_follower', str, 'original (default) or fixed'),
    ('--start-heading', 'start_heading', str, 'uniform (default) or original'),
    ('--terminal', 'terminal', str, 'tutorial (default) or textbook'),
    ('--reward', 'reward', str, 'tutorial (default) or distance'),
    ('--goal-radius', 'goal_radius', float, 'goal reward radius (default 30)'),
    ('--max-trial-duration', 'max_trial_duration', float, 's of sim time before a trial times out (default 600)'),
    ('--trials', 'trials', int, 'number of trials per run (default 50)'),
)


def _number(kind: type, flag: str, text: str):
    try:
        value = kind(text)
    except ValueError:
        msg = f'{flag}: not {"an integer" if kind is int else "a number"}: {text!r}'
        raise UsageError(msg) from None
    if kind is float and not math.isfinite(value):
        msg = f'{flag}: not a finite number: {text!r}'
        raise UsageError(msg)
    return value


def _parser(prog: str, sweep: bool) -> _Parser:
    parser = _Parser(prog=prog, description=__doc__.split('\n\n')[0], add_help=True)
    for flag, name, _, text in RUN_OPTIONS:
        parser.add_argument(flag, dest=name, default=None, metavar='LIST' if sweep else None,
                            help=f'{text}{"; comma-separated values" if sweep else ""}')
    parser.add_argument('--seed', default='0', help='first seed (default 0)')
    parser.add_argument('--seeds', default='1', help='number of seeds: S .. S+K-1 (default 1)')
    parser.add_argument('--world', default='', help='world file or name (default entonnoir)')
    parser.add_argument('--out', default=None, help=f'output directory (default {"sweep" if sweep else "results"})')
    parser.add_argument('--jobs', default=None, help=f'parallel processes (default {"the number of cores" if sweep else 1})')
    parser.add_argument('--quiet', action='store_true', help='no progress bar, no summary')
    if sweep:
        parser.add_argument('--no-plots', action='store_true', help='no boxplots.png')
        parser.add_argument('--run-csvs', action='store_true', help="also each run's CSVs (docs/outputs.md) under runs/")
    else:
        parser.add_argument('--bag', action='store_true', help='also write <id>_<gating>.bag (the live topics)')
    return parser


def _values(args, name: str, kind: type, flag: str, sweep: bool) -> list:
    text = getattr(args, name)
    if text is None:
        return [SPEC_DEFAULTS[name]]
    parts = [p.strip() for p in text.split(',')] if sweep else [text.strip()]
    parts = [p for p in parts if p] if sweep else parts
    if kind is str:
        return parts
    return [_number(kind, flag, p) for p in parts]


def _int_option(text: str, flag: str, minimum: int) -> int:
    value = _number(int, flag, text)
    if value < minimum:
        msg = f'{flag} must be >= {minimum}, got {value}'
        raise UsageError(msg)
    return value


def _specs(args, sweep: bool) -> tuple[dict, list[int]]:
    axes = {}
    for flag, name, kind, _ in RUN_OPTIONS:
        axes[name] = _values(args, name, kind, flag, sweep)
        if name == 'trials':
            for value in axes[name]:
                if value < 1:
                    msg = f'--trials must be >= 1, got {value}'
                    raise UsageError(msg)
    axes['world'] = [args.world]
    seed = _int_option(args.seed, '--seed', 0)
    seeds = _int_option(args.seeds, '--seeds', 0 if sweep else 1)
    return axes, list(range(seed, seed + seeds))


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
        except HeadlessError as err:
            raise UsageError(str(err)) from None


def _jobs(args, default: int) -> int:
    return default if args.jobs is None else _int_option(args.jobs, '--jobs', 1)


def _summary_line(result: RunResult) -> str:
    trials = result.trials
    durations = [t.duration for t in trials]
    parts = [f'{result.info.run_id} ({result.info.gating_type}, {result.info.params_tag}, {result.timing} timing): '
             f'{len(trials)}/{result.info.nb_trials} trials']
    if trials:
        rows = {r.trials: r for r in results.duration_stats_rows(durations)}
        bumps = {r.trials: r for r in results.bump_stats_rows([t.bumps for t in trials])}
        text = f'median {rows["All"].median} s'
        if len(trials) > TRIAL_BLOCK:
            last = f'{len(trials) - TRIAL_BLOCK + 1} to {len(trials)}'
            text += f' (1 to 10: {rows["1 to 10"].median}, {last}: {rows[last].median})'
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
    """The output directory, created; None (after one line on stderr) if it cannot be."""
    out = Path(path).expanduser()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f'{prog}: cannot create {out}: {err.strerror or err}', file=sys.stderr)
        return None
    return out


def experiment_main(argv: Sequence[str]) -> int:
    from navigation_strategies.experiments.sweep import Interrupted, Progress, Task, run_many  # noqa: PLC0415

    args = _parser(PROG, sweep=False).parse_args(argv)
    axes, seeds = _specs(args, sweep=False)
    base = RunSpec(**{name: values[0] for name, values in axes.items()})
    specs = [base.with_(seed=seed) for seed in seeds]
    _validate(specs)
    jobs = _jobs(args, 1)
    out = _output_dir(PROG, args.out or 'results')
    if out is None:
        return 1
    tasks = [Task(i, spec, out_dir=out,
                  bag_path=out / f'{spec.run_id}_{spec.gating}.bag' if args.bag else None)
             for i, spec in enumerate(specs)]
    progress = Progress(sum(s.trials for s in specs), len(specs), enabled=not args.quiet, label=f'{PROG}: ')
    status = 0
    try:
        done = run_many(tasks, jobs, progress)
    except Interrupted as stop:
        done, status = stop.results, 130
    except KeyboardInterrupt:
        done, status = [], 130
    finally:
        progress.close()
    if not args.quiet:
        for result in done:
            print(_summary_line(result), flush=True)
        print(f'{PROG}: outputs in {out}', flush=True)
    if status:
        print(f'{PROG}: interrupted; the CSVs of the completed trials are written in {out}', file=sys.stderr)
    return status


def sweep_main(argv: Sequence[str], prog: str = f'{PROG} sweep') -> int:
    from navigation_strategies.experiments.sweep import Interrupted, SweepError, SweepPlan, run_sweep, write_sweep_outputs  # noqa: PLC0415

    args = _parser(prog, sweep=True).parse_args(argv)
    axes, seeds = _specs(args, sweep=True)
    try:
        plan = SweepPlan.grid(dict(axes), seeds)
    except SweepError as err:
        raise UsageError(str(err)) from None
    if not plan.specs:
        raise UsageError('the grid yields no runs')
    _validate(plan.specs)
    jobs = _jobs(args, os.cpu_count() or 1)
    out = _output_dir(prog, args.out or 'sweep')
    if out is None:
        return 1
    if not args.quiet:
        print(f'{prog}: {len(plan)} runs ({len(plan) // max(1, len(seeds))} combinations x {len(seeds)} seeds), '
              f'{jobs} jobs, into {out}', flush=True)
    try:
        done = run_sweep(plan, out, jobs=jobs, progress=not args.quiet, run_csvs=args.run_csvs)
    except (Interrupted, KeyboardInterrupt):
        print(f'{prog}: interrupted; the finished runs are kept in {out / "runs"} (run the same command to resume)',
              file=sys.stderr)
        return 130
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
