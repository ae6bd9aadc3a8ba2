"""Bag analysis: runs reconstructed from bags written in tmp_path, with the definitions embedded as ROS does."""

from __future__ import annotations

import math
import shutil
import struct

import numpy as np
import pytest

from navigation_strategies.io import bag_reader as bag_analysis
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.bag_reader import BagAnalysisError, BagFile
from navigation_strategies.io.run_assembly import analyse_bags
from navigation_strategies.core.contract import GUIDANCE, NO_STRATEGY, WALL_FOLLOWER, WORLD_GOAL_RADIUS
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.io.bag_writer import RunBagWriter

from .run_bags import qlearning_info, trial_records, write_run, write_run_bag

DURATIONS_12 = [6.25, 5.5, 4.75, 7.125, 3.5, 4.0, 20.0, 2.5, 3.25, 2.75, 2.2, 1.9]
BUMPS_12 = [4, 6, 2, 7, 1, 0, 12, 0, 1, 0, 0, 1]


def errors(analysis) -> list[str]:
    return [p.message for p in analysis.problems if p.severity == 'error']


def warnings(analysis) -> list[str]:
    return [p.message for p in analysis.problems if p.severity == 'warning']


@pytest.fixture
def run_bag(tmp_path):
    """A 12-trial qlearning run (trial 7 timed out) in one bag, and what it holds."""
    path = tmp_path / '20261212-093000_qlearning.bag'
    expected = write_run_bag(path, qlearning_info(), trial_records(DURATIONS_12, BUMPS_12, timed_out={7}))
    return path, expected


def test_one_run_trials_q_values_and_csvs_as_the_node_writes_them(run_bag, tmp_path):
    path, expected = run_bag
    analysis = analyse_bags([path])
    assert analysis.problems == []
    (run,) = analysis.runs
    assert run.info == expected.info
    assert run.info_recorded
    assert run.trials == expected.trials
    assert run.trials[6].timed_out and run.trials[6].stalls == 1
    assert run.q_values == expected.q_values
    assert list(run.q_values) == list(expected.q_values)  # first-visit order

    by_analyser = run.write_outputs(tmp_path / 'analyser')
    by_node = results.write_run_outputs(tmp_path / 'node', expected.info, expected.trials, expected.q_values)
    assert [p.name for p in by_analyser] == [p.name for p in by_node]
    for mine, theirs in zip(by_analyser, by_node):
        assert mine.read_bytes() == theirs.read_bytes()
    names = [p.name for p in by_analyser]
    assert names[-1] == '20261212-093000_Q-values_nbTrials_12_a_0.4_b_8.0_g_0.9.csv'
    stats = by_analyser[1].read_text().splitlines()
    assert [line.split(',')[0] for line in stats[1:]] == ['All', '1 to 10', '3 to 12']


def test_states_never_visited_are_written_with_zeros(run_bag, tmp_path):
    path, _ = run_bag
    (run,) = analyse_bags([path]).runs
    assert '1117' not in run.q_values
    q_file = run.write_outputs(tmp_path)[-1]
    rows = q_file.read_text().splitlines()
    assert rows[2] == '1117,0.0,0.0'
    assert [row.split(',')[0] for row in rows[1:]] == ['1110', '1117', '0000', '0007', '0102']


def test_trajectories_per_trial_with_the_active_strategy(run_bag):
    path, expected = run_bag
    (run,) = analyse_bags([path]).runs
    for number in (1, 2, 7, 12):
        trajectory = run.trajectory(number)
        assert len(trajectory) == expected.odom_per_trial[number]  # the pre-teleport sample is dropped
        assert set(trajectory.strategy.tolist()) == expected.strategies_per_trial[number]
        assert trajectory.t[0] == pytest.approx(0.5 / 30, abs=1e-6)
        assert trajectory.t[-1] < run.trials[number - 1].duration
        assert trajectory.x[0] == pytest.approx(300 + 100 * math.sin(1 / 60))
        assert trajectory.y[0] == pytest.approx(41.5)
        assert np.allclose(trajectory.theta, math.pi / 2)
    # choices every 2 s alternate guidance / wall follower from the first pose on
    first = run.trajectory(1)
    assert first.strategy[0] == GUIDANCE
    assert first.strategy[int(2.1 * 30)] == WALL_FOLLOWER
    assert NO_STRATEGY not in first.strategy


