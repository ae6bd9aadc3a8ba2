"""The ROS graph as a newcomer uses it: paths from where roslaunch was started, run ids that never collide."""

from __future__ import annotations

import os
import re
import subprocess
import time
from pathlib import Path

import pytest

from navigation_strategies.io.output_dir import CLAIM_PREFIX, claim_run_id

from tests.helpers import free_port, outputs

REPO = Path(__file__).resolve().parents[2]
ENTONNOIR = REPO / 'catkin_ws/src/navstrat_sim/worlds/entonnoir.yaml'


def near_goal_world(path: Path) -> Path:
    """The tutorial's field with the goal 80 units ahead of the start: a guidance run ends its trials in seconds."""
    path.write_text(ENTONNOIR.read_text().replace('goal: {x: 300, y: 480, radius: 30}',
                                                   'goal: {x: 300, y: 120, radius: 30}').replace('name: entonnoir',
                                                                                                 'name: near_goal'))
    return path


# -- run ids ------------------------------------------------------------------------------


def test_two_runs_started_in_the_same_second_in_one_directory_get_different_ids(tmp_path):
    now = time.mktime((2026, 12, 12, 9, 30, 0, 0, 0, -1))
    first, first_claim = claim_run_id(tmp_path / 'results', now)
    second, second_claim = claim_run_id(tmp_path / 'results', now)
    assert (first, second) == ('20261212-093000', '20261212-093000-2')
    assert first_claim.name == f'{CLAIM_PREFIX}{first}' and first_claim.exists() and second_claim.exists()


def test_a_run_id_whose_files_exist_is_not_given_again(tmp_path):
    now = time.mktime((2026, 12, 12, 9, 30, 0, 0, 0, -1))
    (tmp_path / '20261212-093000_Trials_qlearning_a_0.4_b_8.0_g_0.9.csv').write_text('')
    (tmp_path / '20261212-093000-2_qlearning.bag').write_text('')
    assert claim_run_id(tmp_path, now)[0] == '20261212-093000-3'


# -- paths --------------------------------------------------------------------------------


def test_launch_directory_is_roslaunchs_for_the_nodes_it_starts_and_ones_own_otherwise(tmp_path, python):
    """roslaunch runs its nodes in ROS_HOME: a node it started takes relative paths from roslaunch's directory."""
    user, ros_home = tmp_path / 'user', tmp_path / 'ros_home'
    user.mkdir()
    ros_home.mkdir()
    probe = 'from navstrat_sim.rosutil import launch_directory, user_path, user_world; ' \
            'print(launch_directory(), user_path("graph"), user_world("entonnoir"), user_world("my.yaml"))'
    fake = tmp_path / 'bin' / 'roslaunch'  # a parent named as roslaunch is, starting its child elsewhere
    fake.parent.mkdir()
    fake.write_text(f'import subprocess, sys\nsubprocess.run([sys.executable, "-c", {probe!r}], cwd={str(ros_home)!r})\n')
    started = subprocess.run([python, str(fake)], cwd=user, capture_output=True, text=True, check=True)
    assert started.stdout.split() == [str(user), str(user / 'graph'), 'entonnoir', str(user / 'my.yaml')]
    by_hand = subprocess.run([python, '-c', probe], cwd=ros_home, capture_output=True, text=True, check=True)
    assert by_hand.stdout.split()[:2] == [str(ros_home), str(ros_home / 'graph')]


@pytest.mark.ros
def test_relative_paths_of_a_launch_are_the_users_directorys_and_the_logs_say_them_whole(roslaunch, tmp_path):
    """output_dir:=graph and world:=my.yaml as the docs write them, then view.launch bag:=graph/<id>.bag."""
    work = tmp_path / 'work'
    work.mkdir()
    near_goal_world(work / 'my.yaml')
    launch = roslaunch('navigation_strategies', 'guidance.launch', 'output_dir:=graph', 'world:=my.yaml',
                       'nb_trials:=2', 'max_trial_duration:=60', cwd=work, env={'PWD': str(tmp_path)})  # a stale PWD
    assert launch.wait(240) == 0, launch.log()
    log = launch.log()
    found = outputs(work / 'graph')
    assert {'Trials', 'bag'} <= set(found), (sorted(p.name for p in (work / 'graph').iterdir()), log)
    assert f'world near_goal ({work / "my.yaml"})' in log
    assert f'bag_recorder: recording {work / "graph"}/' in log
    assert f"strategy_gating: results in {work / 'graph'}/: " in log
    assert not list((work / 'graph').glob(f'{CLAIM_PREFIX}*'))  # the run id's claim is gone with the run
    rows = found['Trials'].read_text().splitlines()
    assert len(rows) == 3 and not (tmp_path / 'ros_home' / 'graph').exists()

    view = roslaunch('navigation_strategies', 'view.launch', f'bag:=graph/{found["bag"].name}', 'rate:=20', cwd=work)
    assert view.wait_for(r'play_bag: replaying', 120), view.log()
    assert f'play_bag: replaying {found["bag"]} at 20x' in view.log()


