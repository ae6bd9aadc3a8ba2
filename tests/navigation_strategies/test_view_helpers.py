"""open_rviz and play_bag: why RViz cannot open, why a bag cannot be replayed (one clear line each)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from navigation_strategies.nodes.bag_player import bag_problem
from navigation_strategies.nodes.rviz_launcher import default_config, display_problem

from navigation_strategies.core.records import RunInfo

from .run_bags import trial_records, write_run_bag


def test_display_problems_name_what_is_missing():
    assert display_problem(None) == 'no display ($DISPLAY is not set)'
    assert display_problem('') == 'no display ($DISPLAY is not set)'
    assert display_problem('nonsense') == "$DISPLAY='nonsense' is not a display name"
    free = next(n for n in range(300, 400) if not Path(f'/tmp/.X11-unix/X{n}').exists())
    assert display_problem(f':{free}') == f'no X server answers on display :{free}'
    assert display_problem(f':{free}.0') == f'no X server answers on display :{free}.0'


def test_the_shipped_view_file_is_found():
    config = default_config()
    assert config.name == 'navstrat.rviz' and config.is_file()
    assert 'Fixed Frame: odom' in config.read_text() and 'rviz/TopDownOrtho' in config.read_text()


def test_open_rviz_without_a_display_says_so_and_exits_0():
    env = {'PATH': '/usr/bin:/bin', 'PYTHONPATH': ':'.join(sys.path)}
    done = subprocess.run([sys.executable, '-c', 'from navigation_strategies.nodes.rviz_launcher import main; main()'],
                          env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert done.stderr == 'rviz: no display ($DISPLAY is not set): not opening RViz; the run goes on headless\n'


def test_bag_problems(tmp_path):
    assert bag_problem(tmp_path / 'missing.bag') == f'no such bag file: {tmp_path}/missing.bag'
    assert bag_problem(tmp_path) == f'{tmp_path} is a directory, not a bag file'
    text = tmp_path / 'notes.bag'
    text.write_text('hello\n')
    assert bag_problem(text) == f'{text} is not a ROS1 bag (it does not start with "#ROSBAG V2.0")'
    bag = tmp_path / 'run.bag'
    write_run_bag(bag, RunInfo('r', 'random', nb_trials=1), trial_records([1.0], [0]))
    assert bag_problem(bag) is None
