"""Integration: the launch files with a real roscore, on free ports; every process ended."""

import re
import time

import pytest

from navstrat_sim.contract import LASER_TOPIC
from navigation_strategies.core.contract import NAMESPACE, ROSBAG_NODE
from navigation_strategies.nodes.recorder_node import NODE_NAME as RECORDER_NODE
from tests.helpers import CALLER_ID, outputs

pytestmark = pytest.mark.ros


def subscribers_by_topic(launch) -> dict[str, list[str]]:
    """The launch master's subscribers, by topic ({} while it does not answer)."""
    try:
        code, _, (_, subscribers, _) = launch.master().getSystemState(CALLER_ID)
    except OSError:
        return {}
    return dict(subscribers) if code == 1 else {}


#: What roslaunch itself prints once the gating has said its last words.
ROSLAUNCH_TAIL = re.compile(r'\[[\w/-]+\] killing on exit|shutting down processing monitor\.\.\.|'
                            r'\.\.\. shutting down processing monitor complete|done|')


def test_qlearning_launch_runs_its_trials_ends_with_its_summary_and_its_bag_holds_the_whole_run(roslaunch, tmp_path,
                                                                                                python):
    """One run (RViz asked for, without a display: it says it cannot open) for all of it: the CSVs and their names,
    its last words, and its bag, closed and whole because the live view listens to the gating's topics from the start
    (the gating waits for rosbag itself): the analyser writes byte-identical CSVs from it."""
    launch = roslaunch('navigation_strategies', 'qlearning.launch', 'rviz:=true', 'nb_trials:=2',
                       'real_time_factor:=20', 'max_trial_duration:=20', 'seed:=3', env={'DISPLAY': ''})
    # Once it records, the bag recorder no longer takes /clock (it reads no time: 600 messages per wall second for
    # nothing at factor 20), and is still there: subscribed to run_info, its rosbag recording.
    recorder = f'{NAMESPACE}/{RECORDER_NODE}'
    recording_without_clock = False
    while not recording_without_clock and launch.proc.poll() is None:
        subscribers = subscribers_by_topic(launch)
        recording_without_clock = recorder in subscribers.get(f'{NAMESPACE}/run_info', ()) \
            and recorder not in subscribers.get('/clock', ()) and f'{NAMESPACE}/{ROSBAG_NODE}' in \
            subscribers.get(LASER_TOPIC, ())
        time.sleep(0.05)
    assert recording_without_clock, launch.log()
    assert launch.wait(240) == 0, launch.log()  # ends by itself
    log = launch.log()
    assert 'REQUIRED' not in log and 'has died' not in log and 'Traceback' not in log
    results = tmp_path / 'results'
    found = outputs(results)  # output_dir defaults to results/ under roslaunch's directory
    assert set(found) == {'Trials', 'Stats', 'Bumps', 'Q-values', 'bag'}, found
    bag = found['bag']
    assert bag.name.endswith('_qlearning.bag')
    run_id = bag.name.split('_')[0]
    assert found['Trials'].name == f'{run_id}_Trials_qlearning_a_0.4_b_8.0_g_0.9.csv'
    assert found['Q-values'].name == f'{run_id}_Q-values_nbTrials_2_a_0.4_b_8.0_g_0.9.csv'
    rows = found['Trials'].read_text().splitlines()
    assert rows[0] == 'Trial,Duration,Number of bumps into walls' and len(rows) == 3
    assert [r.split(',')[0] for r in rows[1:]] == ['1', '2']
    q_rows = found['Q-values'].read_text().splitlines()
    assert [r.split(',')[0] for r in q_rows[1:5]] == ['1110', '1117', '0000', '0007']

    lines = [re.sub(r'\x1b\[[0-9;]*m', '', line).strip() for line in log.splitlines()]
    summary = next(i for i, line in enumerate(lines) if line.startswith('strategy_gating: 2/2 trials'))
    # (how many trials a busy machine marked silent is test_faults.py's matter: any count, with the trials it names)
    assert re.fullmatch(r'strategy_gating: 2/2 trials, \d with a silent strategy channel( \(trials [\d ]+\))?; '
                        r'median [\d.]+ s; \d timed out', lines[summary]), lines[summary]
    assert lines[summary + 1].startswith(f'strategy_gating: results in {results}/: ')
    assert lines[summary + 1].endswith(f'_TrialDetails_qlearning_a_0.4_b_8.0_g_0.9.csv, {bag.name}')
    assert lines[summary + 2] == f'next: rosrun navigation_strategies analyze_bag {bag} --out analysis'
    assert f'bag_recorder: bag {bag} closed' in '\n'.join(lines[:summary])  # the recorder's last line came before
    assert all(ROSLAUNCH_TAIL.fullmatch(line) for line in lines[summary + 3:]), lines[summary + 3:]

    # The round trip: the analyser reads the recorded bag and writes byte-identical CSVs.
    analysis = tmp_path / 'analysis'
    result = launch.run(python, '-m', 'navigation_strategies.cli.analyze_bag', str(bag), '--out', str(analysis),
                        '--no-plots', timeout=120)
    assert result.returncode == 0, result.stderr
    assert 'misses the first learning messages' not in result.stdout + result.stderr
    for kind in ('Trials', 'Stats', 'Bumps', 'Q-values'):
        assert (analysis / found[kind].name).read_bytes() == found[kind].read_bytes(), kind


FINISHED_TRIAL = re.compile(r'strategy_gating: trial (\d+)/(\d+) (?:reached the goal|timed out) in ([\d.]+) s')