def test_unknown_trial_is_a_clear_error(run_bag):
    (run,) = analyse_bags([run_bag[0]]).runs
    with pytest.raises(BagAnalysisError, match=r'run 20261212-093000 has no trial 13 \(its trials: 1 to 12\)'):
        run.trajectory(13)


def test_small_run_has_only_all_in_the_stats(tmp_path):
    path = tmp_path / 'small.bag'
    write_run_bag(path, RunInfo('small', 'randomPersist', nb_trials=3), trial_records([3.5, 2.5, 4.5], [1, 0, 2]))
    (run,) = analyse_bags([path]).runs
    files = run.write_outputs(tmp_path / 'out')
    assert len(files) == 3  # no Q-values file for randomPersist
    assert files[1].read_bytes() == b'Trials,Median,1st Quartile,3rd Quartile\r\nAll,3.5,3,4\r\n'
    assert files[2].read_bytes() == b'Trials,Average,Median,1st Quartile,3rd Quartile\r\nAll,1,1,0.5,1.5\r\n'


def test_legacy_definitions_without_variant_fields_and_stalls(tmp_path):
    path = tmp_path / 'old.bag'
    info = RunInfo('old', 'qlearning', alpha=0.6, beta=1.0, gamma=0.5, nb_trials=2, seed=3)
    write_run_bag(path, info, trial_records([3.25, 2.75], [2, 1]), legacy=True)
    with BagFile(path) as bag:
        run_info_def = next(c.msgdef for c in bag.connections if c.topic == bag_analysis.RUN_INFO_TOPIC)
    assert 'bump_reward' not in run_info_def and 'seed' in run_info_def
    (run,) = analyse_bags([path]).runs
    assert run.info == info  # the variant fields take the tutorial's defaults
    assert run.info.bump_reward == 'tick' and run.info.goal_radius == WORLD_GOAL_RADIUS  # unset: the world's
    assert run.info.timing == 'ros'  # bags recorded before RunInfo had the timing: the graph's own
    assert [t.stalls for t in run.trials] == [0, 0]
    assert run.info.params_tag == 'a_0.6_b_1.0_g_0.5'


def test_variant_fields_are_read(tmp_path):
    path = tmp_path / 'variants.bag'
    info = qlearning_info(nb_trials=1, bump_reward='onset', goal_radius=50.0, world='entonnoir', terminal='textbook',
                          timing='lockstep')
    write_run_bag(path, info, trial_records([2.5], [0]))
    (run,) = analyse_bags([path]).runs
    assert run.info == info


def test_several_runs_in_one_bag(tmp_path):
    path = tmp_path / 'three.bag'
    with RunBagWriter(path) as bag:
        first = write_run(bag, RunInfo('a', 'qlearning', alpha=0.4, nb_trials=2), trial_records([3.5, 2.5], [1, 2]))
        second = write_run(
            bag, RunInfo('b', 'qlearning', alpha=0.8, nb_trials=3), trial_records([2.5, 2.25, 3.5], [0, 0, 5]),
            t0=first.end_time + 1, states=('1110', '0005'),
        )
        third = write_run(
            bag, RunInfo('c', 'randomPersist', nb_trials=1), trial_records([4.5], [3]), t0=second.end_time + 1
        )
    analysis = analyse_bags([path])
    assert analysis.problems == []
    assert [r.info.run_id for r in analysis.runs] == ['a', 'b', 'c']
    assert [r.trials for r in analysis.runs] == [first.trials, second.trials, third.trials]
    assert analysis.runs[1].q_values == second.q_values  # each run's own Q-table
    assert list(analysis.runs[1].q_values) == ['1110', '0005']
    assert len(analysis.runs[1].trajectory(1)) == second.odom_per_trial[1]


