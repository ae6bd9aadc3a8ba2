"""The view's shapes as pure functions of a World and a pose: counts, sizes, colours, frames; the live view's state."""

from __future__ import annotations

import math

import pytest

from navstrat_sim.contract import ODOM_FRAME, ROBOT_RADIUS
from navstrat_sim.world import Box, Segment, World, load_world
from navigation_strategies.analysis import scene
from navigation_strategies.core.contract import GUIDANCE, NO_STRATEGY, STRATEGY_COLOURS, TELEPORT_JUMP, WALL_FOLLOWER

WORLD = World(
    name='test', width=400.0, height=300.0,
    walls=(Box(0, 0, 10, 300), Segment(100, 100, 200, 200, 12)),
    goal=(350.0, 250.0), goal_radius=25.0, start=(50.0, 40.0),
)


def by_ns(markers, ns):
    return [m for m in markers if m.ns == ns]


def test_field_markers_draw_every_wall_at_true_size_the_goal_disc_and_the_start():
    markers = scene.field_markers(scene.field_scene(WORLD))
    assert all(m.frame == ODOM_FRAME == 'odom' for m in markers)
    assert len({(m.ns, m.id) for m in markers}) == len(markers)  # RViz replaces markers by (ns, id)
    box, segment = by_ns(markers, 'walls')
    assert (box.kind, box.position[:2], box.yaw, box.scale[:2]) == ('CUBE', (5.0, 150.0), 0.0, (10.0, 300.0))
    assert segment.kind == 'CUBE'
    assert segment.position[:2] == pytest.approx((150.0, 150.0))
    assert segment.yaw == pytest.approx(math.pi / 4)
    assert segment.scale[:2] == pytest.approx((math.hypot(100, 100), 12.0))
    assert box.colour == segment.colour == scene.WALL_COLOUR
    (goal,) = by_ns(markers, 'goal')
    assert (goal.kind, goal.position[:2], goal.scale[:2]) == ('CYLINDER', (350.0, 250.0), (50.0, 50.0))
    assert 0 < goal.colour.a < 1  # translucent
    (start,) = by_ns(markers, 'start')
    assert start.position[:2] == (50.0, 40.0) and start.scale[:2] == (2 * ROBOT_RADIUS, 2 * ROBOT_RADIUS)
    (floor,) = by_ns(markers, 'floor')
    assert floor.position[:2] == (200.0, 150.0) and floor.scale[:2] == (400.0, 300.0)
    assert scene.field_scene(WORLD).with_goal_radius(40).goal_radius == 40.0


def test_the_default_world_has_one_marker_per_wall():
    world = load_world()
    markers = scene.field_markers(scene.field_scene(world))
    assert len(by_ns(markers, 'walls')) == len(world.walls) > 0
    assert len(markers) == len(world.walls) + 3  # floor, goal, start


def test_a_wall_known_only_by_its_outline_is_a_triangle_list():
    class Triangle:
        def outline(self):
            return ((200.0, 100.0), (250.0, 150.0), (300.0, 100.0))  # clockwise

    shape = scene.wall_shape(Triangle())
    assert shape.box is None
    assert shape.outline == ((300.0, 100.0), (250.0, 150.0), (200.0, 100.0))  # counter-clockwise
    world = World('t', 400, 300, (Triangle(),), (350, 250), 25, (50, 40))
    (wall,) = by_ns(scene.field_markers(scene.field_scene(world)), 'walls')
    assert wall.kind == 'TRIANGLE_LIST' and len(wall.points) == 3
    with pytest.raises(ValueError, match='unknown shape'):
        scene.wall_shape(object())


