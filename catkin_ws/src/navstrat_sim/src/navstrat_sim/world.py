"""World files: the field, its walls, the goal and the start pose.

A world is a YAML file::

    name: entonnoir
    field: {width: 600, height: 600}
    walls:
      - {box: [xmin, ymin, xmax, ymax]}
      - {segment: [x1, y1, x2, y2], thickness: 12}   # flat ends at the points
    goal: {x: 300, y: 480, radius: 30}
    start: {x: 300, y: 40}

World units throughout (the original's pixels), x right, y up. Any number of
walls; a malformed file raises :class:`WorldError` naming the file and the
offending entry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Union

from navstrat_sim.contract import share_dir

WORLDS_DIR = share_dir() / 'worlds'
DEFAULT_WORLD = WORLDS_DIR / 'entonnoir.yaml'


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


Wall = Union[Box, Segment]


@dataclass(frozen=True)
class Rectangle:
    """Any wall as an oriented rectangle: centre, half sizes, yaw (rad)."""

    cx: float
    cy: float
    half_length: float
    half_width: float
    yaw: float

    def corners(self) -> list[tuple[float, float]]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        out = []
        for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            dx, dy = u * self.half_length, v * self.half_width
            out.append((self.cx + c * dx - s * dy, self.cy + s * dx + c * dy))
        return out


@dataclass(frozen=True)
class World:
    """A loaded world: field size, walls, goal (x, y, radius), start (x, y)."""

    name: str
    width: float
    height: float
    walls: tuple[Wall, ...]
    goal: tuple[float, float]
    goal_radius: float
    start: tuple[float, float]
    source: str = ''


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
    msg = f'{where}: a wall is {{box: [xmin, ymin, xmax, ymax]}} or {{segment: [x1, y1, x2, y2], thickness: t}}, got {entry!r}'
    raise WorldError(msg)


def parse_world(data, source: str = '<world>') -> World:
    """Builds a :class:`World` from the parsed YAML mapping ``data``."""
    try:
        data = _mapping(data, ('field', 'walls', 'goal', 'start'), source)
        field = _mapping(data['field'], ('width', 'height'), f'{source}: field')
        width = _number(field['width'], f'{source}: field.width')
        height = _number(field['height'], f'{source}: field.height')
        if width <= 0 or height <= 0:
            msg = f'{source}: field width and height must be > 0'
            raise WorldError(msg)
        if not isinstance(data['walls'], list):
            msg = f'{source}: walls must be a list'
            raise WorldError(msg)
        walls = tuple(_wall(w, f'{source}: walls[{i}]') for i, w in enumerate(data['walls']))
        goal = _mapping(data['goal'], ('x', 'y'), f'{source}: goal')
        gx, gy = _number(goal['x'], f'{source}: goal.x'), _number(goal['y'], f'{source}: goal.y')
        radius = _number(goal.get('radius', 30), f'{source}: goal.radius')
        if radius <= 0:
            msg = f'{source}: goal.radius must be > 0'
            raise WorldError(msg)
        start = _mapping(data['start'], ('x', 'y'), f'{source}: start')
        sx, sy = _number(start['x'], f'{source}: start.x'), _number(start['y'], f'{source}: start.y')
        for what, (x, y) in (('goal', (gx, gy)), ('start', (sx, sy))):
            if not (0 <= x <= width and 0 <= y <= height):
                msg = f'{source}: {what} ({x:g}, {y:g}) is outside the {width:g} x {height:g} field'
                raise WorldError(msg)
    except WorldError:
        raise
    except (TypeError, AttributeError) as err:
        msg = f'{source}: malformed world ({err})'
        raise WorldError(msg) from err
    return World(
        name=str(data.get('name', Path(source).stem)),
        width=width,
        height=height,
        walls=walls,
        goal=(gx, gy),
        goal_radius=radius,
        start=(sx, sy),
        source=source,
    )


def load_world(path: str | Path = DEFAULT_WORLD) -> World:
    """Loads a world file; a bare name such as ``entonnoir`` means worlds/entonnoir.yaml."""
    import yaml  # noqa: PLC0415 - only needed here

    path = Path(path)
    if not path.suffix and not path.exists() and (WORLDS_DIR / f'{path}.yaml').exists():
        path = WORLDS_DIR / f'{path}.yaml'
    try:
        text = path.read_text()
    except OSError as err:
        msg = f'cannot read world file {path}: {err.strerror or err}'
        raise WorldError(msg) from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        msg = f'world file {path} is not valid YAML: {err}'.replace('\n', ' ')
        raise WorldError(msg) from err
    return parse_world(data, str(path))
