"""``compare_runs``: runs side by side (the tutorial's alpha / beta / gamma studies).

Usage::

    compare_runs RUN [RUN ...] [--labels L1,L2,...] [--out DIR] [--name NAME] [--no-plots]

Also ``navstrat compare-runs ...`` and, without sourcing ROS, ``python -m navigation_strategies.cli.compare_runs ...``.

It takes runs as bags (every run in them) or Trials CSVs, each optionally
labelled ``LABEL=PATH`` (or with ``--labels``), prints the table of average
duration and bumps per run, and writes ``<NAME>_Compare.csv`` and
``<NAME>_Compare.png`` (boxplots side by side) into DIR
(:mod:`navigation_strategies.analysis.comparison`).

Exit status: as ``analyze_bag``'s (1: some input was bad, the others are still compared).
"""

from __future__ import annotations

from pathlib import Path

from navigation_strategies.analysis.comparison import comparison_rows, load_runs, table_lines, write_comparison
from navigation_strategies.cli.analyze_bag import DEFAULT_OUT, Reporter, reporting_errors
from navigation_strategies.cli.program import Command, program_main

PROG = 'compare_runs'


def add_arguments(parser) -> None:
    parser.add_argument('runs', nargs='+', metavar='RUN', help='bag or Trials CSV, optionally LABEL=PATH')
    parser.add_argument('--labels', default=None, help='comma-separated labels, in the order of the runs')
    parser.add_argument('--out', type=Path, default=DEFAULT_OUT, help='output directory (default: ./analysis)')
    parser.add_argument('--name', default='comparison', help='output file prefix (default: comparison)')
    parser.add_argument('--no-plots', action='store_true', help='table and CSV only')


def run(args, prog: str = PROG) -> int:
    def compare(reporter: Reporter) -> int:
        labels = [label.strip() for label in args.labels.split(',')] if args.labels else None
        if labels is not None and len(labels) != len(args.runs):
            what = ('the last run(s) get default labels' if len(labels) < len(args.runs)
                    else f'the last {len(labels) - len(args.runs)} label(s) are not used')
            reporter.warning(f'--labels gives {len(labels)} label(s) for {len(args.runs)} run(s): {what}')
        runs, problems = load_runs(args.runs, labels)
        reporter.problems(problems)
        for compared in runs:
            if not compared.trials:
                reporter.warning(f'{compared.label}: no trial, left out')
        if not any(r.trials for r in runs):
            reporter.error('nothing to compare')
            return 1
        for line in table_lines(comparison_rows(runs)):
            reporter.say(line)
        written = write_comparison(args.out, args.name, runs, plots=not args.no_plots)
        reporter.say(f'wrote {", ".join(str(p) for p in written)}')
        return 1 if reporter.failed else 0

    return reporting_errors(prog, compare)


COMMAND = Command('compare-runs', PROG, 'runs side by side: average duration and bumps, boxplots', add_arguments, run,
                  description="Average duration and bumps per run, and boxplots side by side (the tutorial's alpha / "
                              'beta / gamma studies). A RUN is a bag (each run in it) or a Trials CSV, optionally '
                              'LABEL=PATH.')
main = program_main(COMMAND)

if __name__ == '__main__':
    main()
