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
``~sim_timeout`` (30 s of wall time to wait for the simulator), ``~strategy_wait`` (``STRATEGY_WAIT``: 10 s of
wall time to wait for the strategies' first messages before the first trial),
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

import glob
import math
import os
import sys
import time
from dataclasses import replace
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navstrat_sim import contract as sim
from navstrat_sim.contract import Pose
from navstrat_sim.rosutil import (
    TickRate,
    end_the_launch,
    exit_with,
    init_node_or_exit,
    param,
    sync_publisher,
    user_path,
)
from navstrat_sim.world import DEFAULT_WORLD, World, WorldError, load_world
from navigation_strategies.core.contract import (
    CHANNELS,
    GATING_NODE,
    LOCKSTEP_CHANNEL_TOPICS,
    N_STRATEGIES,
    OUTPUT_DIR,
    PACKAGE,
    ROSBAG_NODE,
    RUN_STATUS_ENV,
    STRATEGY_NAMES,
    TICK_HZ,
)
from navigation_strategies.core.gating import Choice, QTable, QUpdateRecord
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.core.sensing import CHANNEL_GAP, ChannelWatch, SensorLatch
from navigation_strategies.core.trials import RunConfigError, TickOutcome, TrialRunner, later_start_refused, validate_run
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.output_dir import OutputDirError, claim_run_id, prepare_output_dir
from navigation_strategies.nodes.conversions import (
    latch_lockstep_tick,
    run_info_from_params,
    run_info_message,
    subscribe_sensors,
)

NODE_NAME = GATING_NODE
CHANNEL_TIMEOUT = 1.0  # s of sim time without a channel message: that strategy is treated as stopped
RECORDER_WAIT = 15.0  # s of wall time to wait for a bag recorder
STRATEGY_WAIT = 10.0  # s of wall time to wait for the strategies' first channel messages before starting anyway (default)
TELEPORT_TOLERANCE = 5.0  # world units: the odometry shows the robot at the new pose
END_WAIT = 12.0  # s of wall time for the other nodes to end (roslaunch escalates to SIGTERM after 15 s)
PROGRESS_PERIOD = 30.0  # s of sim time between two progress lines inside a trial


TELEPORT_ATTEMPTS = 3  # a reset teleport tried this many times before the run stops
TELEPORT_RETRY_DELAY = 0.5  # s of wall time between two attempts
TELEPORT_SHOW_TIMEOUT = 5.0  # s of wall time for the odometry to show the teleported pose


class RunStopped(Exception):
    """The run cannot go on; the message is the one line that says why (the trials completed are written)."""


def teleport_or_stop(pose: Pose, attempt: Callable[[Pose], str | None], warn: Callable[[str], None],
                     attempts: int = TELEPORT_ATTEMPTS, delay: float = TELEPORT_RETRY_DELAY) -> None:
    """Moves the robot to ``pose``: ``attempt(pose)`` returns None once it is there, else why not.

    A robot left where its trial ended (at the goal) would end the next trials at once: after ``attempts`` failures
    the run stops (:class:`RunStopped`) instead of going on with trials that mean nothing.
    """
    for number in range(1, attempts + 1):
        problem = attempt(pose)
        if problem is None:
            return
        if number < attempts:
            warn(f'{NODE_NAME}: the teleport to ({pose.x:g}, {pose.y:g}) failed ({problem}); trying again')
            time.sleep(delay)
    msg = (f'{NODE_NAME}: the robot could not be teleported to the start ({pose.x:g}, {pose.y:g}) in {attempts} '
           f'attempt(s) ({problem}): the run stops here, with the trials completed')
    raise RunStopped(msg)


def same_field(a: World, b: World) -> bool:
    """Whether two worlds are the same field (walls, goal, start, size), whatever their files are called."""
    return replace(a, name='', source='') == replace(b, name='', source='')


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
        self._asked = info  # the settings as given (goal_radius 0: the world's)
        self.use_world(world, info.world)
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
        self.tick_time = 0.0  # the sim time of the tick being done (what its messages are stamped with)

    # -- inputs -------------------------------------------------------------------------

    def on_odom(self, x: float, y: float, stamp: float) -> None:
        self.pose = (x, y)
        self.odom_time = stamp

    def on_channel(self, index: int, message: ChannelMessage, received: float) -> None:
        self.channels[index] = (message, received)
        self.channel_watch.heard(index, received)

    # -- the run ------------------------------------------------------------------------

    def use_world(self, world: World, source: str) -> None:
        """Runs on ``world`` (before :meth:`begin`): its goal, start and goal radius; ``source`` names it in RunInfo."""
        self.world = world
        self._asked = replace(self._asked, world=source)
        self.runner = TrialRunner(self._asked, world.goal, world.start, np.random.default_rng(self._asked.seed),
                                  world_goal_radius=world.goal_radius, world_later_start=world.later_start)
        self.info = self.runner.info  # the settings used: the world's goal radius if unset

    def name_run(self, run_id: str) -> None:
        """Gives the run its id (before :meth:`begin`): the one the output directory had free at its start."""
        self._asked = replace(self._asked, run_id=run_id)
        self.runner.info = self.info = replace(self.info, run_id=run_id)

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
        self.tick_time = now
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

    def summary(self, output_dir: Path, outputs: list[Path], bags: list[Path]) -> list[str]:
        """The run's last lines: trials and their median, where the files are, and the command to run next."""
        trials, info = self.runner.trials, self.info
        gaps = [str(t.trial) for t in trials if t.channel_gap]
        first = f'{NODE_NAME}: {len(trials)}/{info.nb_trials} trials, {len(gaps)} with a silent strategy channel' + \
            (f' (trials {" ".join(gaps)})' if gaps else '')
        if trials:
            rows = results.duration_stats_rows([t.duration for t in trials])
            blocks = ''.join(f', {r.trials}: {r.median} s' for r in rows if r.trials != 'All')
            first += f'; median {rows[0].median} s{blocks}; {sum(t.timed_out for t in trials)} timed out'
        lines = [first, f'{NODE_NAME}: results in {output_dir}/: ' + ', '.join(p.name for p in [*outputs, *bags])]
        if bags:
            lines.append(f'next: rosrun {PACKAGE} analyze_bag {" ".join(str(b) for b in bags)} --out analysis')
        elif outputs:
            lines.append(f'next: rosrun {PACKAGE} compare_runs {outputs[0]} --out analysis')
        return lines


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
            info = run_info_from_params('')  # '': the simulator's world, once it answers
        except RunConfigError as err:
            exit_with(f'{NODE_NAME}: {err}', 2)
        self.output_dir = user_path(param('~output_dir', OUTPUT_DIR, str))
        self.world_given = rospy.has_param('~world')
        self.sim_timeout = param('~sim_timeout', 30.0, float)
        self.strategy_wait = param('~strategy_wait', STRATEGY_WAIT, float)
        self.wait_for_recorder = param('~wait_for_recorder', False, bool)

        # Written at once (no queue thread), so they leave before the tick report (TickRate).
        self.speed_topics = (sim.SPEED_LEFT_TOPIC, sim.SPEED_RIGHT_TOPIC)
        pub_left, pub_right = (sync_publisher(topic, Float32) for topic in self.speed_topics)
        self.pub_trial = rospy.Publisher('trial', Trial, queue_size=10)
        pub_q_update = rospy.Publisher('q_update', QUpdate, queue_size=100)
        pub_choice = rospy.Publisher('choice', ChoiceMsg, queue_size=100)
        self.pub_run_info = rospy.Publisher('run_info', RunInfoMsg, queue_size=1, latch=True)
        # What the bag analysis reads: the recorder must record each before the first trial.
        self.recorded = (self.pub_run_info, self.pub_trial, pub_q_update, pub_choice)
        self.last_speeds = (0.0, 0.0)

        def speeds(left: float, right: float) -> None:
            self.last_speeds = (left, right)
            pub_left.publish(Float32(left))
            pub_right.publish(Float32(right))

        stamp = rospy.Time.from_sec  # the messages carry the sim time of their tick: the bag analysis splits by it

        outputs = Outputs(
            speeds=speeds,
            q_update=lambda update: pub_q_update.publish(QUpdate(*update, stamp(self.node.tick_time))),  # (its last field)
            choice=lambda choice: pub_choice.publish(ChoiceMsg(strategy=choice.strategy, state=choice.state,
                                                               stamp=stamp(self.node.tick_time))),
            trial=lambda t: self.pub_trial.publish(Trial(trial=t.trial, duration=t.duration, bumps=t.bumps,
                                                         timed_out=t.timed_out, stalls=t.stalls,
                                                         start=stamp(t.start), end=stamp(t.end))),
            info=rospy.loginfo,
            warn=rospy.logwarn,
        )
        try:
            world = load_world(info.world)
            self.node = GatingNode(info, world, outputs)
        except (RunConfigError, WorldError) as err:
            exit_with(f'{NODE_NAME}: {err}', 2)
        if self.world_given:  # else the start is checked on the simulator's world, once it answers
            self.refuse_a_blocked_later_start()
        node = self.node
        try:
            prepare_output_dir(self.output_dir)
        except OutputDirError as err:
            exit_with(f'{NODE_NAME}: {err}')
        self.run_id_claim: Path | None = None  # holds the run's id in the output directory until its files exist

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
        self.take_simulators_world()
        if not self.world_given:
            self.refuse_a_blocked_later_start()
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
        run_id, self.run_id_claim = claim_run_id(self.output_dir)
        node.name_run(run_id)
        self.pub_run_info.publish(run_info_message(node.info))  # latched; the recorder names the bag from it
        if self.wait_for_recorder:
            self.wait_for_rosbag()

    def refuse_a_blocked_later_start(self) -> None:
        """Ends the node (exit 2) before the run if the later trials' start is outside the field or in a wall."""
        runner = self.node.runner
        if runner.later_start == runner.start:  # refused now, not after the first trial
            return
        from navstrat_sim.simulator import Simulator, SimulatorError  # noqa: PLC0415 - pybullet, for this only

        try:
            probe = Simulator(self.node.world)
        except SimulatorError as err:
            exit_with(f'{NODE_NAME}: {err}', 2)
        with probe:
            if not probe.pose_is_free(*runner.later_start):
                exit_with(f'{NODE_NAME}: {later_start_refused(runner.later_start)}', 2)

    def take_simulators_world(self) -> None:
        """The goal is judged on the simulator's world: the node takes it; a ``~world`` of its own must be the same."""
        rospy, node = self.rospy, self.node
        source = rospy.get_param(sim.WORLD_FILE_PARAM, '')
        if not source:
            rospy.logwarn(f'{NODE_NAME}: the simulator does not say which world it runs ({sim.WORLD_FILE_PARAM} is '
                          f'unset: not simu_fastsim?); judging the goal on {node.info.world or DEFAULT_WORLD}')
            return
        try:
            theirs = load_world(source)
        except WorldError as err:
            exit_with(f"{NODE_NAME}: cannot read the simulator's world: {err}")
        if self.world_given and not same_field(theirs, node.world):
            exit_with(f'{NODE_NAME}: ~world is {node.info.world}, but the simulator runs {source}: the goal would be '
                      'judged on another field than the robot drives in; give both the same world (or leave ~world '
                      "unset: the simulator's is taken)", 2)
        node.use_world(theirs, source)

    def wait_for_rosbag(self) -> None:
        """The first trial starts once the bag recorder's rosbag listens to every topic the analysis reads.

        rosbag subscribes them one by one: a choice of the first tick published before it listens to choice would
        be missing from the bag's Q-values. Other listeners (the live view) do not count.
        """
        import rosgraph  # noqa: PLC0415
        from rosgraph.names import ns_join  # noqa: PLC0415

        rospy = self.rospy
        rosbag = ns_join(rospy.get_namespace(), ROSBAG_NODE)
        master = rosgraph.Master(rospy.get_name())
        deadline = time.monotonic() + RECORDER_WAIT
        missing = ['...']
        while missing and time.monotonic() < deadline and not rospy.is_shutdown():
            # Our topics: connected to rosbag (a subscriber registered with the master is connected only later, and
            # misses what is published meanwhile); the simulator's odometry: rosbag has subscribed.
            missing = [p.resolved_name for p in self.recorded
                       if not any(c.endpoint_id == rosbag for c in p.impl.connections)]
            if rosbag not in dict(master.getSystemState()[1]).get(sim.ODOM_TOPIC, ()):
                missing.append(sim.ODOM_TOPIC)
            if missing:
                time.sleep(0.1)
        if missing:
            rospy.logwarn(f'{NODE_NAME}: the bag recorder ({rosbag}) does not record {", ".join(missing)} after '
                          f'{RECORDER_WAIT:g} s; starting anyway')

    def wait_for_strategies(self) -> None:
        """The first trial starts with both strategies up (nodes still starting would make it a silent-channel trial)."""
        rospy, node = self.rospy, self.node
        deadline = time.monotonic() + self.strategy_wait
        while None in node.channels and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        for index, entry in enumerate(node.channels):
            if entry is None:
                rospy.logwarn(f'{NODE_NAME}: no message from the {STRATEGY_NAMES[index]} ({CHANNELS[index]}) after '
                              f'{self.strategy_wait:g} s; starting anyway')

    def do_teleport(self, pose: Pose) -> None:
        """Teleports the robot to ``pose`` and waits until the sensors show it there, or stops the run."""
        # (lockstep: one attempt; the simulator announces a tick at every teleport, a second one would be unanswered)
        teleport_or_stop(pose, self._teleport_once, self.rospy.logwarn, attempts=1 if self.lockstep else
                         TELEPORT_ATTEMPTS)
        if not self.lockstep:  # (in lockstep the ticks are the latch's only input)
            self.node.latch.read()  # bumpers from before the reset belong to the old trial

    def _teleport_once(self, pose: Pose) -> str | None:
        """One teleport; None once done, else what went wrong."""
        rospy, node = self.rospy, self.node
        try:
            ok = self.teleport(pose.x, pose.y, pose.theta).ack
        except rospy.ServiceException as err:
            return f'the teleport service failed: {err}'
        if not ok:
            return 'the simulator refused it: outside the field or overlapping a wall'
        if self.lockstep:
            return None  # the simulator announces the tick after the teleport, from the new pose
        # Wait for an odometry showing the new pose and a scan of the same step,
        # so the next tick sees the state (and the pose) after the reset. (The
        # stamps alone can't tell: our /clock may lag the simulator's.)
        deadline = time.monotonic() + TELEPORT_SHOW_TIMEOUT
        arrived = None
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if arrived is None and math.dist(node.pose, (pose.x, pose.y)) < TELEPORT_TOLERANCE:
                arrived = node.odom_time
            if arrived is not None and (node.latch.laser_time or 0.0) >= arrived:
                return None
            time.sleep(0.002)
        if rospy.is_shutdown():
            return None  # the run is ending anyway
        return f'no odometry and scan at the new pose within {TELEPORT_SHOW_TIMEOUT:g} s'

    # -- the loop ---------------------------------------------------------------------------

    def start_run(self, now: float) -> None:
        """Begins the first trial at the start pose; a robot that cannot be put there refuses the run (no outputs)."""
        try:
            self.do_teleport(self.node.begin(now))
        except RunStopped:
            self.node.started = False  # refused at start: nothing to write
            raise

    def run(self) -> None:
        rospy, node = self.rospy, self.node
        if self.lockstep:
            self.run_lockstep()
            return
        self.start_run(rospy.get_time())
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
        self.start_run(0.0)  # the simulator has not stepped: its first tick is at step 0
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
        try:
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
            # The run's end, not a death: roslaunch stops the other nodes (the recorder closes its bag, RViz goes)
            # as on Ctrl-C, and the summary comes after their last lines. The recorder's rosbag goes on receiving
            # our last messages for its FLUSH_DELAY meanwhile, while the simulator and the strategies stop: waiting
            # here instead would keep the whole graph stepping at full speed for nothing.
            end_the_launch(END_WAIT)
            bags = sorted(self.output_dir.glob(f'{glob.escape(node.info.run_id)}_{node.info.gating_type}*.bag'))
            print('\n'.join(node.summary(self.output_dir, paths, bags)), flush=True)
        finally:
            if self.run_id_claim is not None:
                self.run_id_claim.unlink(missing_ok=True)


def report_run_status(began: bool) -> None:
    """Writes into the file ``$NAVSTRAT_RUN_STATUS`` names (if set) 0 if the run began, 1 if it was refused at start.

    roslaunch exits 0 whatever its nodes did; ``make run`` reads this to exit non-zero for a refused run.
    """
    path = os.environ.get(RUN_STATUS_ENV)
    if path:
        try:
            Path(path).write_text('0\n' if began else '1\n')
        except OSError:
            pass


def main() -> None:
    init_node_or_exit(NODE_NAME)  # a refusal here writes no run status: ``make run`` reads that as refused
    graph = None
    try:
        import rospy  # noqa: PLC0415

        graph = _RosGating()
        stopped = None
        try:
            graph.wait_for_sim()
            graph.run()
        except (rospy.ROSInterruptException, KeyboardInterrupt):
            pass
        except RunStopped as err:
            stopped = err
            print(err, file=sys.stderr, flush=True)  # before the summary of what was done
        finally:
            graph.finish()
        if stopped is not None:
            raise SystemExit(1)
    finally:
        report_run_status(graph is not None and graph.node.started)