def test_runs_across_bags_and_a_run_split_over_two_bags(tmp_path):
    info = RunInfo('split', 'random', nb_trials=4)
    trials = trial_records([2.5, 3.5, 2.25, 2.75], [1, 2, 3, 4])
    with RunBagWriter(tmp_path / 'split_0.bag') as bag:
        part = write_run(bag, info, trials[:2])
    with RunBagWriter(tmp_path / 'split_1.bag') as bag:  # later in time, no repeated run_info
        write_run(bag, None, trials[2:], t0=part.end_time, odom_before_run_info=0)
    with RunBagWriter(tmp_path / 'other.bag') as bag:  # its own recording: sim time starts again at 0
        other = write_run(bag, RunInfo('other', 'guidance', nb_trials=1), trial_records([3.5], [0]))
    analysis = analyse_bags([tmp_path / 'split_0.bag', tmp_path / 'split_1.bag', tmp_path / 'other.bag'])
    assert analysis.problems == []
    split, second = analysis.runs
    assert split.info == info and split.trials == trials
    assert [b.name for b in split.bags] == ['split_0.bag', 'split_1.bag']
    assert second.info.run_id == 'other' and second.trials == other.trials


def test_latched_run_info_repeated_in_the_next_bag_continues_the_run(tmp_path):
    info = RunInfo('rep', 'random', nb_trials=2)
    trials = trial_records([2.5, 3.5], [1, 2])
    with RunBagWriter(tmp_path / 'rep_0.bag') as bag:
        part = write_run(bag, info, trials[:1])
    with RunBagWriter(tmp_path / 'rep_1.bag') as bag:
        bag.run_info(part.end_time + 0.01, info)
        write_run(bag, None, trials[1:], t0=part.end_time + 0.02, odom_before_run_info=0)
    (run,) = analyse_bags([tmp_path / 'rep_0.bag', tmp_path / 'rep_1.bag']).runs
    assert run.trials == trials


def test_bag_without_run_info_is_one_run_with_defaults_and_a_warning(tmp_path):
    path = tmp_path / 'anonymous.bag'
    expected = write_run_bag(path, None, trial_records([2.5, 3.5], [1, 0]))
    analysis = analyse_bags([path])
    assert errors(analysis) == []
    (warning,) = warnings(analysis)
    assert 'no run_info' in warning and "run id 'anonymous'" in warning and 'a_0.4_b_8.0_g_0.9' in warning
    (run,) = analysis.runs
    assert not run.info_recorded
    assert run.info.run_id == 'anonymous' and run.info.gating_type == 'qlearning'  # it has q_update messages
    assert run.trials == expected.trials
    assert run.q_values == expected.q_values


def test_duplicate_trial_messages_are_ignored_with_a_warning(tmp_path):
    path = tmp_path / 'dup.bag'
    with RunBagWriter(path) as bag:
        expected = write_run(bag, RunInfo('dup', 'random', nb_trials=1), trial_records([2.5], [1]))
        bag.trial(expected.end_time + 0.1, TrialRecord(1, 9.0, 9))
    analysis = analyse_bags([path])
    assert analysis.runs[0].trials == expected.trials
    assert any('repeated trial' in w for w in warnings(analysis))


def test_recording_that_misses_the_first_choice_is_warned_about(tmp_path):
    path = tmp_path / 'late.bag'
    with RunBagWriter(path) as bag:
        bag.run_info(0.0, qlearning_info(nb_trials=1))
        bag.q_update(0.5, '0002', 0, 0.25, next_state='0001')  # its choice in 0002 was not recorded
        bag.choice(0.5, 1, '0001')
        bag.trial(1.0, TrialRecord(1, 1.0, 0))
    analysis = analyse_bags([path])
    (warning,) = warnings(analysis)
    assert 'misses the first learning messages' in warning and 'rosbag play -d' in warning
    assert analysis.runs[0].first_messages_missing


