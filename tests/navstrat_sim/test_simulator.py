import math
import subprocess
import sys

import numpy as np
import pytest

from navstrat_sim.simulator import (
    pybullet,
    LASER_MAX_RANGE,
    PROXIMITY_MARGIN,
    ROBOT_RADIUS,
    WHEEL_BASE,
    Pose,
    Simulator,
    SimulatorError,
    arc_pose,
    radar_slice,
)
from navstrat_sim.world import load_world, parse_world

from .geometry import disc_penetration, laser_by_hand, signed_distance

BOX_WORLD = {  # a 200 x 100 room with one pillar, for hand-computed ranges
    'name': 'room',
    'field': {'width': 200, 'height': 100},
    'walls': [
        {'box': [0, 0, 2, 100]},
        {'box': [198, 0, 200, 100]},
        {'box': [0, 0, 200, 2]},
        {'box': [0, 98, 200, 100]},
        {'box': [120, 40, 140, 60]},
        {'segment': [40, 70, 80, 90], 'thickness': 4},
    ],
    'goal': {'x': 180, 'y': 50, 'radius': 10},
    'start': {'x': 50, 'y': 50},
}


@pytest.fixture
def room():
    with Simulator(parse_world(BOX_WORLD, 'room')) as sim:
        yield sim


@pytest.fixture(scope='module')
def field():
    with Simulator(load_world()) as sim:
        yield sim


@pytest.fixture(scope='module')
def flat_field():
    with Simulator(load_world('entonnoir_flat')) as sim:
        yield sim


# The U's bar's lower face at x = 300 and the left border's inner face at y = 40 (the default's pixels: x = 4 there).
@pytest.mark.parametrize(('world', 'bar', 'left'), [('entonnoir', 291, 4), ('entonnoir_smooth', 289, 3),
                                                    ('entonnoir_flat', 291, 3)])
def test_laser_in_the_built_in_worlds_matches_hand_computed_ranges(world, bar, left):
    with Simulator(load_world(world)) as sim:
        assert sim.teleport(300, 40, 0)
        ranges = sim.laser()
        assert ranges.shape == (200,)
        assert ranges[100] == pytest.approx(594 - 300)  # straight ahead: the right border's inner face
        assert ranges[190] == pytest.approx(bar - 40)  # +90 deg: the U's bottom bar (its lower face)
        assert ranges[10] == pytest.approx(40 - 4)  # -90 deg: the bottom border
        assert ranges[0] == pytest.approx(36 / math.cos(math.radians(10)))  # -100 deg
        assert sim.teleport(300, 40, math.pi)
        assert sim.laser()[100] == pytest.approx(300 - left)


def test_laser_in_a_room_matches_hand_computed_ranges(room):
    assert room.teleport(50, 50, 0)
    ranges = room.laser()
    assert ranges[100] == pytest.approx(120 - 50)  # the pillar's face
    assert ranges[10] == pytest.approx(50 - 2)
    assert ranges[145] == pytest.approx(48 * math.sqrt(2))  # 45 deg: the top wall (y = 98) at x = 98
    assert room.teleport(60, 50, 0)
    # +90 deg: the thick segment's lower face, centre line y = 70 + (x - 40) / 2, half thickness 2
    assert room.laser()[190] == pytest.approx(80 - 2 * math.sqrt(1.25) - 50)


def test_laser_matches_independent_ray_casting_at_random_poses(field, flat_field, room):
    rng = np.random.default_rng(3)
    for sim in (field, flat_field, room):
        checked = 0
        while checked < 15:
            x, y = rng.uniform(0, sim.world.width), rng.uniform(0, sim.world.height)
            theta = rng.uniform(-math.pi, math.pi)
            if not sim.teleport(x, y, theta):
                continue
            expected = laser_by_hand(sim.world, x, y, theta)
            np.testing.assert_allclose(sim.laser(), expected, atol=1e-3)
            checked += 1


def _reach_vector(rng) -> np.ndarray:
    """Beam lengths as a decision reads them: 13 to 60, varying along the scan."""
    return np.repeat(rng.uniform(13.0, 60.0, 20), 10)


def _near_wall_poses(sim, rng, count, near=60.0):
    while count:
        x, y = rng.uniform(0, sim.world.width), rng.uniform(0, sim.world.height)
        if sim.teleport(x, y, rng.uniform(-math.pi, math.pi)) and not sim.clear_of_walls(near):
            count -= 1
            yield x, y