# -- the launch check ---------------------------------------------------------------------------


def test_the_launch_check_reads_roslaunchs_command_line():
    from navigation_strategies.nodes.launch_check import parse_roslaunch_words

    call = parse_roslaunch_words(['-p', '11312', 'navigation_strategies', 'qlearning.launch', 'nb_trial:=5',
                                  '__log:=/x.log'])
    assert (call.typed, call.port, call.querying) == ({'nb_trial': '5'}, 11312, False)
    assert parse_roslaunch_words(['--port=11400', '--nodes', 'a.launch']).port == 11400
    assert parse_roslaunch_words(['--nodes', 'a.launch']).querying


def test_the_launch_check_names_a_misspelled_argument_and_the_closest_one():
    from navigation_strategies.nodes.launch_check import LaunchCheckError, check_argument_names

    declared = {'nb_trials': '50', 'alpha': '0.4', 'world': 'w.yaml'}
    check_argument_names(declared, {'nb_trials': '5'})
    with pytest.raises(LaunchCheckError, match=r"no argument 'nb_trial' \(did you mean nb_trials\? the arguments "
                                               r'are nb_trials, alpha, world\)'):
        check_argument_names(declared, {'nb_trials': '5', 'nb_trial': '5'})


@pytest.mark.parametrize('values, message', [
    ({'alpha': '1.5'}, 'alpha must be in (0, 1], got 1.5'),
    ({'nb_trials': 'five'}, 'nb_trials:=five is not an integer'),
    ({'timing': 'bogus'}, "unknown timing model 'bogus'; valid: ros, lockstep"),
    ({'bump_reward': 'always'}, "unknown bump_reward 'always'; valid: tick, onset"),
    ({'bumper_reading': 'last'}, "unknown bumper_reading 'last'; valid: latched, latest"),
    ({'profile': 'orignal'}, "unknown profile 'orignal'; valid: none, original"),
    ({'record': 'maybe'}, 'record:=maybe is not a boolean (true or false)'),
    ({'real_time_factor': 'fast'}, 'real_time_factor:=fast is not a number'),
    ({'world': 'my.yaml'}, 'cannot read world file {cwd}/my.yaml: no such file'),
    ({'world': 'entonoir'}, 'no built-in world of that name (built-in: {builtin})'),
])
def test_the_launch_check_refuses_a_bad_value_with_the_run_settings_message(tmp_path, monkeypatch, values, message):
    from navigation_strategies.nodes.launch_check import LaunchCheckError, check_values
    from navstrat_sim.world import builtin_worlds

    monkeypatch.chdir(tmp_path)
    check_values({'alpha': '0.4', 'nb_trials': '5', 'timing': 'lockstep', 'record': 'True', 'world': 'entonnoir',
                  'output_dir': 'results', 'real_time_factor': '20', 'profile': 'original', 'bumper_reading': 'latest'})
    with pytest.raises(LaunchCheckError) as refused:
        check_values(values)
    assert message.format(cwd=tmp_path, builtin=', '.join(builtin_worlds())) in str(refused.value)
    assert 'entonnoir_flat' in builtin_worlds()
    assert not (tmp_path / 'results').exists()  # checked, not created


