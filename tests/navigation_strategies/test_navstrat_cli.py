"""``navstrat``: one command whose subcommands are the rosrun programs themselves (same flags, messages, statuses)."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

from navigation_strategies.cli import navstrat
from navigation_strategies.cli.program import Command, UsageError, run_command

REPO = Path(__file__).resolve().parents[2]
PYTHON = str(REPO / '.venv' / 'bin' / 'python') if (REPO / '.venv' / 'bin' / 'python').exists() else sys.executable
#: Each subcommand's rosrun program: the module whose ``main`` its shim calls.
PROGRAMS = {
    'experiment': 'navigation_strategies.cli.experiment',
    'sweep': 'navigation_strategies.cli.sweep',
    'study': 'navigation_strategies.experiments.study.__main__',
    'analyze-bag': 'navigation_strategies.cli.analyze_bag',
    'compare-runs': 'navigation_strategies.cli.compare_runs',
    'export-world': 'navstrat_sim.export_world',
}


def run(capsys, main, *argv) -> tuple[int, str, str]:
    try:
        status = main(list(argv))
    except SystemExit as exit_:  # export_world's and the study's own argparse parsers end on --help
        status = exit_.code
    out, err = capsys.readouterr()
    return status, out, err


def test_navstrat_alone_prints_its_help_and_exits_2(capsys):
    status, out, err = run(capsys, navstrat.main)
    assert (status, out) == (2, '')
    assert err.startswith('usage: navstrat [-h] [--version] COMMAND ...')
    for command in navstrat.COMMANDS:
        assert re.search(rf'^    {command.name}\b', err, re.MULTILINE), command.name


def test_an_unknown_subcommand_is_one_line_listing_the_valid_ones(capsys):
    status, out, err = run(capsys, navstrat.main, 'experiments', '--trials', '3')
    assert (status, out) == (2, '')
    (line,) = err.splitlines()
    assert line.startswith("navstrat: error: argument COMMAND: invalid choice: 'experiments'")
    assert all(f"'{command.name}'" in line for command in navstrat.COMMANDS)


def test_the_version_is_the_packages(capsys):
    import navigation_strategies

    with pytest.raises(SystemExit) as exit_:
        navstrat.parser().parse_args(['--version'])
    assert exit_.value.code == 0
    assert capsys.readouterr().out == f'navstrat {navigation_strategies.__version__}\n'
    assert run(capsys, navstrat.main, '--version')[:2] == (0, f'navstrat {navigation_strategies.__version__}\n')


@pytest.mark.parametrize('name', sorted(PROGRAMS))
def test_each_subcommand_has_the_flags_of_its_rosrun_program(capsys, monkeypatch, name):
    monkeypatch.setenv('COLUMNS', '100')
    program = importlib.import_module(PROGRAMS[name])
    _, own, _ = run(capsys, program.main, '--help')
    status, via_navstrat, err = run(capsys, navstrat.main, name, '--help')
    assert (status, err) == (0, '')
    command = next(c for c in navstrat.COMMANDS if c.name == name)

    def options(text: str) -> str:  # the help after the usage lines (which wrap after the program's name)
        return text.split('\n\n', 1)[1]

    assert own.startswith(f'usage: {command.program} ') and via_navstrat.startswith(f'usage: navstrat {name} ')
    assert options(via_navstrat) == options(own)


@pytest.mark.parametrize(('name', 'argv', 'line'), [
    ('experiment', ['--gamma', '1'], 'argument --gamma: gamma must be in [0, 1), got 1.0'),
    ('sweep', ['--alpha', ','], 'the grid yields no runs'),
    ('analyze-bag', ['x.bag', '--trajectories', 'first'], "argument --trajectories: 'first' is not a trial number"),
    ('compare-runs', ['--labels'], 'argument --labels: expected one argument'),
])
def test_a_bad_value_gives_the_programs_line_under_either_name(capsys, name, argv, line):
    program = importlib.import_module(PROGRAMS[name])
    command = next(c for c in navstrat.COMMANDS if c.name == name)
    for main, args, prog in ((program.main, argv, command.program), (navstrat.main, [name, *argv], f'navstrat {name}')):
        status, out, err = run(capsys, main, *args)
        assert (status, out) == (2, '')
        (shown,) = err.splitlines()
        assert shown.startswith(f'{prog}: error: ') and line in shown


def test_python_m_navstrat_is_the_command(tmp_path):
    done = subprocess.run([PYTHON, '-m', 'navstrat', 'export-world', 'entonnoir', 'out.xml'], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith('navstrat export-world: wrote ')
    assert (tmp_path / 'out.xml').exists() and (tmp_path / 'out.pbm').exists()


def test_a_program_never_shows_a_traceback(capsys, monkeypatch):
    def broken(args, prog):
        raise RuntimeError('the disk said no')

    command = Command('x', 'x', 'a program that fails', lambda parser: None, broken)
    monkeypatch.delenv('NAVSTRAT_DEBUG', raising=False)
    assert run_command(command, []) == 1
    assert capsys.readouterr().err == ('x: error: RuntimeError: the disk said no (internal error; NAVSTRAT_DEBUG=1 '
                                       'shows the traceback)\n')

    def refused(args, prog):
        raise UsageError('--frob wants a number')

    assert run_command(command._replace(run=refused), [], 'navstrat x') == 2
    assert capsys.readouterr().err == 'navstrat x: error: --frob wants a number\n'
