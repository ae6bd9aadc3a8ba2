"""``analyze_bag``: the tutorial's CSVs, plots and trajectory pictures from recorded bags.

Usage::

    analyze_bag BAG [BAG ...] [--out DIR] [--trajectories 1,96,101|all|none] [--gif] [--world WORLD] [--no-plots]

Also ``navstrat analyze-bag ...`` and, without sourcing ROS, ``python -m navigation_strategies.cli.analyze_bag ...``.

It reads the bags (one run or several, told apart by their
run_info; a run may span several bags, given in recording order) and
writes, per run, into DIR (default ``./analysis``): the tutorial's CSVs (docs/outputs.md)
(byte-identical to the gating node's), ``<id>_LearningCurve_<gating>_<p>.png``,
``<id>_Boxplots_<gating>_<p>.png`` and ``<id>_Trajectory_<k>_<gating>_<p>.png``
(and ``.gif`` with ``--gif``) for the requested trials (default: the first
and the last). It prints a summary per run on stdout.

Exit status: 0 when everything was read and written (warnings, e.g. a bag
whose index was damaged but whose every record was read, are printed and
leave it 0); 1 when some input was bad (missing file, truncated bag,
unreadable records, no project topics, unknown trial, ...): whatever could
be analysed still is, and each problem is one line on stderr; 2 for a usage
error.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Iterable
from pathlib import Path

from navigation_strategies.analysis.run_outputs import ALL_TRIALS, DEFAULT_TRIALS, NO_TRIALS, write_run_analysis
from navigation_strategies.cli.program import Command, program_main
from navigation_strategies.io.bag_reader import BagAnalysisError, Problem
from navigation_strategies.io.results_csv import ResultsError
from navigation_strategies.io.run_assembly import analyse_bags, summary_lines

PROG = 'analyze_bag'
DEFAULT_OUT = Path('analysis')


class CliError(Exception):
    """A request the CLI cannot carry out (bad option value)."""


class Reporter:
    """Progress on stdout, problems on stderr (one line each); remembers whether an error was reported."""

    def __init__(self, prog: str) -> None:
        self.prog = prog
        self.failed = False

    def say(self, text: str = '') -> None:
        print(text, flush=True)

    def problems(self, problems: Iterable[Problem]) -> None:
        for problem in problems:
            self.failed |= problem.severity == 'error'
            print(f'{self.prog}: {problem.severity}: {problem.message}', file=sys.stderr, flush=True)

    def error(self, message: str) -> None:
        self.problems([Problem('error', message)])

    def warning(self, message: str) -> None:
        self.problems([Problem('warning', message)])


def parse_trial_list(text: str | None) -> list[int] | str:
    """``1,96,101`` -> [1, 96, 101]; ``all``, ``none`` or None (default: first and last) as words."""
    if text is None:
        return DEFAULT_TRIALS
    text = text.strip().lower()
    if text in (ALL_TRIALS, NO_TRIALS):
        return text
    numbers = []
    for part in text.split(','):
        part = part.strip()
        if re.fullmatch(r'\d+-\d+', part):
            first, last = (int(v) for v in part.split('-'))
            numbers.extend(range(first, last + 1))
        elif part.isdigit():
            numbers.append(int(part))
        elif part:
            msg = f'--trajectories: {part!r} is not a trial number (use e.g. 1,96,101, 1-5, all or none)'
            raise CliError(msg)
    return list(dict.fromkeys(numbers))


def _trial_list_type(text: str) -> list[int] | str:
    """argparse ``type=`` of ``--trajectories`` (its default, ``'default'``, is kept as the word)."""
    if text == DEFAULT_TRIALS:
        return text
    try:
        return parse_trial_list(text)
    except CliError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix('--trajectories: ')) from None


def add_arguments(parser) -> None:
    parser.add_argument('bags', nargs='+', type=Path, metavar='BAG', help='ROS1 bag(s), in recording order')
    parser.add_argument('--out', type=Path, default=DEFAULT_OUT, help='output directory (default: ./analysis)')
    parser.add_argument(
        '--trajectories', metavar='TRIALS', default=DEFAULT_TRIALS, type=_trial_list_type,
        help='trials to draw: e.g. 1,96,101 or 1-5, all, none (default: the first and the last)',
    )
    parser.add_argument('--gif', action='store_true', help='also an animated GIF of each drawn trajectory')
    parser.add_argument('--world', default=None, help='world file (or name) for the field picture (default: the run\'s)')
    parser.add_argument('--no-plots', action='store_true', help='CSVs only')


def reporting_errors(prog: str, function) -> int:
    """``function(reporter)``'s status; an input or output that cannot be used (OSError included) is one line and 1."""
    reporter = Reporter(prog)
    try:
        return function(reporter)
    except (BagAnalysisError, ResultsError, CliError, OSError) as err:
        detail = f'{err.strerror}: {err.filename}' if isinstance(err, OSError) and err.strerror else str(err)
        print(f'{prog}: error: {detail}', file=sys.stderr)
        return 1


def run(args, prog: str = PROG) -> int:
    def analyse(reporter: Reporter) -> int:
        reporter.say(f'reading {len(args.bags)} bag(s)...')
        analysis = analyse_bags(args.bags)
        reporter.problems(analysis.problems)
        if not analysis.runs:
            reporter.error('nothing to analyse')
            return 1
        for recording in analysis.runs:
            reporter.say()
            for line in summary_lines(recording):
                reporter.say(line)
            written, problems = write_run_analysis(recording, args.out, plots=not args.no_plots,
                                                   trajectories=args.trajectories, world=args.world, gif=args.gif)
            reporter.problems(problems)
            reporter.say(f'    wrote {len(written)} file(s) in {args.out}/: ' + ', '.join(p.name for p in written))
        return 1 if reporter.failed else 0

    return reporting_errors(prog, analyse)


COMMAND = Command('analyze-bag', PROG, "the tutorial's CSVs, plots and trajectory pictures from recorded bags",
                  add_arguments, run,
                  description="The tutorial's CSVs (Trials, Stats, Bumps, Q-values), learning curve, boxplots and "
                              'trajectory pictures from ROS1 bags of navstrat runs.')
main = program_main(COMMAND)

if __name__ == '__main__':
    main()
