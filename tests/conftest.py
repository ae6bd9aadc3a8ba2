"""Shared fixtures: real roscore / roslaunch processes on free ports, always ended (helpers in tests/helpers.py); the
suite's order: the costly test files first."""

from __future__ import annotations

import sys
import time

import pytest

from tests.helpers import VENV_PYTHON, RosLaunch, cost_class


def pytest_collection_modifyitems(items):
    """The costliest files first (``COST_CLASS`` in tests/helpers.py), each file's tests together and in their own
    order (a stable sort)."""
    items.sort(key=lambda item: -cost_class(item.path))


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
