"""Convex polygon walls: the loader's normalisation and errors, contacts, laser and bumpers against hand geometry."""

import math

import pytest

from navstrat_sim.simulator import HULL_MARGIN, ROBOT_RADIUS, Simulator
from navstrat_sim.world import Polygon, Segment, WorldError, load_world, outline_contains, parse_world, wall_outline

from .geometry import disc_penetration, signed_distance

# A right triangle (right angle at (100, 60)) and a square rotated 45 deg, in a bordered 200 x 200 room.
TRIANGLE = [[100, 60], [140, 60], [100, 120]]
DIAMOND = [[60, 150], [75, 165], [60, 180], [45, 165]]
ROOM = {
    'name': 'polygons',
    'field': {'width': 200, 'height': 200},
    'walls': [
        {'box': [0, 0, 2, 200]},
        {'box': [198, 0, 200, 200]},
        {'box': [0, 0, 200, 2]},
        {'box': [0, 198, 200, 200]},
        {'polygon': TRIANGLE[::-1]},  # written clockwise: normalised
        {'polygon': DIAMOND},
    ],
    'goal': {'x': 180, 'y': 180},
    'start': {'x': 30, 'y': 30},
}
HYPOTENUSE_NORMAL = (60 / math.hypot(40, 60), 40 / math.hypot(40, 60))  # outward, from (140, 60) to (100, 120)


@pytest.fixture(scope='module')
def room():
    with Simulator(parse_world(ROOM, 'polygons.yaml')) as sim:
        yield sim


def signed_area(points):
    return sum(points[i - 1][0] * points[i][1] - points[i][0] * points[i - 1][1] for i in range(len(points))) / 2


# --------------------------------------------------------------------------- loader


def test_any_orientation_is_normalised_to_counter_clockwise():
    ccw = Polygon(tuple(map(tuple, TRIANGLE))).vertices
    cw = Polygon(tuple(map(tuple, TRIANGLE[::-1]))).vertices
    assert signed_area(ccw) == signed_area(cw) == pytest.approx(40 * 60 / 2)
    assert set(ccw) == set(cw) == {(100, 60), (140, 60), (100, 120)}
    assert wall_outline(Polygon(((0, 0), (0, 1), (1, 1), (1, 0)))) == ((1, 0), (1, 1), (0, 1), (0, 0))


def test_a_closed_ring_and_collinear_vertices_are_accepted():
    ring = Polygon(((0, 0), (2, 0), (2, 2), (0, 2), (0, 0)))
    assert len(ring.vertices) == 4
    with_midpoint = Polygon(((0, 0), (1, 0), (2, 0), (2, 2), (0, 2)))
    assert with_midpoint.vertices == ((0, 0), (2, 0), (2, 2), (0, 2))


def test_every_wall_has_a_counter_clockwise_outline():
    world = parse_world(dict(ROOM, walls=[*ROOM['walls'], {'segment': [150, 100, 180, 140], 'thickness': 4}]), 'w')
    outlines = world.outlines()
    assert len(outlines) == len(world.walls)
    for outline in outlines:
        assert signed_area(outline) > 0
    assert outlines[0] == ((0, 0), (2, 0), (2, 200), (0, 200))
    assert signed_area(outlines[-1]) == pytest.approx(50 * 4)  # the segment: length 50, thickness 4
    assert outline_contains(outlines[4], 110, 70) and not outline_contains(outlines[4], 130, 90)
    assert outline_contains(outlines[4], 120, 60)  # on an edge counts as inside


BAD_POLYGONS = {
    'not convex': ([[0, 0], [4, 0], [4, 4], [2, 1], [0, 4]], 'not convex (vertex 3)'),
    'not convex, other orientation': ([[0, 4], [2, 1], [4, 4], [4, 0], [0, 0]], 'not convex (vertex 1)'),
    'collinear': ([[0, 0], [1, 1], [2, 2]], 'degenerate (zero area'),
    'repeated vertex': ([[0, 0], [3, 0], [3, 0], [0, 3]], 'degenerate (vertex 2 repeats vertex 1)'),
    'folds back': ([[0, 0], [4, 0], [2, 0], [2, 3]], 'degenerate (the outline folds back at vertex 1)'),
    'self-intersecting star': ([[0, 10], [6, -8], [-9.5, 3], [9.5, 3], [-6, -8]], 'self-intersecting'),
    'self-intersecting bow tie': ([[0, 0], [4, 4], [4, 0], [0, 4]], 'walls[4].polygon'),
    'two vertices': ([[0, 0], [4, 0]], 'at least 3 vertices, got 2'),
    'non-numeric': ([[0, 0], [4, 'x'], [0, 4]], 'walls[4].polygon[1][1]: expected a finite number'),
    'a vertex of three numbers': ([[0, 0], [4, 0, 1], [0, 4]], 'walls[4].polygon[1]: expected a list of 2 numbers'),
    'not a list': ('square', 'walls[4].polygon: expected a list of [x, y] vertices'),
    'infinite': ([[0, 0], [4, 0], [0, float('inf')]], 'walls[4].polygon[2][1]: expected a finite number'),
}


