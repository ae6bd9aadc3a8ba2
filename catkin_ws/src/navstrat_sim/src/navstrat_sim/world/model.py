"""The world model: the field, its walls (boxes, thick segments, convex polygons), the goal and the start.

No file format here (:mod:`.yaml_format`, :mod:`.pbm`, :mod:`.fastsim_xml` read them; :mod:`.loader` picks
one). World units throughout (the original's pixels), x right, y up. Every wall has one outline
(:func:`wall_outline`, :meth:`World.outlines`): the simulator's laser mesh, the pybullet window and every
picture are drawn from it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Sequence, Union

DEFAULT_GOAL_RADIUS = 30.0  # the tutorial's reward radius, when a world file gives none

# Relative tolerance below which two edges of a polygon count as collinear:
# far below any coordinate a user writes, far above float rounding.
_COLLINEAR_EPS = 1e-9

log = logging.getLogger(__name__)
_logged_warnings: set[str] = set()  # each world warning is logged once per process (World.warnings keeps them all)

Point = tuple[float, float]
Outline = tuple[Point, ...]


class WorldError(ValueError):
    """A world file that cannot be loaded."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned wall, xmin < xmax, ymin < ymax."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def rectangle(self) -> Rectangle:
        return Rectangle(
            cx=(self.xmin + self.xmax) / 2,
            cy=(self.ymin + self.ymax) / 2,
            half_length=(self.xmax - self.xmin) / 2,
            half_width=(self.ymax - self.ymin) / 2,
            yaw=0.0,
        )

    def outline(self) -> Outline:
        return ((self.xmin, self.ymin), (self.xmax, self.ymin), (self.xmax, self.ymax), (self.xmin, self.ymax))


@dataclass(frozen=True)
class Segment:
    """A thick wall along the centre line (x1, y1)-(x2, y2), with flat ends."""

    x1: float
    y1: float
    x2: float
    y2: float
    thickness: float

    def rectangle(self) -> Rectangle:
        return Rectangle(
            cx=(self.x1 + self.x2) / 2,
            cy=(self.y1 + self.y2) / 2,
            half_length=math.hypot(self.x2 - self.x1, self.y2 - self.y1) / 2,
            half_width=self.thickness / 2,
            yaw=math.atan2(self.y2 - self.y1, self.x2 - self.x1),
        )

    def outline(self) -> Outline:
        return tuple(self.rectangle().corners())


@dataclass(frozen=True)
class Polygon:
    """A convex wall: its vertices, normalised to counter-clockwise order.

    Built from any order a user writes (CW or CCW, optionally closed by
    repeating the first vertex); collinear middle vertices are dropped.
    Non-convex, self-intersecting or degenerate outlines raise
    :class:`WorldError`.
    """

    vertices: Outline

    def __post_init__(self):
        object.__setattr__(self, 'vertices', convex_outline(self.vertices, 'polygon'))

    def outline(self) -> Outline:
        return self.vertices


Wall = Union[Box, Segment, Polygon]


@dataclass(frozen=True)
class Rectangle:
    """A box or a thick segment as an oriented rectangle: centre, half sizes, yaw (rad)."""

    cx: float
    cy: float
    half_length: float
    half_width: float
    yaw: float

    def corners(self) -> list[tuple[float, float]]:
        """Counter-clockwise, from the (-length, -width) corner."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        out = []
        for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            dx, dy = u * self.half_length, v * self.half_width
            out.append((self.cx + c * dx - s * dy, self.cy + s * dx + c * dy))
        return out


def wall_outline(wall: Wall) -> Outline:
    """The wall's outline: its vertices in counter-clockwise order (a convex polygon)."""
    return wall.outline()


def outline_contains(outline: Sequence[Point], x: float, y: float) -> bool:
    """True if (x, y) is inside or on the convex counter-clockwise ``outline``."""
    n = len(outline)
    for i in range(n):
        (ax, ay), (bx, by) = outline[i], outline[(i + 1) % n]
        if (bx - ax) * (y - ay) - (by - ay) * (x - ax) < 0:
            return False
    return True


@dataclass(frozen=True)
class World:
    """A loaded world: field size, walls, goal (x, y, radius), start (x, y).

    ``start_theta`` (rad) is the heading of a simulator built without a pose
    (the runs draw a new heading at every trial); ``warnings`` lists what a
    loader read but does not simulate (e.g. a fastsim sensor that differs
    from ours), for callers to print. ``pieces``: convex outlines that
    together cover every wall, far fewer than the walls where those are a
    bitmap's boxes (:func:`~.pbm.bitmap_pieces`); empty: every wall is its
    own piece (:meth:`convex_pieces`). ``later_start``: where the trials after
    the first start (a fastsim world's sidecar YAML; a run's ``start`` setting
    overrides it); None: at ``start``, as the first.
    """

    name: str
    width: float
    height: float
    walls: tuple[Wall, ...]
    goal: tuple[float, float]
    goal_radius: float
    start: tuple[float, float]
    source: str = ''
    start_theta: float = 0.0
    warnings: tuple[str, ...] = field(default=(), compare=False)
    pieces: tuple[Outline, ...] = ()
    later_start: tuple[float, float] | None = None

    def outlines(self) -> tuple[Outline, ...]:
        """Every wall's outline (:func:`wall_outline`), in the order of ``walls``."""
        return tuple(wall_outline(w) for w in self.walls)

    def convex_pieces(self) -> tuple[Outline, ...]:
        """Convex outlines covering every wall: ``pieces``, or else every wall's outline."""
        return self.pieces or self.outlines()

    def geometry(self) -> tuple:
        """What a simulator builds from the world (field size, walls, pieces): not its goal, start or name."""
        return self.width, self.height, self.walls, self.pieces

    def same_geometry(self, other: World) -> bool:
        """True if a simulator of ``other`` is one of this world (robots of both can share one)."""
        return self is other or self.geometry() == other.geometry()


