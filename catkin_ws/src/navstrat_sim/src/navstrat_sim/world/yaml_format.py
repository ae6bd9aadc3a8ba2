"""World files in YAML (ours), and bare fastsim bitmaps described by the YAML beside them.

::

    name: entonnoir
    field: {width: 600, height: 600}
    walls:
      - {box: [xmin, ymin, xmax, ymax]}
      - {segment: [x1, y1, x2, y2], thickness: 12}   # flat ends at the points
      - {polygon: [[x, y], [x, y], [x, y], ...]}     # convex, CW or CCW
    goal: {x: 300, y: 480, radius: 30}
    start: {x: 300, y: 40}
    pixel_size: 1      # optional: the walls drawn on a grid of 1-unit pixels, as a fastsim bitmap draws them

With ``pixel_size``, every wall becomes the pixels whose centres it covers (a diagonal edge a staircase), as
the boxes and convex pieces of that bitmap (:mod:`.pbm`): the same world as the drawing exported to a PBM
and read back. A YAML world may also take its walls from a fastsim bitmap: ``map: {name: map.pbm, size: 600}`` (name
relative to the YAML's folder) replaces ``field``; ``walls`` then adds walls to the bitmap's. A bare ``.pbm``
takes its goal and start from the YAML beside it with the same stem (``map.yaml`` for ``map.pbm``):
``goal: {x, y}``, ``start: {x, y}``, optionally ``map: {size: 600}`` (default: 1 unit per pixel) and ``walls``.
A malformed file raises :class:`~.model.WorldError` naming the file and the offending entry.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from navstrat_sim.world.model import (
    DEFAULT_GOAL_RADIUS,
    Box,
    Polygon,
    Segment,
    Wall,
    World,
    WorldError,
    check_mapping,
    check_number,
    check_numbers,
    convex_outline,
    make_world,
)
from navstrat_sim.world.pbm import MAX_PIXELS, Bitmap, bitmap_boxes, bitmap_pieces, check_start_pixel, rasterise, read_pbm


def _wall(entry, where: str) -> Wall:
    if isinstance(entry, dict) and 'box' in entry:
        xmin, ymin, xmax, ymax = check_numbers(entry['box'], 4, f'{where}.box')
        if not (xmin < xmax and ymin < ymax):
            msg = f'{where}.box: needs xmin < xmax and ymin < ymax, got {entry["box"]!r}'
            raise WorldError(msg)
        return Box(xmin, ymin, xmax, ymax)
    if isinstance(entry, dict) and 'segment' in entry:
        x1, y1, x2, y2 = check_numbers(entry['segment'], 4, f'{where}.segment')
        thickness = check_number(entry.get('thickness'), f'{where}.thickness')
        if thickness <= 0 or (x1, y1) == (x2, y2):
            msg = f'{where}: a segment needs two distinct points and a thickness > 0'
            raise WorldError(msg)
        return Segment(x1, y1, x2, y2, thickness)
    if isinstance(entry, dict) and 'polygon' in entry:
        return Polygon(convex_outline(entry['polygon'], f'{where}.polygon'))
    msg = (f'{where}: a wall is {{box: [xmin, ymin, xmax, ymax]}}, {{segment: [x1, y1, x2, y2], thickness: t}} '
           f'or {{polygon: [[x, y], ...]}}, got {entry!r}')
    raise WorldError(msg)


def read_point(data, what: str, source: str) -> tuple[float, float]:
    """``data[what]`` as ``{x: .., y: ..}``: the point (x, y), or a WorldError naming ``source`` and the entry."""
    entry = check_mapping(data.get(what), ('x', 'y'), f'{source}: {what}')
    return check_number(entry['x'], f'{source}: {what}.x'), check_number(entry['y'], f'{source}: {what}.y')


def parse_world(data, source: str = '<world>', *, bitmap: str | Path | None = None) -> World:
    """Builds a :class:`World` from the parsed YAML mapping ``data``.

    ``bitmap``: the fastsim bitmap this mapping describes (a bare ``.pbm``
    being loaded with its YAML beside it); otherwise a ``map`` entry names one.
    """
    map_entry = data.get('map') if isinstance(data, dict) else None
    if bitmap is not None or map_entry is not None:
        return _parse_bitmap_world(data, source, bitmap)
    data = check_mapping(data, ('field', 'walls', 'goal', 'start'), source)
    field_ = check_mapping(data['field'], ('width', 'height'), f'{source}: field')
    width = check_number(field_['width'], f'{source}: field.width')
    height = check_number(field_['height'], f'{source}: field.height')
    if not isinstance(data['walls'], list):
        msg = f'{source}: walls must be a list'
        raise WorldError(msg)
    walls = tuple(_wall(w, f'{source}: walls[{i}]') for i, w in enumerate(data['walls']))
    if 'pixel_size' not in data:
        return _finish(data, source, width, height, walls)
    pixel = check_number(data['pixel_size'], f'{source}: pixel_size')
    if pixel <= 0:
        msg = f'{source}: pixel_size must be > 0'
        raise WorldError(msg)
    shape = (math.ceil(height / pixel), math.ceil(width / pixel))
    if max(shape) > MAX_PIXELS:
        msg = (f'{source}: pixel_size {pixel:g} makes a grid of {shape[1]} x {shape[0]} pixels '
               f'(at most {MAX_PIXELS} on a side)')
        raise WorldError(msg)
    image = Bitmap(shape[1], shape[0], rasterise([w.outline() for w in walls], pixel, shape))
    return _finish(data, source, width, height, bitmap_boxes(image, pixel), pieces=bitmap_pieces(image, pixel))


def _finish(data: dict, source: str, width: float, height: float, walls, warnings=(), pieces=()) -> World:
    gx, gy = read_point(data, 'goal', source)
    radius = check_number(data['goal'].get('radius', DEFAULT_GOAL_RADIUS), f'{source}: goal.radius')
    sx, sy = read_point(data, 'start', source)
    theta = check_number(data['start'].get('theta', 0.0), f'{source}: start.theta')
    return make_world(name=str(data.get('name', Path(source).stem)), width=width, height=height, walls=walls,
                      goal=(gx, gy), goal_radius=radius, start=(sx, sy), source=source, start_theta=theta,
                      warnings=warnings, pieces=pieces)


def _parse_bitmap_world(data, source: str, bitmap: str | Path | None) -> World:
    data = check_mapping(data, ('goal', 'start'), source)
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
    image = read_pbm(path)
    size = check_number(entry.get('size', image.width), f'{source}: map.size')
    if size <= 0:
        msg = f'{source}: map.size must be > 0'
        raise WorldError(msg)
    scale = size / image.width
    extra = data.get('walls', [])
    if not isinstance(extra, list):
        msg = f'{source}: walls must be a list'
        raise WorldError(msg)
    extra = [_wall(w, f'{source}: walls[{i}]') for i, w in enumerate(extra)]
    world = _finish(data, source, size, size, [*bitmap_boxes(image, scale), *extra],
                    pieces=[*bitmap_pieces(image, scale), *(w.outline() for w in extra)])
    check_start_pixel(image, size, world.start, str(path))
    return world


def load_pbm_world(path: str | Path, *, goal: tuple[float, float] | None = None,
                   start: tuple[float, float] | None = None, size: float | None = None) -> World:
    """A bare PBM; goal and start from the arguments, else from the same-stem YAML beside it."""
    path = Path(path)
    beside = path.with_suffix('.yaml')
    if goal is not None and start is not None:
        data = {'goal': {'x': goal[0], 'y': goal[1]}, 'start': {'x': start[0], 'y': start[1]}, 'name': path.stem}
        if size is not None:
            data['map'] = {'size': size}
        return parse_world(data, str(path), bitmap=path)
    if not beside.exists():
        msg = (f'{path}: a bare PBM needs its goal and start: write {beside.name} beside it '
               f'(goal: {{x: .., y: ..}}, start: {{x: .., y: ..}}, optionally map: {{size: ..}})')
        raise WorldError(msg)
    data = read_yaml(beside)
    if isinstance(data, dict):
        data = dict(data)
        data.setdefault('name', path.stem)
        if goal is not None:
            data['goal'] = {'x': goal[0], 'y': goal[1]}
        if start is not None:
            data['start'] = {'x': start[0], 'y': start[1]}
        entry = data.get('map') or {}
        if size is not None and isinstance(entry, dict):  # (a malformed map entry is the parser's to name)
            data['map'] = dict(entry, size=size)
    # Its entries' errors name the YAML, but the world is the bitmap's: loading its source again (the gating node
    # loads the simulator's) must find the bitmap, and a sidecar alone names none.
    return replace(parse_world(data, str(beside), bitmap=path), source=str(path))


def read_yaml(path: Path):
    """The parsed YAML of a world file, or a :class:`WorldError` saying why not."""
    import yaml  # noqa: PLC0415 - only needed here

    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        msg = f'cannot read world file {path}: {getattr(err, "strerror", None) or err}'
        raise WorldError(msg) from err
    try:
        # (libyaml's parser where PyYAML has it: the same data, a quarter of a default world's loading time)
        return yaml.load(text, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))  # noqa: S506 - a safe loader
    except yaml.YAMLError as err:
        msg = f'world file {path} is not valid YAML: {err}'.replace('\n', ' ')
        raise WorldError(msg) from err
