"""The simulator core: a disc robot with a laser, a radar and two bumpers.

pybullet does the geometry: every box or thick segment is a box collision
shape and every convex polygon a convex hull (for the robot's overlap
queries, ``getClosestPoints``), and every wall's outline
(:meth:`World.outlines`) is also extruded into one triangle mesh (for the
laser's ``rayTestBatch``: ray/triangle hits are exact and about twice as fast
as ray/box casts in Bullet), so contacts and rays see the same walls. The
shapes live in one pybullet client owned by the :class:`Simulator`, the mesh
alone in a second one (a ray visits every shape whose bounding box it
crosses before the filter drops it: without the hundreds of wall and piece
shapes beside the mesh, a 200-ray batch costs about 0.55 of what it does
among them, with the same hits); with ``gui``,
pybullet's window draws the same outlines. Precision: edges are exact; a
polygon's corners are rounded by pybullet's hull margin (``HULL_MARGIN``,
a thousandth of a unit) for contacts, and a ray grazing a corner within
about 1e-4 of the face's size may count as a hit (Bullet's triangle test).

Step (:meth:`Simulator.step`), one call = 1/30 s of simulated time:

=================  =========================================================
action             ``speed_left``, ``speed_right``: wheel displacements in
                   world units per step (1.0 = 30 units/s), finite floats
state              ``pose``: x, y (world units), theta (rad, CCW, wrapped to
                   [-pi, pi)); ``time`` (s), ``steps``
result             :class:`StepResult`: ``moved`` (False: the move was
                   rejected), ``left_bumper``, ``right_bumper``
=================  =========================================================

Sensors, read at the current pose:

=================  =========================================================
``laser()``        200 ranges (numpy float64), beam i at heading
                   + (i - 100) deg, from the robot centre to the first wall,
                   ``LASER_MAX_RANGE`` when nothing is hit
``radar()``        goal bearing slice 0..7: bearing atan2(gy - y, gx - x)
                   - theta in [0, 2 pi), slice = floor(bearing / 45 deg);
                   0 is front-left, counter-clockwise; walls don't block it
=================  =========================================================

Kinematics: the exact arc of a differential drive (wheel base 20). A step
whose path overlaps a wall anywhere is rejected whole (no sliding): the path
is checked in sub-steps of at most ``MAX_SUBSTEP`` units, so no speed jumps
through a wall. The first overlapping sub-step sets the bumpers from the
contact patch's bearing relative to the heading (CCW positive): left for
0 < a < 90 deg, right for -90 < a < 0 deg, both when the patch straddles 0,
none for contacts behind (|a| >= 90 deg), as fastsim does with its pixels.
"""

from __future__ import annotations

import ctypes
import math
import operator
import os
import sys
import time
from collections.abc import Sequence
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np

from navstrat_sim.contract import (
    FLOOR_COLOUR,
    GOAL_COLOUR,
    LASER_BEAMS,
    LASER_FIRST_BEAM_DEG,
    LASER_INCREMENT_DEG,
    LASER_MAX_RANGE,
    RADAR_SLICES,
    ROBOT_RADIUS,
    START_COLOUR,
    STEP_DT,
    WALL_COLOUR,
    WHEEL_BASE,
    Pose,
    rgba,
)
from navstrat_sim.world.model import Box, Outline, Polygon, World

MAX_SUBSTEP = 1.0  # world units of centre travel between two overlap checks
# The one wall-proximity query (Simulator._proximity_at) looks this much farther than the longest distance it has
# been asked about (the laser's longest reach, clear_of_walls' distance; the motion asks about the disc itself), so
# that its answer serves every question until the robot has moved this far from where it was made (world units).
PROXIMITY_MARGIN = 15.0
STRAIGHT_EPS = 1e-10  # |alpha| below which a step is a straight line
OVERLAP_EPS = 1e-7  # penetration below which a touch is not an overlap
WALL_HALF_HEIGHT = 20.0  # walls are prisms around the z = 0 plane of motion
BUMPER_HALF_SPAN = math.pi / 2
# pybullet gives every convex hull this collision margin (its default, not
# settable per shape): the hull's surface lies that far outside its points.
# Polygon hulls are built from the outline inset by it, so their surface is
# the outline itself (corners rounded with this radius).
HULL_MARGIN = 0.001
_LINKS_PER_BODY = 127  # pybullet's limit of links in one multibody (its MAX_DEGREE_OF_FREEDOM)

# Collision filter groups: walls and their pieces meet only the robot, the mesh only rays.
_WALLS_GROUP, _RAYS_GROUP, _ROBOT_GROUP, _PIECES_GROUP = 8, 2, 4, 16
_RAY_CALLBACK_GROUP = 1  # Bullet's RayResultCallback default filter group

BEAM_ANGLES = np.radians(LASER_FIRST_BEAM_DEG + LASER_INCREMENT_DEG * np.arange(LASER_BEAMS))
_HIT_FRACTION = operator.itemgetter(2)  # of a rayTestBatch result
# Beam end points at heading 0, relative to the robot; rotated per scan.
_BEAM_REACH = LASER_MAX_RANGE * np.column_stack([np.cos(BEAM_ANGLES), np.sin(BEAM_ANGLES)])
_NO_BEAMS = np.array([], dtype=np.intp)
_ALL_BEAMS = np.arange(LASER_BEAMS)
# A wall's closest point, as pybullet finds it, lies within this of the outline the rays meet (hull corners are
# rounded by HULL_MARGIN; boxes are exact): the beam cull of Simulator.laser allows for it.
CULL_SLACK = 0.05


# The pybullet window (gui=True): colours, redraw rate, and the trail drawn behind the robot.
GUI_FIELD_OF_VIEW_DEG = 88.0  # vertical, of the debug camera (measured on a 1024x768 window)
GUI_WALL_RGBA = rgba(WALL_COLOUR)  # the field's colours as every view draws them
GUI_FLOOR_RGBA = rgba(FLOOR_COLOUR)
GUI_GOAL_RGBA = rgba(GOAL_COLOUR, 0.5)
GUI_START_RGBA = rgba(START_COLOUR, 0.8)
GUI_ROBOT_RGBA = [0.1, 0.1, 0.1, 1.0]
GUI_ROBOT_HEIGHT = 6.0
GUI_TRAIL_RGB = (0.5, 0.5, 0.5)  # until someone sets the colour (the viz node: the active strategy's)
GUI_TRAIL_SPACING = 2.0  # world units between two trail points
GUI_REDRAW_PERIOD = 1 / 12  # s of wall time: every call to the window waits for its render loop


