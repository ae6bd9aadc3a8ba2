"""Small helpers shared by the project's ROS nodes (rospy imported lazily)."""

from __future__ import annotations

import sys
import time


def exit_with(message: str, code: int = 1) -> None:
    """Ends the node with one clear line on stderr, no traceback."""
    print(message, file=sys.stderr, flush=True)
    raise SystemExit(code)


def init_node_or_exit(name: str, master_timeout: float = 10.0, **kwargs) -> None:
    """rospy.init_node, but a missing roscore gives one clear line and exit 1.

    rospy itself would wait forever for a master that never comes.
    """
    import rosgraph  # noqa: PLC0415
    import rospy  # noqa: PLC0415

    deadline = time.monotonic() + master_timeout
    warned = False
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            exit_with(
                f'{name}: no ROS master at {rosgraph.get_master_uri()} '
                f'(start roscore, or use roslaunch, which starts one)'
            )
        if not warned:
            print(f'{name}: waiting for the ROS master at {rosgraph.get_master_uri()} ...', file=sys.stderr, flush=True)
            warned = True
        time.sleep(0.2)
    rospy.init_node(name, **kwargs)


def param(name: str, default, kind=None):
    """A private parameter, converted to ``kind`` (default: the default's type); bad values end the node."""
    import rospy  # noqa: PLC0415

    value = rospy.get_param(name, default)
    kind = kind or type(default)
    try:
        if kind is bool and isinstance(value, str):
            if value.lower() not in ('true', 'false', '1', '0'):
                raise ValueError(value)
            return value.lower() in ('true', '1')
        return kind(value)
    except (TypeError, ValueError):
        exit_with(f'{rospy.get_name()}: parameter {rospy.resolve_name(name)} = {value!r} is not a valid {kind.__name__}')


def sync_publisher(name: str, data_class, **kwargs):
    """A rospy Publisher that writes in the caller's thread (no per-connection queue thread).

    The simulator publishes ~7 messages per step, thousands per second at high
    real-time factors, to local subscribers; rospy's queued connections cost a
    thread hand-off per message and subscriber, which more than halved the
    achievable factor here (measured 16x queued vs 27-40x synchronous).
    """
    import warnings  # noqa: PLC0415

    import rospy  # noqa: PLC0415

    with warnings.catch_warnings():
        warnings.simplefilter('ignore', SyntaxWarning)  # rospy's nudge toward queue_size
        return rospy.Publisher(name, data_class, queue_size=None, **kwargs)