@pytest.mark.ros
@pytest.mark.parametrize('argument, line', [
    ('timing:=bogus', "qlearning.launch: unknown timing model 'bogus'; valid: ros, lockstep"),
    ('nb_trial:=5', "qlearning.launch: no argument 'nb_trial' (did you mean nb_trials? the arguments are nb_trials, "),
    ('alpha:=1.5', 'qlearning.launch: alpha must be in (0, 1], got 1.5'),
])
def test_a_bad_launch_argument_stops_roslaunch_before_it_starts_anything_in_one_line(roslaunch, tmp_path, argument,
                                                                                      line):
    launch = roslaunch('navigation_strategies', 'qlearning.launch', argument)
    assert launch.wait(120) not in (None, 0), launch.log()
    log = launch.log()
    assert line in log
    assert 'RLException' not in log and '$(eval' not in log and 'Traceback' not in log
    assert 'process[' not in log and 'ROS_MASTER_URI=' not in log  # no master, no node was started
    assert not (tmp_path / 'results').exists()


@pytest.mark.ros
def test_a_second_run_on_a_master_where_one_is_going_is_refused_and_the_first_goes_on(roslaunch, tmp_path):
    # The first run's simulator paused mid-trial while the second is tried: the first is going on, whatever the load.
    first = roslaunch('navigation_strategies', 'guidance.launch', 'nb_trials:=2', 'max_trial_duration:=40',
                      'record:=false', 'output_dir:=first')
    assert first.wait_for(r'trial 1/2: 30 s', 240), first.log()
    with first.paused('simu_fastsim'):
        second = roslaunch('navigation_strategies', 'qlearning.launch', 'nb_trials:=3', 'output_dir:=second',
                           port=first.port)
        assert second.wait(120) not in (None, 0), second.log()
        gating = first.run('rosparam', 'get', '/navigation_strategies/strategy_gating/gating_type', timeout=30)
    lines = [line for line in second.log().splitlines() if 'qlearning.launch:' in line]
    assert len(lines) == 1, second.log()
    assert f'a run is going on the ROS master at http://127.0.0.1:{first.port} (/navigation_strategies/' \
           'strategy_gating): a second one there would stop it; to run both, give this one a master of its own: ' \
           'roslaunch -p ' in lines[0]
    assert lines[0].endswith(' navigation_strategies qlearning.launch nb_trials:=3 output_dir:=second')
    assert not (tmp_path / 'second').exists()
    assert gating.stdout.strip() == 'guidance'  # its parameters untouched
    assert first.wait(300) == 0, first.log()
    assert 'strategy_gating: 2/2 trials' in first.log() and 'Traceback' not in first.log()
    assert len(outputs(tmp_path / 'first')['Trials'].read_text().splitlines()) == 3


@pytest.mark.ros
def test_make_run_exits_non_zero_when_the_run_is_refused_at_start(tmp_path):
    """By the launch check (roslaunch exits non-zero) and by the simulator at start (roslaunch exits 0)."""
    wall = tmp_path / 'start_in_a_wall.yaml'  # loads (the launch check passes), but the simulator refuses its start
    wall.write_text(ENTONNOIR.read_text().replace('start: {x: 300, y: 40}', 'start: {x: 300, y: 296}'))
    env = {**os.environ, 'ROS_MASTER_URI': f'http://127.0.0.1:{free_port()}', 'ROS_HOME': str(tmp_path / 'ros')}
    for args in ('timing:=bogus', f'world:={wall} record:=false'):
        made = subprocess.run(['make', '-s', '-C', str(REPO), 'run', f'ARGS={args} output_dir:={tmp_path}/r'],
                              env=env, capture_output=True, text=True, timeout=300)
        assert made.returncode != 0, (args, made.stdout, made.stderr)
    assert 'simu_fastsim' in made.stdout + made.stderr and not (tmp_path / 'r').exists()


# -- trials that cannot go wrong silently -------------------------------------------------------


def test_a_failed_reset_teleport_is_tried_again_then_stops_the_run():
    from navstrat_sim.contract import Pose
    from navigation_strategies.nodes.gating_node import RunStopped, teleport_or_stop

    answers, warnings = ['refused', None], []
    teleport_or_stop(Pose(300, 40, 1.0), lambda pose: answers.pop(0), warnings.append, delay=0)
    assert answers == [] and len(warnings) == 1 and 'failed (refused); trying again' in warnings[0]
    attempts = []
    with pytest.raises(RunStopped, match=r'could not be teleported to the start \(300, 40\) in 3 attempt\(s\) '
                                         r'\(no odometry\): the run stops here, with the trials completed'):
        teleport_or_stop(Pose(300, 40, 1.0), lambda pose: attempts.append(pose) or 'no odometry', warnings.append,
                         delay=0)
    assert len(attempts) == 3