class GuiView:
    """pybullet's window on a world: floor, walls, goal disc, start, the robot with its heading, its trail.

    The robot is drawn dark with a white bar along its heading; the trail in the colour last set (grey until
    then; the viz node sets the active strategy's).

    A client of its own: the simulation's queries go to the headless client (a GUI client answers each call
    only between two frames, hundreds of times slower), and the window is redrawn at most every
    ``GUI_REDRAW_PERIOD`` of wall time, the trail points gathered in between drawn in one call. No side
    panels; the camera looks straight down on the whole field. The trail restarts at each teleport.
    """

    def __init__(self, world: World):
        with _silenced(STDOUT):  # pybullet prints its OpenGL details
            self.client = pybullet.connect(pybullet.GUI)
        if self.client < 0:
            msg = 'cannot open the pybullet window'
            raise SimulatorError(msg)
        cid = self.client
        for option in (pybullet.COV_ENABLE_GUI, pybullet.COV_ENABLE_SHADOWS, pybullet.COV_ENABLE_MOUSE_PICKING):
            pybullet.configureDebugVisualizer(option, 0, physicsClientId=cid)
        w, h = world.width, world.height
        # At this distance the whole field fills about 90 % of the window's height.
        distance = 1.1 * max(w, h) / (2 * math.tan(math.radians(GUI_FIELD_OF_VIEW_DEG / 2)))
        pybullet.resetDebugVisualizerCamera(distance, 0, -89.999, [w / 2, h / 2, 0], physicsClientId=cid)
        self._body(pybullet.GEOM_BOX, GUI_FLOOR_RGBA, [w / 2, h / 2, -WALL_HALF_HEIGHT - 0.5],
                   halfExtents=[w / 2, h / 2, 0.5])
        if world.walls:  # one body for every wall (a GUI client's call waits for a frame: a bitmap has hundreds)
            vertices, indices = _prisms(world.outlines(), caps=True)
            self._body(pybullet.GEOM_MESH, GUI_WALL_RGBA, [0, 0, 0], vertices=vertices, indices=indices)
        for (x, y), radius, rgba in ((world.goal, world.goal_radius, GUI_GOAL_RGBA),
                                     (world.start, ROBOT_RADIUS, GUI_START_RGBA)):
            self._body(pybullet.GEOM_CYLINDER, rgba, [x, y, -WALL_HALF_HEIGHT + 1.0], radius=radius, length=1.0)
        # The robot: a disc and, on top, a white bar along its heading (one body: one call moves both).
        robot = pybullet.createVisualShapeArray(
            [pybullet.GEOM_CYLINDER, pybullet.GEOM_BOX],
            radii=[ROBOT_RADIUS, 0], lengths=[GUI_ROBOT_HEIGHT, 0],
            halfExtents=[[0, 0, 0], [0.4 * ROBOT_RADIUS, 1.5, 0.5]],
            rgbaColors=[GUI_ROBOT_RGBA, [1, 1, 1, 1]],
            visualFramePositions=[[0, 0, 0], [0.5 * ROBOT_RADIUS, 0, GUI_ROBOT_HEIGHT / 2 + 0.5]],
            physicsClientId=cid,
        )
        self.robot = pybullet.createMultiBody(0, -1, robot, physicsClientId=cid)
        self.colour = GUI_TRAIL_RGB
        self.pending: list[tuple[float, float]] = []  # trail points not drawn yet
        self.pending_colours: list[tuple[float, float, float]] = []
        self.drawn: list[int] = []  # the trail's debug items
        self.last_point: tuple[float, float] | None = None
        self.last_redraw = -math.inf

    def _body(self, shape: int, rgba, position, **sizes) -> int:
        visual = pybullet.createVisualShape(shape, rgbaColor=rgba, physicsClientId=self.client, **sizes)
        return pybullet.createMultiBody(0, -1, visual, position, physicsClientId=self.client)

    def show(self, pose: Pose, teleported: bool = False) -> None:
        x, y, theta = pose
        if teleported:
            for item in self.drawn:
                pybullet.removeUserDebugItem(item, physicsClientId=self.client)
            self.drawn, self.pending, self.pending_colours, self.last_point = [], [], [], None
        if self.last_point is None or math.dist(self.last_point, (x, y)) >= GUI_TRAIL_SPACING:
            self.pending.append((x, y))
            self.pending_colours.append(self.colour)
            self.last_point = (x, y)
        now = time.monotonic()
        if not teleported and now - self.last_redraw < GUI_REDRAW_PERIOD:
            return
        self.last_redraw = now
        cid = self.client
        z = -WALL_HALF_HEIGHT + GUI_ROBOT_HEIGHT / 2 + 0.5  # on the floor
        pybullet.resetBasePositionAndOrientation(self.robot, [x, y, z], pybullet.getQuaternionFromEuler([0, 0, theta]),
                                                 physicsClientId=cid)
        z = -WALL_HALF_HEIGHT + 1.5  # the trail, just above the floor and the goal disc
        if self.pending:
            self.drawn.append(pybullet.addUserDebugPoints([[px, py, z] for px, py in self.pending],
                                                          self.pending_colours, pointSize=4, physicsClientId=cid))
            self.pending, self.pending_colours = [], []

    def close(self) -> None:
        pybullet.disconnect(physicsClientId=self.client)


class SimulatorError(RuntimeError):
    """The simulator cannot do what was asked (e.g. a start pose in a wall)."""


class StepResult(NamedTuple):
    moved: bool
    left_bumper: bool
    right_bumper: bool


_MOVED = StepResult(True, False, False)


class Proximity(NamedTuple):
    """What one closest-points query found around the robot centre at (x, y): every wall within ``reach`` of it.

    Its answers hold wherever the robot is, loosened by how far it has moved
    since (:meth:`bounds`): the distance to a set changes by at most the
    centre's displacement, and a half-plane bounds its convex wall whatever
    the pose. A plain value, one per robot: the motion clearance, the
    far-scan skip and the beam cull all read the same one.
    """

    x: float
    y: float
    reach: float  # no wall nearer than this to (x, y) is missing
    nearest: float  # the centre's distance to the nearest wall (math.inf: none within reach)
    normals: np.ndarray  # k x 2, unit: the wall whose closest point was in direction normals[i] from (x, y) ...
    offsets: np.ndarray  # k: ... lies in {z : z . normals[i] >= offsets[i]}

    def moved(self, x: float, y: float) -> float:
        """How far (x, y) is from where the query was made."""
        return math.hypot(x - self.x, y - self.y)

    def covers(self, x: float, y: float, distance: float) -> bool:
        """True if every wall within ``distance`` of (x, y) is among those found."""
        return self.moved(x, y) + distance <= self.reach

    def bounds(self, x: float, y: float) -> tuple[float, float]:
        """A lower and an upper bound of the distance from (x, y) to the nearest wall."""
        moved = self.moved(x, y)
        return min(self.nearest, self.reach) - moved, self.nearest + moved

    def plane_bound(self, x: float, y: float) -> float:
        """Another lower bound of the distance from (x, y) to the nearest wall, tighter than :meth:`bounds` along a
        wall: the distance to the nearest half-plane of a wall found (a convex wall lies beyond its half-plane,
        wherever (x, y) is), or to the walls not found (reach - moved), whichever is less."""
        planes = float((self.offsets - self.normals @ (x, y)).min()) if len(self.offsets) else math.inf
        return min(planes, self.reach - self.moved(x, y))


