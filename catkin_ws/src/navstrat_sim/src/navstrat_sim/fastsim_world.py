"""fastsim worlds: the settings XML, its PBM bitmap, and the way back (export).

Read as libfastsim reads them, so the practical's own files run unchanged:

* XML: ``<map name size>`` (the bitmap, resolved relative to the XML's
  folder, and for a name with a folder such as ``worlds/entonnoir2.pbm``
  relative to the XML's parent folder too; ``size`` world units across),
  ``<robot x y theta diameter>`` (``theta`` in degrees; libfastsim passes
  ``diameter`` as the robot's *radius*), ``<goal x y diameter>`` (the first
  one; its diameter is only drawn: the reward radius stays the run's). The
  ``<laser_scanner>``, ``<laser>`` and ``<radar>`` elements are checked
  against our sensors; a difference is a warning (``World.warnings``), the
  simulation keeps ours.
* PBM: binary ``P4`` only, optional comment lines in the header, square,
  width a multiple of 8, bits most significant first, 1 = obstacle. Scale
  ``size / width`` world units per pixel; pixel column i, row j covers
  [i, i+1) x [j, j+1) times the scale, rows *not* flipped, so fastsim's
  numbers (start, goal, the original scripts' teleport pose and goal test)
  carry over unchanged.
* A bare ``.pbm`` takes its goal and start from the YAML beside it with the
  same stem (``map.yaml`` for ``map.pbm``): ``goal: {x, y}``, ``start: {x, y}``,
  optionally ``map: {size: 600}`` (default: 1 unit per pixel) and ``walls``.

Obstacle pixels become axis-aligned boxes (runs of a row, stacked over the
rows where the same run repeats): the simulator uses the same boxes for
contacts and for laser rays.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from navstrat_sim.world import (
    Box,
    World,
    WorldError,
    make_world,
    parse_world,
    read_yaml,
)

PBM_MAGIC = b'P4'


class Bitmap(NamedTuple):
    """A PBM image: ``pixels[row, column]`` True where there is an obstacle."""

    width: int
    height: int
    pixels: np.ndarray


class SensorFacts(NamedTuple):
    """Our robot and sensors, as a fastsim XML would describe them."""

    robot_radius: float
    laser_first_deg: float
    laser_increment_deg: float
    laser_beams: int
    laser_range: float
    radar_slices: int


def sensor_facts() -> SensorFacts:
    """The simulator's own constants (imported here, not restated)."""
    from navstrat_sim import simulator  # noqa: PLC0415 - pybullet only when a fastsim file is read

    return SensorFacts(
        robot_radius=simulator.ROBOT_RADIUS,
        laser_first_deg=simulator.LASER_FIRST_BEAM_DEG,
        laser_increment_deg=simulator.LASER_INCREMENT_DEG,
        laser_beams=simulator.LASER_BEAMS,
        laser_range=simulator.LASER_MAX_RANGE,
        radar_slices=simulator.RADAR_SLICES,
    )


# --------------------------------------------------------------------------- PBM


def parse_pbm(data: bytes, source: str) -> Bitmap:
    """Decodes a binary PBM (P4); every problem is one :class:`WorldError` line naming ``source``."""
    if data[:2] != PBM_MAGIC:
        hint = ' (an ASCII PBM: convert it to binary, e.g. with `pnmtopnm`)' if data[:2] == b'P1' else ''
        msg = f'{source}: not a binary PBM: starts with {data[:2]!r}, expected {PBM_MAGIC!r}{hint}'
        raise WorldError(msg)
    pos, numbers = 2, []
    while len(numbers) < 2:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b'#':  # a comment runs to the end of its line
            end = data.find(b'\n', pos)
            pos = len(data) if end < 0 else end + 1
            continue
        start = pos
        while pos < len(data) and data[pos:pos + 1].isdigit():
            pos += 1
        if start == pos:
            got = data[pos:pos + 10]
            msg = f'{source}: malformed PBM header: expected the {("width", "height")[len(numbers)]}, got {got!r}'
            raise WorldError(msg)
        numbers.append(int(data[start:pos]))
    width, height = numbers
    if pos >= len(data) or not data[pos:pos + 1].isspace():
        msg = f'{source}: malformed PBM header: no whitespace after the height'
        raise WorldError(msg)
    pos += 1  # exactly one whitespace byte, then the raster
    if width == 0 or width != height:
        msg = f'{source}: the map must be square (fastsim maps are), got {width} x {height} pixels'
        raise WorldError(msg)
    if width % 8:
        msg = f'{source}: the map width ({width} pixels) must be a multiple of 8, as libfastsim reads it'
        raise WorldError(msg)
    size = width * height // 8
    raster = data[pos:pos + size]
    if len(raster) < size:
        msg = f'{source}: truncated PBM: {len(raster)} of {size} data bytes'
        raise WorldError(msg)
    pixels = np.unpackbits(np.frombuffer(raster, np.uint8)).reshape(height, width).astype(bool)
    return Bitmap(width, height, pixels)


