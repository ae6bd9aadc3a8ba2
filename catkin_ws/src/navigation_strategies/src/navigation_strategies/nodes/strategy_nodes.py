"""wall_follower / radar_guidance: a strategy's suggested wheel speeds on channel0 / channel1 at 10 Hz.

Thin nodes around :mod:`navigation_strategies.core.strategies`. Private params:
``~wall_follower`` (variant ``original`` or ``fixed``), ``~side_beams`` and
``~wall_rules`` (wall follower only), ``~guidance_rules`` (guidance only),
``~bumper_reading`` (``latched`` or ``latest``), ``~profile`` (``original``:
the original system's value for each of these left at its default) and
``~timing`` (``ros`` or ``lockstep``).
Until a scan and a radar reading arrive, or when the scan is more than 1 s
old, the channel says ``activated: false`` with zero speeds.

With ``~timing`` ``lockstep`` a strategy ticks at each tick the simulator
announces (:mod:`navstrat_sim.lockstep`), on that tick's sensors only, and
answers on ``lockstep/channel0`` / ``channel1`` as well as on its channel.
"""

from __future__ import annotations

from navstrat_sim.rosutil import TickRate, exit_with, init_node_or_exit, param, sync_publisher
from navigation_strategies.core.contract import (
    CHANNELS,
    GUIDANCE,
    LOCKSTEP_CHANNEL_TOPICS,
    RUN_DEFAULTS,
    TICK_HZ,
    WALL_FOLLOWER,
)
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.core.settings import RunConfigError, check_setting
from navigation_strategies.nodes.conversions import latch_lockstep_tick, settings_from_params, subscribe_sensors
from navigation_strategies.core.strategies import RadarGuidance, StrategyError, WallFollower

#: Each strategy node's run settings (its ~params), by strategy id.
STRATEGY_SETTINGS = {WALL_FOLLOWER: ('wall_follower', 'side_beams', 'wall_rules', 'bumper_reading'),
                     GUIDANCE: ('guidance_rules', 'bumper_reading')}


def strategy_settings(node: str, strategy: int) -> dict[str, object]:
    """The node's settings from its ~params (and ~profile); a bad value ends the node with one line (exit 2)."""
    try:
        return settings_from_params(STRATEGY_SETTINGS[strategy])
    except RunConfigError as err:
        exit_with(f'{node}: {err}', 2)


def strategy_tick(latch: SensorLatch, strategy, now: float) -> tuple[bool, float, float]:
    """One tick of a strategy node: (activated, speed_left, speed_right) of its Channel message."""
    if latch.ready() and not latch.stale(now):
        speed_left, speed_right = strategy.command(latch.read())
        return True, speed_left, speed_right
    return False, 0.0, 0.0


def run_strategy(channel: str, strategy, bumper_reading: str) -> None:
    """Publishes ``strategy``'s speeds on ``channel`` at 10 Hz until shutdown (node already initialised)."""
    import rospy  # noqa: PLC0415

    from navigation_strategies.msg import Channel  # noqa: PLC0415

    latch = SensorLatch(bumper_reading)
    subscribe_sensors(latch)
    # Written within the tick (no queue thread that a busy machine could hold back): the gating takes a channel
    # silent for 0.5 s of sim time, 25 ms of wall time at real_time_factor 20, for a dead node.
    pub = sync_publisher(channel, Channel)
    rate = TickRate(TICK_HZ, inputs=[lambda: latch.laser_time])  # the simulator waits for its ticks
    try:
        while not rospy.is_shutdown():
            activated, speed_left, speed_right = strategy_tick(latch, strategy, rospy.get_time())
            pub.publish(Channel(activated=activated, speed_left=speed_left, speed_right=speed_right))
            rate.sleep()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass


def timing_param(node: str) -> str:
    """``~timing``; an unknown model ends the node with one line (exit 2)."""
    try:
        return check_setting('timing', param('~timing', RUN_DEFAULTS.timing, str))
    except RunConfigError as err:
        exit_with(f'{node}: {err}', 2)


def run_strategy_lockstep(index: int, strategy, bumper_reading: str) -> None:
    """Answers every lockstep tick with ``strategy``'s speeds on that tick's sensors, until shutdown."""
    import rospy  # noqa: PLC0415

    from navigation_strategies.msg import Channel  # noqa: PLC0415
    from navstrat_sim.lockstep import Ticks, lockstep_publisher  # noqa: PLC0415
    from navstrat_sim.msg import LockstepSpeeds  # noqa: PLC0415

    latch = SensorLatch(bumper_reading)
    pub = rospy.Publisher(CHANNELS[index], Channel, queue_size=10)  # as with ros timing: the recorder, your tools
    answer = lockstep_publisher(LOCKSTEP_CHANNEL_TOPICS[index], LockstepSpeeds)
    ticks = Ticks()
    try:
        while not rospy.is_shutdown():
            tick = ticks.next()
            latch_lockstep_tick(tick, latch)
            speed_left, speed_right = strategy.command(latch.read())
            pub.publish(Channel(activated=True, speed_left=speed_left, speed_right=speed_right))
            answer.publish(LockstepSpeeds(tick=tick.tick, speed_left=speed_left, speed_right=speed_right))
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass


def _run(node: str, index: int, strategy, bumper_reading: str) -> None:
    if timing_param(node) == 'lockstep':
        run_strategy_lockstep(index, strategy, bumper_reading)
    else:
        run_strategy(CHANNELS[index], strategy, bumper_reading)


def main_wall_follower() -> None:
    init_node_or_exit('wall_follower')
    settings = strategy_settings('wall_follower', WALL_FOLLOWER)
    try:
        strategy = WallFollower(settings['wall_follower'], side_beams=settings['side_beams'],
                                rules=settings['wall_rules'])
    except StrategyError as err:
        exit_with(f'wall_follower: {err}', 2)
    _run('wall_follower', WALL_FOLLOWER, strategy, settings['bumper_reading'])


def main_radar_guidance() -> None:
    init_node_or_exit('radar_guidance')
    settings = strategy_settings('radar_guidance', GUIDANCE)
    try:
        strategy = RadarGuidance(settings['guidance_rules'])
    except StrategyError as err:
        exit_with(f'radar_guidance: {err}', 2)
    _run('radar_guidance', GUIDANCE, strategy, settings['bumper_reading'])