@pytest.mark.ros
def test_the_gating_judges_the_goal_on_the_simulators_world_and_refuses_another(roslaunch, tmp_path):
    near = near_goal_world(tmp_path / 'near.yaml')
    sim = roslaunch('navigation_strategies', 'sim_and_strategies.launch', f'world:={near}', 'real_time_factor:=10')
    refused = sim.run('rosrun', 'navigation_strategies', 'strategy_gating', '_world:=entonnoir',  # (its params stay:
                      f'_output_dir:={tmp_path}/refused', '__name:=another_gating', timeout=120)  # another name)
    assert refused.returncode == 2, refused.stderr
    assert f'~world is entonnoir, but the simulator runs {near}' in refused.stderr
    assert not (tmp_path / 'refused').exists()
    taken = sim.run('rosrun', 'navigation_strategies', 'strategy_gating', '_gating_type:=guidance', '_nb_trials:=1',
                    '_max_trial_duration:=60', f'_output_dir:={tmp_path}/r', '__ns:=/navigation_strategies',  # (the
                    timeout=180)  # strategies' channels are there) and no ~world: the simulator's
    assert taken.returncode == 0, taken.stderr
    rows = outputs(tmp_path / 'r')['Trials'].read_text().splitlines()
    assert float(rows[1].split(',')[1]) < 30, rows  # the goal 80 units ahead: reached in seconds, no timeout


# -- the end of a run and its bag ------------------------------------------------------------------

#: What roslaunch itself prints once the gating has said its last words.
ROSLAUNCH_TAIL = re.compile(r'\[[\w/-]+\] killing on exit|shutting down processing monitor\.\.\.|'
                            r'\.\.\. shutting down processing monitor complete|done|')


@pytest.mark.ros
def test_a_finished_run_with_rviz_ends_with_its_summary_and_the_next_command_and_its_bag_holds_the_whole_run(
        roslaunch, tmp_path, python):
    """One run (RViz asked for, without a display: it says it cannot open) for both: its last words, and its bag,
    whole because the live view listens to the gating's topics from the start (the gating waits for rosbag itself)."""
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'rviz:=true', 'nb_trials:=2',
                       'max_trial_duration:=20', 'seed:=4', env={'DISPLAY': ''})
    assert launch.wait(240) == 0, launch.log()
    log = launch.log()
    assert 'REQUIRED' not in log and 'has died' not in log and 'Traceback' not in log
    lines = [re.sub(r'\x1b\[[0-9;]*m', '', line).strip() for line in log.splitlines()]
    summary = next(i for i, line in enumerate(lines) if line.startswith('strategy_gating: 2/2 trials'))
    assert re.fullmatch(r'strategy_gating: 2/2 trials, 0 with a silent strategy channel; median [\d.]+ s; '
                        r'\d timed out', lines[summary])
    results = tmp_path / 'results'
    found = outputs(results)
    bag = found['bag']
    assert lines[summary + 1].startswith(f'strategy_gating: results in {results}/: ')
    assert lines[summary + 1].endswith(f'_TrialDetails_qlearning_a_0.4_b_8.0_g_0.9.csv, {bag.name}')
    assert lines[summary + 2] == f'next: rosrun navigation_strategies analyze_bag {bag} --out analysis'
    assert f'bag_recorder: bag {bag} closed' in '\n'.join(lines[:summary])  # the recorder's last line came before
    assert all(ROSLAUNCH_TAIL.fullmatch(line) for line in lines[summary + 3:]), lines[summary + 3:]
    analysed = launch.run(python, '-m', 'navigation_strategies.cli.analyze_bag', str(bag), '--out',
                          str(tmp_path / 'analysis'), '--no-plots', timeout=120)
    assert analysed.returncode == 0, analysed.stderr
    assert 'misses the first learning messages' not in analysed.stdout + analysed.stderr
    for kind in ('Trials', 'Q-values'):
        assert (tmp_path / 'analysis' / found[kind].name).read_bytes() == found[kind].read_bytes(), kind
