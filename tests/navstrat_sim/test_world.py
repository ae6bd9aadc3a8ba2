import math

import pytest

from navstrat_sim.world import DEFAULT_WORLD, Box, Segment, WorldError, load_world


def test_default_world_is_the_tutorials_field():
    world = load_world()
    assert (world.width, world.height) == (600, 600)
    assert world.goal == (300, 480) and world.goal_radius == 30
    assert world.start == (300, 40)
    boxes = [w for w in world.walls if isinstance(w, Box)]
    segments = [w for w in world.walls if isinstance(w, Segment)]
    assert Box(0, 0, 3, 600) in boxes and Box(594, 0, 600, 600) in boxes
    assert Box(0, 0, 600, 4) in boxes and Box(0, 595, 600, 600) in boxes
    assert Box(229, 291, 372, 302) in boxes
    assert Segment(143, 161, 240, 297, 12) in segments
    assert Segment(450, 160, 362, 297, 12) in segments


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
