"""fastsim settings XML: read as libfastsim reads it, and written back (export).

``<map name size>`` (the bitmap, resolved relative to the XML's folder, and for a name with a folder such as
``worlds/entonnoir2.pbm`` relative to the XML's parent folder too; ``size`` world units across),
``<robot x y theta diameter>`` (``theta`` in degrees; libfastsim passes ``diameter`` as the robot's *radius*),
``<goal x y diameter>`` (the first one; its diameter is only drawn: the reward radius stays the run's). The
``<laser_scanner>``, ``<laser>`` and ``<radar>`` elements are checked against our sensors; a difference is a
warning (``World.warnings``), the simulation keeps ours.

The ``<robot>`` pose is the first trial's. Where the later trials start can be given by a *sidecar*: the YAML
beside the XML with its stem (``entonnoir.yaml`` for ``entonnoir.xml``) holding ``start: {x: 300, y: 40}``
(``World.later_start``; the practical's gating teleported every later trial to (300, 40)); without one the later
trials start at the ``<robot>`` pose too.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navstrat_sim import contract
from navstrat_sim.world.model import World, WorldError, make_world
from navstrat_sim.world.pbm import bitmap_boxes, bitmap_pieces, check_start_pixel, pbm_bytes, rasterise, read_pbm
from navstrat_sim.world.yaml_format import read_point, read_yaml

#: The only entry of a fastsim XML's sidecar YAML: where the trials after the first start.
SIDECAR_KEYS = ('start',)


class SensorFacts(NamedTuple):
    """Our robot and sensors, as a fastsim XML would describe them."""

    robot_radius: float
    laser_first_deg: float
    laser_increment_deg: float
    laser_beams: int
    laser_range: float
    radar_slices: int


def sensor_facts() -> SensorFacts:
    """The simulator's own facts (from its contract, not restated)."""
    return SensorFacts(
        robot_radius=contract.ROBOT_RADIUS,
        laser_first_deg=contract.LASER_FIRST_BEAM_DEG,
        laser_increment_deg=contract.LASER_INCREMENT_DEG,
        laser_beams=contract.LASER_BEAMS,
        laser_range=contract.LASER_MAX_RANGE,
        radar_slices=contract.RADAR_SLICES,
    )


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


def _libfastsim_radians(degrees: float) -> np.float32:
    """An angle attribute as libfastsim's settings reader makes it: ``float(attr) / 180 * M_PI``, kept as a float."""
    return np.float32(float(np.float32(degrees) / np.float32(180)) * math.pi)


MAX_COUNTED_BEAMS = 100_000  # past this a scanner is nonsense anyway: counted by division, not by the loop


def libfastsim_beams(angle_min: float, angle_max: float, angle_inc: float) -> int:
    """How many beams libfastsim's laser scanner has for these attributes (degrees).

    It loops ``for (float a = angle_min; a <= angle_max; a += angle_increment)`` on the angles in radians, in
    single precision: the rounding decides the last beam (-100 to 100 every 1 deg gives 200 beams, not 201).
    """
    lo, hi, inc = (_libfastsim_radians(v) for v in (angle_min, angle_max, angle_inc))
    if not inc > 0:
        return 0
    if (hi - lo) / inc > MAX_COUNTED_BEAMS:
        return math.floor((hi - lo) / inc) + 1
    beams, angle = 0, lo
    while angle <= hi:
        beams += 1
        angle = np.float32(angle + inc)
    return beams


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
        beams = libfastsim_beams(lo, hi, inc)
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
    later_start = read_sidecar(path)
    scale = size / image.width
    world = make_world(name=path.stem, width=size, height=size, walls=bitmap_boxes(image, scale),
                       goal=goal, start=start, source=source, start_theta=theta, warnings=warnings,
                       pieces=bitmap_pieces(image, scale), later_start=later_start)
    if later_start is not None:
        check_start_pixel(image, size, later_start, str(path.with_suffix('.yaml')))
    return world


def read_sidecar(xml_path: Path) -> tuple[float, float] | None:
    """The later trials' start from the sidecar YAML beside ``xml_path`` (None: no sidecar)."""
    sidecar = xml_path.with_suffix('.yaml')
    if not sidecar.is_file():
        return None
    source = str(sidecar)
    data = read_yaml(sidecar)
    if not isinstance(data, dict):
        msg = f'{source}: expected a mapping with start: {{x: .., y: ..}} (the later trials\' start), got {data!r}'
        raise WorldError(msg)
    unknown = sorted(set(data) - set(SIDECAR_KEYS), key=str)
    if unknown:
        msg = (f'{source}: unknown entry {unknown[0]!r} (the sidecar of {xml_path.name} takes only start: '
               '{x: .., y: ..}, where the trials after the first start)')
        raise WorldError(msg)
    return read_point(data, 'start', source)


def fastsim_xml_text(world: World, map_name: str, facts: SensorFacts) -> str:
    # Half a step past the last beam: libfastsim's single-precision loop (libfastsim_beams) then counts ours exactly.
    last_deg = facts.laser_first_deg + (facts.laser_beams - 0.5) * facts.laser_increment_deg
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
    image = rasterise(world.outlines(), world.width / pixels, (pixels, pixels))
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
