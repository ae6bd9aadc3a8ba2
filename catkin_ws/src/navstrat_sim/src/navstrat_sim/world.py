"""World files: the field, its walls, the goal and the start pose.

Three formats, chosen by the file's suffix (:func:`load_world`):

* ``.yaml`` / ``.yml``, ours::

    name: entonnoir
    field: {width: 600, height: 600}
    walls:
      - {box: [xmin, ymin, xmax, ymax]}
      - {segment: [x1, y1, x2, y2], thickness: 12}   # flat ends at the points
      - {polygon: [[x, y], [x, y], [x, y], ...]}     # convex, CW or CCW
    goal: {x: 300, y: 480, radius: 30}
    start: {x: 300, y: 40}

  A YAML world may also take its walls from a fastsim bitmap:
  ``map: {name: map.pbm, size: 600}`` (name relative to the YAML's folder)
  replaces ``field``; ``walls`` then adds walls to the bitmap's.
* ``.xml``: a fastsim settings file (see :mod:`navstrat_sim.fastsim_world`).
* ``.pbm``: a bare fastsim bitmap; goal and start come from the YAML file
  beside it with the same stem (``map.yaml`` for ``map.pbm``).

World units throughout (the original's pixels), x right, y up. Any number of
walls; a malformed file raises :class:`WorldError` naming the file and the
offending entry. Every wall has one outline (:func:`wall_outline`,
:meth:`World.outlines`): the simulator's laser mesh, the pybullet window and
every picture are drawn from it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence, Union

from navstrat_sim.contract import share_dir

WORLDS_DIR = share_dir() / 'worlds'
DEFAULT_WORLD = WORLDS_DIR / 'entonnoir.yaml'
DEFAULT_GOAL_RADIUS = 30.0  # the tutorial's reward radius, when a world file gives none
WORLD_SUFFIXES = ('.yaml', '.yml', '.xml', '.pbm')

# Relative tolerance below which two edges of a polygon count as collinear:
# far below any coordinate a user writes, far above float rounding.
_COLLINEAR_EPS = 1e-9

log = logging.getLogger(__name__)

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
    from ours), for callers to print.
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

    def outlines(self) -> tuple[Outline, ...]:
        """Every wall's outline (:func:`wall_outline`), in the order of ``walls``."""
        return tuple(wall_outline(w) for w in self.walls)


# --------------------------------------------------------------------------- validation


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        msg = f'{where}: expected a finite number, got {value!r}'
        raise WorldError(msg)
    return float(value)


