"""``sweep``: parameter grids of headless runs, in parallel, resumable (every run flag takes a list).

Usage::

    sweep [the options of experiment, each taking a comma-separated list of values] [--no-plots] [--run-csvs]

Also ``navstrat sweep ...`` and, without sourcing ROS, ``python -m navigation_strategies.cli.sweep ...``.

It runs the product of the value lists and the seeds into DIR (default
``sweep``): ``runs/<key>.json`` per finished run (an interrupted sweep
resumes: runs already done by the same code on the same world content are
skipped), ``sweep.csv`` (one row per run and
trial), ``summary.csv`` / ``summary.md`` (per combination: average duration
and bumps, mean and spread across seeds) and ``boxplots.png``. ``--jobs``
defaults to the number of cores there; ``--scheduler`` as for ``experiment``.

Exit status: as ``experiment``'s (2 also for a grid with no runs); 130 keeps
the finished runs (run the same command to resume).
"""

from __future__ import annotations

import os
import sys

from navigation_strategies.cli import run_options
from navigation_strategies.cli.program import Command, UsageError, program_main

PROG = 'sweep'


def add_arguments(parser) -> None:
    run_options.add_run_arguments(parser, sweep=True)
    parser.add_argument('--no-plots', action='store_true', help='no boxplots.png')
    parser.add_argument('--run-csvs', action='store_true', help="also each run's CSVs (docs/outputs.md) under runs/")


def run(args, prog: str = PROG) -> int:
    from navigation_strategies.experiments.sweep import (  # noqa: PLC0415
        Interrupted, RunFailed, SweepError, SweepPlan, run_sweep, write_sweep_outputs)

    axes, seeds = run_options.axes_and_seeds(args, sweep=True)
    try:
        plan = SweepPlan.grid(dict(axes), seeds)
    except SweepError as err:
        raise UsageError(str(err)) from None
    if not plan.specs:
        raise UsageError('the grid yields no runs')
    run_options.validate(plan.specs)
    address = run_options.scheduler(args)
    jobs = (os.cpu_count() or 1) if args.jobs is None else args.jobs
    with run_options.connect(address) as cluster:
        out = run_options.output_dir(prog, args.out or run_options.SWEEP_OUTPUT_DIR)
        if out is None:
            return 1
        if not args.quiet:
            where = f'on the Dask scheduler {address}' if cluster is not None else f'{jobs} jobs'
            print(f'{prog}: {len(plan)} runs ({len(plan) // max(1, len(seeds))} combinations x {len(seeds)} seeds), '
                  f'{where}, into {out}', flush=True)
            if cluster is not None:
                print(f'{prog}: {cluster.describe()}', file=sys.stderr, flush=True)
        try:
            done = run_sweep(plan, out, jobs=jobs, progress=not args.quiet, run_csvs=args.run_csvs, scheduler=cluster,
                             batch=args.batch)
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


COMMAND = Command('sweep', PROG, 'parameter grids of headless runs, in parallel, resumable', add_arguments, run,
                  description=__doc__.split('\n\n')[0])
main = program_main(COMMAND)

if __name__ == '__main__':
    main()
