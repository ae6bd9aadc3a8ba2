"""Messages to and from the cores, shared by the nodes (rospy and messages imported when called).

The nodes never import each other: what two of them convert the same way lives here.
"""

from __future__ import annotations

import time
from dataclasses import fields

from navstrat_sim import contract as sim
from navstrat_sim.rosutil import param
from navigation_strategies.core.contract import DEFAULT_PROFILE, RUN_DEFAULTS
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.core.settings import with_profile


def subscribe_sensors(latch: SensorLatch) -> None:
    """Feeds the simulator's laser, radar and bumper topics into ``latch``."""
    import rospy  # noqa: PLC0415
    from sensor_msgs.msg import LaserScan  # noqa: PLC0415
    from std_msgs.msg import Bool, Int16MultiArray  # noqa: PLC0415

    rospy.Subscriber(sim.LASER_TOPIC, LaserScan, lambda m: latch.on_laser(m.ranges, m.header.stamp.to_sec()),
                     queue_size=1)
    rospy.Subscriber(sim.RADAR_TOPIC, Int16MultiArray, lambda m: latch.on_radar(m.data), queue_size=1)
    rospy.Subscriber(sim.LEFT_BUMPER_TOPIC, Bool, lambda m: latch.on_bumpers(left=m.data), queue_size=10)
    rospy.Subscriber(sim.RIGHT_BUMPER_TOPIC, Bool, lambda m: latch.on_bumpers(right=m.data), queue_size=10)


def latch_lockstep_tick(tick, latch: SensorLatch) -> None:
    """Feeds a lockstep tick (navstrat_sim/LockstepTick) into ``latch``, as the sensor topics would."""
    latch.on_laser(tick.ranges, tick.stamp.to_sec())
    latch.on_radar(tick.radars)
    latch.on_bumpers(tick.left_bumper, tick.right_bumper)


#: The run settings a gating node reads from its private parameters, with their types (those of the defaults).
RUN_PARAMS = {f.name: type(getattr(RUN_DEFAULTS, f.name)) for f in fields(RunInfo) if hasattr(RUN_DEFAULTS, f.name)}


def settings_from_params(names) -> dict[str, object]:
    """The run settings ``names`` from the node's private parameters (defaults :data:`RUN_DEFAULTS`), with
    ``~profile``'s values for those left at their defaults (RunConfigError for an unknown profile)."""
    values = {name: param(f'~{name}', getattr(RUN_DEFAULTS, name), RUN_PARAMS[name]) for name in names}
    return with_profile(values, param('~profile', DEFAULT_PROFILE, str))


def run_info_from_params(world: str) -> RunInfo:
    """The run's settings from the node's private parameters (``~alpha`` ...), defaults :data:`RUN_DEFAULTS`."""
    values = settings_from_params(RUN_PARAMS)
    return RunInfo(run_id=time.strftime('%Y%m%d-%H%M%S'), world=param('~world', world, str), **values)


def run_info_message(info: RunInfo):
    """The RunInfo message of a run (every field the message has, by name)."""
    from navigation_strategies.msg import RunInfo as RunInfoMsg  # noqa: PLC0415

    return RunInfoMsg(**{name: getattr(info, name) for name in RunInfoMsg.__slots__})
