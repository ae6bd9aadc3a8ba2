"""Faults: a strategy node dying mid-run (respawned, the trial marked), the simulator dying (the run ends with its
completed trials and a closed bag), an output directory that cannot take the results (refused before the run)."""

from __future__ import annotations

import csv
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from navigation_strategies.io import output_dir
from navigation_strategies.io.output_dir import OutputDirError, prepare_output_dir

from ..conftest import _descendants
from .test_launch import outputs, wait_for


def node_pid(launch, name: str) -> int | None:
    """The PID of the node started as ``__name:=<name>`` under this roslaunch (None if there is none)."""
    for pid in _descendants(launch.proc.pid):
        try:
            args = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        if f'__name:={name}'.encode() in args:
            return pid
    return None


def trial_details(results: Path) -> list[dict]:
    (path,) = results.glob('*_TrialDetails_*.csv')
    with path.open(newline='') as f:
        return list(csv.DictReader(f))


def read_only_dir(tmp_path: Path) -> Path:
    """A directory nobody can write into (root ignores modes: then a directory of the kernel's sysfs)."""
    directory = tmp_path / 'read-only'
    directory.mkdir(exist_ok=True)
    directory.chmod(0o555)
    if os.geteuid() == 0:
        return Path('/sys/fs')
    return directory


@pytest.mark.ros
def test_killed_wall_follower_comes_back_and_marks_the_trials_it_missed(roslaunch, tmp_path):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'nb_trials:=10', 'real_time_factor:=20',
                       'max_trial_duration:=20', 'record:=false', f'output_dir:={results}', 'seed:=2')
    assert wait_for(launch, r'trial 2/10', 240), launch.log()
    first = node_pid(launch, 'wall_follower')
    os.kill(first, signal.SIGKILL)
    killed_during = max(int(n) for n in re.findall(r'trial (\d+)/10 ', launch.log())) + 1  # the trial in progress
    deadline = time.monotonic() + 60
    while (again := node_pid(launch, 'wall_follower')) in (None, first) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert again not in (None, first), 'wall_follower was not respawned'
    assert launch.wait(300) == 0, launch.log()
    log = launch.log()
    assert 'the wall follower (channel0) has been silent for more than 0.5 s of sim time' in log
    marked = [int(row['Trial']) for row in trial_details(results) if row['Channel gap'] == '1']
    assert marked, 'no trial marked'
    assert marked == list(range(marked[0], marked[-1] + 1))  # the trials during the silence, one block
    assert marked[0] <= killed_during <= marked[-1] + 1
    assert marked[-1] <= 8  # later trials are normal: the channel is back
    assert f'10/10 trials, {len(marked)} with a silent strategy channel' in log


@pytest.mark.ros
def test_simulator_death_ends_the_run_with_the_completed_trials_and_a_closed_bag(roslaunch, tmp_path):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'nb_trials:=50', 'real_time_factor:=20',
                       'max_trial_duration:=20', f'output_dir:={results}')
    assert wait_for(launch, r'trial 2/50', 240), launch.log()
    os.kill(node_pid(launch, 'simu_fastsim'), signal.SIGKILL)
    killed = time.monotonic()
    assert launch.wait(30) is not None, 'roslaunch went on without the simulator'
    ended_after = time.monotonic() - killed
    found = outputs(results)
    assert found['bag'].name.endswith('.bag'), 'bag left active'
    trials = found['Trials'].read_text().splitlines()[1:]
    assert 2 <= len(trials) < 50
    assert len(trial_details(results)) == len(trials)
    assert ended_after < 20, f'the run took {ended_after:.1f} s to end'


@pytest.mark.ros
def test_unwritable_output_dir_stops_the_gating_node_before_the_run(roscore, tmp_path):
    for directory, words in ((read_only_dir(tmp_path), 'cannot write in the output directory'),
                             (read_only_dir(tmp_path) / 'results', 'cannot create the output directory')):
        started = time.monotonic()
        result = roscore.run('rosrun', 'navigation_strategies', 'strategy_gating', f'_output_dir:={directory}',
                             '_sim_timeout:=30', timeout=60)
        assert result.returncode == 1
        assert f'strategy_gating: {words} {directory}' in result.stderr
        assert 'Traceback' not in result.stderr
        assert time.monotonic() - started < 25  # refused at start, not after waiting for a simulator


def run_experiment(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'navigation_strategies.cli.experiment', *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_unwritable_output_dir_stops_the_clis_before_the_run(tmp_path):
    directory = read_only_dir(tmp_path)
    for args in (['--trials', '1'], ['sweep', '--trials', '1', '--seeds', '1']):
        done = run_experiment(*args, '--out', str(directory), cwd=tmp_path)
        assert done.returncode == 1
        assert f'cannot write in the output directory {directory}' in done.stderr
        assert 'Traceback' not in done.stderr and 'trials' not in done.stdout


def test_a_nearly_full_disk_is_refused_with_a_clear_message(tmp_path, monkeypatch, capsys):
    from navigation_strategies.cli import experiment  # noqa: PLC0415

    monkeypatch.setattr(output_dir, 'free_bytes', lambda path: 5 * 2**20)
    with pytest.raises(OutputDirError, match=r'is \(nearly\) full: 5 MB free, a run needs at least 100 MB'):
        prepare_output_dir(tmp_path / 'out')
    assert experiment.experiment_main(['--trials', '1', '--out', str(tmp_path / 'cli')]) == 1
    assert 'experiment: the disk of the output directory' in capsys.readouterr().err
    assert list((tmp_path / 'cli').iterdir()) == []  # nothing written, not even the probe


def test_a_writable_dir_with_room_is_accepted_and_left_empty(tmp_path):
    assert prepare_output_dir(tmp_path / 'a' / 'b') == tmp_path / 'a' / 'b'
    assert list((tmp_path / 'a' / 'b').iterdir()) == []
