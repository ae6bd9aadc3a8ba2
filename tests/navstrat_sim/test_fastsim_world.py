"""fastsim worlds: the PBM reader, the box merging, the settings XML, bare PBMs, and export / import."""

import logging
import math

import numpy as np
import pytest

from navstrat_sim.export_world import main as export_main
from navstrat_sim.world.pbm import bitmap_boxes, parse_pbm, pbm_bytes, read_pbm
from navstrat_sim.simulator import ROBOT_RADIUS, Simulator, SimulatorError
from navstrat_sim.world import Box, WorldError, load_world, parse_world

from .geometry import inside_any

# An 8 x 8 bitmap, one byte per row, MSB = column 0: a corner pixel, a run, a block.
ROWS = [0b10000000, 0b00000000, 0b00111100, 0b00111100, 0b00000000, 0b00000000, 0b00000011, 0b00000000]


def pbm(width=8, height=8, rows=ROWS, header=None):
    head = header if header is not None else f'P4\n{width} {height}\n'.encode()
    return head + bytes(rows)


# --------------------------------------------------------------------------- PBM reader


def test_reads_bits_msb_first_one_is_an_obstacle():
    image = parse_pbm(pbm(), 'm.pbm')
    assert (image.width, image.height) == (8, 8)
    assert image.pixels[0].tolist() == [True] + [False] * 7
    assert image.pixels[2].tolist() == [False, False, True, True, True, True, False, False]
    assert image.pixels[6, 6] and image.pixels[6, 7] and not image.pixels[6, 5]
    assert image.pixels.sum() == 1 + 4 + 4 + 2


@pytest.mark.parametrize('header', [
    b'P4\n# made by hand\n8 8\n',
    b'P4 # a comment after the magic\n8 8\n',
    b'P4\n#one\n# two\n8\n8\n',
    b'P4 8 8 ',
])
def test_comment_lines_and_whitespace_in_the_header(header):
    assert (parse_pbm(pbm(header=header), 'm.pbm').pixels == parse_pbm(pbm(), 'm.pbm').pixels).all()


def test_a_raster_byte_that_looks_like_whitespace_or_a_comment_is_data():
    rows = [ord('#'), ord(' '), ord('\n'), 0, 0, 0, 0, 0]
    image = parse_pbm(pbm(rows=rows), 'm.pbm')
    assert image.pixels[0].tolist() == [bool(int(b)) for b in f'{ord("#"):08b}']


BAD_PBMS = {
    'ascii pbm': (b'P1\n8 8\n' + b'0 ' * 64, 'not a binary PBM'),
    'greymap': (b'P5\n8 8\n255\n' + bytes(64), "starts with b'P5', expected b'P4'"),
    'not an image': (b'hello world', 'not a binary PBM'),
    'empty': (b'', 'not a binary PBM'),
    'not square': (pbm(16, 8, rows=[0] * 16), 'must be square (fastsim maps are), got 16 x 8'),
    'width not a multiple of 8': (pbm(12, 12, rows=[0] * 24), 'width (12 pixels) must be a multiple of 8'),
    'truncated': (pbm(rows=ROWS[:5]), 'truncated PBM: 5 of 8 data bytes'),
    'no size': (b'P4\n', 'malformed PBM header: expected the width'),
    'no height': (b'P4\n8 x', 'malformed PBM header: expected the height'),
    'zero size': (b'P4\n0 0\n', 'must be square'),
}


@pytest.mark.parametrize('name', sorted(BAD_PBMS))
def test_bad_pbm_is_one_clear_error(tmp_path, name):
    data, expected = BAD_PBMS[name]
    path = tmp_path / 'map.pbm'
    path.write_bytes(data)
    with pytest.raises(WorldError) as info:
        read_pbm(path)
    assert expected in str(info.value) and str(info.value).startswith(str(path))
    assert '\n' not in str(info.value)


def test_written_pbm_reads_back():
    pixels = np.random.default_rng(1).random((16, 16)) < 0.3
    assert (parse_pbm(pbm_bytes(pixels, 'a comment'), 'x').pixels == pixels).all()


# --------------------------------------------------------------------------- box merging


def coverage(boxes, width, scale=1.0):
    count = np.zeros((width, width), int)
    for b in boxes:
        i0, j0, i1, j1 = (round(v / scale) for v in (b.xmin, b.ymin, b.xmax, b.ymax))
        assert (i0 * scale, j0 * scale, i1 * scale, j1 * scale) == pytest.approx((b.xmin, b.ymin, b.xmax, b.ymax))
        count[j0:j1, i0:i1] += 1
    return count