def test_same_bag_twice_is_read_once(run_bag):
    analysis = analyse_bags([run_bag[0], run_bag[0]])
    assert len(analysis.runs) == 1 and analysis.problems == []


def test_odometry_fast_path_matches_the_generic_decoder(tmp_path):
    path = tmp_path / 'odom.bag'
    with RunBagWriter(path) as bag:
        bag.odom(1.0, 123.25, 456.5, -2.5)
        bag.odom(1.1, 0.0, 0.0, math.pi)
    with BagFile(path) as bag:
        (connection,) = bag.connections
        raw = [data for _, _, data in bag.raw_messages()]
    generic = bag_analysis._typestore_for(connection)
    for data in raw:
        message = generic.deserialize_ros1(data, connection.msgtype)
        assert bag_analysis.decode_odometry_pose(data) == pytest.approx(bag_analysis._pose_from_odometry(message))
    assert bag_analysis.decode_odometry_pose(raw[0]) == pytest.approx((123.25, 456.5, -2.5))


def test_bag_written_by_ros_itself(tmp_path):
    """A bag written by ROS's own rosbag API (genpy messages), as `rosbag record` writes them."""
    rosbag = pytest.importorskip('rosbag')
    genpy_dynamic = pytest.importorskip('genpy.dynamic')
    nav_msgs = pytest.importorskip('nav_msgs.msg')
    rospy_time = pytest.importorskip('genpy').Time
    msg_dir = bag_analysis.PACKAGE_MSG_DIR
    classes = {}
    for name in ('RunInfo', 'Trial', 'QUpdate', 'Choice'):
        generated = genpy_dynamic.generate_dynamic(f'navigation_strategies/{name}', (msg_dir / f'{name}.msg').read_text())
        classes[name] = generated[f'navigation_strategies/{name}']
    path = tmp_path / 'ros.bag'
    with rosbag.Bag(str(path), 'w') as bag:
        def stamp(s):
            return rospy_time.from_sec(s)

        info = classes['RunInfo'](run_id='ros', gating_type='qlearning', alpha=0.4, beta=8.0, gamma=0.9, nb_trials=1,
                                  seed=5, bump_reward='tick', wall_follower='original', start_heading='uniform',
                                  terminal='tutorial', reward='tutorial', goal_radius=30.0, max_trial_duration=600.0,
                                  world='')
        bag.write('/navigation_strategies/run_info', info, stamp(0.5))
        bag.write('/navigation_strategies/choice', classes['Choice'](strategy=1, state='0000'), stamp(0.6))
        for k in range(30):
            odom = nav_msgs.Odometry()
            odom.header.frame_id, odom.child_frame_id = 'odom', 'base_link'
            odom.pose.pose.position.x, odom.pose.pose.position.y = 300.0, 40.0 + k
            odom.pose.pose.orientation.w = 1.0
            bag.write('/simu_fastsim/odom', odom, stamp(0.6 + k / 30))
        bag.write('/navigation_strategies/q_update',
                  classes['QUpdate'](state='0000', action=1, reward=1.0, next_state='0007', delta=1.0, value=0.4),
                  stamp(1.6))
        bag.write('/navigation_strategies/trial', classes['Trial'](trial=1, duration=1.0, bumps=2, timed_out=False,
                                                                   stalls=0), stamp(1.6))
    analysis = analyse_bags([path])
    assert analysis.problems == []
    (run,) = analysis.runs
    assert run.info.run_id == 'ros' and run.info.seed == 5
    assert run.trials == [TrialRecord(1, 1.0, 2)]
    assert run.q_values == {'0000': (0.0, 0.4), '0007': (0.0, 0.0)}
    assert len(run.trajectory(1)) == 30


# --------------------------------------------------------------------------- bad input


def test_missing_file(tmp_path):
    analysis = analyse_bags([tmp_path / 'missing.bag'])
    assert analysis.runs == []
    assert errors(analysis) == [f'{tmp_path / "missing.bag"}: no such file']


