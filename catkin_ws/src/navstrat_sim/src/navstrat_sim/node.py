"""simu_fastsim: steps the simulator at 30 Hz of sim time and publishes its sensors, as fastsim did.

Thin node: the geometry lives in :mod:`navstrat_sim.simulator`; this module
converts messages, paces the loop on wall time by ``~real_time_factor`` and
publishes ``/clock`` when ``/use_sim_time`` is true.

Private parameters: ``~world`` (path or name in worlds/, default
entonnoir), ``~real_time_factor`` (1.0; 0 or less = as fast as possible),
``~gui`` (false; true: pybullet's window, its trail in the colour last
received on ``~trail_colour``), ``~watchdog`` (1.0 s of sim time without a speed command
stops the wheel), ``~laser_threads`` (0 = pybullet picks), ``~report_period``
(10 s of wall time between achieved-factor reports, also written to the
parameter ``~achieved_real_time_factor``) and ``~tick_wait_limit`` (0.5 s
of wall time a step waits for a node's tick at most) and ``~timing``
(``ros``, or ``lockstep``: see below).

Sim time waits for the nodes that tick on it: the tick barrier
(:mod:`navstrat_sim.tick_barrier`). Nodes that loop with
:class:`navstrat_sim.rosutil.TickRate` report each tick on ``~tick_done``;
the next step waits until every node whose tick is due has done it and its
commands have arrived, so a command computed at a /clock drives the next
step at any real-time factor, as it does at real time. On an idle machine at
real time this never waits; at high factors the achieved factor is what the
nodes allow, and is reported. A node that does not answer within
``~tick_wait_limit`` is not waited for again until it reports.

With ``~timing`` ``lockstep`` the node takes exactly 3 steps per tick and
waits, without a time limit, for the gating's speeds of each tick
(:mod:`navstrat_sim.lockstep`); it then takes its wheel speeds from those
answers only, not from ``~speed_left`` / ``~speed_right``, and needs no tick
reports. Its topics are published as usual at every step.
"""

from __future__ import annotations

import math
import threading
import time

from navstrat_sim.rosutil import exit_with, init_node_or_exit, param, sync_publisher, user_world
from navstrat_sim.tick_barrier import TickBarrier
from navstrat_sim.contract import (
    BASE_FRAME,
    LOCKSTEP_SPEEDS_TOPIC,
    LOCKSTEP_TICK_TOPIC,
    LASER_FIRST_BEAM_DEG,
    LASER_FRAME,
    LASER_INCREMENT_DEG,
    LASER_LAST_BEAM_DEG,
    LASER_MAX_RANGE,
    NODE_NAME,
    ODOM_FRAME,
    STEP_DT,
    STEPS_PER_TICK,
    TIMINGS,
    TRAIL_COLOUR_TOPIC,
    WHEEL_BASE,
    yaw_quaternion,
)
from navstrat_sim.simulator import Simulator, SimulatorError, StepResult
from navstrat_sim.world import DEFAULT_WORLD, WorldError, load_world


SHUTDOWN_CHECK = 0.1  # s of wall time between shutdown checks while a step waits for the nodes' ticks


class WheelCommand:
    """The last speed received for one wheel, refused when non-finite, expired by the watchdog."""

    def __init__(self, name: str, watchdog: float):
        self.name = name
        self.watchdog = watchdog
        self.speed = 0.0
        self.received_at = None  # sim time of the last command

    def on_message(self, msg, now: float, logwarn) -> None:
        value = float(msg.data)
        if not math.isfinite(value):
            logwarn(f'{NODE_NAME}: refusing non-finite {self.name} = {value}; using 0')
            value = 0.0
        self.speed = value
        self.received_at = now

    def set_lockstep(self, value: float, logwarn) -> None:
        """The speed of a lockstep answer: it holds until the next answer (no watchdog: the sim waits for it)."""
        if not math.isfinite(value):
            logwarn(f'{NODE_NAME}: refusing non-finite {self.name} = {value}; using 0')
            value = 0.0
        self.speed = value
        self.received_at = math.inf

    def value(self, now: float) -> float:
        if self.received_at == math.inf:
            return self.speed
        if self.received_at is None or now - self.received_at > self.watchdog:
            return 0.0
        return self.speed