@pytest.mark.parametrize('seed', range(6))
def test_boxes_cover_exactly_the_obstacle_pixels_of_random_bitmaps(seed):
    rng = np.random.default_rng(seed)
    width = int(rng.choice([8, 16, 40, 64]))
    density = (0.05, 0.3, 0.5, 0.7, 0.95, 0.5)[seed]
    pixels = rng.random((width, width)) < density
    if seed == 5:  # blocky: runs that repeat over rows
        pixels = np.kron(rng.random((width // 8, width // 8)) < 0.5, np.ones((8, 8), bool))
    image = parse_pbm(pbm_bytes(pixels), 'random')
    boxes = bitmap_boxes(image, 1.0)
    count = coverage(boxes, width)
    assert (count[pixels] == 1).all()  # every obstacle pixel, once
    assert (count[~pixels] == 0).all()  # no free pixel
    assert len(boxes) <= pixels.sum()


def test_merging_makes_few_boxes_and_keeps_rows_unflipped():
    image = parse_pbm(pbm(), 'm.pbm')
    assert bitmap_boxes(image, 1.0) == [Box(0, 0, 1, 1), Box(2, 2, 6, 4), Box(6, 6, 8, 7)]
    assert bitmap_boxes(image, 2.5)[1] == Box(5, 5, 15, 10)  # scale size / width
    full = parse_pbm(pbm_bytes(np.ones((16, 16), bool)), 'full')
    assert bitmap_boxes(full, 1.0) == [Box(0, 0, 16, 16)]
    checker = parse_pbm(pbm_bytes(np.indices((8, 8)).sum(axis=0) % 2 == 0), 'checker')
    assert len(bitmap_boxes(checker, 1.0)) == 32


# --------------------------------------------------------------------------- the settings XML


def write_map(folder, name='map.pbm', size=8):
    """A bordered square bitmap (1-pixel border, a block in the middle)."""
    pixels = np.zeros((size, size), bool)
    pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = True
    pixels[size // 2 - 1:size // 2 + 1, size // 2 - 1:size // 2 + 1] = True
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pbm_bytes(pixels))
    return path


SENSORS = '<laser_scanner angle_min="-100" angle_max="100" angle_inc="1" range="3000"/>\n<radar color="0" slices="8"/>'


def write_xml(path, map_name='map.pbm', size=400, robot='x="100" y="60" theta="90" diameter="10"',
              goal='x="300" y="300" diameter="20" color="0"', extra=SENSORS):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'<?xml version="1.0"?>\n<fastsim>\n<display enable="true"/>\n<map name="{map_name}" size="{size}"/>\n'
                    f'<robot {robot}/>\n<goal {goal}/>\n{extra}\n</fastsim>\n')
    return path


def test_xml_attributes_as_libfastsim_reads_them(tmp_path):
    write_map(tmp_path, size=16)
    world = load_world(write_xml(tmp_path / 'w.xml'))
    assert (world.width, world.height) == (400, 400)  # <map size>
    assert world.start == (100, 60) and world.goal == (300, 300)
    assert world.start_theta == pytest.approx(math.pi / 2)  # degrees
    assert world.goal_radius == 30  # the goal's diameter is only drawn
    assert world.warnings == ()
    assert Box(0, 0, 400, 25) in world.walls  # the top row of pixels, 25 units each, y in [0, 25): not flipped
    with Simulator(world) as sim:
        assert tuple(sim.pose) == pytest.approx((100, 60, math.pi / 2))
        assert sim.laser()[190] == pytest.approx(100 - 25)  # +90 deg from heading +y: the left border's inner face
        assert sim.laser()[10] == pytest.approx(375 - 100)  # -90 deg: the right border's


def test_the_robots_diameter_is_its_radius_for_libfastsim(tmp_path, caplog):
    write_map(tmp_path, size=16)
    with caplog.at_level(logging.WARNING, logger='navstrat_sim.world'):
        world = load_world(write_xml(tmp_path / 'w.xml', robot='x="100" y="60" theta="0" diameter="30"'))
    assert len(world.warnings) == 1
    assert 'diameter="30"' in world.warnings[0] and 'robot radius' in world.warnings[0]
    assert f'ours is {ROBOT_RADIUS:g}' in world.warnings[0]
    assert caplog.messages == list(world.warnings)  # logged too, for callers that print nothing


def test_a_world_loaded_once_per_seed_logs_its_warnings_once(tmp_path, caplog):
    write_map(tmp_path, size=16)
    xml = write_xml(tmp_path / 'w.xml', robot='x="100" y="60" theta="0" diameter="30"')
    with caplog.at_level(logging.WARNING, logger='navstrat_sim.world'):
        worlds = [load_world(xml) for _seed in range(3)]
    assert all(len(world.warnings) == 1 for world in worlds)  # each world still says it
    assert caplog.messages == list(worlds[0].warnings)  # the log once


SENSOR_MISMATCHES = {
    'angle_min': ('<laser_scanner angle_min="-90" angle_max="110" angle_inc="1" range="3000"/><radar slices="8" color="0"/>',
                  ['angle_min is -90']),
    'range': ('<laser_scanner angle_min="-100" angle_max="100" angle_inc="1" range="100"/><radar slices="8" color="0"/>',
              ['range is 100']),
    'beams': ('<laser_scanner angle_min="-100" angle_max="99" angle_inc="1" range="3000"/><radar slices="8" color="0"/>',
              ['beams is 199']),  # libfastsim's float loop: -100 to 99 every 1 deg is 199 beams
    'increment': ('<laser_scanner angle_min="-100" angle_max="100" angle_inc="2" range="3000"/><radar slices="8" color="0"/>',
                  ['angle_inc is 2', 'beams is 100']),
    'radar': ('<laser_scanner angle_min="-100" angle_max="100" angle_inc="1" range="3000"/><radar slices="4" color="0"/>',
              ['<radar> slices is 4']),
    'nothing': ('', ['no <laser_scanner>', 'no <radar>']),
    'single lasers': (SENSORS + '<laser range="100" angle="45"/><laser range="100" angle="-45"/>',
                      ['2 single <laser> element(s) are not simulated']),
    'other elements': (SENSORS + '<light_sensor angle="100" color="0" angular_range="50"/>',
                       ['<light_sensor> is not simulated']),
    'scanner without range': ('<laser_scanner angle_min="-100" angle_max="100" angle_inc="1"/><radar slices="8" color="0"/>',
                              ['<laser_scanner> has no range attribute']),
}


@pytest.mark.parametrize('attributes, beams', [
    ((-100, 100, 1), 200),  # the original practical's entonnoir.xml: our 200 beams, no warning
    ((-100, 99, 1), 199), ((-100, 99.5, 1), 200), ((-100, 101, 1), 201), ((-100, 100, 2), 100), ((0, 0, 1), 1),
    ((10, 0, 1), 0), ((-100, 100, 0), 0),
])
def test_beams_are_counted_as_libfastsims_single_precision_loop_counts_them(attributes, beams):
    from navstrat_sim.world.fastsim_xml import libfastsim_beams

    assert libfastsim_beams(*attributes) == beams


@pytest.mark.parametrize('name', sorted(SENSOR_MISMATCHES))
def test_sensor_mismatches_are_warnings_naming_them(tmp_path, name):
    extra, expected = SENSOR_MISMATCHES[name]
    write_map(tmp_path, size=16)
    world = load_world(write_xml(tmp_path / 'w.xml', extra=extra))
    assert len(world.warnings) == len(expected)
    for warning, text in zip(world.warnings, expected):
        assert text in warning and warning.startswith(str(tmp_path / 'w.xml'))


def test_map_path_resolution(tmp_path):
    # beside the XML
    write_map(tmp_path / 'a', size=16)
    assert load_world(write_xml(tmp_path / 'a' / 'w.xml')).walls
    # a name with a folder, as the practical's worlds/entonnoir2.pbm: relative to the XML's parent folder
    write_map(tmp_path / 'pkg' / 'worlds', 'e.pbm', size=16)
    world = load_world(write_xml(tmp_path / 'pkg' / 'worlds' / 'w.xml', map_name='worlds/e.pbm'))
    assert len(world.walls) == len(load_world(tmp_path / 'a' / 'w.xml').walls)
    # ... and relative to the XML's own folder first
    write_map(tmp_path / 'b' / 'sub', size=16)
    assert load_world(write_xml(tmp_path / 'b' / 'w.xml', map_name='sub/map.pbm')).walls
    # an absolute name
    assert load_world(write_xml(tmp_path / 'c' / 'w.xml', map_name=str(tmp_path / 'a' / 'map.pbm'))).walls


def test_a_missing_map_names_it_and_where_it_was_looked_for(tmp_path):
    path = write_xml(tmp_path / 'worlds' / 'w.xml', map_name='worlds/nope.pbm')
    with pytest.raises(WorldError) as info:
        load_world(path)
    message = str(info.value)
    assert message.startswith(f'{path}: the map \'worlds/nope.pbm\' named by <map> does not exist')
    assert str(tmp_path / 'worlds' / 'worlds' / 'nope.pbm') in message and str(tmp_path / 'worlds' / 'nope.pbm') in message


BAD_XMLS = {
    'not xml': ('<fastsim><map', 'not valid XML'),
    'wrong root': ('<world/>', 'not a fastsim settings file (root element <world>'),
    'no map': ('<fastsim><robot x="1" y="1"/><goal x="1" y="1"/></fastsim>', 'no <map> element'),
    'no goal': ('<fastsim><map name="map.pbm" size="100"/><robot x="50" y="30"/></fastsim>', 'no <goal> element'),
    'map without size': ('<fastsim><map name="map.pbm"/><robot x="1" y="1"/><goal x="1" y="1"/></fastsim>',
                         '<map> has no size attribute'),
    'map without name': ('<fastsim><map size="100"/><robot x="1" y="1"/><goal x="1" y="1"/></fastsim>',
                         '<map> has no name attribute'),
    'non-numeric': ('<fastsim><map name="map.pbm" size="100"/><robot x="fifty" y="30"/><goal x="1" y="1"/></fastsim>',
                    '<robot x="fifty">: expected a finite number'),
    'goal outside': ('<fastsim><map name="map.pbm" size="100"/><robot x="50" y="30"/><goal x="150" y="1"/></fastsim>',
                     'goal (150, 1) is outside the 100 x 100 field'),
    'start on an obstacle': ('<fastsim><map name="map.pbm" size="100"/><robot x="3" y="50"/><goal x="50" y="50"/></fastsim>',
                             'no free cell at the start pose (3, 50): pixel column 0, row 4 is an obstacle'),
}


@pytest.mark.parametrize('name', sorted(BAD_XMLS))
def test_bad_xml_is_one_clear_error(tmp_path, name):
    text, expected = BAD_XMLS[name]
    write_map(tmp_path)
    path = tmp_path / 'w.xml'
    path.write_text(text)
    with pytest.raises(WorldError) as info:
        load_world(path)
    assert expected in str(info.value) and str(info.value).startswith(str(path))
    assert '\n' not in str(info.value)


def test_a_start_whose_disc_touches_an_obstacle_is_refused_by_the_simulator(tmp_path):
    write_map(tmp_path, size=16)
    world = load_world(write_xml(tmp_path / 'w.xml', robot='x="30" y="60"'))  # 5 units from the 25-unit border
    with pytest.raises(SimulatorError, match='start pose \\(30, 60\\) is outside the field or overlaps a wall'):
        Simulator(world)


def test_the_robot_pose_is_the_first_trials_and_a_sidecar_gives_the_later_trials_start(tmp_path):
    write_map(tmp_path, size=16)
    xml = write_xml(tmp_path / 'w.xml')
    assert load_world(xml).later_start is None  # no sidecar: the later trials start at <robot> too
    (tmp_path / 'w.yaml').write_text('start: {x: 200, y: 150}\n')
    world = load_world(xml)
    assert world.start == (100, 60) and world.later_start == (200, 150)


@pytest.mark.parametrize(('text', 'expected'), [
    ('goal: {x: 1, y: 1}\nstart: {x: 200, y: 150}\n', "unknown entry 'goal' (the sidecar of w.xml takes only start"),
    ('start: {x: 200}\n', 'start: missing y'),
    ('[1, 2]\n', 'expected a mapping with start'),
    ('start: {x: 10, y: 150}\n', 'no free cell at the start pose (10, 150)'),  # on the left border's pixels
    ('start: {x: 450, y: 150}\n', 'later start (450, 150) is outside the 400 x 400 field'),
])
def test_a_bad_sidecar_is_one_clear_error_naming_it(tmp_path, text, expected):
    write_map(tmp_path, size=16)
    xml = write_xml(tmp_path / 'w.xml')
    (tmp_path / 'w.yaml').write_text(text)
    with pytest.raises(WorldError) as info:
        load_world(xml)
    assert expected in str(info.value) and '\n' not in str(info.value)
    assert str(info.value).startswith((str(tmp_path / 'w.yaml'), str(xml)))


# --------------------------------------------------------------------------- bare PBM, YAML with a map


def test_a_bare_pbm_takes_goal_and_start_from_the_yaml_beside_it(tmp_path):
    write_map(tmp_path, size=16)
    (tmp_path / 'map.yaml').write_text('map: {size: 160}\ngoal: {x: 120, y: 120}\nstart: {x: 30, y: 40}\n')
    world = load_world(tmp_path / 'map.pbm')
    assert world.name == 'map' and (world.width, world.start, world.goal) == (160, (30, 40), (120, 120))
    assert Box(0, 0, 160, 10) in world.walls
    # the same YAML is a world on its own once it names its map
    (tmp_path / 'own.yaml').write_text('map: {name: map.pbm, size: 160}\ngoal: {x: 120, y: 120}\nstart: {x: 30, y: 40}\n'
                                       'walls: [{box: [100, 20, 110, 30]}]\n')
    own = load_world(tmp_path / 'own.yaml')
    assert own.walls == (*world.walls, Box(100, 20, 110, 30))


def test_every_world_format_reloads_from_its_source(tmp_path):
    """The gating node loads the world the simulator says it runs (its ``source``): a bare PBM's is the bitmap, not
    the YAML beside it, which names no map."""
    write_map(tmp_path, size=16)
    (tmp_path / 'map.yaml').write_text('map: {size: 160}\ngoal: {x: 120, y: 120}\nstart: {x: 30, y: 40}\n')
    (tmp_path / 'own.yaml').write_text('map: {name: map.pbm, size: 160}\ngoal: {x: 120, y: 120}\nstart: {x: 30, y: 40}\n')
    for given in (tmp_path / 'map.pbm', tmp_path / 'own.yaml', write_xml(tmp_path / 'w.xml'), None):
        world = load_world(given)
        assert load_world(world.source) == world, given


def test_a_bare_pbm_without_its_yaml_says_what_to_write(tmp_path):
    path = write_map(tmp_path)
    with pytest.raises(WorldError, match='a bare PBM needs its goal and start: write map.yaml beside it'):
        load_world(path)


def test_a_bare_pbm_with_goal_and_start_passed_by_the_caller(tmp_path):
    from navstrat_sim.world.yaml_format import load_pbm_world

    world = load_pbm_world(write_map(tmp_path, size=16), goal=(12, 12), start=(3, 3))
    assert (world.width, world.goal, world.start) == (16, (12, 12), (3, 3))  # 1 unit per pixel by default
    with pytest.raises(WorldError, match='no free cell at the start pose'):
        load_pbm_world(tmp_path / 'map.pbm', goal=(12, 12), start=(0.5, 3))


def test_unknown_world_suffix(tmp_path):
    path = tmp_path / 'w.json'
    path.write_text('{}')
    with pytest.raises(WorldError, match=r"unknown format '.json' \(expected .yaml, .yml, .xml, .pbm\)"):
        load_world(path)


# --------------------------------------------------------------------------- export then import


@pytest.mark.parametrize('name', ['entonnoir', 'entonnoir_flat'])
def test_export_then_import_keeps_the_free_space(tmp_path, name, capsys):
    original = load_world(name)
    assert export_main([name, str(tmp_path / 'out' / 'e.xml')]) == 0
    assert 'wrote' in capsys.readouterr().out
    back = load_world(tmp_path / 'out' / 'e.xml')
    assert back.warnings == ()
    assert (back.width, back.height, back.start, back.goal, back.goal_radius) == (
        original.width, original.height, original.start, original.goal, original.goal_radius)
    assert read_pbm(tmp_path / 'out' / 'e.pbm').width == 600  # 1 unit per pixel
    assert 100 < len(back.walls) < 600  # hundreds of boxes, not one per pixel
    centres = np.arange(600) + 0.5  # every pixel's centre
    free_back, free_original = ~inside_any(back.walls, centres, centres), ~inside_any(original.walls, centres, centres)
    np.testing.assert_array_equal(free_back, free_original)
    assert 0.8 < free_original.mean() < 0.99
    with Simulator(back) as sim:  # the start is free, and a step out of it works
        assert sim.step(1.0, 1.0).moved


def test_exported_world_reads_back_the_same_after_a_second_export(tmp_path):
    assert export_main(['entonnoir', str(tmp_path / 'a.xml')]) == 0
    assert export_main([str(tmp_path / 'a.xml'), str(tmp_path / 'b.xml')]) == 0
    assert (tmp_path / 'a.pbm').read_bytes().split(b'\n', 2)[2] == (tmp_path / 'b.pbm').read_bytes().split(b'\n', 2)[2]


@pytest.mark.parametrize(('args', 'expected'), [
    (['nope.yaml', 'out.xml'], 'cannot read world file nope.yaml'),
    (['entonnoir', 'out.pbm'], 'the output must be a .xml file'),
    (['entonnoir', 'out.xml', '--pixels', '100'], 'must be a positive multiple of 8'),
])
def test_export_errors_are_one_line_and_write_nothing(tmp_path, monkeypatch, capsys, args, expected):
    monkeypatch.chdir(tmp_path)
    assert export_main(args) == 1
    err = capsys.readouterr().err
    assert err.startswith('export_world: ') and expected in err and err.count('\n') == 1
    assert list(tmp_path.iterdir()) == []


def test_export_refuses_a_field_that_is_not_square(tmp_path):
    world = parse_world({'field': {'width': 200, 'height': 100}, 'walls': [], 'goal': {'x': 1, 'y': 1},
                         'start': {'x': 50, 'y': 50}}, 'rect.yaml')
    from navstrat_sim.world.fastsim_xml import export_fastsim

    with pytest.raises(WorldError, match='fastsim maps are square, this field is 200 x 100'):
        export_fastsim(world, tmp_path / 'r.xml')
    assert list(tmp_path.iterdir()) == []


def test_contacts_and_laser_in_an_exported_world_match_the_independent_geometry(tmp_path):
    """Hundreds of boxes: every one of them takes part in the contacts and the rays."""
    from .geometry import box_laser, box_penetration, boxes_array, disc_penetration, laser_by_hand

    assert export_main(['entonnoir', str(tmp_path / 'e.xml')]) == 0
    world = load_world(tmp_path / 'e.xml')
    assert len(world.walls) > 200
    boxes = boxes_array(world.walls)
    rng = np.random.default_rng(7)
    with Simulator(world) as sim:
        # every box takes part: a disc centred on it overlaps
        for box in world.walls:
            cx, cy = (box.xmin + box.xmax) / 2, (box.ymin + box.ymax) / 2
            if sim.in_field(cx, cy):
                assert not sim.pose_is_free(cx, cy), box
        checked = 0
        while checked < 1000:
            x, y = rng.uniform(10, 590, 2)
            depth = box_penetration(boxes, x, y, ROBOT_RADIUS)
            if box_penetration(boxes, x, y, ROBOT_RADIUS + 1e-6) > 0 and box_penetration(boxes, x, y, ROBOT_RADIUS - 1e-6) == 0:
                continue  # touching: either answer is right
            assert sim.pose_is_free(x, y) is (depth == 0), (x, y, depth)
            checked += 1
        assert box_penetration(boxes, 300, 296, ROBOT_RADIUS) == disc_penetration(world, 300, 296, ROBOT_RADIUS) > 0
        for k in range(20):
            while not sim.teleport(*rng.uniform(10, 590, 2), rng.uniform(-math.pi, math.pi)):
                pass
            expected, ranges = box_laser(boxes, *sim.pose), sim.laser()
            # Bullet lets a ray that grazes a corner within ~1e-4 of the face's size hit it (or slip by):
            # any difference must be such a graze, i.e. the nearer of the two hits lies on a box corner.
            for beam in np.flatnonzero(np.abs(ranges - expected) > 1e-3):
                angle = sim.pose.theta + math.radians(beam - 100)
                reach = min(ranges[beam], expected[beam])
                hx, hy = sim.pose.x + reach * math.cos(angle), sim.pose.y + reach * math.sin(angle)
                corner = ((boxes[:, [0, 2]] - hx) ** 2)[:, :, None] + ((boxes[:, [1, 3]] - hy) ** 2)[:, None, :]
                assert math.sqrt(corner.min()) < 0.02, (sim.pose, beam, ranges[beam], expected[beam])
            assert np.mean(np.abs(ranges - expected) <= 1e-3) > 0.97
            if k == 0:  # the vectorised caster agrees with the plain one
                np.testing.assert_allclose(expected, laser_by_hand(world, *sim.pose), atol=1e-9)