def _check_speeds(speed_left: float, speed_right: float) -> None:
    """SimulatorError for wheel speeds that are not finite (a step and a drive refuse them alike)."""
    if not (math.isfinite(speed_left) and math.isfinite(speed_right)):
        msg = f'non-finite wheel speeds ({speed_left}, {speed_right})'
        raise SimulatorError(msg)


def _beams_that_may_hit(proximity: Proximity, x: float, y: float, beam_vectors: np.ndarray) -> np.ndarray | None:
    """The beams from (x, y) that may meet a wall within their reach (indices); ``beam_vectors``: each beam to its
    reach. None: the centre has gone round a corner of some wall since the query, whose half-plane says nothing.

    A batch costs pybullet about the same for every ray, hit or miss, so
    the beams that cannot meet a wall are left out. Every wall is convex:
    with p its point closest to some point q, in unit direction n from q,
    the whole wall lies in the half-plane {z : (z - p) . n >= 0}. From
    the robot centre, at distance h from that half-plane's edge, a beam
    at angle phi to n meets the wall no nearer than h / cos(phi); it is
    cast if some wall has cos(phi) * reach > h - ``CULL_SLACK`` (the
    slack covers the hulls' rounded corners). No wall found: no beam.
    """
    if not len(proximity.offsets):
        return _NO_BEAMS
    heights = proximity.offsets - proximity.normals @ (x, y)  # the centre's distance to each half-plane
    if heights.min() < 2 * CULL_SLACK:
        return None
    return np.flatnonzero((beam_vectors @ proximity.normals.T > heights - CULL_SLACK).any(axis=1))


STDOUT, STDERR = 1, 2  # file descriptors


@contextmanager
def _silenced(*descriptors: int):
    """Sends what C code writes to these file descriptors to /dev/null (pybullet's banners bypass sys.stdout)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in descriptors]
    try:
        with open(os.devnull, 'wb') as null:
            for fd in descriptors:
                os.dup2(null.fileno(), fd)
            yield
    finally:
        ctypes.CDLL(None).fflush(None)  # what C printf buffered goes to /dev/null
        for fd, copy in zip(descriptors, saved):
            os.dup2(copy, fd)
            os.close(copy)


with _silenced(STDOUT, STDERR):  # pybullet prints its build time on stderr
    import pybullet


_TWO_PI = 2 * math.pi


def wrap_angle(angle: float) -> float:
    """Wraps to [-pi, pi)."""
    return (angle + math.pi) % _TWO_PI - math.pi


def arc_pose(pose: Pose, d_left: float, d_right: float, fraction: float = 1.0) -> Pose:
    """The pose after moving ``fraction`` of the arc of wheel displacements d_left, d_right."""
    if fraction != 1.0:
        d_left *= fraction
        d_right *= fraction
    alpha = (d_right - d_left) / WHEEL_BASE
    x, y, theta = pose
    if abs(alpha) > STRAIGHT_EPS:
        radius = d_left / alpha + WHEEL_BASE / 2
        x += radius * (math.sin(theta + alpha) - math.sin(theta))
        y -= radius * (math.cos(theta + alpha) - math.cos(theta))
    else:
        x += d_left * math.cos(theta)
        y += d_left * math.sin(theta)
    return Pose(x, y, (theta + alpha + math.pi) % _TWO_PI - math.pi)  # (wrap_angle, inline: every step makes one)


def radar_slice(x: float, y: float, theta: float, goal: tuple[float, float]) -> int:
    bearing = (math.atan2(goal[1] - y, goal[0] - x) - theta) % (2 * math.pi)
    return min(int(bearing // (2 * math.pi / RADAR_SLICES)), RADAR_SLICES - 1)


def _bumpers_from_patches(patches: list[tuple[float, float]]) -> tuple[bool, bool]:
    """Left/right bumpers from contact patches (centre bearing, half-angle) in rad."""
    left = right = False
    for centre, half in patches:
        lo, hi = centre - half, centre + half
        left |= hi > 0 and lo < BUMPER_HALF_SPAN
        right |= lo < 0 and hi > -BUMPER_HALF_SPAN
    return left, right


def _inset(outline: Outline, distance: float) -> list[tuple[float, float]]:
    """The convex counter-clockwise outline with every edge moved ``distance`` inward."""
    n = len(outline)
    normals = []
    for i in range(n):
        (ax, ay), (bx, by) = outline[i], outline[(i + 1) % n]
        length = math.hypot(bx - ax, by - ay)
        normals.append((-(by - ay) / length, (bx - ax) / length))  # left of the edge: inward
    out = []
    for i in range(n):
        (px, py), (qx, qy) = normals[i - 1], normals[i]  # the edges ending and starting at vertex i
        k = distance / (1.0 + px * qx + py * qy)
        out.append((outline[i][0] + k * (px + qx), outline[i][1] + k * (py + qy)))
    return out


def _hull_shape(outline: Outline, client: int) -> tuple[int, tuple[float, float]]:
    """A convex-hull collision shape of the polygon prism, and where its local origin goes (the centroid)."""
    points = _inset(outline, HULL_MARGIN)
    cx = sum(p[0] for p in points) / len(points)
    cy = sum(p[1] for p in points) / len(points)
    vertices = [[x - cx, y - cy, z] for z in (-WALL_HALF_HEIGHT, WALL_HALF_HEIGHT) for x, y in points]
    return pybullet.createCollisionShape(pybullet.GEOM_MESH, vertices=vertices, physicsClientId=client), (cx, cy)


def _prisms(outlines, caps: bool) -> tuple[list[list[float]], list[int]]:
    """Triangles of every outline extruded to +-WALL_HALF_HEIGHT: the vertical faces, and with ``caps`` top and bottom."""
    vertices: list[list[float]] = []
    indices: list[int] = []
    for outline in outlines:
        base, n = len(vertices), len(outline)
        for z in (-WALL_HALF_HEIGHT, WALL_HALF_HEIGHT):
            vertices.extend([x, y, z] for x, y in outline)
        for i in range(n):  # the vertical faces, two triangles each
            j = (i + 1) % n
            indices += [base + i, base + j, base + n + j, base + i, base + n + j, base + n + i]
        if caps:  # convex outlines: a fan from the first vertex
            for i in range(1, n - 1):
                indices += [base + n, base + n + i, base + n + i + 1, base, base + i + 1, base + i]
    return vertices, indices


def _union_faces(boxes) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The boundary of the union of axis-aligned boxes, as maximal straight segments.

    A bitmap's boxes are one per row along a diagonal wall: their own
    outlines would stack a long face inside the wall at every row, which
    every ray crossing the wall's bounding volume has to test. The union's
    boundary keeps only the faces a ray can meet first.
    """
    xs = np.unique([v for b in boxes for v in (b.xmin, b.xmax)])
    ys = np.unique([v for b in boxes for v in (b.ymin, b.ymax)])
    covered = np.zeros((len(ys) + 1, len(xs) + 1), bool)  # cell [j, i]: ys[j-1]..ys[j] x xs[i-1]..xs[i]
    for b in boxes:
        i0, i1 = np.searchsorted(xs, (b.xmin, b.xmax))
        j0, j1 = np.searchsorted(ys, (b.ymin, b.ymax))
        covered[j0 + 1:j1 + 1, i0 + 1:i1 + 1] = True
    faces = []
    for j, row in enumerate(np.diff(covered, axis=0)):  # at ys[j]: the cells below and above differ
        edges = np.flatnonzero(np.diff(np.r_[False, row[1:-1], False]))
        faces += [((xs[a], ys[j]), (xs[b], ys[j])) for a, b in zip(edges[::2], edges[1::2])]
    for i, column in enumerate(np.diff(covered, axis=1).T):  # at xs[i]: the cells left and right differ
        edges = np.flatnonzero(np.diff(np.r_[False, column[1:-1], False]))
        faces += [((xs[i], ys[a]), (xs[i], ys[b])) for a, b in zip(edges[::2], edges[1::2])]
    return [((float(ax), float(ay)), (float(bx), float(by))) for (ax, ay), (bx, by) in faces]