class SimNode:
    def __init__(self):
        import rospy  # noqa: PLC0415
        from geometry_msgs.msg import TransformStamped  # noqa: PLC0415
        from nav_msgs.msg import Odometry  # noqa: PLC0415
        from rosgraph_msgs.msg import Clock  # noqa: PLC0415
        from sensor_msgs.msg import LaserScan  # noqa: PLC0415
        from std_msgs.msg import Bool, Float32, Int16MultiArray  # noqa: PLC0415
        from tf2_msgs.msg import TFMessage  # noqa: PLC0415

        from navstrat_sim.msg import TickDone  # noqa: PLC0415
        from navstrat_sim.srv import Teleport, TeleportResponse  # noqa: PLC0415

        self.rospy = rospy
        self._msg = {'Odometry': Odometry, 'LaserScan': LaserScan, 'Bool': Bool, 'Int16MultiArray': Int16MultiArray,
                     'Clock': Clock, 'TFMessage': TFMessage, 'TransformStamped': TransformStamped}
        self._TeleportResponse = TeleportResponse

        world_path = user_world(param('~world', str(DEFAULT_WORLD), str))
        self.real_time_factor = param('~real_time_factor', 1.0, float)
        gui = param('~gui', False, bool)
        watchdog = param('~watchdog', 1.0, float)
        laser_threads = param('~laser_threads', 0, int)
        self.report_period = param('~report_period', 10.0, float)
        self.tick_wait_limit = param('~tick_wait_limit', 0.5, float)
        self.timing = param('~timing', TIMINGS[0], str)
        if self.timing not in TIMINGS:
            exit_with(f'{NODE_NAME}: unknown timing model {self.timing!r}; valid: {", ".join(TIMINGS)}', 2)
        self.lockstep = self.timing == 'lockstep'
        self.watchdog = watchdog
        self.use_sim_time = param('/use_sim_time', False, bool)
        try:
            world = load_world(world_path)
            self.sim = Simulator(world, gui=gui, laser_threads=laser_threads)
        except (WorldError, SimulatorError) as err:
            exit_with(f'{NODE_NAME}: {err}')
        for warning in world.warnings:  # e.g. a fastsim file's laser that differs from ours
            rospy.logwarn(f'{NODE_NAME}: {warning}')
        rospy.set_param('~world_file', world.source)  # WORLD_FILE_PARAM: the gating takes the same world
        rospy.loginfo(f'{NODE_NAME}: world {world.name} ({world.source}), real_time_factor {self.real_time_factor:g}, '
                      f'sim time {"on" if self.use_sim_time else "off"}, timing {self.timing}')

        self.lock = threading.Lock()  # pybullet calls from the loop and the teleport service
        self.wheels = (WheelCommand('speed_left', watchdog), WheelCommand('speed_right', watchdog))
        self.last_step = StepResult(True, False, False)
        self.last_speeds = (0.0, 0.0)

        self.pub_laser = sync_publisher('~laser_scan', LaserScan)
        self.pub_radars = sync_publisher('~radars', Int16MultiArray)
        self.pub_left_bumper = sync_publisher('~left_bumper', Bool)
        self.pub_right_bumper = sync_publisher('~right_bumper', Bool)
        self.pub_odom = sync_publisher('~odom', Odometry)
        self.pub_tf = sync_publisher('/tf', TFMessage)
        # lockstep: latched, as the clock may stand still for long (at step 0, until the first tick is answered)
        self.pub_clock = sync_publisher('/clock', Clock, latch=self.lockstep) if self.use_sim_time else None
        self.barrier = TickBarrier()
        self.clock_ns = 0  # the last /clock published, in ns as the nodes see it
        self.waited_steps = 0
        if self.lockstep:
            from navstrat_sim.lockstep import Answers, lockstep_publisher  # noqa: PLC0415
            from navstrat_sim.msg import LockstepTick  # noqa: PLC0415

            self._LockstepTick = LockstepTick
            self.pub_tick = lockstep_publisher(LOCKSTEP_TICK_TOPIC, LockstepTick)
            self.gating_answers = Answers([LOCKSTEP_SPEEDS_TOPIC])
            self.announced = -1  # the last tick announced; the first comes with the first teleport
            self.bumped_since_tick = [False, False]
        else:
            for wheel in self.wheels:
                rospy.Subscriber(f'~{wheel.name}', Float32, self._on_speed,
                                 callback_args=(wheel, rospy.resolve_name(f'~{wheel.name}')), queue_size=10)
            if self.use_sim_time:
                rospy.Subscriber('~tick_done', TickDone, self._on_tick_done, queue_size=100)
        if self.sim.gui:  # the window's trail takes the colour it is sent (the viz node: the active strategy's)
            from std_msgs.msg import ColorRGBA  # noqa: PLC0415

            rospy.Subscriber(TRAIL_COLOUR_TOPIC, ColorRGBA, self._on_trail_colour, queue_size=10)
        rospy.Service('~teleport', Teleport, self._on_teleport)  # last: its callback uses all of the above

    # -- callbacks -------------------------------------------------------------

    def _on_speed(self, msg, args) -> None:
        wheel, topic = args
        wheel.on_message(msg, self.sim.time, lambda text: self.rospy.logwarn_throttle(5.0, text))
        self.barrier.heard(topic, self.clock_ns)

    def _on_trail_colour(self, msg) -> None:
        with self.lock:
            self.sim.set_trail_colour((msg.r, msg.g, msg.b))

    def _on_tick_done(self, msg) -> None:
        self.barrier.report(msg.node, msg.tick.to_nsec(), msg.next_tick.to_nsec(), msg.published)

    def wait_for_ticks(self) -> None:
        """Waits until no node's tick at the last /clock is pending (the tick barrier), or gives up on it."""
        barrier, clock_ns = self.barrier, self.clock_ns
        if not barrier.pending(clock_ns):
            return
        self.waited_steps += 1
        deadline = time.monotonic() + self.tick_wait_limit
        while (late := barrier.wait_until_clear(clock_ns, min(SHUTDOWN_CHECK, deadline - time.monotonic()))) \
                and not self.rospy.is_shutdown():
            if time.monotonic() >= deadline:
                barrier.forget(late)
                self.rospy.logwarn(f'{NODE_NAME}: {", ".join(late)} did not finish its tick at sim time '
                                   f'{clock_ns / 1e9:.3f} s within {self.tick_wait_limit:g} s; '
                                   'not waiting for it until it reports again')
                return

    def _on_teleport(self, req):
        with self.lock:
            ok = self.sim.teleport(req.x, req.y, req.theta)
            if self.lockstep:  # the start or reset tick, at the same step (also when refused: the gating waits)
                self.announce()
        if not ok:
            self.rospy.logwarn(f'{NODE_NAME}: teleport to ({req.x:g}, {req.y:g}, {req.theta:g}) refused: '
                               'outside the field or overlapping a wall')
        return self._TeleportResponse(ack=ok)

    # -- lockstep (navstrat_sim.lockstep) -------------------------------------------

    def announce(self) -> None:
        """Announces the next lockstep tick with what the simulator senses now (call with ``self.lock`` held)."""
        sim = self.sim
        x, y, theta = sim.pose
        msg = self._LockstepTick(tick=self.announced + 1, step=sim.steps, stamp=self.rospy.Time.from_sec(sim.time),
                                 ranges=sim.laser().tolist(), radars=list(sim.radar()),
                                 left_bumper=self.bumped_since_tick[0], right_bumper=self.bumped_since_tick[1],
                                 x=x, y=y, theta=theta)
        self.bumped_since_tick = [False, False]
        self.announced += 1
        self.pub_tick.publish(msg)

    def take_lockstep_speeds(self) -> None:
        """Waits (no time limit) for the gating's answer to the last tick announced; its speeds drive the next steps."""
        hint = None if self.announced >= 0 else 'the first lockstep tick (it comes with the gating\'s start teleport)'
        (answer,) = self.gating_answers.wait(lambda: self.announced, hint)
        warn = lambda text: self.rospy.logwarn_throttle(5.0, text)  # noqa: E731
        self.wheels[0].set_lockstep(answer.speed_left, warn)
        self.wheels[1].set_lockstep(answer.speed_right, warn)

    # -- publishing -----------------------------------------------------------------

    def _stamp(self):
        rospy = self.rospy
        return rospy.Time.from_sec(self.sim.time) if self.use_sim_time else rospy.Time.now()

    def publish(self) -> None:
        m = self._msg
        with self.lock:
            ranges = self.sim.laser()
            radars = self.sim.radar()
            x, y, theta = self.sim.pose
        stamp = self._stamp()
        self.clock_ns = stamp.to_nsec()
        if self.pub_clock is not None:
            clock = stamp
            if self.lockstep and stamp.is_zero():
                # roscpp nodes (rosbag record) take time 0 for "no clock yet" and wait for a valid one, which a
                # lockstep simulator gives only once the run has begun: its step 0 says 1 ns instead.
                clock = self.rospy.Time(0, 1)
            self.pub_clock.publish(m['Clock'](clock=clock))

        scan = m['LaserScan']()
        scan.header.stamp = stamp
        scan.header.frame_id = LASER_FRAME
        scan.angle_min = math.radians(LASER_FIRST_BEAM_DEG)
        scan.angle_increment = math.radians(LASER_INCREMENT_DEG)
        scan.angle_max = math.radians(LASER_LAST_BEAM_DEG)
        scan.scan_time = STEP_DT
        scan.range_min = 0.0
        scan.range_max = LASER_MAX_RANGE
        scan.ranges = ranges.tolist()
        self.pub_laser.publish(scan)
        self.pub_radars.publish(m['Int16MultiArray'](data=radars))
        self.pub_left_bumper.publish(m['Bool'](data=self.last_step.left_bumper))
        self.pub_right_bumper.publish(m['Bool'](data=self.last_step.right_bumper))

        _, _, qz, qw = yaw_quaternion(theta)
        odom = m['Odometry']()
        odom.header.stamp = stamp
        odom.header.frame_id = ODOM_FRAME
        odom.child_frame_id = BASE_FRAME
        odom.pose.pose.position.x = x
        odom.pose.pose.position.y = y
        odom.pose.pose.orientation.z = qz
        odom.pose.pose.orientation.w = qw
        if self.last_step.moved:
            d_left, d_right = self.last_speeds
            odom.twist.twist.linear.x = (d_left + d_right) / 2 / STEP_DT
            odom.twist.twist.angular.z = (d_right - d_left) / WHEEL_BASE / STEP_DT
        self.pub_odom.publish(odom)

        tf = m['TransformStamped']()
        tf.header.stamp = stamp
        tf.header.frame_id = ODOM_FRAME
        tf.child_frame_id = BASE_FRAME
        tf.transform.translation.x = x
        tf.transform.translation.y = y
        tf.transform.rotation.z = qz
        tf.transform.rotation.w = qw
        self.pub_tf.publish(m['TFMessage'](transforms=[tf]))

    def step(self) -> None:
        now = self.sim.time
        speeds = (self.wheels[0].value(now), self.wheels[1].value(now))
        with self.lock:
            self.last_step = self.sim.step(*speeds)
            if self.lockstep:
                self.bumped_since_tick[0] |= self.last_step.left_bumper
                self.bumped_since_tick[1] |= self.last_step.right_bumper
        self.last_speeds = speeds
        self.publish()

    # -- the loop ----------------------------------------------------------------------

    def spin(self) -> None:
        rospy = self.rospy
        self.publish()
        wall_period = STEP_DT / self.real_time_factor if self.real_time_factor > 0 else 0.0
        wall_start = time.monotonic()
        report_wall, report_sim = wall_start, self.sim.time
        steps_done = 0
        while not rospy.is_shutdown():
            if self.lockstep:
                if steps_done % STEPS_PER_TICK == 0:
                    if steps_done:
                        with self.lock:
                            self.announce()
                    self.take_lockstep_speeds()
            else:
                self.wait_for_ticks()
            self.step()
            steps_done += 1
            now = time.monotonic()
            # Pace on wall time from the start, so short stalls are caught up
            # and the long-run factor is the requested one.
            delay = wall_start + steps_done * wall_period - now
            if delay > 0:
                time.sleep(delay)
            elif delay < -1.0:  # too far behind: don't sprint to catch up
                wall_start = now - steps_done * wall_period
            if now - report_wall >= self.report_period:
                achieved = (self.sim.time - report_sim) / (now - report_wall)
                rospy.set_param('~achieved_real_time_factor', round(achieved, 3))
                level = rospy.logwarn if self.real_time_factor > 0 and achieved < 0.9 * self.real_time_factor else rospy.loginfo
                waited = f', waited for node ticks at {self.waited_steps} steps' if self.waited_steps else ''
                level(f'{NODE_NAME}: achieved real-time factor {achieved:.2f} (requested {self.real_time_factor:g}), '
                      f'sim time {self.sim.time:.1f} s{waited}')
                self.waited_steps = 0
                report_wall, report_sim = now, self.sim.time

    def close(self) -> None:
        self.sim.close()


def main() -> None:
    init_node_or_exit(NODE_NAME)
    import rospy  # noqa: PLC0415

    node = SimNode()
    try:
        node.spin()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass
    finally:
        node.close()