@pytest.mark.parametrize('name', sorted(BAD_POLYGONS))
def test_bad_polygons_are_one_clear_error_naming_the_file_and_the_wall(tmp_path, name):
    import yaml

    points, expected = BAD_POLYGONS[name]
    data = dict(ROOM, walls=[*ROOM['walls'][:4], {'polygon': points}])
    path = tmp_path / 'my.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError) as info:
        load_world(path)
    message = str(info.value)
    assert message.startswith(f'{path}: walls[4].polygon')
    assert expected in message
    assert '\n' not in message


def test_the_issues_example_message(tmp_path):
    path = tmp_path / 'my.yaml'
    path.write_text('field: {width: 10, height: 10}\nwalls: [{box: [0, 0, 1, 1]}, {box: [0, 0, 1, 1]}, '
                    '{box: [0, 0, 1, 1]}, {box: [0, 0, 1, 1]}, {polygon: [[0, 0], [4, 0], [4, 4], [2, 1], [0, 4]]}]\n'
                    'goal: {x: 5, y: 5}\nstart: {x: 5, y: 5}\n')
    with pytest.raises(WorldError, match=r'my\.yaml: walls\[4\]\.polygon: not convex \(vertex 3\)$'):
        load_world(path)


# --------------------------------------------------------------------------- contacts


def test_inside_a_polygon_is_not_free(room):
    assert not room.pose_is_free(110, 70)  # inside the triangle
    assert not room.pose_is_free(60, 165)  # the diamond's centre
    assert room.pose_is_free(30, 30)


@pytest.mark.parametrize('gap', [1e-4, -1e-4])
def test_contact_with_an_edge_is_exact(room, gap):
    # the triangle's lower edge y = 60, below its middle
    free = gap > 0
    assert room.pose_is_free(120, 60 - ROBOT_RADIUS - gap) is free
    # the hypotenuse, off its midpoint (120, 90) along the outward normal
    d = ROBOT_RADIUS + gap
    x, y = 120 + d * HYPOTENUSE_NORMAL[0], 90 + d * HYPOTENUSE_NORMAL[1]
    assert room.pose_is_free(x, y) is free
    # the diamond's upper-right edge, from (75, 165) to (60, 180): outward normal (1, 1)/sqrt(2)
    x, y = 67.5 + d / math.sqrt(2), 172.5 + d / math.sqrt(2)
    assert room.pose_is_free(x, y) is free


def test_touching_an_edge_is_not_an_overlap(room):
    assert room.pose_is_free(120, 60 - ROBOT_RADIUS)


# pybullet rounds a hull's corners with its collision margin: within a few
# margins of the exact vertex (here 0.005 units, a 200th of a pixel).
VERTEX_TOLERANCE = 5 * HULL_MARGIN


@pytest.mark.parametrize('gap', [VERTEX_TOLERANCE, -VERTEX_TOLERANCE])
def test_contact_at_a_vertex_is_exact_within_the_corner_rounding(room, gap):
    free = gap > 0
    # (140, 60): nearest feature for directions between the edge normals (0, -1) and the hypotenuse's
    for angle in (-80, -11.3, 30):
        u = (math.cos(math.radians(angle)), math.sin(math.radians(angle)))
        x, y = 140 + (ROBOT_RADIUS + gap) * u[0], 60 + (ROBOT_RADIUS + gap) * u[1]
        assert room.pose_is_free(x, y) is free, angle
    # the diamond's right vertex (75, 165), straight out
    assert room.pose_is_free(75 + ROBOT_RADIUS + gap, 165) is free


# --------------------------------------------------------------------------- laser


def test_laser_against_hand_computed_ranges(room):
    assert room.teleport(120, 30, math.pi / 2)
    assert room.laser()[100] == pytest.approx(60 - 30)  # up onto the lower edge
    assert room.teleport(150, 90, math.pi)
    assert room.laser()[100] == pytest.approx(150 - 120)  # left onto the hypotenuse at y = 90: x = 120
    assert room.teleport(30, 165, 0)
    assert room.laser()[100] == pytest.approx(45 - 30)  # right onto the diamond's left vertex
    assert room.teleport(30, 160, 0)
    # +10 deg: the diamond's lower-left edge x + y = 210, at (47.0, 163.0)
    assert room.laser()[110] == pytest.approx(20 / (math.cos(math.radians(10)) + math.sin(math.radians(10))))
    assert room.teleport(170, 60, math.pi)
    # heading left: -90 deg looks up to the top border (y = 198), +90 deg down to the bottom one (y = 2)
    assert room.laser()[10] == pytest.approx(138) and room.laser()[190] == pytest.approx(58)