def test_missing_file_next_to_a_good_bag_still_analyses_the_good_one(run_bag, tmp_path):
    analysis = analyse_bags([tmp_path / 'missing.bag', run_bag[0]])
    assert len(analysis.runs) == 1 and len(analysis.runs[0].trials) == 12
    assert errors(analysis) == [f'{tmp_path / "missing.bag"}: no such file']


def test_unindexed_active_bag_is_read_by_scanning(tmp_path):
    path = tmp_path / 'run.bag.active'
    bag = RunBagWriter(path, chunk_threshold=4096)
    bag.__enter__()
    expected = write_run(bag, qlearning_info(nb_trials=4), trial_records([2.5, 3.5, 2.25, 2.75], [1, 2, 3, 4]))
    bag.abort()  # a killed recorder: no index
    analysis = analyse_bags([path])
    assert errors(analysis) == []  # every record was read: the damaged index is only a warning
    (warning,) = warnings(analysis)
    assert 'is not indexed' in warning and 'rosbag reindex' in warning
    (run,) = analysis.runs
    assert run.trials == expected.trials
    assert run.q_values == expected.q_values
    assert len(run.trajectory(2)) == expected.odom_per_trial[2]


def test_bag_of_a_killed_recorder_with_its_open_chunk(tmp_path):
    """rosbag record killed: no index, the last chunk's header says size 0 and its records follow it."""
    path = tmp_path / 'killed.bag.active'
    bag = RunBagWriter(path, chunk_threshold=30000)
    bag.__enter__()
    expected = write_run(bag, qlearning_info(nb_trials=3), trial_records([2.5, 3.5, 2.25], [1, 2, 3]))
    assert bag.writer.chunks[-1].data.tell() > 0, 'the test needs an open chunk'
    bag.kill()
    analysis = analyse_bags([path])
    assert errors(analysis) == []
    (warning,) = warnings(analysis)
    assert 'is not indexed' in warning
    (run,) = analysis.runs
    assert run.trials == expected.trials  # the last trial is in the open chunk
    assert run.q_values == expected.q_values
    assert len(run.trajectory(3)) == expected.odom_per_trial[3]


def test_truncated_bag_gives_the_trials_before_the_cut(tmp_path):
    path = tmp_path / 'cut.bag'
    # small chunks so that the cut loses only the end
    with RunBagWriter(path, chunk_threshold=8192) as bag:
        expected = write_run(bag, qlearning_info(), trial_records(DURATIONS_12, BUMPS_12, timed_out={7}))
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.6)])
    analysis = analyse_bags([path])
    (error,) = errors(analysis)
    assert 'cut short at byte' in error and 'messages up to bag time' in error
    (run,) = analysis.runs
    assert 3 <= len(run.trials) < 12
    assert run.trials == expected.trials[: len(run.trials)]


def test_not_a_bag(tmp_path):
    path = tmp_path / 'notes.bag'
    path.write_text('these are not the droids\n')
    analysis = analyse_bags([path])
    assert errors(analysis) == [f'{path} is not a ROS1 bag (it does not start with "#ROSBAG V2.0")']
    empty = tmp_path / 'empty.bag'
    empty.write_bytes(b'')
    assert errors(analyse_bags([empty])) == [f'{empty} is empty, not a ROS1 bag']
    assert 'is a directory' in errors(analyse_bags([tmp_path]))[0]


@pytest.mark.parametrize('where', [0.2, 0.5, 0.8, 0.97])
def test_corrupt_bytes_are_reported_and_the_rest_analysed(tmp_path, where):
    path = tmp_path / 'corrupt.bag'
    with RunBagWriter(path, chunk_threshold=8192) as bag:
        expected = write_run(bag, qlearning_info(), trial_records(DURATIONS_12, BUMPS_12, timed_out={7}))
    data = bytearray(path.read_bytes())
    at = int(len(data) * where)
    data[at : at + 4000] = b'\xff' * 4000
    path.write_bytes(bytes(data))
    analysis = analyse_bags([path])
    (error,) = errors(analysis)
    assert str(path) in error and 'unreadable records at byte' in error
    (run,) = analysis.runs
    assert len(run.trials) >= 10  # only the damaged chunk is lost
    assert set(run.trials) <= set(expected.trials)