def _faces_mesh(faces, vertices: list[list[float]], indices: list[int]) -> None:
    """Appends each segment as a vertical face from -WALL_HALF_HEIGHT to WALL_HALF_HEIGHT (two triangles)."""
    for (ax, ay), (bx, by) in faces:
        base = len(vertices)
        vertices += [[ax, ay, -WALL_HALF_HEIGHT], [bx, by, -WALL_HALF_HEIGHT], [bx, by, WALL_HALF_HEIGHT],
                     [ax, ay, WALL_HALF_HEIGHT]]
        indices += [base, base + 1, base + 2, base, base + 2, base + 3]


#: The most rays one rayTestBatch takes (pybullet casts none of a larger batch).
RAY_BATCH_LIMIT = 16383


class AimedScans(NamedTuple):
    """Laser scans of robots sharing one pybullet client, aimed by :func:`aim_scans` and cast by :func:`cast_scans`."""

    sims: list[Simulator]
    cast: np.ndarray | None  # n x 200 booleans: the beams whose rays are cast (one robot: their indices; None: all)
    counts: list[int]  # rays cast per robot
    starts: np.ndarray  # m x 3 (m = sum of counts): the rays, robot after robot, beam by beam
    ends: np.ndarray  # m x 3
    lengths: np.ndarray  # n x 200 (or 200, every robot's): how far each beam looks (what its hit fraction scales)


_FULL_REACH = np.full(LASER_BEAMS, LASER_MAX_RANGE)
_FULL_REACH.setflags(write=False)
BATCH_CULL_MIN = 4  # robots with a reach from which aim_scans culls their beams in one pass, not one by one


def aim_scans(sims: Sequence[Simulator], reaches: Sequence[np.ndarray | None]) -> AimedScans:
    """The rays of the laser scans of ``sims`` at their current poses, each beam looking as far as ``reaches`` say
    (one per robot: see :meth:`Simulator.laser`), not cast yet: :func:`cast_scans` casts them in one batch.

    Done for every robot at once: the beams' end points in one stacked ``matmul`` (each robot's slice the very
    product its own scan would take, bit for bit), and from ``BATCH_CULL_MIN`` robots with a reach on, their beam
    cull (:func:`_beams_that_may_hit`) in one pass over their proximity half-planes, padded to the most of them (a
    conservative cull either way: a beam left out cannot meet a wall within its reach, so the ranges are the same).
    """
    first = sims[0]
    if len(sims) == 1:  # (a robot alone: its own scan, in fewer numpy calls than the stacking takes)
        return first._aim_alone(reaches[0])
    rotations, origins, proximities = [], [], []
    for sim, reach in zip(sims, reaches):
        if sim._client != first._client:
            msg = 'the scans of one cast share one pybullet client'
            raise SimulatorError(msg)
        if reach is not sim._reach:
            sim._set_reach(reach)
        x, y, theta = sim.pose
        c, s = math.cos(theta), math.sin(theta)
        rotations.append(((c, s), (-s, c)))
        origins.append((x, y))
        proximities.append(None if reach is None else sim._proximity_at(x, y, sim._max_reach))
    reach = first._reach
    if all(sim._reach is reach for sim in sims):  # (one reach: every robot's beams end where the first one's do)
        vectors = np.matmul(first._beam_reach, np.array(rotations))  # n x 200 x 2: each beam to its reach, field frame
        lengths = _FULL_REACH if reach is None else reach
    else:
        vectors = np.matmul(np.array([sim._beam_reach for sim in sims]), np.array(rotations))
        lengths = np.array([_FULL_REACH if sim._reach is None else sim._reach for sim in sims])
    cast = np.ones((len(sims), LASER_BEAMS), dtype=bool)

    def own_cull(i: int) -> None:  # robot i's beams culled as its scan alone culls them
        cast[i] = False
        cast[i, sims[i]._beams_to_cast(*origins[i], vectors[i])] = True

    culled = [i for i, proximity in enumerate(proximities) if proximity is not None]
    if len(culled) < BATCH_CULL_MIN:  # (a few robots: each one's own cull costs fewer numpy calls than the padding)
        for i in culled:
            own_cull(i)
    else:
        widest = max(len(proximities[i].offsets) for i in culled)
        normals = np.zeros((len(culled), widest, 2))
        offsets = np.full((len(culled), widest), math.inf)  # (a padded half-plane is infinitely far: no beam)
        for row, i in enumerate(culled):
            proximity = proximities[i]
            normals[row, :len(proximity.offsets)] = proximity.normals
            offsets[row, :len(proximity.offsets)] = proximity.offsets
        heights = offsets - np.matmul(normals, np.array([origins[i] for i in culled])[:, :, None])[:, :, 0]
        cast[culled] = (np.matmul(vectors[culled], normals.transpose(0, 2, 1))
                        > (heights - CULL_SLACK)[:, None, :]).any(axis=2)
        for row in np.flatnonzero(heights.min(axis=1, initial=math.inf) < 2 * CULL_SLACK).tolist():
            own_cull(culled[row])  # gone round a corner since the query: its own cull, a new query if need be
    counts = cast.sum(axis=1).tolist()
    starts = np.zeros((sum(counts), 3))  # (z stays 0)
    starts[:, :2] = np.repeat(np.array(origins), counts, axis=0)
    ends = np.zeros_like(starts)
    np.add(vectors[cast], starts[:, :2], out=ends[:, :2])
    return AimedScans(list(sims), cast, counts, starts, ends, lengths)


