"""viz: the live view of a run for RViz (field, robot, trail, status), on a live graph or a replayed bag.

Thin node around :mod:`navigation_strategies.analysis.scene`: it listens to
recorded topics only (the simulator's odometry and bumpers, the gating's
choice, q_update, trial and run_info), so ``rosbag play --clock`` of any
recorded bag drives it as a live run does. Publishes, in frame ``odom``:
``/navigation_strategies/viz/field`` (MarkerArray, latched; redrawn when a
run_info names another world), ``viz/robot`` (MarkerArray), ``viz/trail``
(Marker LINE_STRIP, the current trial's path coloured by strategy, cleared
at a teleport) and ``viz/status`` (Marker TEXT), ``~rate`` times per second
of wall time; the static tf ``base_link -> base_laser_link`` (identity) so
RViz shows the laser; and, for the pybullet window, the active strategy's
colour on ``/simu_fastsim/trail_colour``.

Private params: ``~world`` (the world drawn until a run_info names one;
default the default world), ``~rate`` (10 Hz of wall time).
"""

from __future__ import annotations

import threading
from pathlib import Path

from navstrat_sim import contract as sim
from navstrat_sim.rosutil import exit_with, init_node_or_exit, param
from navstrat_sim.world import DEFAULT_WORLD, WorldError, load_world
from navigation_strategies.analysis import scene
from navigation_strategies.core.contract import (
    CHOICE_TOPIC,
    Q_UPDATE_TOPIC,
    RUN_INFO_TOPIC,
    TRIAL_TOPIC,
    VIZ_FIELD_TOPIC,
    VIZ_NODE,
    VIZ_ROBOT_TOPIC,
    VIZ_STATUS_TOPIC,
    VIZ_TRAIL_TOPIC,
)

NODE_NAME = VIZ_NODE


def marker_message(spec: scene.MarkerSpec, stamp):
    """The ``visualization_msgs/Marker`` of a :class:`scene.MarkerSpec`."""
    from geometry_msgs.msg import Point  # noqa: PLC0415
    from std_msgs.msg import ColorRGBA  # noqa: PLC0415
    from visualization_msgs.msg import Marker  # noqa: PLC0415

    marker = Marker()
    marker.header.frame_id = spec.frame
    marker.header.stamp = stamp
    marker.ns = spec.ns
    marker.id = spec.id
    marker.type = getattr(Marker, spec.kind)
    marker.action = Marker.ADD
    marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = spec.position
    _, _, marker.pose.orientation.z, marker.pose.orientation.w = sim.yaw_quaternion(spec.yaw)
    marker.scale.x, marker.scale.y, marker.scale.z = spec.scale
    marker.color = ColorRGBA(*spec.colour)
    marker.points = [Point(*p) for p in spec.points]
    marker.colors = [ColorRGBA(*c) for c in spec.colours]
    marker.text = spec.text
    marker.frame_locked = False
    return marker


def _yaw(q) -> float:
    return sim.quaternion_yaw(q.x, q.y, q.z, q.w)


