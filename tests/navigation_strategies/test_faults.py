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
import xmlrpc.client
from pathlib import Path

import pytest

from navigation_strategies.core.contract import CHANNEL_TOPICS, ROSBAG_NODE, TRIAL_TOPIC
from navigation_strategies.io import output_dir
from navigation_strategies.io.output_dir import OutputDirError, prepare_output_dir

from tests.helpers import CALLER_ID, alive, descendants, outputs


def subscribed(launch, node: str, topic: str) -> bool:
    """Whether a node named ``node`` (in any namespace) subscribes to ``topic`` on the launch's master."""
    code, _, (_, subscribers, _) = launch.master().getSystemState(CALLER_ID)
    return code == 1 and any(name.rsplit('/', 1)[-1] == node for t, names in subscribers if t == topic for name in names)


def publishes(launch, pid: int, topic: str) -> bool:
    """Whether the node of process ``pid`` (not a dead one of the same name, still registered) publishes ``topic``."""
    code, _, (publishers, _, _) = launch.master().getSystemState(CALLER_ID)
    for name in (n for t, names in publishers if t == topic for n in names):
        code, _, uri = launch.master().lookupNode(CALLER_ID, name)
        try:
            if code == 1 and xmlrpc.client.ServerProxy(uri).getPid(CALLER_ID)[2] == pid:
                return True
        except OSError:  # the dead one: nothing listens at its address any more
            continue
    return False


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
    # Once the gating has noticed the silence, the simulator is paused until the respawned node is up: the respawn
    # (1 s delay, then the node's start-up: 40-60 s of sim time at factor 20) costs the run no sim time.
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'nb_trials:=6', 'real_time_factor:=20',
                       'max_trial_duration:=20', 'record:=false', f'output_dir:={results}', 'seed:=2',
                       own_master=True)
    assert launch.wait_for(r'trial 2/6', 240), launch.log()
    first = launch.node_pid('wall_follower')
    done_before = max(int(n) for n in re.findall(r'trial (\d+)/6 ', launch.log()))
    os.kill(first, signal.SIGKILL)
    assert launch.wait_for(r'the wall follower \(channel0\) has been silent', 60), launch.log()
    with launch.paused('simu_fastsim'):
        deadline = time.monotonic() + 60
        while (again := launch.node_pid('wall_follower')) in (None, first) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert again not in (None, first), 'wall_follower was not respawned'
        while not publishes(launch, again, CHANNEL_TOPICS[0]):
            assert time.monotonic() < deadline, 'the respawned wall_follower does not publish its channel'
            time.sleep(0.2)
    assert launch.wait(300) == 0, launch.log()
    log = launch.log()
    silence = re.search(r'the wall follower \(channel0\) has been silent for more than 0\.5 s of sim time at '
                        r'[\d.]+ s: trial (\d+) is marked', log)
    assert silence, log
    marked = [int(row['Trial']) for row in trial_details(results) if row['Channel gap'] == '1']
    killed_during = int(silence[1])  # the trial in progress when the silence was noticed: after the kill
    assert killed_during > done_before and killed_during in marked, (done_before, killed_during, marked)
    # Later trials are normal: the channel is back. (Not necessarily every later one: on a very busy machine at
    # factor 20 a node held back 25 ms of wall time is also a silence of 0.5 s of sim time, and is marked.)
    assert any(n not in marked for n in range(killed_during + 1, 7)), marked
    assert f'6/6 trials, {len(marked)} with a silent strategy channel' in log