def cast_scans(scans: AimedScans) -> np.ndarray:
    """The 200 ranges of every aimed scan (n x 200, robot by robot), their rays cast together: one ``rayTestBatch``
    (per ``RAY_BATCH_LIMIT`` rays). A ray's hit does not depend on the other rays of its batch: each robot's ranges
    are those its own :meth:`~Simulator.laser` gives."""
    starts, ends = scans.starts, scans.ends
    first = scans.sims[0]
    fractions = np.empty(len(starts))
    for low in range(0, len(starts), RAY_BATCH_LIMIT):
        high = min(low + RAY_BATCH_LIMIT, len(starts))
        hits = pybullet.rayTestBatch(starts[low:high], ends[low:high], numThreads=first.laser_threads,
                                     collisionFilterMask=_RAYS_GROUP, physicsClientId=first._ray_client)
        fractions[low:high] = np.fromiter(map(_HIT_FRACTION, hits), np.float64, len(hits))
    for sim, count in zip(scans.sims, scans.counts):
        sim.rays_cast += count
    if len(scans.sims) == 1:
        return first._ranges(scans.cast, fractions)[None]
    cast = scans.cast
    ranges = np.full(cast.shape, LASER_MAX_RANGE)
    lengths = np.broadcast_to(scans.lengths, cast.shape)[cast]
    ranges[cast] = np.where(fractions < 1.0, fractions * lengths, LASER_MAX_RANGE)  # (a miss: 1.0)
    return ranges


