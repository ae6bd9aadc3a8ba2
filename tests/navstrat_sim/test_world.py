import copy
import math

import numpy as np
import pytest
import yaml

from navstrat_sim.world import DEFAULT_WORLD, Box, Polygon, Segment, WorldError, load_world, outline_contains, \
    parse_world, yaml_format
from navstrat_sim.world.pbm import read_pbm, rasterise
from navstrat_sim.world.yaml_format import load_pbm_world

from tests.helpers import ORIGINAL_PRACTICAL

BORDERS = [Box(0, 0, 3, 600), Box(594, 0, 600, 600), Box(0, 0, 600, 4), Box(0, 595, 600, 600)]
ORIGINAL_BITMAP = ORIGINAL_PRACTICAL / 'entonnoir2.pbm'


def test_default_world_is_the_tutorials_field_drawn_in_pixels():
    world = load_world()
    assert world.source == str(DEFAULT_WORLD) and world.name == 'entonnoir'
    assert (world.width, world.height) == (600, 600)
    assert world.goal == (300, 480) and world.goal_radius == 30
    assert world.start == (300, 40)
    # every wall is pixels of 1 unit; the arms are staircases, about a box per row
    assert all(isinstance(w, Box) for w in world.walls)
    assert all(float(v).is_integer() for w in world.walls for v in (w.xmin, w.ymin, w.xmax, w.ymax))
    arms = [w for w in world.walls if 160 <= w.ymin < 289 and w.xmax - w.xmin < 40]
    assert len(arms) > 200
    # a few convex pieces cover them: borders, arms, bar
    assert 7 <= len(world.pieces) < 20
    for wall in world.walls:
        assert any(all(outline_contains(piece, x, y) for x, y in wall.outline()) for piece in world.pieces), wall


@pytest.mark.skipif(not ORIGINAL_BITMAP.is_file(), reason=f'the practical\'s bitmap is not at {ORIGINAL_BITMAP}')
def test_default_world_follows_the_practicals_bitmap(record_property):
    """Pixel by pixel against the original: the count of wall pixels that differ, printed (pytest -s) and bounded."""
    original = read_pbm(ORIGINAL_BITMAP).pixels
    ours = rasterise(load_world().outlines(), 1.0, original.shape)
    differ = ours != original
    free = ~ours & ~original
    facing = np.zeros_like(free)  # next to free space in both: where a robot or a beam meets the difference
    facing[1:] |= free[:-1]
    facing[:-1] |= free[1:]
    facing[:, 1:] |= free[:, :-1]
    facing[:, :-1] |= free[:, 1:]
    count, faces = int(differ.sum()), int((differ & facing).sum())
    record_property('differing_pixels', count)
    print(f'\nthe default world differs from {ORIGINAL_BITMAP.name} in {count} of its {int(original.sum())} wall pixels '
          f'({faces} of them on faces toward the free space; {int((ours & ~original).sum())} ours only)')
    assert count <= 0.04 * original.sum() and faces <= 0.02 * original.sum()
    # the smooth world's outlines, drawn on the same grid, are much farther from it
    smooth = rasterise(load_world('entonnoir_smooth').outlines(), 1.0, original.shape)
    assert int((smooth != original).sum()) > 2 * count


def test_smooth_world_has_the_original_outlines():
    world = load_world('entonnoir_smooth')
    assert world.name == 'entonnoir_smooth' and not world.pieces
    assert (world.goal, world.start, world.goal_radius) == ((300, 480), (300, 40), 30)
    assert [w for w in world.walls if isinstance(w, Box)] == BORDERS
    polygons = [w for w in world.walls if isinstance(w, Polygon)]
    assert len(polygons) == 3 and len(world.walls) == 7
    left, right, bar = polygons
    # a few vertices of the outlines, and the tips cut by a horizontal and a vertical edge
    assert {(138, 163), (138, 170), (140, 161), (147, 161)} <= set(left.vertices)
    assert {(454, 160), (447, 160), (456, 162), (456, 169)} <= set(right.vertices)
    assert min(y for _, y in bar.vertices) == 289 and max(y for _, y in bar.vertices) == 303


def test_flat_world_keeps_the_old_geometry():
    world = load_world('entonnoir_flat')
    assert world.name == 'entonnoir_flat'
    assert (world.goal, world.start, world.goal_radius) == ((300, 480), (300, 40), 30)
    assert list(world.walls) == [*BORDERS, Segment(143, 161, 240, 297, 12), Segment(450, 160, 362, 297, 12),
                                 Box(229, 291, 372, 302)]


def test_segment_rectangle_has_flat_ends_at_the_points():
    rect = Segment(0, 0, 10, 0, 4).rectangle()
    xs = sorted(round(x, 9) for x, _ in rect.corners())
    ys = sorted(round(y, 9) for _, y in rect.corners())
    assert xs == [0, 0, 10, 10] and ys == [-2, -2, 2, 2]
    diagonal = Segment(0, 0, 3, 4, 2).rectangle()
    assert diagonal.half_length == pytest.approx(2.5)
    assert diagonal.yaw == pytest.approx(math.atan2(4, 3))


def test_bare_name_finds_a_world_in_worlds_dir():
    assert load_world('entonnoir').source == str(DEFAULT_WORLD)


