"""play_bag: replays a recorded bag for the view (``rosbag play --clock``), or stops with one clear line.

Usage (as view.launch runs it): ``play_bag BAG RATE``. A missing or
unreadable file, or one that is not a ROS1 bag, is an error (exit 1; the
launch, which requires this node, ends). Otherwise it replaces itself with
``rosbag play --clock -k -r RATE BAG``: ``-k`` keeps the last view on screen
after the end of the bag (Ctrl-C ends it). It first waits (at most
``VIEW_WAIT``) until the view listens to the trials, so that a view slow to
start misses none of the first trial's messages.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import time
from pathlib import Path

from navstrat_sim.rosutil import require_ros

NODE_NAME = 'play_bag'
BAG_MAGIC = b'#ROSBAG V2.0\n'
# On an error, the launch ends with this node (it is required): it waits so that the view's nodes, started
# beside it, are up and shut down cleanly rather than in the middle of their imports.
ERROR_EXIT_DELAY = 3.0  # s
VIEW_WAIT = 30.0  # s of wall time
ADVERTISE_DELAY = 0.2  # s after each topic is advertised: the view subscribes before the first messages


def bag_problem(path: Path) -> str | None:
    """Why ``path`` cannot be replayed (None: it looks like a ROS1 bag)."""
    if not path.exists():
        return f'no such bag file: {path}'
    if path.is_dir():
        return f'{path} is a directory, not a bag file'
    try:
        with path.open('rb') as f:
            magic = f.read(len(BAG_MAGIC))
    except OSError as err:
        return f'cannot read {path}: {err.strerror or err}'
    if magic != BAG_MAGIC:
        return f'{path} is not a ROS1 bag (it does not start with "#ROSBAG V2.0")'
    return None


def wait_for_the_view(timeout: float = VIEW_WAIT) -> bool:
    """True once some node subscribes to the trials on this ROS master (the viz node), False after ``timeout``."""
    import rosgraph  # noqa: PLC0415

    from navigation_strategies.core.contract import TRIAL_TOPIC  # noqa: PLC0415

    master = rosgraph.Master(f'/{NODE_NAME}')
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            _, subscribers, _ = master.getSystemState()
        except OSError:  # the master is still starting
            subscribers = []
        if any(topic == TRIAL_TOPIC and nodes for topic, nodes in subscribers):
            return True
        time.sleep(0.2)
    return False


def main() -> None:
    require_ros(NODE_NAME)
    args = [a for a in sys.argv[1:] if ':=' not in a]  # roslaunch's __name:= / __log:= are for the node
    if len(args) != 2:
        print(f'{NODE_NAME}: usage: play_bag BAG RATE', file=sys.stderr)
        sys.exit(2)
    bag, rate_text = Path(args[0]).expanduser(), args[1]
    try:
        rate = float(rate_text)
    except ValueError:
        rate = float('nan')
    if not (math.isfinite(rate) and rate > 0):
        print(f'{NODE_NAME}: error: rate must be a number > 0, got {rate_text!r}', file=sys.stderr, flush=True)
        sys.exit(2)
    problem = bag_problem(bag)
    if problem is not None:
        print(f'{NODE_NAME}: error: {problem}', file=sys.stderr, flush=True)
        time.sleep(ERROR_EXIT_DELAY)
        sys.exit(1)
    rosbag = shutil.which('rosbag')
    if rosbag is None:
        print(f'{NODE_NAME}: error: rosbag is not installed', file=sys.stderr, flush=True)
        sys.exit(1)
    if not wait_for_the_view():
        print(f'{NODE_NAME}: warning: no view listens after {VIEW_WAIT:g} s; replaying anyway', file=sys.stderr,
              flush=True)
    print(f'{NODE_NAME}: replaying {bag} at {rate:g}x', flush=True)
    os.execv(rosbag, [rosbag, 'play', '--clock', '-k', '-d', f'{ADVERTISE_DELAY:g}', '-r', f'{rate:g}', str(bag)])