def test_short_beams_read_the_full_ranges_within_their_reach_and_the_max_range_beyond(field, flat_field, room):
    """Near walls, where the cull of beams that cannot meet a wall matters: every beam is the full scan's range
    within its reach, the max range beyond; on the built-in worlds, a room with a thick segment, and a field of many
    small boxes (as a bitmap world is)."""
    pixels = dict(BOX_WORLD, name='pixels', walls=BOX_WORLD['walls'][:4] + [
        {'box': [x, y, x + 3, y + 3]} for x in range(30, 180, 30) for y in range(15, 90, 30)], start={'x': 15, 'y': 50})
    rng = np.random.default_rng(5)
    with Simulator(parse_world(pixels, 'pixels')) as boxes:
        for sim in (field, flat_field, room, boxes):
            reach = _reach_vector(rng)
            culled = 0
            for _ in _near_wall_poses(sim, rng, 40):
                for _ in range(15):  # and along a short random drive from there (the cull's half-planes reused)
                    full = sim.laser()
                    before = sim.rays_cast
                    short = sim.laser(reach)
                    culled += 200 - (sim.rays_cast - before)
                    expected = np.where(full < reach, full, LASER_MAX_RANGE)
                    on_the_edge = np.abs(full - reach) < 1e-6
                    np.testing.assert_allclose(short[~on_the_edge], expected[~on_the_edge], rtol=0, atol=1e-9)
                    sim.step(*rng.uniform(-1.5, 3.0, 2))
            assert culled > 0  # the cull did leave beams out


def test_a_bad_laser_reach_is_refused(room):
    for reach in (np.full(199, 10.0), np.zeros(200), np.full(200, 2 * LASER_MAX_RANGE)):
        with pytest.raises(SimulatorError, match='laser reach'):
            room.laser(reach)


def test_laser_without_walls_reads_max_range():
    world = parse_world({'field': {'width': 100, 'height': 100}, 'walls': [], 'goal': {'x': 1, 'y': 1},
                         'start': {'x': 50, 'y': 50}})
    with Simulator(world) as sim:
        assert (sim.laser() == LASER_MAX_RANGE).all()


@pytest.mark.parametrize('heading_deg', [0, 33, 90, 180, -120])
def test_radar_slices_all_around(heading_deg):
    theta = math.radians(heading_deg)
    goal = (300.0, 300.0)
    for k in range(8):
        bearing = theta + math.radians(45 * k + 22.5)
        x, y = goal[0] - 100 * math.cos(bearing), goal[1] - 100 * math.sin(bearing)
        assert radar_slice(x, y, theta, goal) == k


def test_radar_sees_through_walls_and_slice_0_is_front_left(field):
    assert field.teleport(300, 250, math.pi / 2 - 0.1)  # inside the U, goal beyond the bar, slightly left
    assert field.radar() == [0]
    assert field.teleport(300, 250, math.pi / 2 + 0.1)
    assert field.radar() == [7]


def test_arc_kinematics_against_the_formula():
    start = Pose(100.0, 100.0, 0.3)
    straight = arc_pose(start, 2.0, 2.0)
    assert straight == pytest.approx(Pose(100 + 2 * math.cos(0.3), 100 + 2 * math.sin(0.3), 0.3))
    spin = arc_pose(start, -1.0, 1.0)
    assert spin[:2] == pytest.approx((100, 100))
    assert spin.theta == pytest.approx(0.3 + 2 / WHEEL_BASE)
    # d_l = 1, d_r = 2: alpha = 1/20, R = d_l/alpha + D/2 = 30 around the centre of curvature on the left
    arc = arc_pose(Pose(0.0, 0.0, 0.0), 1.0, 2.0)
    alpha, radius = 1 / 20, 30.0
    assert arc.x == pytest.approx(radius * math.sin(alpha))
    assert arc.y == pytest.approx(radius * (1 - math.cos(alpha)))
    assert arc.theta == pytest.approx(alpha)
    assert math.hypot(arc.x, arc.y - radius) == pytest.approx(radius)  # stays on the circle
    right_turn = arc_pose(Pose(0.0, 0.0, 0.0), 2.0, 1.0)
    assert right_turn.y < 0 and right_turn.theta < 0  # d_r < d_l turns right (CW)


def test_heading_wraps():
    pose = Pose(0.0, 0.0, math.pi - 0.01)
    turned = arc_pose(pose, -1.0, 1.0)
    assert -math.pi <= turned.theta < math.pi
    assert turned.theta == pytest.approx(-math.pi - 0.01 + 2 / WHEEL_BASE)


def test_free_step_moves_and_reads_no_bumper(room):
    assert room.teleport(50, 50, 0)
    result = room.step(1.0, 1.0)
    assert result.moved and not result.left_bumper and not result.right_bumper
    assert room.pose.x == pytest.approx(51)
    assert room.steps == 1 and room.time == pytest.approx(1 / 30)


def head_on(sim, x, y, theta, speed=1.0):
    assert sim.teleport(x, y, theta)
    before = sim.pose
    result = sim.step(speed, speed)
    return result, before


