"""The lockstep protocol between ``simu_fastsim`` and the nodes (timing ``lockstep``; rospy imported when used).

With ``~timing`` ``lockstep`` (``timing:=lockstep`` on the launch files) a run does not depend on wall-clock
time or on the machine's load: the simulator takes exactly ``STEPS_PER_TICK`` (3) steps per 10 Hz tick, every
node acts on the sensors of its tick's step and the gating on the channels computed at the same tick.

One tick k:

1. ``simu_fastsim`` announces tick k on ``/simu_fastsim/lockstep/tick`` (``navstrat_sim/LockstepTick``,
   latched): its number, the step (sim time = step / 30 s), the laser, the radar, the bumpers OR-ed over the
   steps since the previous announcement, and the pose;
2. each strategy computes from that message alone and answers ``navstrat_sim/LockstepSpeeds`` (``tick`` = k)
   on ``/navigation_strategies/lockstep/channel0`` / ``channel1`` (latched);
3. the gating waits for both answers to tick k, decides, and answers on ``/simu_fastsim/lockstep/speeds``; at
   the end of a trial it teleports the robot instead, and the simulator announces tick k + 1 at the same step,
   from the new pose (the reset tick); the very first tick is announced at the gating's start teleport;
4. ``simu_fastsim`` drives the next 3 steps with the gating's answer, then announces tick k + 1.

Nothing waits on a clock: the simulator waits for the gating, the gating for the strategies, the strategies
for the simulator, each without a time limit (only a shutdown ends a wait). The usual topics (laser_scan,
odom, channel0, speed_left, ...) are still published, for the bag recorder and the user's tools, but
nothing in the protocol reads them: ROS keeps messages in order per connection only, so a node could not
tell whether a radar or bumper message of its step has reached it yet. Hence one message per tick, and
every answer tagged with the tick it answers. Everything is latched, so a node that connects late still gets
the tick or the answer it must act on, and every receiver ignores ticks it has already answered.
"""

from __future__ import annotations

import threading
import time

WAIT_SLICE = 0.2  # s of wall time between shutdown checks while waiting (not a time limit)
HINT_AFTER = 30.0  # s of wall time of waiting after which a wait says once what it waits for (it goes on waiting)


def _wait(condition: threading.Condition, ready, hint: str | None = None) -> None:
    """Waits on ``condition`` (held) until ``ready()``; a ROS shutdown raises ``rospy.ROSInterruptException``."""
    import rospy  # noqa: PLC0415

    hint_at = time.monotonic() + HINT_AFTER
    while not ready():
        if rospy.is_shutdown():
            raise rospy.ROSInterruptException('ROS shutdown request')
        if hint is not None and time.monotonic() > hint_at:
            rospy.logwarn(f'{rospy.get_name()}: still waiting for {hint}')
            hint = None
        condition.wait(WAIT_SLICE)


def lockstep_publisher(topic: str, data_class):
    """A latched publisher writing in the caller's thread (see :func:`navstrat_sim.rosutil.sync_publisher`)."""
    from navstrat_sim.rosutil import sync_publisher  # noqa: PLC0415

    return sync_publisher(topic, data_class, latch=True)


class Ticks:
    """The simulator's announced ticks, each returned once, in order (a node's side of the protocol)."""

    def __init__(self) -> None:
        import rospy  # noqa: PLC0415

        from navstrat_sim.contract import LOCKSTEP_TICK_TOPIC  # noqa: PLC0415
        from navstrat_sim.msg import LockstepTick  # noqa: PLC0415

        self._condition = threading.Condition()
        self._newest = None
        self.last = -1  # the number of the tick last returned
        rospy.Subscriber(LOCKSTEP_TICK_TOPIC, LockstepTick, self._on_tick, queue_size=None)

    def _on_tick(self, msg) -> None:
        with self._condition:
            if self._newest is None or msg.tick > self._newest.tick:
                self._newest = msg
                self._condition.notify_all()

    def next(self):
        """The next tick announced after the one last returned (a LockstepTick); blocks until there is one."""
        with self._condition:
            _wait(self._condition, lambda: self._newest is not None and self._newest.tick > self.last,
                  f'lockstep tick {self.last + 1} from simu_fastsim (is it running with timing lockstep?)')
            tick = self._newest
        self.last = tick.tick
        return tick


class Answers:
    """The newest ``LockstepSpeeds`` heard on each of ``topics`` (thread-safe)."""

    def __init__(self, topics) -> None:
        import rospy  # noqa: PLC0415

        from navstrat_sim.msg import LockstepSpeeds  # noqa: PLC0415

        self._condition = threading.Condition()
        self._newest: dict[str, object] = {}
        self.topics = tuple(topics)
        for topic in self.topics:
            rospy.Subscriber(topic, LockstepSpeeds, self._on_answer, callback_args=topic, queue_size=None)

    def _on_answer(self, msg, topic: str) -> None:
        with self._condition:
            self._newest[topic] = msg
            self._condition.notify_all()

    def _all_answer(self, tick: int) -> bool:
        return all(topic in self._newest and self._newest[topic].tick == tick for topic in self.topics)

    def wait(self, tick, hint: str | None = None) -> list:
        """The answers to ``tick`` on every topic, in the order of ``topics``; blocks until they are all in.

        ``tick``: a number, or a callable giving it (re-read at each wake-up: the simulator's latest tick
        changes when a teleport announces a new one while it waits). ``hint``: what it waits for, said once
        if the wait lasts (default: the answers to the tick).
        """
        current = tick if callable(tick) else (lambda: tick)
        with self._condition:
            _wait(self._condition, lambda: self._all_answer(current()),
                  hint or f'the answers to lockstep tick {current()} on {", ".join(self.topics)}')
            return [self._newest[topic] for topic in self.topics]