def test_robot_markers_follow_the_pose_and_take_the_strategy_colour():
    disc, arrow = scene.robot_markers((120.0, 80.0, 1.0), WALL_FOLLOWER)
    assert (disc.kind, disc.position[:2], disc.scale[:2]) == ('CYLINDER', (120.0, 80.0), (20.0, 20.0))
    assert disc.colour.hex() == STRATEGY_COLOURS[WALL_FOLLOWER] == '#ff7f0e'  # orange
    assert (arrow.kind, arrow.position[:2], arrow.yaw) == ('ARROW', (120.0, 80.0), 1.0)
    assert arrow.scale[0] > ROBOT_RADIUS
    assert scene.robot_markers((0, 0, 0), GUIDANCE)[0].colour.hex() == '#1f77b4'  # blue
    assert scene.robot_markers((0, 0, 0), None)[0].colour == scene.STRATEGY_RGBA[NO_STRATEGY]
    assert all(m.frame == 'odom' for m in (disc, arrow))


def test_trail_marker_colours_each_point_by_its_strategy():
    assert scene.trail_marker([]) is None and scene.trail_marker([(0, 0, None)]) is None
    trail = scene.trail_marker([(0, 0, None), (5, 0, WALL_FOLLOWER), (10, 0, GUIDANCE)])
    assert trail.kind == 'LINE_STRIP' and trail.frame == 'odom'
    assert [p[:2] for p in trail.points] == [(0, 0), (5, 0), (10, 0)]
    assert [c.hex() for c in trail.colours] == ['#7f7f7f', '#ff7f0e', '#1f77b4']


def test_status_marker_sits_above_the_field():
    field = scene.field_scene(WORLD)
    status = scene.status_marker(field, 'hello')
    assert status.kind == 'TEXT_VIEW_FACING' and status.text == 'hello'
    assert status.position[0] == 200.0 and status.position[1] > 300.0


def test_live_view_trail_is_cleared_at_a_teleport_and_spaced():
    view = scene.LiveView()
    view.on_choice(0.0, GUIDANCE, '0000')
    for k in range(20):
        view.on_odom(k / 30, 300.0 + 0.5 * k, 40.0, 0.0)  # 0.5 units per step: a point every 2 units
    assert [p[0] for p in view.trail] == [300.0, 302.0, 304.0, 306.0, 308.0]
    view.on_choice(1.0, WALL_FOLLOWER, '1000')
    view.on_odom(1.0, 310.0, 40.0, 0.0)  # a change of strategy adds a point at once
    assert view.trail[-1] == (310.0, 40.0, WALL_FOLLOWER)
    view.on_odom(1.1, 310.0 + TELEPORT_JUMP + 1, 40.0, 0.0)
    assert view.teleports == 1 and view.trail == [(310.0 + TELEPORT_JUMP + 1, 40.0, WALL_FOLLOWER)]


def test_live_view_status_counts_trials_time_bumps_and_shows_the_q_values():
    view = scene.LiveView()
    view.on_run_info(5)
    view.on_odom(10.0, 300.0, 40.0, 0.0)
    view.on_choice(10.0, WALL_FOLLOWER, '1117')
    view.on_q_update('1117', WALL_FOLLOWER, 0.25)
    view.on_q_update('1117', GUIDANCE, -0.5)
    for t in (11.0, 11.02, 11.15, 12.0):  # three 0.1 s ticks with a bumper pressed
        view.on_bumper(t, True)
    view.on_bumper(13.0, False)
    view.on_odom(52.5, 300.0, 41.0, 0.0)
    assert view.status_text() == ('trial 1/5   t 42.5 s   bumps 3   wall follower\n'
                                  'state 1117   Q wall follower 0.250   guidance -0.500')
    view.on_trial(53.0, 1, 43.0, 4, True)
    view.on_odom(55.0, 300.0, 40.0, 0.0)
    lines = view.status_text().splitlines()
    assert lines[0] == 'trial 2/5   t 2.0 s   bumps 0   wall follower'
    assert lines[2] == 'last: trial 1 timed out in 43.0 s, 4 bumps'
    view.on_trial(60.0, 5, 5.0, 0, False)
    assert view.status_text().splitlines()[0] == 'run finished: 5 trials'


def test_before_any_choice_the_status_says_so():
    view = scene.LiveView()
    assert view.status_text() == 'trial 1   t 0.0 s   bumps 0   no choice yet'