def read_pbm(path: str | Path) -> Bitmap:
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        msg = f'cannot read map {path}: {err.strerror or err}'
        raise WorldError(msg) from err
    return parse_pbm(data, str(path))


def pbm_bytes(pixels: np.ndarray, comment: str = '') -> bytes:
    """A binary PBM of the boolean ``pixels[row, column]`` (width a multiple of 8)."""
    height, width = pixels.shape
    header = b'P4\n' + (f'# {comment}\n'.encode() if comment else b'') + f'{width} {height}\n'.encode()
    return header + np.packbits(pixels.astype(bool), axis=1).tobytes()


def bitmap_boxes(image: Bitmap, scale: float) -> list[Box]:
    """Obstacle pixels as boxes: each row's runs, stacked over the rows where the same run repeats.

    Covers exactly the obstacle pixels (no pixel lost, none added); rows
    are not flipped (row j is y in [j, j+1) * scale).
    """
    pixels = image.pixels
    boxes: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (first column, end column) -> first row
    padded = np.zeros(pixels.shape[1] + 2, np.int8)
    for row in range(pixels.shape[0] + 1):
        runs = set()
        if row < pixels.shape[0]:
            padded[1:-1] = pixels[row]
            edges = np.flatnonzero(np.diff(padded))
            runs = set(zip(edges[::2].tolist(), edges[1::2].tolist()))
        for run in [r for r in open_runs if r not in runs]:
            boxes.append((run[0], open_runs.pop(run), run[1], row))
        for run in runs:
            open_runs.setdefault(run, row)
    boxes.sort(key=lambda b: (b[1], b[0]))
    return [Box(i0 * scale, j0 * scale, i1 * scale, j1 * scale) for i0, j0, i1, j1 in boxes]


def check_start_pixel(image: Bitmap, size: float, start: tuple[float, float], source: str) -> None:
    """A start on an obstacle pixel cannot be a start pose (the simulator also checks the whole disc)."""
    scale = size / image.width
    col = min(int(start[0] / scale), image.width - 1)
    row = min(int(start[1] / scale), image.height - 1)
    if image.pixels[row, col]:
        msg = (f'{source}: no free cell at the start pose ({start[0]:g}, {start[1]:g}): '
               f'pixel column {col}, row {row} is an obstacle')
        raise WorldError(msg)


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
        if size is not None:
            data['map'] = dict(data.get('map') or {}, size=size)
    return parse_world(data, str(beside), bitmap=path)


# --------------------------------------------------------------------------- XML


def _attr(element: ET.Element, name: str, source: str, default: float | None = None) -> float:
    value = element.get(name)
    if value is None:
        if default is not None:
            return default
        msg = f'{source}: <{element.tag}> has no {name} attribute'
        raise WorldError(msg)
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not math.isfinite(number):
        msg = f'{source}: <{element.tag} {name}="{value}">: expected a finite number'
        raise WorldError(msg)
    return number


def map_candidates(xml_path: Path, name: str) -> list[Path]:
    """Where libfastsim users' files find their map: beside the XML, and for a name with a folder, from its parent."""
    named = Path(name)
    if named.is_absolute():
        return [named]
    candidates = [xml_path.parent / named]
    if len(named.parts) > 1:
        candidates.append(xml_path.parent.parent / named)
    return candidates