# --------------------------------------------------------------------------- validation


def check_number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        msg = f'{where}: expected a finite number, got {value!r}'
        raise WorldError(msg)
    return float(value)


def check_numbers(value, count: int, where: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != count:
        msg = f'{where}: expected a list of {count} numbers, got {value!r}'
        raise WorldError(msg)
    return [check_number(v, f'{where}[{i}]') for i, v in enumerate(value)]


def check_mapping(value, keys: tuple[str, ...], where: str) -> dict:
    if not isinstance(value, dict):
        msg = f'{where}: expected a mapping with {", ".join(keys)}, got {value!r}'
        raise WorldError(msg)
    missing = [k for k in keys if k not in value]
    if missing:
        msg = f'{where}: missing {", ".join(missing)}'
        raise WorldError(msg)
    return value


def convex_outline(points, where: str) -> Outline:
    """Validates a convex polygon given in any orientation; returns it counter-clockwise.

    Vertex numbers in the messages are 0-based indices into ``points`` as
    written. Raises :class:`WorldError` for fewer than 3 vertices,
    non-numeric coordinates, a repeated vertex, zero area, an edge that
    folds back, a concave vertex or a self-intersecting (star) outline.
    """
    if not isinstance(points, (list, tuple)):
        msg = f'{where}: expected a list of [x, y] vertices, got {points!r}'
        raise WorldError(msg)
    pts = [tuple(check_numbers(p, 2, f'{where}[{i}]')) for i, p in enumerate(points)]
    if len(pts) > 3 and pts[0] == pts[-1]:
        pts.pop()  # a closed ring, as drawing tools write it
    if len(pts) < 3:
        msg = f'{where}: a polygon needs at least 3 vertices, got {len(pts)}'
        raise WorldError(msg)
    n = len(pts)
    for i in range(n):
        if pts[i] == pts[i - 1]:
            msg = f'{where}: degenerate (vertex {i} repeats vertex {(i - 1) % n})'
            raise WorldError(msg)
    area2 = sum(pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1] for i in range(n))
    scale = max(max(abs(x), abs(y)) for x, y in pts) or 1.0
    if abs(area2) <= _COLLINEAR_EPS * scale * scale:
        msg = f'{where}: degenerate (zero area: the vertices are collinear)'
        raise WorldError(msg)
    sign = 1.0 if area2 > 0 else -1.0
    keep = []
    turning = 0.0
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = pts[i - 1], pts[i], pts[(i + 1) % n]
        ux, uy, vx, vy = bx - ax, by - ay, cx - bx, cy - by
        cross, dot = ux * vy - uy * vx, ux * vx + uy * vy
        if abs(cross) <= _COLLINEAR_EPS * math.hypot(ux, uy) * math.hypot(vx, vy):
            if dot < 0:
                msg = f'{where}: degenerate (the outline folds back at vertex {i})'
                raise WorldError(msg)
            continue  # a collinear middle vertex adds nothing to the shape
        if cross * sign < 0:
            msg = f'{where}: not convex (vertex {i})'
            raise WorldError(msg)
        turning += math.atan2(cross * sign, dot)
        keep.append(pts[i])
    # Every turn the same way, yet more than one full turn: a star that crosses itself.
    if abs(turning - 2 * math.pi) > 1e-6:
        msg = f'{where}: self-intersecting (the outline winds {turning / (2 * math.pi):.0f} times around)'
        raise WorldError(msg)
    if sign < 0:
        keep.reverse()
    return tuple(keep)


def make_world(*, name: str, width: float, height: float, walls: Sequence[Wall], goal: tuple[float, float],
               start: tuple[float, float], source: str, goal_radius: float = DEFAULT_GOAL_RADIUS,
               start_theta: float = 0.0, warnings: Sequence[str] = (), pieces: Sequence[Outline] = (),
               later_start: tuple[float, float] | None = None) -> World:
    """A :class:`World` after the checks every format shares (sizes, goal and starts in the field)."""
    if not (width > 0 and height > 0):
        msg = f'{source}: field width and height must be > 0'
        raise WorldError(msg)
    if not goal_radius > 0:
        msg = f'{source}: goal.radius must be > 0'
        raise WorldError(msg)
    points = (('goal', goal), ('start', start), *((('later start', later_start),) if later_start else ()))
    for what, (x, y) in points:
        if not (0 <= x <= width and 0 <= y <= height):
            msg = f'{source}: {what} ({x:g}, {y:g}) is outside the {width:g} x {height:g} field'
            raise WorldError(msg)
    for warning in warnings:
        if warning not in _logged_warnings:  # a file loaded once per seed of a study says it once
            _logged_warnings.add(warning)
            log.warning('%s', warning)
    return World(name=name, width=float(width), height=float(height), walls=tuple(walls),
                 goal=(float(goal[0]), float(goal[1])), goal_radius=float(goal_radius),
                 start=(float(start[0]), float(start[1])), source=source, start_theta=float(start_theta),
                 warnings=tuple(warnings), pieces=tuple(pieces),
                 later_start=None if later_start is None else (float(later_start[0]), float(later_start[1])))
