"""The bag recorder's handling of its rosbag child (no ROS master needed)."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

from navigation_strategies.nodes.recorder_node import stop_recording


def child(code: str) -> subprocess.Popen:
    """A child that has set itself up (printed 'ready') before the test signals it."""
    script = textwrap.dedent(code) + '\nprint("ready", flush=True)\nimport time\ntime.sleep(60)\n'
    proc = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline() == 'ready\n'
    return proc


def test_a_rosbag_that_closes_on_sigint_is_stopped_by_it():
    proc = child('import signal, sys\nsignal.signal(signal.SIGINT, lambda *_: sys.exit(3))')  # as rosbag: close, exit
    stop_recording(proc, timeout=30)
    assert proc.returncode == 3
    proc.stdout.close()


def test_a_rosbag_that_ignores_sigint_is_killed_and_reaped_before_stop_recording_returns():
    proc = child('import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)')
    stop_recording(proc, timeout=0.5)
    assert proc.returncode == -signal.SIGKILL  # reaped: no zombie, nothing writes the bag any more
    proc.stdout.close()