BAD_WORLDS = {
    'not yaml': ('walls: [\n', 'not valid YAML'),
    'no walls key': ('field: {width: 10, height: 10}\ngoal: {x: 1, y: 1}\nstart: {x: 2, y: 2}\n', 'missing walls'),
    'bad box': (
        'field: {width: 10, height: 10}\nwalls: [{box: [0, 0, 1]}]\ngoal: {x: 1, y: 1}\nstart: {x: 2, y: 2}\n',
        'walls[0].box',
    ),
    'inverted box': (
        'field: {width: 10, height: 10}\nwalls: [{box: [5, 0, 1, 1]}]\ngoal: {x: 1, y: 1}\nstart: {x: 2, y: 2}\n',
        'xmin < xmax',
    ),
    'string number': (
        'field: {width: ten, height: 10}\nwalls: []\ngoal: {x: 1, y: 1}\nstart: {x: 2, y: 2}\n',
        'field.width',
    ),
    'unknown wall': (
        'field: {width: 10, height: 10}\nwalls: [{circle: 3}]\ngoal: {x: 1, y: 1}\nstart: {x: 2, y: 2}\n',
        'walls[0]',
    ),
    'segment without thickness': (
        'field: {width: 10, height: 10}\nwalls: [{segment: [0, 0, 1, 1]}]\ngoal: {x: 1, y: 1}\nstart: {x: 2, y: 2}\n',
        'walls[0].thickness',
    ),
    'goal outside': (
        'field: {width: 10, height: 10}\nwalls: []\ngoal: {x: 11, y: 1}\nstart: {x: 2, y: 2}\n',
        'goal (11, 1) is outside',
    ),
    'a list': ('- 1\n- 2\n', 'expected a mapping'),
}


@pytest.mark.parametrize('name', sorted(BAD_WORLDS))
def test_malformed_world_names_the_problem(tmp_path, name):
    text, expected = BAD_WORLDS[name]
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(WorldError) as info:
        load_world(path)
    assert expected in str(info.value)
    assert str(path) in str(info.value)


def test_missing_world_file(tmp_path):
    with pytest.raises(WorldError, match='cannot read world file .*nope.yaml'):
        load_world(tmp_path / 'nope.yaml')


# Values a hand-written world file can hold where a number, a list or a mapping belongs.
WRONG_VALUES = (None, 'x', [], {}, [1], {'a': 1}, True, float('nan'), -1, 0, [[1, 2]], [None] * 4)
_DELETE = object()


def _entries(node, path=()):
    """Every entry of a parsed YAML document, as key paths (the document itself first)."""
    yield path
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        yield from _entries(value, (*path, key))


def _with(data, path, value):
    if not path:
        return value
    data = copy.deepcopy(data)
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    if value is _DELETE:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return data


def _mutations(data):
    for path in _entries(data):
        for value in (*WRONG_VALUES, _DELETE) if path else WRONG_VALUES:
            yield path, _with(data, path, value)


def _is_world_or_world_error(load) -> bool:
    try:
        load()
    except WorldError:
        pass
    return True


@pytest.mark.parametrize('pixels', [{}, {'pixel_size': 2}])
def test_every_wrong_entry_of_a_yaml_world_is_a_world_error(pixels):
    """Each entry of a world (every wall kind, drawn smooth or in pixels) replaced by a value of the wrong kind, or
    removed: a World or one WorldError, never another exception."""
    data = {'name': 'w', 'field': {'width': 100, 'height': 100}, 'goal': {'x': 80, 'y': 80, 'radius': 5},
            'start': {'x': 10, 'y': 90, 'theta': 0.5},
            'walls': [{'box': [30, 30, 40, 40]}, {'segment': [10, 10, 20, 20], 'thickness': 3},
                      {'polygon': [[50, 10], [60, 10], [55, 20]]}], **pixels}
    world = parse_world(data, 'w.yaml')
    assert len(world.walls) == 3 if not pixels else len(world.walls) > 3 and len(world.pieces) == 3
    for path, mutated in _mutations(data):
        assert _is_world_or_world_error(lambda: parse_world(mutated, 'mutated.yaml')), path


def test_every_wrong_entry_of_a_bitmap_worlds_yaml_is_a_world_error(tmp_path, monkeypatch):
    (tmp_path / 'm.pbm').write_bytes(b'P4\n16 16\n' + b'\xff\xff' + b'\x00\x00' * 15)  # a wall along row 0
    (tmp_path / 'm.yaml').touch()  # the bare bitmap's YAML beside it: read as `mutated` below
    data = {'name': 'm', 'map': {'name': 'm.pbm', 'size': 160}, 'goal': {'x': 80, 'y': 80},
            'start': {'x': 40, 'y': 100}, 'walls': [{'box': [100, 100, 110, 110]}]}
    assert parse_world(data, str(tmp_path / 'w.yaml')).name == 'm'
    for path, mutated in _mutations(data):
        monkeypatch.setattr(yaml_format, 'read_yaml', lambda _path, parsed=mutated: copy.deepcopy(parsed))
        for load in (lambda: parse_world(mutated, str(tmp_path / 'w.yaml')), lambda: load_world(tmp_path / 'm.pbm'),
                     lambda: load_pbm_world(tmp_path / 'm.pbm', size=160)):
            assert _is_world_or_world_error(load), path


def test_a_bug_in_the_reader_is_not_reported_as_a_malformed_world(monkeypatch):
    def broken(*args, **kwargs):
        raise TypeError('a bug')

    monkeypatch.setattr(yaml_format, 'make_world', broken)
    with pytest.raises(TypeError, match='a bug'):
        load_world()
