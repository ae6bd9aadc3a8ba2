"""``experiment``: headless runs of the practical (docs/timing.md), one or several seeds.

Usage::

    experiment [--gating G] [--trials N] [--seed S] [--seeds K] [--alpha A] [--beta B] [--gamma C]
               [--world W] [--timing ros|lockstep] [--bump-reward tick|onset]
               [--wall-follower original|fixed] [--start-heading uniform|original]
               [--terminal tutorial|textbook] [--reward tutorial|distance] [--goal-radius R]
               [--max-trial-duration T] [--out DIR] [--bag] [--jobs J | --scheduler ADDRESS] [--quiet]

Also ``navstrat experiment ...`` and, without sourcing ROS, ``python -m navigation_strategies.cli.experiment ...``.

It runs seeds S .. S+K-1 (``--seeds K``, default 1), in ``--jobs``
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

``--scheduler tcp://HOST:PORT`` (or the ``DASK_SCHEDULER_ADDRESS``
environment variable) runs every run as a task on that Dask distributed
cluster instead of local processes (not with ``--jobs`` or ``--bag``): the
workers return the results and this process writes every file, so the tables
are the same as a local run's (docs/dask.md).

Exit status: 0 done; 2 bad input (one line on stderr: unknown option or
value, alpha outside (0, 1], gamma outside [0, 1), zero trials, a world that
does not load, a scheduler address that is malformed or does not answer,
workers that cannot run the project's code, Dask not installed); 130 interrupted
by Ctrl-C (the CSVs of the completed trials are written); 1 when the outputs
cannot be written (an output directory that cannot be created or written, or
whose disk is nearly full, is found before the first run) or a run fails.
"""

from __future__ import annotations

import sys

from navigation_strategies.cli import run_options
from navigation_strategies.cli.program import Command, program_main
from navigation_strategies.core.contract import OUTPUT_DIR
from navigation_strategies.experiments.specs import RunSpec, summary_line
from navigation_strategies.io import results_csv as results

PROG = 'experiment'


def add_arguments(parser) -> None:
    run_options.add_run_arguments(parser, sweep=False)
    parser.add_argument('--bag', action='store_true', help='also write <id>_<gating>.bag (the live topics)')


def run(args, prog: str = PROG) -> int:
    from navigation_strategies.experiments.pool import Interrupted, Progress, RunFailed, Task, run_many  # noqa: PLC0415

    axes, seeds = run_options.axes_and_seeds(args, sweep=False)
    base = RunSpec(**{name: values[0] for name, values in axes.items()})
    specs = [base.with_(seed=seed) for seed in seeds]
    run_options.validate(specs)
    address = run_options.scheduler(args)
    jobs = 1 if args.jobs is None else args.jobs
    with run_options.connect(address) as cluster:
        out = run_options.output_dir(prog, args.out or OUTPUT_DIR)
        if out is None:
            return 1
        if cluster is not None and not args.quiet:
            print(f'{prog}: {cluster.describe()}', file=sys.stderr, flush=True)
        tasks = [Task(i, spec, out_dir=out,
                      bag_path=results.bag_path(out, spec.run_id, spec.gating) if args.bag else None)
                 for i, spec in enumerate(specs)]
        progress = Progress(sum(s.trials for s in specs), len(specs), enabled=not args.quiet, label=f'{prog}: ')
        status, failed = 0, None
        try:
            done = run_many(tasks, jobs, progress, cluster=cluster, batch=args.batch)
        except Interrupted as stop:
            done, status = stop.results, 130
        except RunFailed as failure:
            done, status, failed = failure.results, 1, failure
        except KeyboardInterrupt:
            done, status = [], 130
        finally:
            progress.close()
    if failed is not None:
        print(f'{prog}: {failed}', file=sys.stderr)
    if not args.quiet:
        for result in done:
            print(summary_line(result), flush=True)
        print(f'{prog}: outputs in {out}', flush=True)
    if status == 130:
        where = '; the runs in flight on the cluster were cancelled' if cluster is not None else ''
        print(f'{prog}: interrupted; the CSVs of the completed trials are written in {out}{where}', file=sys.stderr)
    return status


COMMAND = Command('experiment', PROG, 'headless runs of the practical, one or several seeds', add_arguments, run,
                  description=__doc__.split('\n\n')[0])
main = program_main(COMMAND)

if __name__ == '__main__':
    main()