def test_head_on_contact_sets_both_bumpers_and_rejects_the_step(room):
    # pillar face at x = 120; the disc is 0.5 from it, the step would go 1 into it
    result, before = head_on(room, 120 - ROBOT_RADIUS - 0.5, 50, 0.0)
    assert not result.moved
    assert result.left_bumper and result.right_bumper
    assert room.pose == before
    assert room.step(0.0, 0.0) == (True, False, False)  # bumpers only on rejected steps


def test_oblique_contacts_set_the_side_bumper(room):
    # The pillar's left face (x = 120) is 0.5 away; heading -45 deg puts it at +45 deg: the left side.
    result, _ = head_on(room, 120 - ROBOT_RADIUS - 0.5, 50, math.radians(-45), speed=2.0)
    assert not result.moved and result.left_bumper and not result.right_bumper
    result, _ = head_on(room, 120 - ROBOT_RADIUS - 0.5, 50, math.radians(45), speed=2.0)
    assert not result.moved and result.right_bumper and not result.left_bumper


def test_contact_behind_rejects_without_bumper(room):
    result, before = head_on(room, 120 - ROBOT_RADIUS - 0.5, 50, math.pi, speed=-1.0)  # backing into it
    assert not result.moved and not result.left_bumper and not result.right_bumper
    assert room.pose == before


def test_large_speed_cannot_jump_through_a_wall(room):
    # 60 units in one step would carry the disc from x=105 clean past the 20-thick pillar.
    result, before = head_on(room, 105, 50, 0.0, speed=60.0)
    assert not result.moved and result.left_bumper and result.right_bumper
    assert room.pose == before


def test_teleport_refusals(field):
    assert field.teleport(300, 40, 1.0)
    before = field.pose
    for x, y, theta in [(-5, 40, 0), (300, 700, 0), (5, 300, 0), (300, 296, 0), (191.5, 229, 0),
                        (float('nan'), 40, 0), (300, 40, float('inf'))]:
        assert not field.teleport(x, y, theta), (x, y)
        assert field.pose == before
    assert field.teleport(300, 100, 7.0)
    assert field.pose.theta == pytest.approx(7.0 - 2 * math.pi)


def test_non_finite_speeds_are_refused(room):
    with pytest.raises(SimulatorError, match='non-finite'):
        room.step(float('nan'), 1.0)


def connected_clients() -> set[int]:
    return {cid for cid in range(64) if pybullet.getConnectionInfo(physicsClientId=cid)['isConnected']}


def test_start_pose_in_a_wall_is_an_error_and_leaves_no_pybullet_client():
    data = dict(BOX_WORLD, start={'x': 130, 'y': 50})
    before = connected_clients()
    with pytest.raises(SimulatorError, match='start pose'):
        Simulator(parse_world(data, 'room'))
    assert connected_clients() == before


def test_importing_the_simulator_prints_nothing():
    """pybullet's build banner (C code, on stderr) is silenced: a CLI's output is its own."""
    done = subprocess.run([sys.executable, '-c', 'import navstrat_sim.simulator'], capture_output=True, text=True,
                          timeout=60, check=True)
    assert (done.stdout, done.stderr) == ('', '')


def random_rollout(sim, rng, steps):
    poses = []
    for _ in range(steps):
        scale = rng.choice([1.0, 5.0, 50.0, 400.0])
        sim.step(*(rng.uniform(-scale, scale, 2)))
        poses.append(sim.pose)
    return poses


def test_never_tunnels_under_random_commands(field, flat_field, room):
    rng = np.random.default_rng(11)
    for sim in (field, flat_field, room):
        assert sim.teleport(*sim.world.start, 0.0)
        for _ in range(3000):
            scale = rng.choice([1.0, 3.0, 20.0, 150.0, 1000.0])
            sim.step(*(rng.uniform(-scale, scale, 2)))
            x, y, _ = sim.pose
            assert disc_penetration(sim.world, x, y, ROBOT_RADIUS) < 1e-6, sim.pose
            assert sim.in_field(x, y)


def test_same_seed_same_rollout():
    world = load_world()
    runs = []
    for _ in range(2):
        with Simulator(world) as sim:
            poses = random_rollout(sim, np.random.default_rng(5), 500)
            runs.append((poses, sim.laser()))
    assert runs[0][0] == runs[1][0]
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    with Simulator(world) as sim:
        other = random_rollout(sim, np.random.default_rng(6), 500)
    assert other != runs[0][0]


