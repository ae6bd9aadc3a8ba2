"""Shared fixtures: real roscore / roslaunch processes on free ports, always ended (helpers in tests/helpers.py); the
suite's order: the costly test files first; the CPU each test file took, printed at the end."""

from __future__ import annotations

import collections
import os
import sys
import time

import pytest

from tests.helpers import VENV_PYTHON, RosLaunch, cost_class


def pytest_collection_modifyitems(items):
    """The costliest files first (``COST_CLASS`` in tests/helpers.py), each file's tests together and in their own
    order (a stable sort)."""
    items.sort(key=lambda item: -cost_class(item.path))


# -- the CPU each test file takes: this process's and that of the processes it started and waited for (roslaunch's
# nodes, the CLIs, pip...), setup and teardown included; a process still running at the test's end (the shared
# roscore, a Dask cluster of the module) is counted when it is waited for, or not at all.

CPU_SECONDS = pytest.StashKey[float]()
#: CPU seconds per test file, summed on the process that reports (the xdist controller: its workers' reports).
_cpu_per_file: collections.Counter = collections.Counter()


def _cpu_now() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _counting_cpu(item):
    """The body of a hook wrapper of a test's phase: adds the phase's CPU to the test's, whether it passed or not."""
    start = _cpu_now()
    try:
        return (yield)
    finally:
        item.stash[CPU_SECONDS] = item.stash.get(CPU_SECONDS, 0.0) + _cpu_now() - start


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    return (yield from _counting_cpu(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    return (yield from _counting_cpu(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item, nextitem):
    return (yield from _counting_cpu(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    if call.when == 'teardown':
        report.user_properties.append(('cpu_seconds', round(item.stash.get(CPU_SECONDS, 0.0), 2)))
    return report


def pytest_runtest_logreport(report):
    _cpu_per_file[report.nodeid.split('::')[0]] += dict(report.user_properties).get('cpu_seconds', 0.0)


def pytest_terminal_summary(terminalreporter):
    if not _cpu_per_file:
        return
    total = sum(_cpu_per_file.values())
    terminalreporter.write_sep('=', f'CPU per test file: {total:.0f} s in all (with the processes each started)')
    for path, seconds in _cpu_per_file.most_common(12):
        terminalreporter.write_line(f'{seconds:7.1f} s  {path}')


@pytest.fixture
def roslaunch(tmp_path, shared_master):
    """Factory: roslaunch(*args) starts one on the shared roscore (``own_master=True``: with a roscore of its own, for a
    test that kills nodes, whose registrations would outlive it); every one started is ended at teardown, and the
    parameters they set are deleted from the shared master."""
    started: list[RosLaunch] = []
    before = shared_master.param_names()

    def start(*args: str, own_master: bool = False, **kwargs) -> RosLaunch:
        if not own_master and kwargs.get('command', ('roslaunch',)) == ('roslaunch',):
            kwargs.setdefault('port', shared_master.port)
        launch = RosLaunch(tmp_path, *args, **kwargs)
        started.append(launch)
        return launch

    yield start
    for launch in started:
        launch.stop()
    shared_master.delete_params(shared_master.param_names() - before)


@pytest.fixture(scope='session')
def shared_master(tmp_path_factory):
    """One roscore for every test's nodes and launch files that need none of their own (see ``roslaunch`` and
    ``roscore``): a master starts once per session, not once per test."""
    core = RosLaunch(tmp_path_factory.mktemp('shared_master'), command=('roscore',))
    try:
        deadline = time.monotonic() + 60
        while not core.master_is_up():
            if time.monotonic() > deadline or core.proc.poll() is not None:
                pytest.fail('roscore did not start: ' + core.log())
            time.sleep(0.1)
        yield core
    finally:
        core.stop()


@pytest.fixture
def roscore(shared_master):
    """The shared roscore (a RosLaunch: .env, .run(), .log()); the parameters the test set are deleted after it, so
    the next test finds the master as this one did."""
    before = shared_master.param_names()
    yield shared_master
    shared_master.delete_params(shared_master.param_names() - before)


@pytest.fixture
def python():
    """The venv's interpreter (the one the nodes run under)."""
    return str(VENV_PYTHON if VENV_PYTHON.exists() else sys.executable)