class VizNode:
    def __init__(self):
        import rospy  # noqa: PLC0415
        import tf2_ros  # noqa: PLC0415
        from geometry_msgs.msg import TransformStamped  # noqa: PLC0415
        from nav_msgs.msg import Odometry  # noqa: PLC0415
        from std_msgs.msg import Bool, ColorRGBA  # noqa: PLC0415
        from visualization_msgs.msg import Marker, MarkerArray  # noqa: PLC0415

        from navigation_strategies.msg import Choice, QUpdate, RunInfo, Trial  # noqa: PLC0415

        self.rospy = rospy
        self.Marker, self.MarkerArray, self.ColorRGBA = Marker, MarkerArray, ColorRGBA
        self.rate = param('~rate', 10.0, float)
        if not self.rate > 0:
            exit_with(f'{NODE_NAME}: ~rate must be > 0, got {self.rate:g}', 2)
        world = param('~world', str(DEFAULT_WORLD), str)
        self.lock = threading.Lock()
        self.view = scene.LiveView()
        self.world_source = ''
        self.field: scene.FieldScene | None = None
        self.pub_field = rospy.Publisher(VIZ_FIELD_TOPIC, MarkerArray, queue_size=1, latch=True)
        self.pub_robot = rospy.Publisher(VIZ_ROBOT_TOPIC, MarkerArray, queue_size=1)
        self.pub_trail = rospy.Publisher(VIZ_TRAIL_TOPIC, Marker, queue_size=1)
        self.pub_status = rospy.Publisher(VIZ_STATUS_TOPIC, Marker, queue_size=1)
        self.pub_trail_colour = rospy.Publisher(sim.TRAIL_COLOUR_TOPIC, ColorRGBA, queue_size=1, latch=True)
        self._trail_colour_strategy: object = object()  # none published yet
        self._teleports_drawn = 0
        self._trail_drawn = False
        if not self.set_world(world, from_run_info=False):
            exit_with(f'{NODE_NAME}: cannot draw world {world}')

        laser = TransformStamped()
        laser.header.stamp = rospy.Time.now()
        laser.header.frame_id = sim.BASE_FRAME
        laser.child_frame_id = sim.LASER_FRAME
        laser.transform.rotation.w = 1.0  # the laser sits at the robot's centre
        self.tf_static = tf2_ros.StaticTransformBroadcaster()
        self.tf_static.sendTransform(laser)

        rospy.Subscriber(sim.ODOM_TOPIC, Odometry, self._on_odom, queue_size=50)
        for topic in (sim.LEFT_BUMPER_TOPIC, sim.RIGHT_BUMPER_TOPIC):
            rospy.Subscriber(topic, Bool, self._on_bumper, queue_size=50)
        rospy.Subscriber(CHOICE_TOPIC, Choice, self._on_choice, queue_size=50)
        rospy.Subscriber(Q_UPDATE_TOPIC, QUpdate, self._on_q_update, queue_size=200)
        rospy.Subscriber(TRIAL_TOPIC, Trial, self._on_trial, queue_size=10)
        rospy.Subscriber(RUN_INFO_TOPIC, RunInfo, self._on_run_info, queue_size=1)

    # -- the field ---------------------------------------------------------------

    def set_world(self, world: str, *, from_run_info: bool) -> bool:
        """Draws ``world``; a run's world that cannot be read falls back on the default one, with a warning."""
        rospy = self.rospy
        if world == self.world_source and self.field is not None:
            return True
        try:
            loaded = load_world(world)
        except WorldError as err:
            if not from_run_info:
                rospy.logerr(f'{NODE_NAME}: {err}')
                return False
            rospy.logwarn(f'{NODE_NAME}: the run\'s world cannot be read ({err}); drawing the default world '
                          f'{Path(DEFAULT_WORLD).name}')
            if self.field is not None:
                return True
            loaded = load_world(DEFAULT_WORLD)
        with self.lock:
            self.field = scene.field_scene(loaded)
            self.world_source = world
        self.publish_field()
        return True

    def publish_field(self) -> None:
        stamp = self.rospy.Time(0)
        markers = [self.Marker(action=self.Marker.DELETEALL)]
        markers += [marker_message(spec, stamp) for spec in scene.field_markers(self.field)]
        self.pub_field.publish(self.MarkerArray(markers=markers))

    # -- callbacks -------------------------------------------------------------------

    def _now(self) -> float:
        return self.rospy.get_time()

    def _on_run_info(self, msg) -> None:
        with self.lock:
            self.view.on_run_info(msg.nb_trials)
        if msg.world:
            self.set_world(msg.world, from_run_info=True)
        if msg.goal_radius > 0 and msg.goal_radius != self.field.goal_radius:  # the run's reward radius
            with self.lock:
                self.field = self.field.with_goal_radius(msg.goal_radius)
            self.publish_field()

    def _on_odom(self, msg) -> None:
        p = msg.pose.pose
        with self.lock:
            self.view.on_odom(self._now(), p.position.x, p.position.y, _yaw(p.orientation))

    def _on_bumper(self, msg) -> None:
        with self.lock:
            self.view.on_bumper(self._now(), msg.data)

    def _on_choice(self, msg) -> None:
        with self.lock:
            self.view.on_choice(self._now(), msg.strategy, msg.state)

    def _on_q_update(self, msg) -> None:
        with self.lock:
            self.view.on_q_update(msg.state, msg.action, msg.value)

    def _on_trial(self, msg) -> None:
        with self.lock:
            self.view.on_trial(self._now(), msg.trial, msg.duration, msg.bumps, msg.timed_out)
        self.rospy.loginfo(f'{NODE_NAME}: {self.view.last_trial_end}')

    # -- drawing ------------------------------------------------------------------------

    def draw(self) -> None:
        stamp = self.rospy.Time(0)  # the latest tf: markers follow the view at any replay speed
        with self.lock:
            view = self.view
            pose, strategy = view.pose, view.strategy
            trail = scene.trail_marker(view.trail)
            cleared = view.teleports != self._teleports_drawn
            self._teleports_drawn = view.teleports
            status = scene.status_marker(self.field, view.status_text())
        if pose is not None:
            robot = [marker_message(spec, stamp) for spec in scene.robot_markers(pose, strategy)]
            self.pub_robot.publish(self.MarkerArray(markers=robot))
        if trail is not None:
            self.pub_trail.publish(marker_message(trail, stamp))
            self._trail_drawn = True
        elif cleared or self._trail_drawn:
            self.pub_trail.publish(self.Marker(header=self._header(stamp), ns='trail', id=0, action=self.Marker.DELETE))
            self._trail_drawn = False
        self.pub_status.publish(marker_message(status, stamp))
        if strategy != self._trail_colour_strategy:
            self.pub_trail_colour.publish(self.ColorRGBA(*scene.strategy_colour(strategy)))
            self._trail_colour_strategy = strategy

    def _header(self, stamp):
        from std_msgs.msg import Header  # noqa: PLC0415

        return Header(frame_id=sim.ODOM_FRAME, stamp=stamp)

    def spin(self) -> None:
        import time  # noqa: PLC0415

        # Wall-time pacing: a replay at -r 20 or a graph at factor 20 is drawn as smoothly as at real time.
        period = 1.0 / self.rate
        while not self.rospy.is_shutdown():
            self.draw()
            time.sleep(period)


def main() -> None:
    init_node_or_exit(NODE_NAME)
    import rospy  # noqa: PLC0415

    node = VizNode()
    try:
        node.spin()
    except (rospy.ROSInterruptException, KeyboardInterrupt):
        pass
