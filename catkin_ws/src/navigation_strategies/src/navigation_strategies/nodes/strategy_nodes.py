"""wall_follower / radar_guidance: a strategy's suggested wheel speeds on channel0 / channel1 at 10 Hz.

Thin nodes around :mod:`navigation_strategies.core.strategies`. Private params:
``~wall_follower`` (variant ``original`` or ``fixed``, wall follower only).
Until a scan and a radar reading arrive, or when the scan is more than 1 s
old, the channel says ``activated: false`` with zero speeds.
"""

from __future__ import annotations

from navstrat_sim.rosutil import TickRate, exit_with, init_node_or_exit, param, sync_publisher
from navigation_strategies.core.contract import RUN_DEFAULTS, TICK_HZ
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.nodes.conversions import subscribe_sensors
from navigation_strategies.core.strategies import RadarGuidance, StrategyError, WallFollower

def run_strategy(channel: str, strategy) -> None:
    """Publishes ``strategy``'s speeds on ``channel`` at 10 Hz until shutdown (node already initialised)."""
    import rospy  # noqa: PLC0415

    from navigation_strategies.msg import Channel  # noqa: PLC0415

    latch = SensorLatch()
    subscribe_sensors(latch)
    # Written within the tick (no queue thread that a busy machine could hold back): the gating takes a channel
    # silent for 0.5 s of sim time, 25 ms of wall time at real_time_factor 20, for a dead node.
    pub = sync_publisher(channel, Channel)
    rate = TickRate(TICK_HZ, inputs=[lambda: latch.laser_time])  # the simulator waits for its ticks
    try:
        while not rospy.is_shutdown():
            now = rospy.get_time()
            if latch.ready() and not latch.stale(now):
                speed_left, speed_right = strategy.command(latch.read())
                pub.publish(Channel(activated=True, speed_left=speed_left, speed_right=speed_right))
            else:
                pub.publish(Channel(activated=False, speed_left=0.0, speed_right=0.0))
            rate.sleep()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass


def main_wall_follower() -> None:
    init_node_or_exit('wall_follower')
    try:
        strategy = WallFollower(param('~wall_follower', RUN_DEFAULTS.wall_follower, str))
    except StrategyError as err:
        exit_with(f'wall_follower: {err}')
    run_strategy('channel0', strategy)


def main_radar_guidance() -> None:
    init_node_or_exit('radar_guidance')
    run_strategy('channel1', RadarGuidance())
