"""strategy_gating: gates the two strategies' channels at 10 Hz, learns, runs the trials and writes the CSVs.

Thin node around :class:`navigation_strategies.core.trials.TrialRunner` (the same
run logic the headless runner uses). Private params (docs/topics.md):
``~gating_type`` (qlearning), ``~nb_trials`` (50), ``~alpha`` (0.4),
``~beta`` (8), ``~gamma`` (0.9), ``~seed`` (0), ``~output_dir`` (results),
``~max_trial_duration`` (600 s), ``~goal_radius`` (30), ``~world``, the
variants ``~bump_reward ~wall_follower ~start_heading ~terminal ~reward``,
``~sim_timeout`` (30 s of wall time to wait for the simulator) and
``~wait_for_recorder`` (false; true: start only once a bag recorder listens).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from navstrat_sim.rosutil import TickRate, exit_with, init_node_or_exit, param, sync_publisher
from navstrat_sim.world import DEFAULT_WORLD, WorldError, load_world
from navigation_strategies.io import results_csv as results
from navstrat_sim import contract as sim
from navigation_strategies.core.contract import GATING_NODE, STRATEGY_NAMES, TICK_HZ
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.nodes.conversions import run_info_from_params, run_info_message, subscribe_sensors
from navigation_strategies.core.trials import RunConfigError, TrialRunner

NODE_NAME = GATING_NODE
CHANNEL_TIMEOUT = 1.0  # s of sim time without a channel message: that strategy is treated as stopped
RECORDER_WAIT = 15.0  # s of wall time to wait for a bag recorder
TELEPORT_TOLERANCE = 5.0  # world units: the odometry shows the robot at the new pose
FLUSH_DELAY = 1.0  # s of wall time left to subscribers (the recorder) before exiting


class GatingNode:
    def __init__(self):
        import numpy as np  # noqa: PLC0415
        import rospy  # noqa: PLC0415
        from nav_msgs.msg import Odometry  # noqa: PLC0415
        from std_msgs.msg import Float32  # noqa: PLC0415

        from navigation_strategies.msg import Channel, Choice, QUpdate, RunInfo, Trial  # noqa: PLC0415

        self.rospy = rospy
        self.Float32, self.Choice, self.QUpdate, self.Trial = Float32, Choice, QUpdate, Trial
        self.info = run_info_from_params(str(DEFAULT_WORLD))
        self.output_dir = Path(param('~output_dir', 'results', str)).expanduser()
        self.sim_timeout = param('~sim_timeout', 30.0, float)
        self.wait_for_recorder = param('~wait_for_recorder', False, bool)
        try:
            world = load_world(self.info.world)
            self.runner = TrialRunner(self.info, world.goal, world.start, np.random.default_rng(self.info.seed))
        except (RunConfigError, WorldError) as err:
            exit_with(f'{NODE_NAME}: {err}', 2)
        self.q_record = results.QTable()  # what the q_update / choice messages say, as the analyser replays them

        self.latch = SensorLatch()
        subscribe_sensors(self.latch)
        self.pose = None
        self.odom_time = 0.0
        rospy.Subscriber(sim.ODOM_TOPIC, Odometry, self._on_odom, queue_size=1)
        self.channels = [None, None]  # (Channel, receive time) per strategy
        for index in range(2):
            rospy.Subscriber(f'channel{index}', Channel, self._on_channel, callback_args=index, queue_size=1)
        # Written at once (no queue thread), so they leave before the tick report (TickRate).
        self.speed_topics = (sim.SPEED_LEFT_TOPIC, sim.SPEED_RIGHT_TOPIC)
        self.pub_left, self.pub_right = (sync_publisher(topic, Float32) for topic in self.speed_topics)
        self.pub_trial = rospy.Publisher('trial', Trial, queue_size=10)
        self.pub_q_update = rospy.Publisher('q_update', QUpdate, queue_size=100)
        self.pub_choice = rospy.Publisher('choice', Choice, queue_size=100)
        self.pub_run_info = rospy.Publisher('run_info', RunInfo, queue_size=1, latch=True)
        self._run_info_msg = run_info_message(self.info)
        self._stale_warned = [False, False]

    # -- callbacks ----------------------------------------------------------------

    def _on_odom(self, msg) -> None:
        self.pose = (msg.pose.pose.position.x, msg.pose.pose.position.y)
        self.odom_time = msg.header.stamp.to_sec()

    def _on_channel(self, msg, index: int) -> None:
        self.channels[index] = (msg, self.rospy.get_time())

    # -- start-up ----------------------------------------------------------------------

    def wait_for_sim(self):
        rospy = self.rospy
        from navstrat_sim.srv import Teleport  # noqa: PLC0415

        rospy.loginfo(f'{NODE_NAME}: waiting for the simulator ({sim.TELEPORT_SERVICE}) ...')
        try:
            rospy.wait_for_service(sim.TELEPORT_SERVICE, timeout=self.sim_timeout)
        except rospy.ROSException:
            exit_with(f'{NODE_NAME}: no simulator answered on {sim.TELEPORT_SERVICE} within {self.sim_timeout:g} s '
                      '(is simu_fastsim running? roslaunch navstrat_sim sim.launch)')
        self.teleport = rospy.ServiceProxy(sim.TELEPORT_SERVICE, Teleport)
        deadline = time.monotonic() + self.sim_timeout
        while not (self.latch.ready() and self.pose is not None):
            if rospy.is_shutdown():
                raise rospy.ROSInterruptException('shutdown')
            if time.monotonic() > deadline:
                exit_with(f'{NODE_NAME}: the simulator publishes no laser/radar/odom within {self.sim_timeout:g} s')
            time.sleep(0.05)
        self.pub_run_info.publish(self._run_info_msg)  # latched; the recorder names the bag from it
        if self.wait_for_recorder:
            deadline = time.monotonic() + RECORDER_WAIT
            while self.pub_trial.get_num_connections() == 0 and time.monotonic() < deadline:
                time.sleep(0.1)
            if self.pub_trial.get_num_connections() == 0:
                rospy.logwarn(f'{NODE_NAME}: no bag recorder subscribed after {RECORDER_WAIT:g} s; starting anyway')

    def do_teleport(self, pose) -> None:
        rospy = self.rospy
        try:
            ok = self.teleport(pose.x, pose.y, pose.theta).ack
        except rospy.ServiceException as err:
            rospy.logerr(f'{NODE_NAME}: teleport failed: {err}')
            return
        if not ok:
            rospy.logerr(f'{NODE_NAME}: the simulator refused the start pose ({pose.x:g}, {pose.y:g})')
        # Wait for an odometry showing the new pose and a scan of the same step,
        # so the next tick sees the state (and the pose) after the reset. (The
        # stamps alone can't tell: our /clock may lag the simulator's.)
        deadline = time.monotonic() + 5.0
        arrived = None
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if arrived is None and math.dist(self.pose, (pose.x, pose.y)) < TELEPORT_TOLERANCE:
                arrived = self.odom_time
            if arrived is not None and (self.latch.laser_time or 0.0) >= arrived:
                break
            time.sleep(0.002)
        else:
            rospy.logwarn(f'{NODE_NAME}: no odometry at the teleported pose yet; going on')
        self.latch.read()  # bumpers from before the reset belong to the old trial

    # -- the loop ---------------------------------------------------------------------------

    def channel_speeds(self, action: int, now: float) -> tuple[float, float]:
        entry = self.channels[action]
        if entry is None or now - entry[1] > CHANNEL_TIMEOUT:
            if not self._stale_warned[action]:
                self.rospy.logwarn(f'{NODE_NAME}: no recent speeds from the {STRATEGY_NAMES[action]} '
                                   f'(channel{action}); using 0')
                self._stale_warned[action] = True
            return 0.0, 0.0
        self._stale_warned[action] = False
        msg = entry[0]
        return (msg.speed_left, msg.speed_right) if msg.activated else (0.0, 0.0)

    def publish_speeds(self, left: float, right: float) -> None:
        self.pub_left.publish(self.Float32(left))
        self.pub_right.publish(self.Float32(right))

    def run(self) -> None:
        rospy = self.rospy
        info = self.info
        rospy.loginfo(f'{NODE_NAME}: run {info.run_id}: {info.gating_type}, {info.nb_trials} trials, '
                      f'alpha {info.alpha:g} beta {info.beta:g} gamma {info.gamma:g}, seed {info.seed}')
        self.do_teleport(self.runner.begin(rospy.get_time()))
        # The simulator waits for its ticks; each tick acts on a scan and an odometry of the previous step or newer.
        rate = TickRate(TICK_HZ, published=self.speed_topics, inputs=[lambda: self.latch.laser_time,
                                                                       lambda: self.odom_time])
        while not rospy.is_shutdown():
            now = rospy.get_time()
            if self.latch.stale(now):
                rospy.logwarn_throttle(5.0, f'{NODE_NAME}: no fresh laser scan from the simulator')
            outcome = self.runner.tick(now, *self.pose, self.latch.read())
            for update in outcome.updates:
                self.pub_q_update.publish(self.QUpdate(*update))
                self.q_record.record_update(update.state, update.action, update.next_state, update.value)
            if outcome.choice is not None:
                self.pub_choice.publish(self.Choice(strategy=outcome.choice.strategy, state=outcome.choice.state))
                self.q_record.record_choice(outcome.choice.state)
            if outcome.trial_end is not None:
                t = outcome.trial_end
                self.pub_trial.publish(self.Trial(trial=t.trial, duration=t.duration, bumps=t.bumps,
                                                  timed_out=t.timed_out, stalls=t.stalls))
                rospy.loginfo(f'{NODE_NAME}: trial {t.trial}/{info.nb_trials} {"timed out" if t.timed_out else "reached the goal"} '
                              f'in {t.duration:.2f} s, {t.bumps} bumps')
            if outcome.done:
                rate.detach()
                break
            if outcome.reset_pose is not None:
                self.publish_speeds(0.0, 0.0)
                rate.detach()  # the teleport shows only once the simulator steps on
                self.do_teleport(outcome.reset_pose)
                continue
            self.publish_speeds(*self.channel_speeds(outcome.action, now))
            rate.sleep()

    def finish(self) -> None:
        """Writes the CSVs of the trials completed so far (also after Ctrl-C)."""
        try:
            self.publish_speeds(0.0, 0.0)
        except Exception:  # noqa: BLE001 - publishers may be gone at shutdown; the CSVs matter more
            pass
        trials = self.runner.trials
        q_values = self.q_record.q_values() if self.info.gating_type == 'qlearning' else None
        try:
            paths = results.write_run_outputs(self.output_dir, self.info, trials, q_values)
        except OSError as err:
            exit_with(f'{NODE_NAME}: cannot write the results in {self.output_dir}: {err}')
        print(f'{NODE_NAME}: {len(trials)}/{self.info.nb_trials} trials; wrote ' + ', '.join(str(p) for p in paths),
              flush=True)
        time.sleep(FLUSH_DELAY)


def main() -> None:
    init_node_or_exit(NODE_NAME)
    import rospy  # noqa: PLC0415

    node = GatingNode()
    try:
        node.wait_for_sim()
        node.run()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass
    finally:
        node.finish()