class Simulator:
    """A world, a robot pose, and the pybullet client that answers geometry queries.

    ``laser_threads``: pybullet threads for the ray batch (1 suits parallel
    sweeps; 0 lets pybullet use every core).
    """

    def __init__(self, world: World, pose: Pose | None = None, *, gui: bool = False, laser_threads: int = 1,
                 shares: Simulator | None = None):
        self.world = world
        self.laser_threads = laser_threads
        self._view: GuiView | None = None
        self._shares = shares
        self._ray_client: int | None = None
        if shares is not None:
            self._share(shares)
        else:
            self._client = self._connect(gui)
        try:
            self._set_up(pose)
        except BaseException:
            self.close()  # a simulator that could not start leaves no pybullet client behind
            raise

    def _share(self, other: Simulator) -> None:
        """Uses ``other``'s pybullet client, walls and mesh: one client, many robots (a batch of runs)."""
        if not self.world.same_geometry(other.world):
            msg = (f'world {self.world.source or self.world.name} has other walls than '
                   f'{other.world.source or other.world.name}: the robots of one client share one geometry')
            raise SimulatorError(msg)
        if other._client is None:
            msg = 'the simulator to share has been closed'
            raise SimulatorError(msg)
        self.gui = False
        self._client, self._ray_client = other._client, other._ray_client
        self._wall_links, self._piece_links, self._robot = other._wall_links, other._piece_links, other._robot

    def _set_up(self, pose: Pose | None) -> None:
        world = self.world
        if self._shares is None:
            self._build_walls()
            self._build_ray_mesh()
            self._view = GuiView(world) if self.gui else None
            # The disc the closest-points queries place (every query moves it first: robots sharing it don't meet).
            shape = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=ROBOT_RADIUS,
                                                  physicsClientId=self._client)
            self._robot = pybullet.createMultiBody(0, shape, physicsClientId=self._client)
            pybullet.setCollisionFilterGroupMask(self._robot, -1, _ROBOT_GROUP, _WALLS_GROUP,
                                                 physicsClientId=self._client)
        self._ray_from = np.zeros((LASER_BEAMS, 3))  # the rays of a scan aimed alone (aim_scans of one robot)
        self._ray_to = np.zeros((LASER_BEAMS, 3))
        self._reach: np.ndarray | None = None  # the last laser() call's reach, and its beam end points
        self._bare_rays: tuple[Pose, tuple[np.ndarray, np.ndarray]] | None = None  # (bare_ray_batch's)
        self._beam_reach = _BEAM_REACH
        self._proximity: Proximity | None = None  # the last wall-proximity query's answer (see _proximity_at)
        self._distance_asked = ROBOT_RADIUS  # the longest distance from the centre a question has been about
        self.rays_cast = 0  # laser beams cast so far (the benchmarks' count)
        self.proximity_queries = 0  # wall-proximity queries made so far (the benchmarks' count)
        self.steps = 0
        start = pose if pose is not None else Pose(*world.start, world.start_theta)
        self.pose = Pose(float('nan'), float('nan'), 0.0)
        if not self.teleport(*start):
            msg = f'start pose ({start.x:g}, {start.y:g}) is outside the field or overlaps a wall in {world.source or world.name}'
            raise SimulatorError(msg)

    def _connect(self, gui: bool) -> int:
        self.gui = gui and bool(os.environ.get('DISPLAY'))
        if gui and not self.gui:
            print('navstrat_sim: no display, running without the pybullet GUI', file=sys.stderr)
        with _silenced(STDOUT):
            client = pybullet.connect(pybullet.DIRECT)  # the window, if any, is a client of its own (GuiView)
        if client < 0:
            msg = 'cannot start a pybullet client'
            raise SimulatorError(msg)
        return client

    def set_trail_colour(self, rgb: tuple[float, float, float]) -> None:
        """The colour of the window's trail from the next point on (e.g. the active strategy's)."""
        if self._view is not None:
            self._view.colour = tuple(float(c) for c in rgb[:3])

    def _show(self, teleported: bool = False) -> None:
        """In the GUI, draws the robot where it is, and its trail."""
        if self._view is not None:
            self._view.show(self.pose, teleported)

    def _build_walls(self) -> None:
        self._wall_links: set[tuple[int, int]] = set()  # the walls themselves: contacts
        self._piece_links: set[tuple[int, int]] = set()  # their convex pieces: the wall-proximity query
        if not self.world.walls:
            return
        # Each box or thick segment is a box shape (exact), each polygon a
        # convex hull: one shape per wall, each a link of a multibody
        # without a base shape (pybullet caps compounds at 16 children and
        # multibodies at 127 links, and a bitmap world has hundreds of
        # boxes). Queries ask the broadphase which links are near, then
        # only those (see _contacts). A world with pieces (a bitmap's) has
        # them as hulls too, which only the proximity query asks about.
        cid = self._client
        shapes = []
        for wall in self.world.walls:
            if isinstance(wall, Polygon):
                shapes.append((*_hull_shape(wall.outline(), cid), 0.0))
            else:
                r = wall.rectangle()
                box = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[r.half_length, r.half_width,
                                                    WALL_HALF_HEIGHT], physicsClientId=cid)
                shapes.append((box, (r.cx, r.cy), r.yaw))
        self._wall_links = self._add_links(shapes, _WALLS_GROUP)
        pieces = [(*_hull_shape(outline, cid), 0.0) for outline in self.world.pieces]
        self._piece_links = self._add_links(pieces, _PIECES_GROUP) if pieces else self._wall_links

    def _add_links(self, shapes: list, group: int) -> set[tuple[int, int]]:
        """Multibodies holding the collision ``shapes`` (shape, (x, y), yaw) as links of filter ``group``, which
        meet only the robot; returns their (body, link) pairs."""
        cid = self._client
        pairs = set()
        for first in range(0, len(shapes), _LINKS_PER_BODY):
            links = shapes[first:first + _LINKS_PER_BODY]
            n = len(links)
            body = pybullet.createMultiBody(
                0, -1,
                linkMasses=[0] * n, linkCollisionShapeIndices=[shape for shape, _, _ in links],
                linkVisualShapeIndices=[-1] * n, linkPositions=[[x, y, 0.0] for _, (x, y), _ in links],
                linkOrientations=[pybullet.getQuaternionFromEuler([0, 0, yaw]) for _, _, yaw in links],
                linkInertialFramePositions=[[0, 0, 0]] * n,
                linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
                linkJointTypes=[pybullet.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n,
                physicsClientId=cid,
            )
            for link in range(n):
                pybullet.setCollisionFilterGroupMask(body, link, group, _ROBOT_GROUP, physicsClientId=cid)
                pairs.add((body, link))
        return pairs

    def _build_ray_mesh(self) -> None:
        """The walls' mesh in a client of its own: what the laser's rays are cast in."""
        with _silenced(STDOUT):
            self._ray_client = pybullet.connect(pybullet.DIRECT)
        if self._ray_client < 0:
            msg = 'cannot start a pybullet client'
            raise SimulatorError(msg)
        if not self.world.walls:
            return
        cid = self._ray_client
        # The boxes' union (a bitmap's staircases as their outer faces only), and every other wall's outline.
        boxes = [wall for wall in self.world.walls if isinstance(wall, Box)]
        vertices, indices = _prisms([wall.outline() for wall in self.world.walls if not isinstance(wall, Box)],
                                    caps=False)
        _faces_mesh(_union_faces(boxes), vertices, indices)
        mesh = pybullet.createCollisionShape(
            pybullet.GEOM_MESH,
            vertices=vertices,
            indices=indices,
            flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=cid,
        )
        mesh_body = pybullet.createMultiBody(0, mesh, physicsClientId=cid)
        # Bullet's ray callbacks carry group 1: the mesh's mask must let them in.
        pybullet.setCollisionFilterGroupMask(mesh_body, -1, _RAYS_GROUP, _RAY_CALLBACK_GROUP, physicsClientId=cid)

    def close(self) -> None:
        """Ends the pybullet clients (one that shares another's clients only lets go of them)."""
        for client in (self._client, self._ray_client):
            if client is not None and client >= 0 and self._shares is None:
                pybullet.disconnect(physicsClientId=client)
        self._client = self._ray_client = None
        if self._view is not None:
            self._view.close()
            self._view = None

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def time(self) -> float:
        return self.steps * STEP_DT

    # -- geometry queries -------------------------------------------------

    def _contacts(self, x: float, y: float, distance: float, links: set[tuple[int, int]] | None = None) -> list:
        """Closest points (pybullet's tuples) of every wall (or of the given ``links``: the pieces) within
        ``distance`` of the robot disc at (x, y)."""
        links = self._wall_links if links is None else links
        if not links:
            return []
        cid = self._client
        reach = ROBOT_RADIUS + distance + 1.0  # a margin over the shapes' own AABB margins
        near = pybullet.getOverlappingObjects([x - reach, y - reach, -1.0], [x + reach, y + reach, 1.0],
                                              physicsClientId=cid) or ()
        near = [item for item in near if item in links]
        if not near:
            return []
        pybullet.resetBasePositionAndOrientation(self._robot, [x, y, 0.0], [0, 0, 0, 1], physicsClientId=cid)
        points = []
        for body, link in near:
            points += pybullet.getClosestPoints(self._robot, body, distance, linkIndexB=link, physicsClientId=cid)
        return points

    def _overlaps(self, x: float, y: float) -> list:
        return [p for p in self._contacts(x, y, 0.0) if p[8] < -OVERLAP_EPS]

    def in_field(self, x: float, y: float) -> bool:
        r = ROBOT_RADIUS
        return r <= x <= self.world.width - r and r <= y <= self.world.height - r

    def pose_is_free(self, x: float, y: float) -> bool:
        """True if the robot disc at (x, y) is inside the field and touches no wall."""
        return math.isfinite(x) and math.isfinite(y) and self.in_field(x, y) and not self._overlaps(x, y)

    def _patches(self, pose: Pose, overlaps: list) -> list[tuple[float, float]]:
        patches = []
        for point in overlaps:
            normal_on_wall = point[7]  # points from the wall toward the robot
            depth = min(-point[8], 2 * ROBOT_RADIUS)
            centre = wrap_angle(math.atan2(-normal_on_wall[1], -normal_on_wall[0]) - pose.theta)
            half = math.acos(max(-1.0, min(1.0, (ROBOT_RADIUS - depth) / ROBOT_RADIUS)))
            patches.append((centre, half))
        return patches

    # -- the step ------------------------------------------------------------

    def step(self, speed_left: float, speed_right: float) -> StepResult:
        """Advances 1/30 s with the given wheel displacements (units per step)."""
        _check_speeds(speed_left, speed_right)
        self.steps += 1
        start = self.pose
        path_length = abs(speed_left + speed_right) / 2  # distance the centre travels
        end = arc_pose(start, speed_left, speed_right)
        # No point of the path is farther from the start than its length: a
        # path shorter than the clearance cannot touch a wall (no sub-steps).
        clearance = self._clearance(path_length + OVERLAP_EPS)
        r = ROBOT_RADIUS
        if path_length < clearance - OVERLAP_EPS and r <= end[0] <= self.world.width - r and \
                r <= end[1] <= self.world.height - r:  # (in_field, inline: the step's common case)
            self.pose = end
            if self._view is not None:
                self._show()
            return _MOVED
        substeps = max(1, math.ceil(path_length / MAX_SUBSTEP))
        for k in range(1, substeps + 1):
            pose = arc_pose(start, speed_left, speed_right, k / substeps)
            overlaps = self._overlaps(pose.x, pose.y)
            if overlaps:
                left, right = _bumpers_from_patches(self._patches(pose, overlaps))
                return StepResult(False, left, right)
            if not self.in_field(pose.x, pose.y):
                return StepResult(False, False, False)
        self.pose = end
        self._show()
        return StepResult(True, False, False)

    def drive(self, speed_left: float, speed_right: float, steps: int) -> tuple[bool, bool, bool, StepResult | None]:
        """``steps`` steps at the same wheel speeds, each what :meth:`step` does (the same arithmetic: the arc's
        constants made once, a clear step's pose in place; a step near a wall is :meth:`step` itself). Returns
        whether any step moved, each bumper OR-ed over the steps, and the last step's result (None: no step)."""
        if steps <= 0:
            return False, False, False, None
        _check_speeds(speed_left, speed_right)
        if self._view is not None:  # (the window draws each step)
            results = [self.step(speed_left, speed_right) for _ in range(steps)]
            return (any(result[0] for result in results), any(result[1] for result in results),
                    any(result[2] for result in results), results[-1])
        sin, cos = math.sin, math.cos
        path_length = abs(speed_left + speed_right) / 2
        needed = path_length + OVERLAP_EPS
        alpha = (speed_right - speed_left) / WHEEL_BASE  # (arc_pose's, inline)
        curved = abs(alpha) > STRAIGHT_EPS
        radius = speed_left / alpha + WHEEL_BASE / 2 if curved else 0.0
        r = ROBOT_RADIUS
        x_max, y_max = self.world.width - r, self.world.height - r
        moved = left = right = False
        result = _MOVED
        for _ in range(steps):
            x0, y0, theta = self.pose
            if curved:
                x = x0 + radius * (sin(theta + alpha) - sin(theta))
                y = y0 - radius * (cos(theta + alpha) - cos(theta))
            else:
                x = x0 + speed_left * cos(theta)
                y = y0 + speed_left * sin(theta)
            clearance = -math.inf  # (_clearance's first answer inline: the last query's bound, if clear enough)
            proximity = self._proximity
            if proximity is not None:
                since = math.hypot(x0 - proximity.x, y0 - proximity.y)
                if since <= proximity.reach:
                    clearance = min(proximity.nearest, proximity.reach) - since - r
            if not clearance > needed:
                clearance = self._clearance(needed)
            if path_length < clearance - OVERLAP_EPS and r <= x <= x_max and r <= y <= y_max:
                self.steps += 1
                self.pose = Pose(x, y, (theta + alpha + math.pi) % _TWO_PI - math.pi)
                result = _MOVED
                moved = True
                continue
            result = self.step(speed_left, speed_right)
            moved |= result[0]
            left |= result[1]
            right |= result[2]
        return moved, left, right, result

    # -- the wall-proximity query --------------------------------------------------

    def _proximity_at(self, x: float, y: float, distance: float) -> Proximity:
        """The answer for questions about the walls within ``distance`` of the centre at (x, y): the last query's
        while it covers them, else a new query's made there."""
        if distance > self._distance_asked:
            self._distance_asked = distance
        proximity = self._proximity
        if proximity is None or not proximity.covers(x, y, distance):
            proximity = self._query_proximity(x, y)
        return proximity

    def _query_proximity(self, x: float, y: float) -> Proximity:
        """One closest-points query at (x, y) looking ``PROXIMITY_MARGIN`` beyond the longest distance asked about."""
        reach = self._distance_asked + PROXIMITY_MARGIN
        self.proximity_queries += 1
        nearest = math.inf
        normals, offsets = [], []
        for point in self._contacts(x, y, reach - ROBOT_RADIUS, self._piece_links):
            nearest = min(nearest, point[8] + ROBOT_RADIUS)
            px, py = point[6][0], point[6][1]
            d = math.hypot(px - x, py - y)
            if d > 0.0:
                n = ((px - x) / d, (py - y) / d)
                normals.append(n)
                offsets.append(px * n[0] + py * n[1])
        self._proximity = Proximity(x, y, reach, nearest, np.array(normals).reshape(-1, 2), np.array(offsets))
        return self._proximity

    def _clearance(self, needed: float) -> float:
        """A lower bound of the distance from the robot disc to the nearest wall, from a new query made here if the
        last one's is not above ``needed``."""
        x, y, _ = self.pose
        # (_proximity_at, Proximity.covers and bounds inline, the same arithmetic: every step asks)
        proximity = self._proximity
        if proximity is not None:
            moved = math.hypot(x - proximity.x, y - proximity.y)
            if moved <= proximity.reach:
                clearance = min(proximity.nearest, proximity.reach) - moved - ROBOT_RADIUS
                if clearance > needed or moved == 0.0:
                    return clearance
                clearance = proximity.plane_bound(x, y) - ROBOT_RADIUS  # (tighter along a wall)
                if clearance > needed:
                    return clearance
        proximity = self._query_proximity(x, y)
        return min(proximity.nearest, proximity.reach) - ROBOT_RADIUS

    def clear_of_walls(self, distance: float) -> bool:
        """True if the robot centre is farther than ``distance`` from every wall (any wall shape).

        Answered from the wall-proximity query (:class:`Proximity`): its
        bounds at the current pose decide unless the robot has moved too far
        since to tell, and then a new query made here does (teleports
        included: the bounds follow the pose, not the path).
        """
        x, y, _ = self.pose
        if distance > self._distance_asked:  # (_proximity_at and the bounds inline, the same arithmetic: every scan)
            self._distance_asked = distance
        proximity = self._proximity
        if proximity is not None:
            moved = math.hypot(x - proximity.x, y - proximity.y)
            if moved + distance <= proximity.reach:
                lower = min(proximity.nearest, proximity.reach) - moved
                if not lower <= distance < proximity.nearest + moved:
                    return lower > distance
        proximity = self._query_proximity(x, y)  # (at its own pose both bounds are exact)
        return min(proximity.nearest, proximity.reach) > distance

    def teleport(self, x: float, y: float, theta: float) -> bool:
        """Moves the robot if (x, y) is free; returns False (pose unchanged) otherwise."""
        if not (math.isfinite(theta) and self.pose_is_free(x, y)):
            return False
        self.pose = Pose(float(x), float(y), wrap_angle(float(theta)))
        self._show(teleported=True)
        return True

    # -- sensors -----------------------------------------------------------------

    def laser(self, reach: np.ndarray | None = None) -> np.ndarray:
        """The 200 laser ranges at the current pose.

        ``reach``: how far each beam looks (200 lengths, at most ``LASER_MAX_RANGE``; default: every beam the max
        range; pass the same read-only array at every call). A beam that meets no wall within its reach reads
        ``LASER_MAX_RANGE``, as one that meets none at all: a reader that only asks whether a wall is nearer than
        some distance gets the same answers from beams as long as those distances. Short beams cost less: only the
        beams that can meet a wall within their reach are cast (:func:`aim_scans`).
        """
        return cast_scans(aim_scans([self], [reach]))[0]

    def _aim_alone(self, reach: np.ndarray | None) -> AimedScans:
        """:func:`aim_scans` of this robot alone: each beam's end point the same product, the same cull."""
        if reach is not self._reach:
            self._set_reach(reach)
        x, y, theta = self.pose
        c, s = math.cos(theta), math.sin(theta)
        rotation = np.array([[c, s], [-s, c]])
        if reach is None:
            self._ray_from[:, 0] = x
            self._ray_from[:, 1] = y
            np.matmul(_BEAM_REACH, rotation, out=self._ray_to[:, :2])
            self._ray_to[:, 0] += x
            self._ray_to[:, 1] += y
            return AimedScans([self], None, [LASER_BEAMS], self._ray_from, self._ray_to, _FULL_REACH)
        beam_vectors = self._beam_reach @ rotation  # each beam to its reach, in the field's frame
        beams = self._beams_to_cast(x, y, beam_vectors)
        count = beams.size
        starts, ends = self._ray_from[:count], self._ray_to[:count]  # (z stays 0)
        if count:
            starts[:, 0] = x
            starts[:, 1] = y
            np.add(beam_vectors[beams], (x, y), out=ends[:, :2])
        return AimedScans([self], beams, [count], starts, ends, reach)

    def _ranges(self, beams: np.ndarray | None, fractions: np.ndarray) -> np.ndarray:
        """The 200 ranges of this robot's scan alone (``beams``: those cast; None: all) from its rays' hit fractions
        (1.0: a miss)."""
        if beams is None:
            return fractions * LASER_MAX_RANGE
        ranges = np.full(LASER_BEAMS, LASER_MAX_RANGE)
        if len(fractions):
            hit = fractions < 1.0
            hit_beams = beams[hit]
            ranges[hit_beams] = fractions[hit] * self._reach[hit_beams]
        return ranges

    def _beams_to_cast(self, x: float, y: float, beam_vectors: np.ndarray) -> np.ndarray:
        """The beams that may meet a wall within their reach (:func:`_beams_that_may_hit` on the wall-proximity query's
        answer; a new query if the robot has gone round a corner since the last; all of them if even that one's
        half-planes say nothing)."""
        proximity = self._proximity_at(x, y, self._max_reach)
        beams = _beams_that_may_hit(proximity, x, y, beam_vectors)
        if beams is None and proximity.moved(x, y) > 0.0:
            beams = _beams_that_may_hit(self._query_proximity(x, y), x, y, beam_vectors)
        return _ALL_BEAMS if beams is None else beams

    def _set_reach(self, reach: np.ndarray | None) -> None:
        if reach is None:
            self._beam_reach = _BEAM_REACH
        else:
            lengths = np.asarray(reach, dtype=float)
            if lengths.shape != (LASER_BEAMS,) or not np.all((lengths > 0) & (lengths <= LASER_MAX_RANGE)):
                msg = f'laser reach must be {LASER_BEAMS} lengths in (0, {LASER_MAX_RANGE:g}]'
                raise SimulatorError(msg)
            self._beam_reach = _BEAM_REACH * (lengths / LASER_MAX_RANGE)[:, None]
            self._max_reach = float(lengths.max())
        self._reach = reach

    def radar(self) -> list[int]:
        """One slice per goal (the worlds have one goal)."""
        x, y, theta = self.pose
        return [radar_slice(x, y, theta, self.world.goal)]

    def full_rays(self) -> tuple[np.ndarray, np.ndarray]:
        """The 200 beams at the max range from the current pose: (starts, ends), for :meth:`bare_ray_batch`."""
        x, y, theta = self.pose
        c, s = math.cos(theta), math.sin(theta)
        ends = np.zeros((LASER_BEAMS, 3))
        ends[:, :2] = _BEAM_REACH @ np.array([[c, s], [-s, c]]) + (x, y)
        starts = np.zeros((LASER_BEAMS, 3))
        starts[:, :2] = (x, y)
        return starts, ends

    def bare_ray_batch(self, rays: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """One ray batch with no conversion, the benchmarks' yardstick: ``rays`` (starts, ends), or the 200 rays at
        the max range from the current pose (:meth:`full_rays`, kept while the robot stays there)."""
        if rays is None:
            if self._bare_rays is None or self._bare_rays[0] != self.pose:
                self._bare_rays = (self.pose, self.full_rays())
            rays = self._bare_rays[1]
        starts, ends = rays
        self.rays_cast += len(starts)
        pybullet.rayTestBatch(
            starts,
            ends,
            numThreads=self.laser_threads,
            collisionFilterMask=_RAYS_GROUP,
            physicsClientId=self._ray_client,
        )
