"""``navstrat``: the practical's programs as one command (also ``python -m navstrat``), with or without ROS.

Usage::

    navstrat COMMAND [options]          navstrat COMMAND --help      navstrat --version

========================  =====================================================  ==============================
command                   what it does                                           the same as
========================  =====================================================  ==============================
``experiment``            headless runs, one or several seeds                    ``rosrun navigation_strategies experiment``
``sweep``                 parameter grids of headless runs                       ``rosrun navigation_strategies sweep``
``study``                 the tutorial's whole analysis into ``study/REPORT.md``  ``make study``
``analyze-bag``           the tutorial's CSVs and pictures from bags             ``rosrun navigation_strategies analyze_bag``
``compare-runs``          runs side by side                                      ``rosrun navigation_strategies compare_runs``
``export-world``          a world as fastsim XML + PBM                           ``rosrun navstrat_sim export_world``
========================  =====================================================  ==============================

Each subcommand is the very program it names (the same :class:`~navigation_strategies.cli.program.Command`):
the same flags, outputs, messages (prefixed ``navstrat <command>:``) and exit statuses. ``navstrat`` alone
prints this help and exits with status 2; an unknown command is one line listing the valid ones (status 2).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import navstrat_sim.export_world as export_world
from navigation_strategies import __version__
from navigation_strategies.cli import analyze_bag, compare_runs, experiment, sweep
from navigation_strategies.cli.program import Command, OneLineParser, guarded
from navigation_strategies.experiments.study import __main__ as study

PROG = 'navstrat'
DESCRIPTION = "The navigation strategies practical's programs as one command, with or without ROS."

#: The subcommands, in the order ``navstrat --help`` lists them.
COMMANDS = (
    experiment.COMMAND,
    sweep.COMMAND,
    Command('study', 'study', "the tutorial's whole analysis, headless over many seeds, into REPORT.md",
            study.add_arguments, study.run, description=study.DESCRIPTION, epilog=study.EPILOG),
    analyze_bag.COMMAND,
    compare_runs.COMMAND,
    Command('export-world', 'export_world', 'a world as a fastsim settings XML + PBM pair', export_world.add_arguments,
            export_world.run, description=export_world.DESCRIPTION),
)


def parser() -> OneLineParser:
    top = OneLineParser(prog=PROG, description=DESCRIPTION, epilog=f'`{PROG} COMMAND --help` for the options of one.')
    top.add_argument('--version', action='version', version=f'{PROG} {__version__}')
    commands = top.add_subparsers(dest='command', metavar='COMMAND', title='commands', parser_class=OneLineParser)
    for command in COMMANDS:
        sub = commands.add_parser(command.name, help=command.summary, description=command.description or command.summary,
                                  epilog=command.epilog)
        command.add_arguments(sub)
    return top


def main(argv: Sequence[str] | None = None) -> int:
    """``navstrat ...``: exits with the command's status (``main(argv)`` returns it instead)."""
    status = guarded(PROG, lambda: _dispatch(sys.argv[1:] if argv is None else argv))
    if argv is None:
        raise SystemExit(status)
    return status


def _dispatch(argv: Sequence[str]) -> int:
    top = parser()
    args = top.parse_args(list(argv))
    if args.command is None:
        top.print_help(sys.stderr)
        return 2
    command = next(c for c in COMMANDS if c.name == args.command)
    prog = f'{PROG} {command.name}'
    return guarded(prog, lambda: command.run(args, prog))


if __name__ == '__main__':
    main()