def _sensor_warnings(root: ET.Element, source: str, facts: SensorFacts) -> list[str]:
    out = []
    last_deg = facts.laser_first_deg + (facts.laser_beams - 1) * facts.laser_increment_deg
    ours = (f'ours: {facts.laser_beams} beams from {facts.laser_first_deg:g} to {last_deg:+g} deg '
            f'every {facts.laser_increment_deg:g} deg, range {facts.laser_range:g}')
    scanners = root.findall('laser_scanner')
    if not scanners:
        out.append(f'{source}: no <laser_scanner>: the simulation has ours ({ours})')
    for scanner in scanners[:1]:
        try:
            lo, hi = _attr(scanner, 'angle_min', source), _attr(scanner, 'angle_max', source)
            inc, reach = _attr(scanner, 'angle_inc', source), _attr(scanner, 'range', source)
        except WorldError as err:
            out.append(f'{err}; the simulation has ours ({ours})')
            continue
        # libfastsim's beams: a = angle_min, then += angle_inc while a <= angle_max
        beams = math.floor((hi - lo) / inc + 1e-9) + 1 if inc > 0 else 0
        for what, theirs, mine in (('angle_min', lo, facts.laser_first_deg), ('angle_inc', inc, facts.laser_increment_deg),
                                   ('beams', beams, facts.laser_beams), ('range', reach, facts.laser_range)):
            if not math.isclose(theirs, mine, abs_tol=1e-6):
                out.append(f'{source}: <laser_scanner> {what} is {theirs:g}, {ours}; the simulation keeps ours')
    if len(scanners) > 1:
        out.append(f'{source}: {len(scanners)} <laser_scanner> elements: the simulation has one laser ({ours})')
    lasers = root.findall('laser')
    if lasers:
        out.append(f'{source}: {len(lasers)} single <laser> element(s) are not simulated (the laser scanner is: {ours})')
    radars = root.findall('radar')
    if not radars:
        out.append(f'{source}: no <radar>: the simulation has ours ({facts.radar_slices} slices)')
    for radar in radars[:1]:
        try:
            slices = _attr(radar, 'slices', source)
        except WorldError as err:
            out.append(f'{err}; the simulation has ours ({facts.radar_slices} slices)')
            continue
        if slices != facts.radar_slices:
            out.append(f'{source}: <radar> slices is {slices:g}, ours has {facts.radar_slices}; the simulation keeps ours')
    if len(radars) > 1:
        out.append(f'{source}: {len(radars)} <radar> elements: the simulation has one radar, toward the goal')
    known = {'map', 'robot', 'goal', 'laser_scanner', 'laser', 'radar', 'display'}
    for tag in sorted({child.tag for child in root} - known):
        out.append(f'{source}: <{tag}> is not simulated')
    return out


