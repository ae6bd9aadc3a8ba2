"""Shared fixtures: real roscore / roslaunch processes on free ports, always ended (helpers in tests/helpers.py)."""

from __future__ import annotations

import sys
import time

import pytest

from tests.helpers import VENV_PYTHON, RosLaunch


@pytest.fixture
def roslaunch(tmp_path):
    """Factory: roslaunch(*args) starts one; every one started is ended at teardown."""
    started: list[RosLaunch] = []

    def start(*args: str, **kwargs) -> RosLaunch:
        launch = RosLaunch(tmp_path, *args, **kwargs)
        started.append(launch)
        return launch

    yield start
    for launch in started:
        launch.stop()


@pytest.fixture
def roscore(roslaunch):
    """A bare roscore on a free port (a RosLaunch: .env, .run(), .log())."""
    core = roslaunch(command=('roscore',))
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        if core.run('rosnode', 'list', timeout=10).returncode == 0:
            return core
        time.sleep(0.3)
    pytest.fail('roscore did not start: ' + core.log())


@pytest.fixture
def python():
    """The venv's interpreter (the one the nodes run under)."""
    return str(VENV_PYTHON if VENV_PYTHON.exists() else sys.executable)
