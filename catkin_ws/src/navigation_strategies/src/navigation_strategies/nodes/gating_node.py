"""strategy_gating: gates the two strategies' channels at 10 Hz, learns, runs the trials and writes the CSVs.

Thin node around :class:`navigation_strategies.core.trials.TrialRunner` (the same
run logic the headless runner uses); inside a trial it logs a progress line
every 30 s of sim time. Private params: the run settings
(``~gating_type ~nb_trials ~alpha ~beta ~gamma ~seed ~max_trial_duration
~goal_radius`` and the variants ``~bump_reward ~wall_follower ~start_heading
~terminal ~reward ~bumper_reading ~choice_timer ~side_beams ~wall_rules
~guidance_rules``, defaults the run defaults; ``~goal_radius`` 0: the world
file's; ``~start`` ``X,Y``: where the trials after the first start, '': the world's;
``~profile`` ``original`` sets each variant left at its default to
the original system's value), ``~world`` (the default world), ``~output_dir`` (results),
``~sim_timeout`` (30 s of wall time to wait for the simulator),
``~wait_for_recorder`` (false; true: start only once a bag recorder listens)
and ``~timing`` (a run setting too: ``ros``, or ``lockstep``: the node ticks at
each tick the simulator announces, on that tick's sensors and the strategies'
answers to it, and answers with its speeds, :mod:`navstrat_sim.lockstep`; the
simulator must be started with the same timing and not have stepped yet).

:class:`GatingNode` is the node's logic (what arrives, what one tick does, what
the run writes) without rospy: :func:`main` wires it to the topics, the
teleport service and the tick rate.

Faults: an output directory that cannot be written (or a nearly full disk)
ends the node before the first trial. A strategy channel silent for more than
``CHANNEL_GAP`` (0.5 s of sim time; its node died and is being respawned)
marks the trial it happens in (``Channel gap`` in TrialDetails, a warning,
the count in the final summary). At shutdown (the end of the run, Ctrl-C, or
roslaunch stopping everything because the simulator died) the CSVs of the
completed trials are written.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navstrat_sim import contract as sim
from navstrat_sim.contract import Pose
from navstrat_sim.rosutil import TickRate, exit_with, init_node_or_exit, param, sync_publisher
from navstrat_sim.world import DEFAULT_WORLD, World, WorldError, load_world
from navigation_strategies.core.contract import (
    CHANNELS,
    GATING_NODE,
    LOCKSTEP_CHANNEL_TOPICS,
    N_STRATEGIES,
    OUTPUT_DIR,
    STRATEGY_NAMES,
    TICK_HZ,
)
from navigation_strategies.core.gating import Choice, QTable, QUpdateRecord
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.core.sensing import CHANNEL_GAP, ChannelWatch, SensorLatch
from navigation_strategies.core.trials import RunConfigError, TickOutcome, TrialRunner, later_start_refused, validate_run
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.output_dir import OutputDirError, prepare_output_dir
from navigation_strategies.nodes.conversions import (
    latch_lockstep_tick,
    run_info_from_params,
    run_info_message,
    subscribe_sensors,
)

NODE_NAME = GATING_NODE
CHANNEL_TIMEOUT = 1.0  # s of sim time without a channel message: that strategy is treated as stopped
RECORDER_WAIT = 15.0  # s of wall time to wait for a bag recorder
STRATEGY_WAIT = 10.0  # s of wall time to wait for the strategies' first channel messages before starting anyway
TELEPORT_TOLERANCE = 5.0  # world units: the odometry shows the robot at the new pose
FLUSH_DELAY = 1.0  # s of wall time left to subscribers (the recorder) before exiting
PROGRESS_PERIOD = 30.0  # s of sim time between two progress lines inside a trial


class Outputs(NamedTuple):
    """Where the node's results go: its publishers and its log (rospy in :func:`main`, recorders in tests)."""

    speeds: Callable[[float, float], None]
    q_update: Callable[[QUpdateRecord], None]
    choice: Callable[[Choice], None]
    trial: Callable[[TrialRecord], None]
    info: Callable[[str], None]
    warn: Callable[[str], None]