def _numbers(value, count: int, where: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != count:
        msg = f'{where}: expected a list of {count} numbers, got {value!r}'
        raise WorldError(msg)
    return [_number(v, f'{where}[{i}]') for i, v in enumerate(value)]


def _mapping(value, keys: tuple[str, ...], where: str) -> dict:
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
    pts = [tuple(_numbers(p, 2, f'{where}[{i}]')) for i, p in enumerate(points)]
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


def _wall(entry, where: str) -> Wall:
    if isinstance(entry, dict) and 'box' in entry:
        xmin, ymin, xmax, ymax = _numbers(entry['box'], 4, f'{where}.box')
        if not (xmin < xmax and ymin < ymax):
            msg = f'{where}.box: needs xmin < xmax and ymin < ymax, got {entry["box"]!r}'
            raise WorldError(msg)
        return Box(xmin, ymin, xmax, ymax)
    if isinstance(entry, dict) and 'segment' in entry:
        x1, y1, x2, y2 = _numbers(entry['segment'], 4, f'{where}.segment')
        thickness = _number(entry.get('thickness'), f'{where}.thickness')
        if thickness <= 0 or (x1, y1) == (x2, y2):
            msg = f'{where}: a segment needs two distinct points and a thickness > 0'
            raise WorldError(msg)
        return Segment(x1, y1, x2, y2, thickness)
    if isinstance(entry, dict) and 'polygon' in entry:
        return Polygon(convex_outline(entry['polygon'], f'{where}.polygon'))
    msg = (f'{where}: a wall is {{box: [xmin, ymin, xmax, ymax]}}, {{segment: [x1, y1, x2, y2], thickness: t}} '
           f'or {{polygon: [[x, y], ...]}}, got {entry!r}')
    raise WorldError(msg)


def _point(data, what: str, source: str) -> tuple[float, float]:
    entry = _mapping(data.get(what), ('x', 'y'), f'{source}: {what}')
    return _number(entry['x'], f'{source}: {what}.x'), _number(entry['y'], f'{source}: {what}.y')


def make_world(*, name: str, width: float, height: float, walls: Sequence[Wall], goal: tuple[float, float],
               start: tuple[float, float], source: str, goal_radius: float = DEFAULT_GOAL_RADIUS,
               start_theta: float = 0.0, warnings: Sequence[str] = ()) -> World:
    """A :class:`World` after the checks every format shares (sizes, goal and start in the field)."""
    if not (width > 0 and height > 0):
        msg = f'{source}: field width and height must be > 0'
        raise WorldError(msg)
    if not goal_radius > 0:
        msg = f'{source}: goal.radius must be > 0'
        raise WorldError(msg)
    for what, (x, y) in (('goal', goal), ('start', start)):
        if not (0 <= x <= width and 0 <= y <= height):
            msg = f'{source}: {what} ({x:g}, {y:g}) is outside the {width:g} x {height:g} field'
            raise WorldError(msg)
    for warning in warnings:
        log.warning('%s', warning)
    return World(name=name, width=float(width), height=float(height), walls=tuple(walls),
                 goal=(float(goal[0]), float(goal[1])), goal_radius=float(goal_radius),
                 start=(float(start[0]), float(start[1])), source=source, start_theta=float(start_theta),
                 warnings=tuple(warnings))


def parse_world(data, source: str = '<world>', *, bitmap: str | Path | None = None) -> World:
    """Builds a :class:`World` from the parsed YAML mapping ``data``.

    ``bitmap``: the fastsim bitmap this mapping describes (a bare ``.pbm``
    being loaded with its YAML beside it); otherwise a ``map`` entry names one.
    """
    try:
        map_entry = data.get('map') if isinstance(data, dict) else None
        if bitmap is not None or map_entry is not None:
            return _parse_bitmap_world(data, source, bitmap)
        data = _mapping(data, ('field', 'walls', 'goal', 'start'), source)
        field_ = _mapping(data['field'], ('width', 'height'), f'{source}: field')
        width = _number(field_['width'], f'{source}: field.width')
        height = _number(field_['height'], f'{source}: field.height')
        if not isinstance(data['walls'], list):
            msg = f'{source}: walls must be a list'
            raise WorldError(msg)
        walls = tuple(_wall(w, f'{source}: walls[{i}]') for i, w in enumerate(data['walls']))
        return _finish(data, source, width, height, walls)
    except WorldError:
        raise
    except (TypeError, AttributeError) as err:
        msg = f'{source}: malformed world ({err})'
        raise WorldError(msg) from err


def _finish(data: dict, source: str, width: float, height: float, walls, warnings=()) -> World:
    gx, gy = _point(data, 'goal', source)
    radius = _number(data['goal'].get('radius', DEFAULT_GOAL_RADIUS), f'{source}: goal.radius')
    sx, sy = _point(data, 'start', source)
    theta = _number(data['start'].get('theta', 0.0), f'{source}: start.theta')
    return make_world(name=str(data.get('name', Path(source).stem)), width=width, height=height, walls=walls,
                      goal=(gx, gy), goal_radius=radius, start=(sx, sy), source=source, start_theta=theta,
                      warnings=warnings)


def _parse_bitmap_world(data, source: str, bitmap: str | Path | None) -> World:
    from navstrat_sim import fastsim_world  # noqa: PLC0415 - it imports this module

    data = _mapping(data, ('goal', 'start'), source)
    entry = data.get('map') or {}
    if not isinstance(entry, dict):
        msg = f'{source}: map: expected {{name: file.pbm, size: world units}}, got {entry!r}'
        raise WorldError(msg)
    if bitmap is None:
        if 'name' not in entry:
            msg = f'{source}: map: missing name'
            raise WorldError(msg)
        path = Path(source).parent / str(entry['name'])
    else:
        path = Path(bitmap)
    image = fastsim_world.read_pbm(path)
    size = _number(entry.get('size', image.width), f'{source}: map.size')
    if size <= 0:
        msg = f'{source}: map.size must be > 0'
        raise WorldError(msg)
    walls = list(fastsim_world.bitmap_boxes(image, size / image.width))
    extra = data.get('walls', [])
    if not isinstance(extra, list):
        msg = f'{source}: walls must be a list'
        raise WorldError(msg)
    walls += [_wall(w, f'{source}: walls[{i}]') for i, w in enumerate(extra)]
    world = _finish(data, source, size, size, walls)
    fastsim_world.check_start_pixel(image, size, world.start, str(path))
    return world


def resolve_world_path(path: str | Path) -> Path:
    """A world path; a bare name such as ``entonnoir`` means the first of worlds/entonnoir.{yaml,yml,xml,pbm}."""
    path = Path(path)
    if not path.suffix and not path.exists():
        for suffix in WORLD_SUFFIXES:
            if (WORLDS_DIR / f'{path}{suffix}').exists():
                return WORLDS_DIR / f'{path}{suffix}'
    return path


def load_world(path: str | Path = DEFAULT_WORLD) -> World:
    """Loads a world file of any format (by suffix: .yaml/.yml, .xml, .pbm); a bare name looks in WORLDS_DIR."""
    path = resolve_world_path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        reason = 'it is a directory' if path.is_dir() else 'no such file'
        msg = f'cannot read world file {path}: {reason}'
        raise WorldError(msg)
    if suffix in ('.xml', '.pbm'):
        from navstrat_sim import fastsim_world  # noqa: PLC0415 - it imports this module

        return fastsim_world.load_fastsim_xml(path) if suffix == '.xml' else fastsim_world.load_pbm_world(path)
    if suffix not in ('.yaml', '.yml') and not path.exists():
        msg = f'cannot read world file {path}: no such file, and no world of that name in {WORLDS_DIR}'
        raise WorldError(msg)
    if suffix not in ('.yaml', '.yml'):
        msg = f'world file {path}: unknown format {path.suffix or "(no suffix)"!r} (expected {", ".join(WORLD_SUFFIXES)})'
        raise WorldError(msg)
    return parse_world(read_yaml(path), str(path))


def read_yaml(path: Path):
    """The parsed YAML of a world file, or a :class:`WorldError` saying why not."""
    import yaml  # noqa: PLC0415 - only needed here

    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        msg = f'cannot read world file {path}: {getattr(err, "strerror", None) or err}'
        raise WorldError(msg) from err
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        msg = f'world file {path} is not valid YAML: {err}'.replace('\n', ' ')
        raise WorldError(msg) from err
