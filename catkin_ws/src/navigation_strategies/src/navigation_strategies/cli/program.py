"""What every command-line program shares: one-line usage errors, the exit statuses, and one command behind two names.

A :class:`Command` is a program's argument handling (``add_arguments``) and what it runs (``run``). The same
command is reached as a ``rosrun`` program (``rosrun navigation_strategies experiment``,
``python -m navigation_strategies.cli.experiment``) and as a subcommand of ``navstrat``
(:mod:`navigation_strategies.cli.navstrat`); :func:`run_command` gives both the same messages and exit statuses:

* 0 done; what ``run`` returns otherwise (1: an input or output could not be used, as each program documents);
* 2 a usage error: one line ``<prog>: error: <what>`` on stderr, nothing written;
* 130 interrupted by Ctrl-C (``<prog>: interrupted``);
* 1 an unexpected error: one line naming it (``NAVSTRAT_DEBUG=1`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import NamedTuple


class UsageError(Exception):
    """A bad command line; the message is the one line shown (after ``<prog>: error: ``).

    ``prog``: the (sub)command whose arguments were wrong, when the parser knows it better than the caller.
    """

    def __init__(self, message: str, prog: str | None = None) -> None:
        super().__init__(message)
        self.prog = prog


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line (raised as :class:`UsageError`), not a usage block and an exit."""

    def error(self, message: str):
        raise UsageError(message, self.prog)


class Command(NamedTuple):
    """One program: its name as a ``navstrat`` subcommand, its ``rosrun`` name, a summary, its arguments and its run.

    ``add_arguments(parser)`` declares the flags; ``run(args, prog)`` does the work and returns the exit status
    (raising :class:`UsageError` for a bad value found after parsing); ``prog`` prefixes its messages.
    """

    name: str
    program: str
    summary: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace, str], int]
    description: str = ''
    epilog: str | None = None


def build_parser(command: Command, prog: str) -> OneLineParser:
    parser = OneLineParser(prog=prog, description=command.description or command.summary, epilog=command.epilog)
    command.add_arguments(parser)
    return parser


def guarded(prog: str, function: Callable[[], int]) -> int:
    """``function()``'s exit status, with usage errors, Ctrl-C, a closed pipe and any other error as one line."""
    try:
        return function()
    except UsageError as err:
        print(f'{err.prog or prog}: error: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'{prog}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1
    except SystemExit as exit_:  # argparse's --help and --version
        return exit_.code if isinstance(exit_.code, int) else 0
    except Exception as err:  # never a traceback for the user; NAVSTRAT_DEBUG=1 shows it
        if os.environ.get('NAVSTRAT_DEBUG'):
            raise
        print(f'{prog}: error: {type(err).__name__}: {err} (internal error; NAVSTRAT_DEBUG=1 shows the traceback)',
              file=sys.stderr)
        return 1


def run_command(command: Command, argv: Sequence[str], prog: str | None = None) -> int:
    """Parses ``argv`` for ``command`` and runs it; the exit status (see the module docstring)."""
    prog = prog or command.program
    return guarded(prog, lambda: command.run(build_parser(command, prog).parse_args(list(argv)), prog))


def program_main(command: Command) -> Callable[[Sequence[str] | None], int]:
    """The ``main`` of a rosrun program: ``main()`` exits with the status; ``main(argv)`` returns it (tests, docs)."""
    def main(argv: Sequence[str] | None = None) -> int:
        status = run_command(command, sys.argv[1:] if argv is None else argv)
        if argv is None:
            raise SystemExit(status)
        return status

    main.__doc__ = f'``{command.program}``: {command.summary}'
    return main
