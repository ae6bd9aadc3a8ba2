"""bag_recorder: records a run into <output_dir>/<run_id>_<gating>.bag, named from the latched run_info.

Thin wrapper around ``rosbag record``: it waits for run_info (so the bag can
be named as docs/outputs.md says), records the project's topics, and on
shutdown (the end of the run, or Ctrl-C) stops rosbag with SIGINT and waits
for it to close the bag, so a ``.bag`` is left, never a ``.bag.active``.
Private params: ``~output_dir`` (results), ``~topics`` (regex of the topics
to record; default the simulator's, the strategies' and /tf).
"""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

from navstrat_sim.rosutil import init_node_or_exit, param

NODE_NAME = 'bag_recorder'
DEFAULT_TOPICS = '/navigation_strategies/.*|/simu_fastsim/.*|/tf'
CLOSE_TIMEOUT = 30.0  # s to let rosbag close a large bag


def bag_path(output_dir: str | Path, run_id: str, gating_type: str) -> Path:
    return Path(output_dir) / f'{run_id}_{gating_type}.bag'


def main() -> None:
    init_node_or_exit(NODE_NAME)
    import rospy  # noqa: PLC0415

    from navigation_strategies.msg import RunInfo  # noqa: PLC0415

    output_dir = Path(param('~output_dir', 'results', str)).expanduser()
    topics = param('~topics', DEFAULT_TOPICS, str)
    got: list = []
    rospy.Subscriber('run_info', RunInfo, got.append, queue_size=1)
    while not got and not rospy.is_shutdown():
        time.sleep(0.05)
    if not got:
        return
    info = got[0]
    output_dir.mkdir(parents=True, exist_ok=True)
    path = bag_path(output_dir, info.run_id, info.gating_type)
    rosbag = subprocess.Popen(
        # rosrun execs the recorder itself, so the SIGINT below reaches the process that closes the bag.
        ['rosrun', 'rosbag', 'record', '-O', str(path), '-e', topics, '--lz4', '__name:=rosbag_record'],
        start_new_session=True,  # Ctrl-C reaches it through us, after the last messages
    )
    rospy.loginfo(f'{NODE_NAME}: recording {path}')
    try:
        while not rospy.is_shutdown() and rosbag.poll() is None:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        if rosbag.poll() is None:
            rosbag.send_signal(signal.SIGINT)
            try:
                rosbag.wait(timeout=CLOSE_TIMEOUT)
            except subprocess.TimeoutExpired:
                rosbag.kill()
        active = path.with_name(path.name + '.active')
        status = 'closed' if path.exists() and not active.exists() else 'NOT closed properly'
        print(f'{NODE_NAME}: bag {path} {status}', flush=True)
