"""The suite's order: the costly test files first, each file's tests together (what pytest-xdist's ``loadfile``
hands out, in that order, under ``make test``); the CPU per test file it prints at its end."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.helpers import COST_CLASS, REPO, cost_class


def test_the_files_run_costliest_first_each_in_one_stretch(request):
    files = [item.path for item in request.session.items]
    stretches = [path for k, path in enumerate(files) if k == 0 or files[k - 1] != path]
    assert len(stretches) == len(set(stretches))  # no file's tests split up
    classes = [cost_class(path) for path in stretches]
    assert classes == sorted(classes, reverse=True), list(zip(classes, (p.name for p in stretches)))


def test_every_file_the_cost_classes_name_is_a_test_file():
    names = {path.name for path in (REPO / 'tests').rglob('test_*.py')}
    assert set(COST_CLASS) <= names
    assert sorted(set(COST_CLASS.values())) == [1, 2, 3]


def test_the_suite_ends_with_the_cpu_of_each_test_file_its_child_processes_included(tmp_path):
    """A test that only waits for a child burning CPU costs that CPU (a second of it at the least)."""
    (tmp_path / 'test_burn.py').write_text(
        'import subprocess, sys\n\n\n'
        'def test_a_child_burning_a_second_of_cpu():\n'
        '    subprocess.run([sys.executable, "-c", "import time\\nend = time.process_time() + 1.2\\n'
        'while time.process_time() < end: pass"], check=True, timeout=120)\n')
    pytest = [sys.executable, '-m', 'pytest', '-n', '0', '-q', '-p', 'no:cacheprovider', '-p', 'tests.conftest']
    done = subprocess.run([*pytest, '--rootdir', str(tmp_path), '-c', os.devnull, str(tmp_path / 'test_burn.py')],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    lines = done.stdout.splitlines()
    at = next(i for i, line in enumerate(lines) if 'CPU per test file: ' in line)
    seconds, path = lines[at + 1].split(' s  ')
    assert path == 'test_burn.py' and float(seconds) >= 1.0, lines[at:at + 2]