def test_clear_of_walls_agrees_with_the_laser_and_with_a_fresh_query(field, room):
    """Along random rollouts (bounds reused from earlier queries) and after teleports, the answer is the exact one."""
    rng = np.random.default_rng(4)
    for sim, distance in ((field, 58.0), (room, 30.0)):  # the room is 100 high
        fresh = Simulator(sim.world)
        answers = set()
        for k in range(1500):
            if k % 100 == 0:
                while not sim.teleport(*rng.uniform(0, [sim.world.width, sim.world.height]), rng.uniform(-3, 3)):
                    pass
            left, right = rng.uniform(-1.5, 2.5, 2)
            sim.step(left, right)
            clear = sim.clear_of_walls(distance)
            assert fresh.teleport(*sim.pose)
            assert fresh.clear_of_walls(distance) == clear
            fresh._proximity = None  # noqa: SLF001 - forget the last query: each pose is asked afresh
            if clear:
                assert sim.laser().min() > distance
            answers.add(clear)
        fresh.close()
        assert answers == {True, False}


def test_one_proximity_query_serves_the_motion_the_far_scan_skip_and_the_beam_cull(room):
    """One closest-points query answers all three questions until the robot has moved PROXIMITY_MARGIN from where
    it was made, and its bounds hold the true wall distance (independent geometry) wherever the robot has gone."""
    reach = np.full(200, 60.0)
    with Simulator(load_world(), Pose(300.0, 60.0, 0.0)) as sim:  # 56 from the bottom border's face
        sim.laser(reach)
        assert sim.proximity_queries == 1
        assert sim.clear_of_walls(40.0) and not sim.clear_of_walls(56.5)
        moved = 0.0
        while moved + 2.0 <= PROXIMITY_MARGIN:  # along the border, away from every other wall
            assert sim.step(2.0, 2.0).moved
            moved += 2.0
            assert sim.laser(reach)[10] == pytest.approx(56.0)
            assert sim.clear_of_walls(40.0)
        assert sim.proximity_queries == 1
        sim.step(2.0, 2.0)
        sim.laser(reach)
        assert sim.clear_of_walls(40.0)
        assert sim.proximity_queries == 2
    rng = np.random.default_rng(8)
    for _ in range(300):
        room.step(*rng.uniform(-1.0, 3.0, 2))
        x, y, _ = room.pose
        lower, upper = room._proximity.bounds(x, y)  # noqa: SLF001 - the cached answer, however old
        true = min(signed_distance(wall, x, y) for wall in room.world.walls)
        assert lower - 1e-3 <= true <= upper + 1e-3


def test_without_walls_everything_is_clear():
    empty = dict(BOX_WORLD, walls=[])
    with Simulator(parse_world(empty, 'empty')) as sim:
        assert sim.clear_of_walls(1000.0)


def test_drive_is_step_after_step(field, flat_field, room):
    """drive(l, r, n) does what n calls of step do: the same poses to the last bit, the same rejections and bumpers
    (random commands near and into the walls, so both its in-place steps and the steps it hands to step() occur)."""
    rng = np.random.default_rng(12)
    for sim in (field, flat_field, room):
        stepper = Simulator(sim.world)
        blocked = 0
        for k in range(600):
            if k % 100 == 0:
                pose = next(iter(_near_wall_poses(sim, rng, 1, near=25.0)))
                assert stepper.teleport(*pose, sim.pose.theta)
            assert stepper.pose == sim.pose
            left, right = rng.uniform(-3.0, 4.0, 2)
            count = int(rng.integers(0, 5))
            before = sim.steps, stepper.steps  # (the fixtures' simulators have stepped in other tests)
            results = [stepper.step(left, right) for _ in range(count)]
            moved, left_bumper, right_bumper, last = sim.drive(left, right, count)
            assert sim.pose == stepper.pose
            assert sim.steps - before[0] == stepper.steps - before[1] == count
            assert moved == any(r.moved for r in results)
            assert (left_bumper, right_bumper) == (any(r.left_bumper for r in results),
                                                   any(r.right_bumper for r in results))
            assert last == (results[-1] if results else None)
            blocked += sum(not r.moved for r in results)
        stepper.close()
        assert blocked > 0  # some steps met a wall


def test_the_plane_bound_never_exceeds_the_wall_distance_along_random_drives(field, room):
    """The motion's tighter clearance (Proximity.plane_bound: half-planes of the walls found, reach - moved for the
    others) is a lower bound of the true distance to every wall (independent geometry) wherever the robot has driven
    since the query, round corners included; and along a wall it is tighter than the plain bound."""
    rng = np.random.default_rng(13)
    for sim in (field, room):
        tighter = 0
        for x, y in _near_wall_poses(sim, rng, 30, near=30.0):
            proximity = sim._proximity_at(x, y, 60.0)  # noqa: SLF001 - the query the motion reads
            for _ in range(40):
                sim.step(*rng.uniform(-1.0, 3.0, 2))
                px, py, _ = sim.pose
                true = min(signed_distance(wall, px, py) for wall in sim.world.walls)
                bound = proximity.plane_bound(px, py)
                assert bound <= true + 1e-3
                tighter += bound > proximity.bounds(px, py)[0] + 1.0
        assert tighter > 0