@pytest.mark.ros
def test_simulator_death_ends_the_run_with_the_completed_trials_and_a_closed_bag(roslaunch, tmp_path):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'nb_trials:=50', 'real_time_factor:=20',
                       'max_trial_duration:=20', f'output_dir:={results}', own_master=True)
    assert launch.wait_for(r'trial 2/50', 240), launch.log()
    os.kill(launch.node_pid('simu_fastsim'), signal.SIGKILL)
    # The simulator is a required node: roslaunch ends the run (the recorder closing the bag within its own limit).
    assert launch.wait(60) is not None, 'roslaunch went on without the simulator'
    assert re.search(r'REQUIRED process \[simu_fastsim[^\]]*\] has died', launch.log()), launch.log()
    found = outputs(results)
    assert found['bag'].name.endswith('.bag'), 'bag left active'
    trials = found['Trials'].read_text().splitlines()[1:]
    assert 2 <= len(trials) < 50
    assert len(trial_details(results)) == len(trials)


@pytest.mark.ros
def test_unwritable_output_dir_stops_the_gating_node_before_the_run(roscore, tmp_path):
    for directory, words in ((read_only_dir(tmp_path), 'cannot write in the output directory'),
                             (read_only_dir(tmp_path) / 'results', 'cannot create the output directory')):
        result = roscore.run('rosrun', 'navigation_strategies', 'strategy_gating', f'_output_dir:={directory}',
                             '_sim_timeout:=30', timeout=60)
        assert result.returncode == 1
        assert f'strategy_gating: {words} {directory}' in result.stderr
        assert 'Traceback' not in result.stderr
        assert 'no simulator answered' not in result.stderr  # refused at start, before waiting for a simulator