def load_fastsim_xml(path: str | Path) -> World:
    """A fastsim settings XML and its bitmap; sensor differences become ``World.warnings``."""
    path = Path(path)
    source = str(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as err:
        msg = f'cannot read world file {path}: {err.strerror or err}'
        raise WorldError(msg) from err
    except ET.ParseError as err:
        msg = f'{source}: not valid XML ({err})'
        raise WorldError(msg) from err
    if root.tag != 'fastsim':
        msg = f'{source}: not a fastsim settings file (root element <{root.tag}>, expected <fastsim>)'
        raise WorldError(msg)
    elements = {}
    for tag in ('map', 'robot', 'goal'):
        element = root.find(tag)
        if element is None:
            msg = f'{source}: no <{tag}> element'
            raise WorldError(msg)
        elements[tag] = element
    name = elements['map'].get('name')
    if not name:
        msg = f'{source}: <map> has no name attribute'
        raise WorldError(msg)
    size = _attr(elements['map'], 'size', source)
    if size <= 0:
        msg = f'{source}: <map size="{size:g}">: must be > 0'
        raise WorldError(msg)
    candidates = map_candidates(path, name)
    map_path = next((c for c in candidates if c.is_file()), None)
    if map_path is None:
        looked = ', '.join(str(c) for c in candidates)
        msg = f'{source}: the map {name!r} named by <map> does not exist (looked for {looked})'
        raise WorldError(msg)
    robot = elements['robot']
    start = (_attr(robot, 'x', source), _attr(robot, 'y', source))
    theta = math.radians(_attr(robot, 'theta', source, 0.0))
    facts = sensor_facts()
    warnings = []
    radius = _attr(robot, 'diameter', source, facts.robot_radius)
    if radius != facts.robot_radius:
        warnings.append(f'{source}: <robot diameter="{radius:g}">: libfastsim takes it as the robot radius; '
                        f'ours is {facts.robot_radius:g}, the simulation keeps ours')
    goals = root.findall('goal')
    goal = (_attr(goals[0], 'x', source), _attr(goals[0], 'y', source))
    if len(goals) > 1:
        warnings.append(f'{source}: {len(goals)} <goal> elements: the runs use the first, ({goal[0]:g}, {goal[1]:g})')
    warnings += _sensor_warnings(root, source, facts)
    image = read_pbm(map_path)
    check_start_pixel(image, size, start, source)
    return make_world(name=path.stem, width=size, height=size, walls=bitmap_boxes(image, size / image.width),
                      goal=goal, start=start, source=source, start_theta=theta, warnings=warnings)


# --------------------------------------------------------------------------- export


def rasterise(outlines: Sequence[Sequence[tuple[float, float]]], size: float, pixels: int) -> np.ndarray:
    """``pixels`` x ``pixels`` booleans [row, column]: True where the pixel's centre is inside or on an outline."""
    scale = size / pixels
    image = np.zeros((pixels, pixels), bool)
    for outline in outlines:
        xs, ys = [p[0] for p in outline], [p[1] for p in outline]
        # only the pixels whose centres can fall inside the outline's bounding box
        c0, c1 = max(0, math.floor(min(xs) / scale - 0.5)), min(pixels, math.ceil(max(xs) / scale + 0.5))
        r0, r1 = max(0, math.floor(min(ys) / scale - 0.5)), min(pixels, math.ceil(max(ys) / scale + 0.5))
        if c0 >= c1 or r0 >= r1:
            continue
        cx = (np.arange(c0, c1) + 0.5)[None, :] * scale
        cy = (np.arange(r0, r1) + 0.5)[:, None] * scale
        inside = np.ones((r1 - r0, c1 - c0), bool)
        for i in range(len(outline)):
            (ax, ay), (bx, by) = outline[i], outline[(i + 1) % len(outline)]
            inside &= (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) >= 0
        image[r0:r1, c0:c1] |= inside
    return image


def fastsim_xml_text(world: World, map_name: str, facts: SensorFacts) -> str:
    last_deg = facts.laser_first_deg + (facts.laser_beams - 1) * facts.laser_increment_deg
    return f"""<?xml version="1.0"?>
<!-- {world.name}: written by navstrat_sim export_world{f' from {Path(world.source).name}' if world.source else ''} -->
<fastsim>
  <display enable="false"/>
  <map name="{map_name}" size="{world.width:g}"/>
  <!-- libfastsim reads "diameter" as the robot's radius -->
  <robot x="{world.start[0]:g}" y="{world.start[1]:g}" theta="{math.degrees(world.start_theta):g}" diameter="{facts.robot_radius:g}"/>
  <goal x="{world.goal[0]:g}" y="{world.goal[1]:g}" diameter="{2 * world.goal_radius:g}" color="0"/>
  <laser_scanner angle_min="{facts.laser_first_deg:g}" angle_max="{last_deg:g}" angle_inc="{facts.laser_increment_deg:g}" range="{facts.laser_range:g}"/>
  <radar color="0" slices="{facts.radar_slices}"/>
</fastsim>
"""


def export_fastsim(world: World, xml_path: str | Path, pixels: int | None = None) -> tuple[Path, Path]:
    """Writes ``xml_path`` and the PBM beside it (same stem); returns both paths.

    Every wall is rasterised from its outline (a pixel is an obstacle if its
    centre is inside a wall); ``pixels`` across defaults to the field width
    rounded up to a multiple of 8 (1 unit per pixel for a 600 field).
    Nothing is written if the world cannot be exported.
    """
    xml_path = Path(xml_path)
    if xml_path.suffix.lower() != '.xml':
        msg = f'{xml_path}: the output must be a .xml file (the .pbm is written beside it)'
        raise WorldError(msg)
    if world.width != world.height:
        msg = f'{world.source or world.name}: fastsim maps are square, this field is {world.width:g} x {world.height:g}'
        raise WorldError(msg)
    if pixels is None:
        pixels = 8 * math.ceil(world.width / 8)
    if pixels <= 0 or pixels % 8:
        msg = f'the map width ({pixels} pixels) must be a positive multiple of 8'
        raise WorldError(msg)
    image = rasterise(world.outlines(), world.width, pixels)
    pbm_path = xml_path.with_suffix('.pbm')
    text = fastsim_xml_text(world, pbm_path.name, sensor_facts())
    data = pbm_bytes(image, f'{world.name}: {world.width:g} units, written by navstrat_sim export_world')
    try:
        xml_path.parent.mkdir(parents=True, exist_ok=True)
        pbm_path.write_bytes(data)
        xml_path.write_text(text)
    except OSError as err:
        msg = f'cannot write {xml_path}: {err.strerror or err}'
        raise WorldError(msg) from err
    return xml_path, pbm_path
