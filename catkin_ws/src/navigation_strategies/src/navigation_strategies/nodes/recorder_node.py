"""bag_recorder: records a run into <output_dir>/<run_id>_<gating>.bag, named from the latched run_info.

Thin wrapper around ``rosbag record``: it waits for run_info (so the bag can
be named as docs/outputs.md says), records the project's topics, and on
shutdown (the end of the run, or Ctrl-C) lets rosbag receive for
``FLUSH_DELAY`` more, then stops it with SIGINT and waits for it to close
the bag, so a ``.bag`` is left, never a ``.bag.active``.
Private params: ``~output_dir`` (results), ``~topics`` (regex of the topics
to record; default the simulator's, the strategies' and /tf) and ``~exclude``
(regex of topics not to record; default the lockstep protocol's, whose content
the other topics already hold).

If this node dies (roslaunch respawns it), its rosbag gets SIGINT from the
kernel (parent-death signal) and closes the bag; the respawned recorder goes
on in ``<run_id>_<gating>_part2.bag`` (part3, ...), never over the first
bag. ``analyze_bag`` given all the parts assembles the run.
"""

from __future__ import annotations

import ctypes
import signal
import subprocess
import threading
import time
from pathlib import Path

from navstrat_sim import contract as sim
from navstrat_sim.rosutil import exit_with, init_node_or_exit, param, stop_following_the_clock, user_path
from navigation_strategies.core.contract import NAMESPACE, OUTPUT_DIR, ROSBAG_NODE
from navigation_strategies.io import results_csv as results

NODE_NAME = 'bag_recorder'
DEFAULT_TOPICS = f'{NAMESPACE}/.*|{sim.NAMESPACE}/.*|/tf'
DEFAULT_EXCLUDE = '.*/lockstep/.*'
CLOSE_TIMEOUT = 30.0  # s to let rosbag close a large bag
#: s of wall time rosbag goes on receiving once this node is asked to stop: the run's last messages (the gating's
#: final choice and zero speeds) may still be on their way when roslaunch stops the launch.
FLUSH_DELAY = 1.0


def free_bag_path(output_dir: str | Path, run_id: str, gating_type: str) -> Path:
    """The run's bag path, or after a respawn the first ``..._part<k>.bag`` not recorded yet."""
    path = results.bag_path(output_dir, run_id, gating_type)
    part = 1
    while path.exists() or path.with_name(path.name + '.active').exists():
        part += 1
        path = results.bag_path(output_dir, run_id, f'{gating_type}_part{part}')
    return path


PR_SET_PDEATHSIG = 1  # prctl(2)


def _interrupt_when_orphaned() -> None:
    """In the rosbag child: SIGINT when this recorder dies, so rosbag closes the bag (Linux; kept across exec)."""
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGINT)


def record_program() -> str:
    """The path of rosbag's ``record`` program (what ``rosrun rosbag record`` runs)."""
    from roslib.packages import find_node  # noqa: PLC0415

    found = find_node('rosbag', 'record')
    if not found:
        exit_with(f'{NODE_NAME}: rosbag\'s record program is not installed (Debian: python3-rosbag)')
    return found[0]


def stop_recording(rosbag: subprocess.Popen, timeout: float = CLOSE_TIMEOUT) -> None:
    """SIGINT (rosbag then closes the bag), SIGKILL after ``timeout`` s; returns once the process has ended, so
    nothing writes the bag any more when its state is reported."""
    if rosbag.poll() is None:
        rosbag.send_signal(signal.SIGINT)
        try:
            rosbag.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            rosbag.kill()
            rosbag.wait()


def main() -> None:
    init_node_or_exit(NODE_NAME)
    import rospy  # noqa: PLC0415

    from navigation_strategies.msg import RunInfo  # noqa: PLC0415

    output_dir = user_path(param('~output_dir', OUTPUT_DIR, str))
    topics = param('~topics', DEFAULT_TOPICS, str)
    exclude = param('~exclude', DEFAULT_EXCLUDE, str)
    # Ctrl-C (roslaunch's SIGINT at the run's end too) is handled here, not by rospy: rospy would shut down at once,
    # and its XML-RPC thread then spins a core until the process exits, all through rosbag's FLUSH_DELAY and close.
    # rospy shuts down at exit instead, once the bag is closed.
    stopping = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stopping.set())
    got: list = []
    rospy.Subscriber('run_info', RunInfo, got.append, queue_size=1)
    while not got and not stopping.is_set() and not rospy.is_shutdown():
        stopping.wait(0.05)
    if not got:
        return
    info = got[0]
    output_dir.mkdir(parents=True, exist_ok=True)
    path = free_bag_path(output_dir, info.run_id, info.gating_type)
    rosbag = subprocess.Popen(
        # rosbag's record program itself, so the SIGINT below reaches the process that closes the bag (found as
        # rosrun finds it, without rosrun's shell and its two catkin_find runs: the first trial waits for rosbag)
        [record_program(), '-O', str(path), '-e', topics, '-x', exclude, '--lz4', f'__name:={ROSBAG_NODE}'],
        start_new_session=True,  # Ctrl-C reaches it through us, after the last messages
        stdout=subprocess.DEVNULL,  # its INFO lines ("Subscribing to ..."), flushed at the very end; errors stay
        preexec_fn=_interrupt_when_orphaned,
    )
    rospy.loginfo(f'{NODE_NAME}: recording {path}')
    stop_following_the_clock()  # from here on it waits on wall time only
    try:
        while not stopping.is_set() and not rospy.is_shutdown() and rosbag.poll() is None:
            stopping.wait(0.1)
    finally:
        if rosbag.poll() is None:
            time.sleep(FLUSH_DELAY)
        stop_recording(rosbag)
        active = path.with_name(path.name + '.active')
        status = 'closed' if path.exists() and not active.exists() else 'NOT closed properly'
        print(f'{NODE_NAME}: bag {path} {status}', flush=True)