def run_cli(module: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', f'navigation_strategies.cli.{module}', *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_unwritable_output_dir_stops_the_clis_before_the_run(tmp_path):
    directory = read_only_dir(tmp_path)
    for module, args in (('experiment', ['--trials', '1']), ('sweep', ['--trials', '1', '--seeds', '1'])):
        done = run_cli(module, *args, '--out', str(directory), cwd=tmp_path)
        assert done.returncode == 1
        assert f'cannot write in the output directory {directory}' in done.stderr
        assert 'Traceback' not in done.stderr and 'trials' not in done.stdout


def test_a_nearly_full_disk_is_refused_with_a_clear_message(tmp_path, monkeypatch, capsys):
    from navigation_strategies.cli import experiment  # noqa: PLC0415

    monkeypatch.setattr(output_dir, 'free_bytes', lambda path: 5 * 2**20)
    with pytest.raises(OutputDirError, match=r'is \(nearly\) full: 5 MB free, a run needs at least 100 MB'):
        prepare_output_dir(tmp_path / 'out')
    assert experiment.main(['--trials', '1', '--out', str(tmp_path / 'cli')]) == 1
    assert 'experiment: the disk of the output directory' in capsys.readouterr().err
    assert not (tmp_path / 'cli').exists()  # nothing written, not even the directory or the probe


def test_a_writable_dir_with_room_is_accepted_and_nothing_is_created(tmp_path):
    assert prepare_output_dir(tmp_path / 'a' / 'b') == tmp_path / 'a' / 'b'
    assert list(tmp_path.iterdir()) == []  # checked through its existing parent
    (tmp_path / 'c').mkdir()
    assert prepare_output_dir(tmp_path / 'c') == tmp_path / 'c'
    assert list((tmp_path / 'c').iterdir()) == []  # the probe file is gone


def test_a_file_in_the_way_of_the_output_dir_is_named(tmp_path):
    (tmp_path / 'f').write_text('')
    with pytest.raises(OutputDirError, match=f'cannot create the output directory {tmp_path}/f/out: {tmp_path}/f is not'):
        prepare_output_dir(tmp_path / 'f' / 'out')


def test_channel_watch_reports_a_silence_once_and_not_a_jump_of_the_gating_clock():
    from navigation_strategies.core.sensing import ChannelWatch  # noqa: PLC0415

    watch = ChannelWatch(2)
    watch.start(10.0)
    silences = []
    for k in range(1, 21):  # 2 s of 10 Hz ticks; channel 1 dies after 0.5 s
        now = 10.0 + k / 10
        watch.heard(0, now)
        if now <= 10.5:
            watch.heard(1, now)
        silent = watch.tick(now)
        silences.append((round(now, 1), silent, watch.newly_silent(silent)))
    assert [s for s in silences if s[1]][0] == (11.1, [1], [1])  # 6 ticks unheard, more than 0.5 s
    assert all(s[2] == [] for s in silences if s[0] > 11.1)  # warned once
    assert all(s[1] == [1] for s in silences if s[0] >= 11.1)
    watch.heard(1, 12.05)
    assert watch.tick(12.1) == []  # back
    # The gating's own clock jumps 2 s (its threads held back): one tick, no silence.
    assert watch.tick(14.1) == []


def test_a_marked_trial_is_the_one_in_progress():
    import numpy as np  # noqa: PLC0415

    from navigation_strategies.core.records import RunInfo  # noqa: PLC0415
    from navigation_strategies.core.strategies import Perception  # noqa: PLC0415
    from navigation_strategies.core.trials import TrialRunner  # noqa: PLC0415

    runner = TrialRunner(RunInfo('r', 'guidance', nb_trials=3, max_trial_duration=1.0), (500.0, 500.0), (50.0, 50.0),
                         np.random.default_rng(0), world_goal_radius=30.0)
    runner.begin(0.0)
    perception = Perception(np.full(200, 3000.0), 0)
    k = 0
    while not runner.tick(k / 10, 50.0, 50.0, perception).done:  # 1 s trials (timeouts)
        k += 1
        if k == 13:
            assert runner.mark_channel_gap() == 2
    assert [t.channel_gap for t in runner.trials] == [False, True, False]
    assert runner.mark_channel_gap() is None  # the run is over


@pytest.mark.ros
def test_killed_recorder_leaves_a_closed_bag_and_goes_on_in_a_second_part(roslaunch, tmp_path, python):
    results = tmp_path / 'results'
    # The gating does not wait for the respawned recorder (1 s delay, then rospy, then rosbag waiting for the /clock):
    # the simulator is paused from before the kill, and goes on in steps of 50 ms until the new rosbag subscribes to
    # the trials (a step gives it the clock, its next look at the master finds the topics), so no trial ends unseen.
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'nb_trials:=4', 'max_trial_duration:=10',
                       f'output_dir:={results}', 'seed:=1', own_master=True)
    assert launch.wait_for(r'trial 2/4', 240), launch.log()
    with launch.paused('simu_fastsim') as simulator:
        recorder = launch.node_pid('bag_recorder')
        its_rosbag = descendants(recorder)
        os.kill(recorder, signal.SIGKILL)
        deadline = time.monotonic() + 120
        while any(alive(pid) for pid in its_rosbag):  # (its subscriptions gone with it)
            assert time.monotonic() < deadline, 'the killed recorder\'s rosbag did not end'
            time.sleep(0.1)
        while not subscribed(launch, ROSBAG_NODE, TRIAL_TOPIC):
            assert time.monotonic() < deadline, 'the respawned recorder did not record the trials: ' + launch.log()
            if subscribed(launch, ROSBAG_NODE, '/clock'):
                os.kill(simulator, signal.SIGCONT)
                time.sleep(0.05)
                os.kill(simulator, signal.SIGSTOP)
            time.sleep(0.2)
    assert launch.wait(300) == 0, launch.log()
    (first,) = results.glob('*_qlearning.bag')
    (second,) = results.glob('*_qlearning_part2.bag')
    assert not list(results.glob('*.active')), 'a bag was left active'
    analysis = launch.run(python, '-m', 'navigation_strategies.cli.analyze_bag', str(first), str(second),
                          '--out', str(tmp_path / 'analysis'), '--no-plots', timeout=120)
    assert analysis.returncode == 0, analysis.stderr
    (trials_csv,) = (tmp_path / 'analysis').glob('*_Trials_*.csv')
    recorded = [row.split(',')[0] for row in trials_csv.read_text().splitlines()[1:]]
    assert recorded[0] == '1' and recorded[-1] == '4'  # both parts: the start of the run and its end
    assert '3' in recorded  # the trial in progress at the kill: the second part's first
