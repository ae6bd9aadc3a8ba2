"""World files: the field, its walls, the goal and the start pose.

===================  ========================================================================
:mod:`.model`        :class:`World` and its walls (:class:`Box`, :class:`Segment`, :class:`Polygon`)
:mod:`.yaml_format`  our YAML files, and a bare fastsim ``.pbm`` with the YAML beside it
:mod:`.pbm`          fastsim bitmaps: read, write, obstacle pixels as boxes (a leaf: the model only)
:mod:`.fastsim_xml`  fastsim settings XML: read as libfastsim does, and export
:mod:`.loader`       :func:`load_world`: picks the format; the only "load a world or raise WorldError"
===================  ========================================================================

Imports run one way: model <- pbm <- yaml_format, fastsim_xml <- loader.
"""

from navstrat_sim.world.model import (
    DEFAULT_GOAL_RADIUS,
    Box,
    Outline,
    Point,
    Polygon,
    Rectangle,
    Segment,
    Wall,
    World,
    WorldError,
    convex_outline,
    make_world,
    outline_contains,
    wall_outline,
)
from navstrat_sim.world.loader import DEFAULT_WORLD, WORLD_SUFFIXES, WORLDS_DIR, builtin_worlds, load_world, resolve_world_path
from navstrat_sim.world.yaml_format import parse_world

__all__ = [
    'DEFAULT_GOAL_RADIUS', 'DEFAULT_WORLD', 'WORLDS_DIR', 'WORLD_SUFFIXES', 'Box', 'Outline', 'Point', 'Polygon',
    'Rectangle', 'Segment', 'Wall', 'World', 'WorldError', 'builtin_worlds', 'convex_outline', 'load_world',
    'make_world', 'outline_contains', 'parse_world', 'resolve_world_path', 'wall_outline',
]
