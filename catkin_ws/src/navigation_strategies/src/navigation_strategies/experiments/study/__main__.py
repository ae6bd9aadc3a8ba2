"""``make study``: ``python -m navigation_strategies.experiments.study`` (see the package's docstring)."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from navigation_strategies.experiments.cluster import ClusterError, connect, scheduler_address
from navigation_strategies.experiments.pool import BATCH_HELP, DEFAULT_BATCH
from navigation_strategies.experiments.study import __doc__ as STUDY_DOC

INTERRUPTED = 'study: interrupted; finished runs are kept in the cache, run again to resume'


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        msg = f'expected a positive integer, got {text!r}'
        raise argparse.ArgumentTypeError(msg)
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0:
        msg = f'expected a positive number, got {text!r}'
        raise argparse.ArgumentTypeError(msg)
    return value


DESCRIPTION = STUDY_DOC.splitlines()[0]
EPILOG = 'Output files: docs/outputs.md; the runs and the report: the package docstring.'


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument('--out', default='study', help='where REPORT.md and its PNGs go (default: study)')
    p.add_argument('--cache', default='results/study-cache',
                   help='sweep records of the runs, reused and resumed (default: results/study-cache)')
    p.add_argument('--jobs', type=positive_int, default=None, help='worker processes (default: the number of cores)')
    p.add_argument('--batch', type=positive_int, default=DEFAULT_BATCH, metavar='K', help=BATCH_HELP)
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='run on the Dask scheduler at ADDRESS (tcp://HOST:PORT; default $DASK_SCHEDULER_ADDRESS if set) '
                        'instead of local processes')
    p.add_argument('--seeds', type=positive_int, default=20, help='seeds of the main comparison (default: 20)')
    p.add_argument('--grid-seeds', type=positive_int, default=6,
                   help='seeds of the parameter and variant grids and of the lockstep runs (default: 6)')
    p.add_argument('--max-trial-duration', type=positive_float, default=300.0,
                   help='s; a trial ends (timed out) there (default: 300)')
    # quick checks only (default: the plan's, MAIN_TRIALS ...)
    p.add_argument('--main-trials', type=positive_int, default=None, help=argparse.SUPPRESS)
    p.add_argument('--long-trials', type=positive_int, default=None, help=argparse.SUPPRESS)
    p.add_argument('--grid-trials', type=positive_int, default=None, help=argparse.SUPPRESS)
    p.add_argument('--from-cache', action='store_true',
                   help='run nothing: write the report from the runs already in the cache (the sections whose runs '
                        'are missing say so)')
    p.add_argument('--graph', default=None,
                   help='a Markdown fragment to include (default: <out>/graph_vs_headless.md if it exists, as '
                        'bench/bench_graph_vs_headless.py --record --markdown writes it)')


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='study', description=DESCRIPTION, epilog=EPILOG)
    add_arguments(p)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    return run(parser().parse_args(argv))


def run(args, prog: str = 'study') -> int:
    """The study of the parsed ``args`` (``navstrat study`` parses them too); the exit status."""
    try:
        scheduler = scheduler_address(args.scheduler)
        if scheduler is not None and args.jobs is not None:
            raise ClusterError('--jobs and a Dask scheduler exclude each other')
        cluster = connect(scheduler) if scheduler is not None and not args.from_cache else None
    except ClusterError as err:
        print(f'{prog}: error: {err}', file=sys.stderr)
        return 2
    args.jobs = args.jobs or os.cpu_count() or 1
    with cluster or contextlib.nullcontext():
        return _study(args, cluster)


def _study(args, cluster) -> int:
    # the study's modules (scipy.stats among them) load only when a study runs, not for `navstrat --help`
    from navigation_strategies.experiments.study.plan import (  # noqa: PLC0415
        GRID_TRIALS, LONG_TRIALS, MAIN_TRIALS, Plan, run_groups, search_combination)
    from navigation_strategies.experiments.study.report import Meta, write_report  # noqa: PLC0415
    from navigation_strategies.experiments.sweep import Interrupted, RunFailed  # noqa: PLC0415

    out, cache = Path(args.out), Path(args.cache)
    plan = Plan(args.seeds, args.grid_seeds, args.max_trial_duration, args.main_trials or MAIN_TRIALS,
                args.grid_trials or GRID_TRIALS, args.long_trials or LONG_TRIALS)
    start = time.monotonic()
    runs_dir = cache / 'runs'
    before = len(list(runs_dir.glob('*.json'))) if runs_dir.exists() else 0
    runs, trials = plan.size()
    where = (f'{args.jobs} jobs' if cluster is None else cluster.describe()) + f', batches of {args.batch} runs'
    print(f'study: {runs} runs, {trials} trials (+ the combination search) into {cache}; {where}', flush=True)
    run = not args.from_cache
    try:
        groups = run_groups(plan.groups, cache, args.jobs, run=run, partial=plan.world_groups, scheduler=cluster,
                            batch=args.batch)
        search = search_combination(plan, groups, cache, args.jobs, run=run, scheduler=cluster, batch=args.batch)
    except (KeyboardInterrupt, Interrupted):
        print(INTERRUPTED, file=sys.stderr)
        return 130
    except (RunFailed, ClusterError) as err:  # finished runs are in the cache
        print(f'study: {err}', file=sys.stderr)
        return 1
    after = len(list(runs_dir.glob('*.json'))) if runs_dir.exists() else 0
    graph_path = Path(args.graph) if args.graph else out / 'graph_vs_headless.md'
    graph = graph_path.read_text() if graph_path.exists() else None
    numbers_path = graph_path.with_suffix('.json')
    rtf1_path = graph_path.with_name('graph_timing_rtf1.md')
    original_path = out / 'original_nodes.md'
    meta = Meta(date=time.strftime('%Y-%m-%d'), ran=after - before, wall=time.monotonic() - start, jobs=args.jobs,
                cache=str(cache), batch=args.batch, graph=graph,
                graph_numbers=json.loads(numbers_path.read_text()) if graph and numbers_path.exists() else None,
                graph_rtf1=rtf1_path.read_text() if graph and rtf1_path.exists() else None,
                original_nodes=original_path.read_text() if original_path.exists() else None,
                complete=search is not None and all(k in groups and groups[k].n == len(specs)
                                                    for k, specs in plan.groups.items()))
    path = write_report(out, groups, plan, search, meta)
    print(f'study: wrote {path} and its figures in {out}/ ({(time.monotonic() - start) / 60:.1f} min)', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
