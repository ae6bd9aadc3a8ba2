"""Integration: timing:=lockstep makes the ROS graph repeat the headless lockstep runner byte for byte."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from navigation_strategies.io.run_assembly import analyse_bags

from tests.helpers import outputs

pytestmark = pytest.mark.ros

KINDS = ('Trials', 'Stats', 'Bumps', 'Q-values')
# Seed 7 with trials of at most 60 s: two goals (reset ticks), a timeout and 4 bump ticks in 110 s of sim time.
RUN = {'seed': '7', 'trials': '3', 'max_trial_duration': '60'}


@pytest.fixture(scope='module')
def headless_lockstep(tmp_path_factory):
    """The CSVs of ``experiment --timing lockstep`` for RUN, by kind."""
    out = tmp_path_factory.mktemp('headless')
    subprocess.run([sys.executable, '-m', 'navigation_strategies.cli.experiment', '--gating', 'qlearning',
                    '--seed', RUN['seed'], '--trials', RUN['trials'], '--max-trial-duration', RUN['max_trial_duration'],
                    '--timing', 'lockstep', '--out', str(out), '--quiet'], check=True, timeout=120)
    return {kind: path.read_bytes() for kind, path in outputs(out).items() if kind in KINDS}


@pytest.mark.parametrize('real_time_factor, record', [(10, 'false'), (50, 'true')])
def test_lockstep_graph_writes_the_headless_lockstep_csvs(roslaunch, tmp_path, headless_lockstep, real_time_factor,
                                                           record):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'timing:=lockstep', f'seed:={RUN["seed"]}',
                       f'nb_trials:={RUN["trials"]}', f'max_trial_duration:={RUN["max_trial_duration"]}',
                       f'real_time_factor:={real_time_factor}', f'record:={record}', f'output_dir:={results}')
    assert launch.wait(300) == 0, launch.log()
    assert 'Traceback' not in launch.log()
    found = outputs(results)
    assert set(headless_lockstep) == set(KINDS)
    for kind in KINDS:
        assert found[kind].read_bytes() == headless_lockstep[kind], kind
    if record == 'true':  # the bag says which timing the run had, and gives the same CSVs again
        (run,) = analyse_bags([found['bag']]).runs
        assert run.info.timing == 'lockstep' and len(run.trials) == 3
        analysed = outputs(Path(run.write_outputs(tmp_path / 'analysis')[0]).parent)
        for kind in KINDS:
            assert analysed[kind].read_bytes() == headless_lockstep[kind], kind


def test_ctrl_c_ends_a_lockstep_run_with_its_finished_trials_and_a_closed_bag(roslaunch, tmp_path):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'randomPersist.launch', 'timing:=lockstep', 'nb_trials:=50',
                       'max_trial_duration:=20', 'real_time_factor:=50', f'output_dir:={results}')
    assert launch.wait_for(r'trial 1/50', 240), launch.log()
    launch.interrupt()  # while every node waits on another: the waits end at shutdown
    assert launch.wait(60) is not None, 'roslaunch did not end on Ctrl-C'
    found = outputs(results)
    assert found['bag'].name.endswith('.bag'), 'bag left active'
    rows = found['Trials'].read_text().splitlines()
    assert 2 <= len(rows) < 51


def test_an_unknown_timing_stops_roslaunch_before_anything_starts(roslaunch, tmp_path):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'randomPersist.launch', 'timing:=bogus', f'output_dir:={results}')
    assert launch.wait(60) not in (None, 0)
    log = launch.log()
    assert "'timing:=bogus is not a timing model; valid: ros, lockstep'" in log, log
    assert 'process[' not in log  # no node was started
    assert not results.exists()


@pytest.mark.parametrize('package, node', [('navstrat_sim', 'simu_fastsim'),
                                           ('navigation_strategies', 'strategy_gating'),
                                           ('navigation_strategies', 'wall_follower')])
def test_an_unknown_timing_param_stops_each_node_with_one_line(roscore, tmp_path, package, node):
    result = roscore.run('rosrun', package, node, '_timing:=bogus', f'_output_dir:={tmp_path}/r', timeout=60)
    assert result.returncode == 2
    assert f"{node}: unknown timing model 'bogus'; valid: ros, lockstep" in result.stderr
    assert 'Traceback' not in result.stderr
    assert not (tmp_path / 'r').exists()
