"""The launch files: generated from the run defaults, and the shared file passes every run setting to the node."""

from __future__ import annotations

import importlib.util
import re
import shlex
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from navigation_strategies.core.contract import GATING_TYPES, OUTPUT_DIR, RUN_DEFAULTS
from navigation_strategies.nodes.conversions import RUN_PARAMS

REPO = Path(__file__).resolve().parents[2]
LAUNCH_DIR = REPO / 'catkin_ws/src/navigation_strategies/launch'


def _generator():
    spec = importlib.util.spec_from_file_location('generate_launch_files', REPO / 'tools/generate_launch_files.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_committed_launch_files_are_the_generated_ones():
    assert _generator().main(['--check']) == 0


@pytest.mark.parametrize('gating_type', GATING_TYPES)
def test_every_gating_launch_file_defaults_to_the_run_defaults(gating_type):
    root = ET.parse(LAUNCH_DIR / f'{gating_type}.launch').getroot()
    defaults = {arg.get('name'): arg.get('default') for arg in root.findall('arg')}
    for name, kind in RUN_PARAMS.items():
        if name == 'gating_type':
            continue
        assert kind(defaults[name]) == getattr(RUN_DEFAULTS, name), name
    assert float(defaults['real_time_factor']) == RUN_DEFAULTS.real_time_factor
    include = root.find('include')
    assert include.get('pass_all_args') == 'true'
    passed = {a.get('name'): a.get('value') for a in include.findall('arg')}
    assert passed == {'gating_type': gating_type}


def test_the_shared_file_takes_every_argument_and_passes_each_run_setting_to_the_gating_node():
    root = ET.parse(LAUNCH_DIR / 'navstrat.launch.xml').getroot()
    declared = {arg.get('name') for arg in root.findall('arg')}
    assert all(arg.get('default') is None for arg in root.findall('arg'))  # defaults live in the generated files
    assert declared == {a.name for a in _generator().LAUNCH_ARGS} | {'gating_type'}
    gating = next(n for n in root.iter('node') if n.get('type') == 'strategy_gating')
    params = {p.get('name'): p.get('value') for p in gating.findall('param')}
    for name in RUN_PARAMS:
        assert params.get(name) == f'$(arg {name})', name
    # The launch check comes before everything else and is given every argument's value.
    first = next(e for e in root if e.tag != 'arg')
    assert first.tag == 'param' and first.get('name') == 'launch_check'
    # (the script itself, not through rosrun: its shell and two catkin_find runs cost each launch ~0.3 s before
    # anything starts)
    command = re.sub(r'\$\(find (\w+)\)', r'<\1>', re.sub(r'\$\(arg (\w+)\)', r'<\1>', first.get('command')))
    words = shlex.split(command)  # as roslaunch substitutes, then splits
    assert words[:2] == ['<navigation_strategies>/scripts/launch_check', '<gating_type>.launch']
    assert (LAUNCH_DIR.parent / 'scripts' / 'launch_check').is_file()
    assert words[2:] == [f'{a.name}:=<{a.name}>' for a in _generator().LAUNCH_ARGS]


@pytest.mark.parametrize('name', ['world', 'output_dir'])
def test_every_launch_file_that_defaults_a_world_or_output_dir_takes_it_from_the_generator(name):
    """One default world and one output directory: a launch file that types another one (or that the generator does
    not keep in step) fails here."""
    generator = _generator()
    expected = {'world': generator.WORLD_DEFAULT, 'output_dir': OUTPUT_DIR}[name]  # (relative: the nodes take it
    # from where roslaunch was started)
    kept = set(generator.expected_files())
    found = []
    for path in sorted((REPO / 'catkin_ws/src').glob('*/launch/*.launch*')):
        for arg in ET.parse(path).getroot().iter('arg'):
            if arg.get('name') == name and arg.get('default') is not None:
                found.append(path.name)
                assert arg.get('default') == expected, path
                assert path in kept, f'{path} is not written by tools/generate_launch_files.py'
    assert len(found) >= len(GATING_TYPES), found


def test_the_generator_rewrites_a_hand_written_world_default():
    generator = _generator()
    planted = '<launch>\n  <arg name="world" default="$(find navstrat_sim)/worlds/other.yaml"/>  <!-- x -->\n</launch>\n'
    assert generator.with_world_default(planted) == planted.replace('$(find navstrat_sim)/worlds/other.yaml',
                                                                    generator.WORLD_DEFAULT)