class ChannelMessage(NamedTuple):
    """What a Channel message says (the fields the gating reads)."""

    activated: bool
    speed_left: float
    speed_right: float


class GatingNode:
    """The gating node's logic: sensor and channel inputs, the 10 Hz tick, the run's CSVs.

    Construct it with the run settings and the loaded world (raises RunConfigError for a bad setting);
    feed it what the subscribers receive (:attr:`latch`, :meth:`on_odom`, :meth:`on_channel`); call
    :meth:`begin` once, then :meth:`tick` at every tick; :meth:`write_outputs` at the end.
    """

    def __init__(self, info: RunInfo, world: World, outputs: Outputs) -> None:
        validate_run(info)  # before the generator is seeded from it
        self.runner = TrialRunner(info, world.goal, world.start, np.random.default_rng(info.seed),
                                  world_goal_radius=world.goal_radius, world_later_start=world.later_start)
        self.info = self.runner.info  # the settings used: the world's goal radius if unset
        self.outputs = outputs
        self.q_record = QTable()  # what the q_update / choice messages say, as the analyser replays them
        self.latch = SensorLatch(self.info.bumper_reading)
        self.pose: tuple[float, float] | None = None
        self.odom_time = 0.0
        self.channels: list[tuple[ChannelMessage, float] | None] = [None] * N_STRATEGIES  # (message, receive time)
        self._stale_warned = [False] * N_STRATEGIES
        self.channel_watch = ChannelWatch(N_STRATEGIES)  # silences of a strategy channel mark their trial
        self.started = False  # a trial began: from then on the run has results to write
        self._progress_due = (0, PROGRESS_PERIOD)  # (trial, its time at which the next progress line is due)
        self._action: int | None = None  # the strategy driving since the last tick

    # -- inputs -------------------------------------------------------------------------

    def on_odom(self, x: float, y: float, stamp: float) -> None:
        self.pose = (x, y)
        self.odom_time = stamp

    def on_channel(self, index: int, message: ChannelMessage, received: float) -> None:
        self.channels[index] = (message, received)
        self.channel_watch.heard(index, received)

    # -- the run ------------------------------------------------------------------------

    def begin(self, now: float) -> Pose:
        """Starts the first trial; returns the pose to teleport the robot to."""
        self.started = True
        self.outputs.info(f'{NODE_NAME}: run {self.info.run_id}: {self.info.gating_type}, {self.info.nb_trials} '
                          f'trials, alpha {self.info.alpha:g} beta {self.info.beta:g} gamma {self.info.gamma:g}, '
                          f'seed {self.info.seed}, timing {self.info.timing}')
        pose = self.runner.begin(now)
        self.channel_watch.start(now)
        return pose

    def channel_speeds(self, action: int, now: float) -> tuple[float, float]:
        entry = self.channels[action]
        if entry is None or now - entry[1] > CHANNEL_TIMEOUT:
            if not self._stale_warned[action]:
                self.outputs.warn(f'{NODE_NAME}: no recent speeds from the {STRATEGY_NAMES[action]} '
                                  f'({CHANNELS[action]}); using 0')
                self._stale_warned[action] = True
            return 0.0, 0.0
        self._stale_warned[action] = False
        msg = entry[0]
        return (msg.speed_left, msg.speed_right) if msg.activated else (0.0, 0.0)

    def watch_channels(self, now: float) -> None:
        """Marks the current trial while a strategy channel is silent (a dead or respawning node); warns once per silence."""
        silent = self.channel_watch.tick(now)
        if not silent:
            return
        trial = self.runner.mark_channel_gap()
        for index in self.channel_watch.newly_silent(silent):
            self.outputs.warn(f'{NODE_NAME}: the {STRATEGY_NAMES[index]} ({CHANNELS[index]}) has been silent for more '
                              f'than {CHANNEL_GAP:g} s of sim time at {now:.1f} s: trial {trial} is marked '
                              '(Channel gap in TrialDetails)')

    def tick_lockstep(self, tick, answers) -> TickOutcome:
        """One tick on a lockstep tick (a LockstepTick) and the strategies' answers to it (LockstepSpeeds, by id).

        Its time is the tick's step (not /clock), so that it is the headless runner's to the bit.
        """
        now = tick.step * sim.STEP_DT
        latch_lockstep_tick(tick, self.latch)  # (in lockstep nothing else feeds the latch)
        self.on_odom(tick.x, tick.y, now)
        for index, answer in enumerate(answers):
            self.on_channel(index, ChannelMessage(True, answer.speed_left, answer.speed_right), now)
        return self.tick(now)

    def tick(self, now: float) -> TickOutcome:
        """One tick at sim time ``now``: the run logic on the latched sensors, its messages, the wheel speeds.

        After a trial end the speeds are 0 and the caller teleports the robot to ``reset_pose`` (then ticks
        again at once, on the sensors after the teleport); after the last trial (``done``) nothing is sent.
        """
        out = self.outputs
        self.watch_channels(now)
        self._log_progress(now)
        outcome = self.runner.tick(now, *self.pose, self.latch.read())
        self._action = outcome.action
        for update in outcome.updates:
            out.q_update(update)
            self.q_record.replay(update)
        if outcome.choice is not None:
            out.choice(outcome.choice)
            self.q_record.record_choice(outcome.choice.state)
        if outcome.trial_end is not None:
            t = outcome.trial_end
            out.trial(t)
            out.info(f'{NODE_NAME}: trial {t.trial}/{self.info.nb_trials} '
                     f'{"timed out" if t.timed_out else "reached the goal"} in {t.duration:.2f} s, {t.bumps} bumps')
        if outcome.done:
            return outcome
        if outcome.reset_pose is not None:
            out.speeds(0.0, 0.0)
        else:
            out.speeds(*self.channel_speeds(outcome.action, now))
        return outcome

    def _log_progress(self, now: float) -> None:
        """Every ``PROGRESS_PERIOD`` of sim time inside a trial: ``trial 3/50: 60 s, 14 bumps, wall follower``."""
        progress = self.runner.progress(now)
        if progress is None or self._action is None:
            return
        trial, due = self._progress_due
        if progress.trial != trial:
            trial, due = progress.trial, PROGRESS_PERIOD
        if progress.elapsed >= due:
            self.outputs.info(f'{NODE_NAME}: trial {progress.trial}/{self.info.nb_trials}: {progress.elapsed:.0f} s, '
                              f'{progress.bumps} bumps, {STRATEGY_NAMES[self._action]}')
            due += PROGRESS_PERIOD * (1 + (progress.elapsed - due) // PROGRESS_PERIOD)
        self._progress_due = (trial, due)

    def write_outputs(self, output_dir: Path) -> list[Path]:
        """The CSVs of the trials completed so far (also after Ctrl-C); nothing for a run that never began."""
        if not self.started:
            return []
        q_values = self.q_record.q_values() if self.info.gating_type == 'qlearning' else None
        paths = results.write_run_outputs(output_dir, self.info, self.runner.trials, q_values)
        return [*paths, results.write_trial_details(output_dir, self.info, self.runner.trials)]

    def summary(self) -> str:
        """The run's last line: trials done, and those a silent strategy channel affected."""
        trials = self.runner.trials
        gaps = [str(t.trial) for t in trials if t.channel_gap]
        affected = f'{len(gaps)} with a silent strategy channel' + (f' (trials {" ".join(gaps)})' if gaps else '')
        return f'{NODE_NAME}: {len(trials)}/{self.info.nb_trials} trials, {affected}'


# --------------------------------------------------------------------------- the ROS wiring


class _RosGating:
    """:class:`GatingNode` on the graph: params, subscribers, publishers, the teleport service, the tick rate."""

    def __init__(self) -> None:
        import rospy  # noqa: PLC0415
        from nav_msgs.msg import Odometry  # noqa: PLC0415
        from std_msgs.msg import Float32  # noqa: PLC0415

        from navigation_strategies.msg import Channel  # noqa: PLC0415
        from navigation_strategies.msg import Choice as ChoiceMsg  # noqa: PLC0415
        from navigation_strategies.msg import QUpdate, Trial  # noqa: PLC0415
        from navigation_strategies.msg import RunInfo as RunInfoMsg  # noqa: PLC0415

        self.rospy = rospy
        try:
            info = run_info_from_params(str(DEFAULT_WORLD))
        except RunConfigError as err:
            exit_with(f'{NODE_NAME}: {err}', 2)
        self.output_dir = Path(param('~output_dir', OUTPUT_DIR, str)).expanduser()
        self.sim_timeout = param('~sim_timeout', 30.0, float)
        self.wait_for_recorder = param('~wait_for_recorder', False, bool)

        # Written at once (no queue thread), so they leave before the tick report (TickRate).
        self.speed_topics = (sim.SPEED_LEFT_TOPIC, sim.SPEED_RIGHT_TOPIC)
        pub_left, pub_right = (sync_publisher(topic, Float32) for topic in self.speed_topics)
        self.pub_trial = rospy.Publisher('trial', Trial, queue_size=10)
        pub_q_update = rospy.Publisher('q_update', QUpdate, queue_size=100)
        pub_choice = rospy.Publisher('choice', ChoiceMsg, queue_size=100)
        self.pub_run_info = rospy.Publisher('run_info', RunInfoMsg, queue_size=1, latch=True)
        # The topics the bag analysis rebuilds the CSVs from: the recorder must listen to all before the run begins.
        self.recorded = (self.pub_trial, pub_q_update, pub_choice)
        self.last_speeds = (0.0, 0.0)

        def speeds(left: float, right: float) -> None:
            self.last_speeds = (left, right)
            pub_left.publish(Float32(left))
            pub_right.publish(Float32(right))

        outputs = Outputs(
            speeds=speeds,
            q_update=lambda update: pub_q_update.publish(QUpdate(*update)),
            choice=lambda choice: pub_choice.publish(ChoiceMsg(strategy=choice.strategy, state=choice.state)),
            trial=lambda t: self.pub_trial.publish(Trial(trial=t.trial, duration=t.duration, bumps=t.bumps,
                                                         timed_out=t.timed_out, stalls=t.stalls)),
            info=rospy.loginfo,
            warn=rospy.logwarn,
        )
        try:
            world = load_world(info.world)
            self.node = GatingNode(info, world, outputs)
        except (RunConfigError, WorldError) as err:
            exit_with(f'{NODE_NAME}: {err}', 2)
        later_start = self.node.runner.later_start
        if later_start != self.node.runner.start:  # refused now, not after the first trial
            from navstrat_sim.simulator import Simulator, SimulatorError  # noqa: PLC0415 - pybullet, for this only

            try:
                probe = Simulator(world)
            except SimulatorError as err:
                exit_with(f'{NODE_NAME}: {err}', 2)
            with probe:
                if not probe.pose_is_free(*later_start):
                    exit_with(f'{NODE_NAME}: {later_start_refused(later_start)}', 2)
        node = self.node
        try:
            prepare_output_dir(self.output_dir)
        except OutputDirError as err:
            exit_with(f'{NODE_NAME}: {err}')
        self._run_info_msg = run_info_message(node.info)  # the settings used (the world's goal radius if unset)

        self.lockstep = node.info.timing == 'lockstep'
        if self.lockstep:  # the lockstep ticks are its only inputs (latched: subscribed before anything is missed)
            from navstrat_sim.lockstep import Answers, Ticks, lockstep_publisher  # noqa: PLC0415
            from navstrat_sim.msg import LockstepSpeeds  # noqa: PLC0415

            self.LockstepSpeeds = LockstepSpeeds
            self.ticks = Ticks()
            self.channel_answers = Answers(LOCKSTEP_CHANNEL_TOPICS)
            self.pub_answer = lockstep_publisher(sim.LOCKSTEP_SPEEDS_TOPIC, LockstepSpeeds)
            return
        subscribe_sensors(node.latch)
        rospy.Subscriber(sim.ODOM_TOPIC, Odometry, lambda m: node.on_odom(
            m.pose.pose.position.x, m.pose.pose.position.y, m.header.stamp.to_sec()), queue_size=1)
        for index, channel in enumerate(CHANNELS):
            rospy.Subscriber(channel, Channel, self._on_channel, callback_args=index, queue_size=1)

    def _on_channel(self, msg, index: int) -> None:
        self.node.on_channel(index, ChannelMessage(msg.activated, msg.speed_left, msg.speed_right),
                             self.rospy.get_time())

    # -- start-up ----------------------------------------------------------------------

    def wait_for_sim(self) -> None:
        rospy, node = self.rospy, self.node
        from navstrat_sim.srv import Teleport  # noqa: PLC0415

        rospy.loginfo(f'{NODE_NAME}: waiting for the simulator ({sim.TELEPORT_SERVICE}) ...')
        try:
            rospy.wait_for_service(sim.TELEPORT_SERVICE, timeout=self.sim_timeout)
        except rospy.ROSException:
            exit_with(f'{NODE_NAME}: no simulator answered on {sim.TELEPORT_SERVICE} within {self.sim_timeout:g} s '
                      '(is simu_fastsim running? roslaunch navstrat_sim sim.launch)')
        self.teleport = rospy.ServiceProxy(sim.TELEPORT_SERVICE, Teleport)
        deadline = time.monotonic() + self.sim_timeout
        # (lockstep: the simulator publishes nothing more until the start teleport announces the first tick)
        while not self.lockstep and not (node.latch.ready() and node.pose is not None):
            if rospy.is_shutdown():
                raise rospy.ROSInterruptException('shutdown')
            if time.monotonic() > deadline:
                exit_with(f'{NODE_NAME}: the simulator publishes no laser/radar/odom within {self.sim_timeout:g} s')
            time.sleep(0.05)
        if not self.lockstep:  # (in lockstep the gating waits for the strategies' answers at every tick)
            self.wait_for_strategies()
        self.pub_run_info.publish(self._run_info_msg)  # latched; the recorder names the bag from it
        if self.wait_for_recorder:
            # rosbag subscribes them one by one: a choice of the first tick published before it listens to
            # choice would be missing from the bag's Q-values.
            deadline = time.monotonic() + RECORDER_WAIT
            while not all(p.get_num_connections() for p in self.recorded) and time.monotonic() < deadline:
                time.sleep(0.1)
            if not all(p.get_num_connections() for p in self.recorded):
                rospy.logwarn(f'{NODE_NAME}: no bag recorder subscribed after {RECORDER_WAIT:g} s; starting anyway')

    def wait_for_strategies(self) -> None:
        """The first trial starts with both strategies up (nodes still starting would make it a silent-channel trial)."""
        rospy, node = self.rospy, self.node
        deadline = time.monotonic() + STRATEGY_WAIT
        while None in node.channels and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        for index, entry in enumerate(node.channels):
            if entry is None:
                rospy.logwarn(f'{NODE_NAME}: no message from the {STRATEGY_NAMES[index]} ({CHANNELS[index]}) after '
                              f'{STRATEGY_WAIT:g} s; starting anyway')

    def do_teleport(self, pose: Pose) -> None:
        rospy, node = self.rospy, self.node
        try:
            ok = self.teleport(pose.x, pose.y, pose.theta).ack
        except rospy.ServiceException as err:
            rospy.logerr(f'{NODE_NAME}: teleport failed: {err}')
            return
        if not ok:
            rospy.logerr(f'{NODE_NAME}: the simulator refused the start pose ({pose.x:g}, {pose.y:g})')
        if self.lockstep:
            return  # the simulator announces the tick after the teleport, from the new pose
        # Wait for an odometry showing the new pose and a scan of the same step,
        # so the next tick sees the state (and the pose) after the reset. (The
        # stamps alone can't tell: our /clock may lag the simulator's.)
        deadline = time.monotonic() + 5.0
        arrived = None
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if arrived is None and math.dist(node.pose, (pose.x, pose.y)) < TELEPORT_TOLERANCE:
                arrived = node.odom_time
            if arrived is not None and (node.latch.laser_time or 0.0) >= arrived:
                break
            time.sleep(0.002)
        else:
            rospy.logwarn(f'{NODE_NAME}: no odometry at the teleported pose yet; going on')
        node.latch.read()  # bumpers from before the reset belong to the old trial

    # -- the loop ---------------------------------------------------------------------------

    def run(self) -> None:
        rospy, node = self.rospy, self.node
        if self.lockstep:
            self.run_lockstep()
            return
        self.do_teleport(node.begin(rospy.get_time()))
        # The simulator waits for its ticks; each tick acts on a scan and an odometry of the previous step or newer.
        rate = TickRate(TICK_HZ, published=self.speed_topics, inputs=[lambda: node.latch.laser_time,
                                                                       lambda: node.odom_time])
        while not rospy.is_shutdown():
            now = rospy.get_time()
            if node.latch.stale(now):
                rospy.logwarn_throttle(5.0, f'{NODE_NAME}: no fresh laser scan from the simulator')
            outcome = node.tick(now)
            if outcome.done:
                rate.detach()
                break
            if outcome.reset_pose is not None:
                rate.detach()  # the teleport shows only once the simulator steps on
                self.do_teleport(outcome.reset_pose)
                continue
            rate.sleep()

    def run_lockstep(self) -> None:
        """The run under the lockstep protocol: one tick per tick announced, none skipped, no clock read."""
        node = self.node
        self.do_teleport(node.begin(0.0))  # the simulator has not stepped: its first tick is at step 0
        first = True
        while not self.rospy.is_shutdown():
            tick = self.ticks.next()
            if first and tick.step != 0:
                exit_with(f'{NODE_NAME}: timing lockstep needs a simulator that has not stepped yet, but its tick '
                          f'{tick.tick} is at step {tick.step} (start simu_fastsim with _timing:=lockstep for this '
                          'run, as timing:=lockstep on the launch files does)')
            first = False
            outcome = node.tick_lockstep(tick, self.channel_answers.wait(tick.tick))
            if outcome.done:
                break
            if outcome.reset_pose is not None:
                self.do_teleport(outcome.reset_pose)  # the simulator announces the reset tick at the same step
                continue
            left, right = self.last_speeds  # what the tick sent on speed_left / speed_right
            self.pub_answer.publish(self.LockstepSpeeds(tick=tick.tick, speed_left=left, speed_right=right))

    def finish(self) -> None:
        """Writes the CSVs of the trials completed so far (also after Ctrl-C); nothing if the run never began."""
        node = self.node
        if not node.started:
            return
        try:
            node.outputs.speeds(0.0, 0.0)
        except Exception:  # noqa: BLE001 - publishers may be gone at shutdown; the CSVs matter more
            pass
        try:
            paths = node.write_outputs(self.output_dir)
        except OSError as err:
            exit_with(f'{NODE_NAME}: cannot write the results in {self.output_dir}: {err}')
        print(f'{node.summary()}; wrote ' + ', '.join(str(p) for p in paths), flush=True)
        time.sleep(FLUSH_DELAY)


def main() -> None:
    init_node_or_exit(NODE_NAME)
    import rospy  # noqa: PLC0415

    graph = _RosGating()
    try:
        graph.wait_for_sim()
        graph.run()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass
    finally:
        graph.finish()