def test_ctrl_c_keeps_the_finished_trials_and_closes_the_bag(roslaunch, tmp_path):
    results = tmp_path / 'results'
    launch = roslaunch('navigation_strategies', 'randomPersist.launch', 'nb_trials:=50', 'real_time_factor:=20',
                       f'output_dir:={results}', 'max_trial_duration:=20')
    assert launch.wait_for(FINISHED_TRIAL.pattern, 240), launch.log()  # a trial has finished: Ctrl-C now
    launch.interrupt()
    assert launch.wait(60) is not None, 'roslaunch did not end on Ctrl-C'
    log = launch.log()
    logged = [(int(m[1]), m[3]) for m in FINISHED_TRIAL.finditer(log)]  # every trial the node said was finished
    assert logged and [n for n, _ in logged] == list(range(1, len(logged) + 1)) and len(logged) < 50
    # The summary counts the finished trials. How many a busy machine marked silent is not this test's matter
    # (test_faults.py kills a strategy node for that): any count, with the trials it names, is accepted here.
    assert re.search(rf'strategy_gating: {len(logged)}/50 trials, \d+ with a silent strategy channel'
                     r'( \(trials [\d ]+\))?; median ', log), log
    found = outputs(results)
    assert found['bag'].name.endswith('.bag'), 'bag left active'
    rows = found['Trials'].read_text().splitlines()
    assert rows[0] == 'Trial,Duration,Number of bumps into walls'
    assert [row.split(',')[0] for row in rows[1:]] == [str(n) for n, _ in logged]  # exactly the finished trials
    assert [float(row.split(',')[1]) for row in rows[1:]] == pytest.approx([float(d) for _, d in logged], abs=0.01)
    assert 'Q-values' not in found  # randomPersist learns nothing


def test_unknown_gating_type_stops_the_node_with_the_valid_ones(roscore):
    result = roscore.run('rosrun', 'navigation_strategies', 'strategy_gating', '_gating_type:=bogus', timeout=60)
    assert result.returncode == 2
    assert "strategy_gating: unknown gating type 'bogus'; valid types: random, randomPersist, wallFollower, " \
           'guidance, qlearning' in result.stderr
    assert 'Traceback' not in result.stderr


@pytest.mark.parametrize('param, message', [
    ('_alpha:=1.5', 'alpha must be in (0, 1], got 1.5'),
    ('_nb_trials:=0', 'nb_trials must be >= 1, got 0'),
    ('_seed:=-1', 'seed must be an integer >= 0, got -1'),
    ('_goal_radius:=-5', "goal_radius must be a number > 0 (or 0: the world file's), got -5.0"),
])
def test_out_of_range_params_stop_the_node_with_exit_2(roscore, tmp_path, param, message):
    result = roscore.run('rosrun', 'navigation_strategies', 'strategy_gating', param, f'_output_dir:={tmp_path}/r',
                         timeout=60)
    assert result.returncode == 2
    assert message in result.stderr and 'Traceback' not in result.stderr
    assert not (tmp_path / 'r').exists()


@pytest.mark.parametrize('start, message', [
    ('_start:=300;40', "start must be X,Y (two numbers, world units) or '' (the world's), got '300;40'"),
    ('_start:=2,300', 'the trials after the first cannot start at (2, 300): outside the field or the robot overlaps '
                      'a wall there'),
])
def test_a_bad_later_start_stops_the_node_before_the_run_with_exit_2(roscore, tmp_path, start, message):
    # (a ~world given: the start is checked on it at once; else on the simulator's, once it answers)
    result = roscore.run('rosrun', 'navigation_strategies', 'strategy_gating', start, '_world:=entonnoir',
                         f'_output_dir:={tmp_path}/r', timeout=60)
    assert result.returncode == 2
    assert message in result.stderr and 'Traceback' not in result.stderr
    assert not (tmp_path / 'r').exists()


def test_no_simulator_gives_up_with_a_clear_message(roscore, tmp_path):
    result = roscore.run('rosrun', 'navigation_strategies', 'strategy_gating', '_sim_timeout:=2',
                         f'_output_dir:={tmp_path}/r', timeout=60)
    assert result.returncode == 1
    assert 'no simulator answered on /simu_fastsim/teleport within 2 s' in result.stderr
    assert 'Traceback' not in result.stderr
    assert not (tmp_path / 'r').exists()  # a run refused at start writes nothing (no header-only CSVs)


def test_silent_strategy_is_treated_as_stopped_and_the_trial_times_out(roslaunch, tmp_path):
    results = tmp_path / 'r'
    sim = roslaunch('navstrat_sim', 'sim.launch', 'real_time_factor:=10')
    result = sim.run('rosrun', 'navigation_strategies', 'strategy_gating', '_gating_type:=guidance',
                     '_nb_trials:=1', '_max_trial_duration:=3', f'_output_dir:={results}', '_strategy_wait:=0.5',
                     timeout=120)
    assert result.returncode == 0, result.stderr
    text = result.stdout + result.stderr
    assert 'no message from the guidance (channel1) after 0.5 s; starting anyway' in text
    assert 'no recent speeds from the guidance (channel1); using 0' in text
    rows = outputs(results)['Trials'].read_text().splitlines()
    assert len(rows) == 2, rows
    number, duration, _bumps = rows[1].split(',')
    assert (number, duration) == ('1', '3'), rows  # timed out after exactly max_trial_duration of sim time