def test_bag_with_none_of_the_project_topics(tmp_path):
    path = tmp_path / 'chatter.bag'
    with RunBagWriter(path) as bag:
        bag.other(0.0, '/chatter', 'hello')
        bag.other(0.1, '/rosout_agg', 'log')
    analysis = analyse_bags([path])
    assert analysis.runs == []
    (error,) = errors(analysis)
    assert "has none of the project's topics" in error and '/chatter' in error


def test_bag_with_odometry_only_has_no_run(tmp_path):
    path = tmp_path / 'odom_only.bag'
    with RunBagWriter(path) as bag:
        bag.odom(0.0, 1.0, 2.0, 0.0)
    analysis = analyse_bags([path])
    assert analysis.runs == []
    assert 'no run found' in errors(analysis)[0]


def test_message_that_does_not_decode_is_skipped_and_reported(tmp_path):
    path = tmp_path / 'bad_message.bag'
    with RunBagWriter(path) as bag:
        expected = write_run(bag, RunInfo('bm', 'random', nb_trials=2), trial_records([2.5, 3.5], [1, 2]))
        connection = bag.connection(bag_analysis.TRIAL_TOPIC, 'navigation_strategies/msg/Trial')
        bag.write_raw(connection, expected.end_time + 1, b'\x01\x02')
    analysis = analyse_bags([path])
    (error,) = errors(analysis)
    assert '1 message(s) on /navigation_strategies/trial could not be decoded' in error
    assert analysis.runs[0].trials == expected.trials


def test_odometry_of_another_definition_is_reported_as_undecodable(tmp_path):
    """A bag may embed its own definition of nav_msgs/Odometry: one without a pose is the input's problem."""
    path = tmp_path / 'other_odometry.bag'
    with RunBagWriter(path) as bag:
        expected = write_run(bag, RunInfo('oo', 'random', nb_trials=1), trial_records([2.5], [1]))
        other = bag.writer.add_connection(bag_analysis.sim_contract.ODOM_TOPIC, bag_analysis.ODOMETRY_TYPE,
                                          msgdef='float64 x\n', md5sum='0' * 32, callerid='/other')
        bag.write_raw(other, expected.end_time, struct.pack('<d', 1.0))
    analysis = analyse_bags([path])
    (error,) = errors(analysis)
    assert f'1 message(s) on {bag_analysis.sim_contract.ODOM_TOPIC} could not be decoded' in error
    assert 'without a numeric pose.pose' in error
    assert analysis.runs[0].trials == expected.trials


def test_a_bug_while_decoding_is_not_counted_as_an_undecodable_message(tmp_path, monkeypatch):
    path = tmp_path / 'run.bag'
    with RunBagWriter(path) as bag:
        write_run(bag, RunInfo('b', 'random', nb_trials=1), trial_records([2.5], [1]))

    def broken(self, data):
        raise TypeError('a bug')

    monkeypatch.setattr(bag_analysis._Decoder, '__call__', broken)
    with pytest.raises(TypeError, match='a bug'):
        analyse_bags([path])


def test_a_copy_of_an_unindexed_bag_is_left_untouched(tmp_path):
    path = tmp_path / 'keep.bag.active'
    bag = RunBagWriter(path, chunk_threshold=4096)
    bag.__enter__()
    write_run(bag, RunInfo('k', 'random', nb_trials=1), trial_records([2.5], [0]))
    bag.abort()
    before = path.read_bytes()
    shutil.copy(path, tmp_path / 'copy.bag.active')
    analyse_bags([path])
    assert path.read_bytes() == before