# Bullet's ray/triangle test lets a ray through a triangle's edge within about
# 1e-4 of the triangle's size (here 0.01 at most): grazing rays pass 0.02 off the vertex.
@pytest.mark.parametrize('offset', [0.02, -0.02])
def test_grazing_rays_at_a_vertex(room, offset):
    # A leftward ray just above / below the lower edge's line passes the vertex (140, 60)
    # on the inside (hits the hypotenuse there) or the outside (on to the left border, x = 2).
    assert room.teleport(170, 60 + offset, math.pi)
    expected = 30 + 40 * offset / 60 if offset > 0 else 170 - 2
    assert room.laser()[100] == pytest.approx(expected, abs=1e-6)
    # Down along the triangle's vertical edge x = 100 from above its top vertex (100, 120):
    # just right of it hits the hypotenuse near the vertex, just left of it misses to the bottom border.
    assert room.teleport(100 + offset, 150, -math.pi / 2)
    expected = 30 + 60 * offset / 40 if offset > 0 else 150 - 2
    assert room.laser()[100] == pytest.approx(expected, abs=1e-6)


def test_laser_in_the_polygon_room_matches_the_independent_caster(room):
    from .geometry import laser_by_hand

    for x, y, theta in [(30, 30, 0.3), (160, 100, 2.5), (90, 140, -1.0), (60, 130, 1.2), (120, 45, 2.0)]:
        assert room.teleport(x, y, theta), (x, y)
        expected = laser_by_hand(room.world, x, y, theta)
        assert room.laser() == pytest.approx(expected, abs=1e-3)


# --------------------------------------------------------------------------- bumpers at corners


def approach_vertex(sim, vertex, outward_deg, contact_deg, distance=10.5, speed=1.0):
    """The robot 'distance' from the vertex along 'outward_deg', heading so the vertex is at 'contact_deg' (CCW)."""
    u = (math.cos(math.radians(outward_deg)), math.sin(math.radians(outward_deg)))
    x, y = vertex[0] + distance * u[0], vertex[1] + distance * u[1]
    toward = math.radians(outward_deg + 180)
    assert sim.teleport(x, y, toward - math.radians(contact_deg))
    before = sim.pose
    result = sim.step(speed, speed)
    assert sim.pose == before
    return result


@pytest.mark.parametrize(('contact_deg', 'left', 'right'), [(45, True, False), (-45, False, True), (0, True, True)])
def test_bumper_sides_at_polygon_corners(room, contact_deg, left, right):
    result = approach_vertex(room, (140, 60), -11.3, contact_deg)
    assert (result.moved, result.left_bumper, result.right_bumper) == (False, left, right)
    result = approach_vertex(room, (75, 165), 0, contact_deg)  # the diamond's right vertex
    assert (result.moved, result.left_bumper, result.right_bumper) == (False, left, right)


def test_backing_into_a_corner_sets_no_bumper(room):
    result = approach_vertex(room, (140, 60), -11.3, 180, speed=-1.0)
    assert (result.moved, result.left_bumper, result.right_bumper) == (False, False, False)


# --------------------------------------------------------------------------- the default world's tips


def inner_tip_probe(arm: Segment, distance: float = 9.0) -> tuple[float, float]:
    """A point ``distance`` outside the flat end's inner corner (the one facing the funnel), along its bisector."""
    (x1, y1), (x2, y2) = (arm.x1, arm.y1), (arm.x2, arm.y2)
    length = math.hypot(x2 - x1, y2 - y1)
    d = ((x2 - x1) / length, (y2 - y1) / length)  # from the lower tip up the arm
    n = (-d[1], d[0])
    corner_a = (x1 + n[0] * arm.thickness / 2, y1 + n[1] * arm.thickness / 2)
    corner_b = (x1 - n[0] * arm.thickness / 2, y1 - n[1] * arm.thickness / 2)
    # the inner corner is the one nearer the funnel's axis x = 300; outward from it: off the end and off the side
    inner, side = (corner_a, n) if abs(corner_a[0] - 300) < abs(corner_b[0] - 300) else (corner_b, (-n[0], -n[1]))
    bx, by = -d[0] + side[0], -d[1] + side[1]
    norm = math.hypot(bx, by)
    return inner[0] + distance * bx / norm, inner[1] + distance * by / norm


def test_a_pose_just_outside_an_inner_tip_corner_is_free_in_the_default_world_not_in_the_flat_one():
    flat, default = load_world('entonnoir_flat'), load_world()
    arms = [w for w in flat.walls if isinstance(w, Segment)]
    assert len(arms) == 2
    with Simulator(flat) as old, Simulator(default) as new:
        for arm in arms:
            x, y = inner_tip_probe(arm)
            assert disc_penetration(flat, x, y, ROBOT_RADIUS) == pytest.approx(1.0)  # 9 from the corner
            assert not old.pose_is_free(x, y), (x, y)
            assert new.pose_is_free(x, y), (x, y)
            clearance = min(signed_distance(w, x, y) for w in default.walls)
            assert clearance > 12, clearance  # the issue measured 12.6 for the left arm
