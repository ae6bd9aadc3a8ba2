"""The run outputs (docs/outputs.md): number format, statistics rows and the CSV files, against the tutorial's examples."""

from __future__ import annotations

import numpy as np
import pytest

from navigation_strategies.io import results_csv as results
from navigation_strategies.core.gating import QTable

# The tutorial's bump table (50 trials): averages 4.2 / 0.4 / 2.36, quartiles 1.25, 2.75, ...
from navigation_strategies.core.records import RunInfo, TrialRecord

# The tutorial's bump table (50 trials): averages 4.2 / 0.4 / 2.36, quartiles 1.25, 2.75, ...
FIRST_10_BUMPS = [0, 10, 1, 7, 2, 8, 3, 0, 4, 7]  # sorted 0 0 1 2 3 4 7 7 8 10: mean 4.2, median 3.5, Q1 1.25, Q3 7
MIDDLE_30_BUMPS = [0] * 23 + [3, 9, 10, 10, 10, 15, 15]
LAST_10_BUMPS = [0] * 8 + [2, 2]  # mean 0.4, median 0, quartiles 0
TUTORIAL_BUMPS = FIRST_10_BUMPS + MIDDLE_30_BUMPS + LAST_10_BUMPS

INFO = RunInfo('20261212-093000', 'qlearning', alpha=0.4, beta=8, gamma=0.9, nb_trials=50, seed=1)


def read(path) -> str:
    return path.read_bytes().decode()


@pytest.mark.parametrize(
    ('value', 'text'),
    [
        (69.5412, '69.54'),
        (42.2, '42.2'),
        (42.20, '42.2'),
        (56, '56'),
        (56.0, '56'),
        (100.0, '100'),
        (101.775, '101.78'),
        (0, '0'),
        (0.0, '0'),
        (0.004, '0'),
        (-0.004, '0'),
        (-0.0, '0'),
        (0.005, '0.01'),
        (0.1, '0.1'),
        (-1.256, '-1.26'),
        (-3.5, '-3.5'),
        (1234567.891, '1234567.89'),
        (np.float64(2.75), '2.75'),
        (np.int64(7), '7'),
    ],
)
def test_truncate_formats_like_the_tutorial(value, text):
    assert results.truncate(value) == text


def test_params_tag_prints_numbers_as_python_floats():
    assert results.params_tag(0.4, 8, 0.9) == 'a_0.4_b_8.0_g_0.9'
    assert results.params_tag(1, 0.1, 0) == 'a_1.0_b_0.1_g_0.0'
    assert INFO.params_tag == 'a_0.4_b_8.0_g_0.9'


def test_trial_blocks_only_all_up_to_10_trials():
    assert [b.label for b in results.trial_blocks(0)] == []
    assert [b.label for b in results.trial_blocks(1)] == ['All']
    assert [b.label for b in results.trial_blocks(10)] == ['All']
    assert [b.label for b in results.trial_blocks(11)] == ['All', '1 to 10', '2 to 11']
    assert [b.label for b in results.trial_blocks(50)] == ['All', '1 to 10', '41 to 50']


def test_bump_table_of_the_tutorial(tmp_path):
    trials = [TrialRecord(i, 50.0, b) for i, b in enumerate(TUTORIAL_BUMPS, start=1)]
    results.write_run_outputs(tmp_path, INFO, trials)
    text = read(tmp_path / '20261212-093000_Bumps_qlearning_a_0.4_b_8.0_g_0.9.csv')
    assert text == (
        'Trials,Average,Median,1st Quartile,3rd Quartile\r\n'
        'All,2.36,0,0,2.75\r\n'
        '1 to 10,4.2,3.5,1.25,7\r\n'
        '41 to 50,0.4,0,0,0\r\n'
    )


def test_durations_are_truncated_before_the_percentiles():
    # raw: Q1 = 1.006 + 0.25 * 0.994 = 1.2545 -> 1.25; truncated first: 1.01 + 0.25 * 0.99 = 1.2575 -> 1.26
    (row,) = results.duration_stats_rows([1.006, 2.0])
    assert row == results.StatsRow('All', '1.5', '1.26', '1.75')


def test_stats_file_with_few_trials_has_only_all(tmp_path):
    trials = [TrialRecord(i, d, 0) for i, d in enumerate([56.28, 36.76, 80.0, 41.5], start=1)]
    paths = results.write_run_outputs(tmp_path, RunInfo('r', 'randomPersist'), trials)
    assert [p.name for p in paths] == [
        'r_Trials_randomPersist_a_0.4_b_8.0_g_0.9.csv',
        'r_Stats_randomPersist_a_0.4_b_8.0_g_0.9.csv',
        'r_Bumps_randomPersist_a_0.4_b_8.0_g_0.9.csv',
    ]
    median = np.percentile([56.28, 36.76, 80.0, 41.5], [50, 25, 75])
    assert read(paths[1]) == (
        'Trials,Median,1st Quartile,3rd Quartile\r\n'
        f'All,{results.truncate(median[0])},{results.truncate(median[1])},{results.truncate(median[2])}\r\n'
    )
    assert read(paths[1]) == 'Trials,Median,1st Quartile,3rd Quartile\r\nAll,48.89,40.31,62.21\r\n'


def test_stats_file_with_more_than_10_trials(tmp_path):
    durations = [70.5, 69.54, 54.63, 101.78, 120.0, 60.0, 33.3, 45.0, 88.8, 99.9, 42.22, 35.38]
    trials = [TrialRecord(i, d, 0) for i, d in enumerate(durations, start=1)]
    (_, stats, _) = results.write_run_outputs(tmp_path, RunInfo('r', 'random'), trials)
    lines = read(stats).split('\r\n')
    assert [line.split(',')[0] for line in lines[1:-1]] == ['All', '1 to 10', '3 to 12']
    first = np.percentile(durations[:10], [50, 25, 75])
    assert lines[2] == '1 to 10,' + ','.join(results.truncate(v) for v in first)
    last = np.percentile(durations[-10:], [50, 25, 75])
    assert lines[3] == '3 to 12,' + ','.join(results.truncate(v) for v in last)


def test_trials_file_truncates_durations_and_keeps_timeouts(tmp_path):
    trials = [TrialRecord(1, 69.5412, 4), TrialRecord(2, 600.0, 31, timed_out=True), TrialRecord(3, 42.2, 0)]
    paths = results.write_run_outputs(tmp_path, RunInfo('r', 'guidance'), trials)
    assert read(paths[0]) == 'Trial,Duration,Number of bumps into walls\r\n1,69.54,4\r\n2,600,31\r\n3,42.2,0\r\n'
    assert read(paths[1]) == 'Trials,Median,1st Quartile,3rd Quartile\r\nAll,69.54,55.87,334.77\r\n'


def test_q_values_file_tutorial_states_first_then_visit_order(tmp_path):
    table = QTable()
    table.record_choice('0102')
    table.record_update('0102', 1, '0000', 0.1 + 0.2)
    table.record_update('0000', 0, '1007', np.float64(-0.25))
    table.record_choice('1117')
    trials = [TrialRecord(i, 10.0, 0) for i in range(1, 4)]
    paths = results.write_run_outputs(tmp_path / 'new' / 'dir', INFO, trials, table.q_values())
    assert paths[-1].name == '20261212-093000_Q-values_nbTrials_3_a_0.4_b_8.0_g_0.9.csv'
    assert read(paths[-1]) == (
        'State,Wall follower,Guidance\r\n'
        '1110,0.0,0.0\r\n'  # never visited
        '1117,0.0,0.0\r\n'
        '0000,-0.25,0.0\r\n'
        '0007,0.0,0.0\r\n'
        '0102,0.0,0.30000000000000004\r\n'  # repr of the float, as the tutorial's csv.writer
        '1007,0.0,0.0\r\n'
    )


def test_q_values_file_without_any_q_value(tmp_path):
    paths = results.write_run_outputs(tmp_path, INFO, [])
    assert paths[-1].name == '20261212-093000_Q-values_nbTrials_0_a_0.4_b_8.0_g_0.9.csv'
    assert read(paths[-1]).split('\r\n')[1:5] == ['1110,0.0,0.0', '1117,0.0,0.0', '0000,0.0,0.0', '0007,0.0,0.0']


def test_no_trial_writes_headers_only(tmp_path):
    paths = results.write_run_outputs(tmp_path, RunInfo('r', 'random'), [])
    assert [read(p) for p in paths] == [
        'Trial,Duration,Number of bumps into walls\r\n',
        'Trials,Median,1st Quartile,3rd Quartile\r\n',
        'Trials,Average,Median,1st Quartile,3rd Quartile\r\n',
    ]


def test_q_table_visit_order_state_then_next_state_then_choice():
    table = QTable()
    table.record_update('0001', 0, '0002', 1.0)
    table.record_choice('0003')
    table.record_update('0002', 1, '0001', 2.0)
    assert table.q_values() == {'0001': (1.0, 0.0), '0002': (0.0, 2.0), '0003': (0.0, 0.0)}
    assert list(table.q_values()) == ['0001', '0002', '0003']


def test_averages_for_the_compare_tables():
    trials = [TrialRecord(1, 1.006, 3), TrialRecord(2, 1.006, 4), TrialRecord(3, 1.0, 4)]
    # durations truncated first: mean(1.01, 1.01, 1) = 1.0067 -> 1.01 (raw mean 1.004 would give 1)
    assert results.average_duration_and_bumps(trials) == ('1.01', '3.67')
    assert results.average_duration_and_bumps([]) == ('', '')


def test_read_trials_csv_round_trip_and_errors(tmp_path):
    trials = [TrialRecord(1, 69.5412, 4), TrialRecord(2, 600.0, 31)]
    path = results.write_run_outputs(tmp_path, RunInfo('r', 'random'), trials)[0]
    assert results.read_trials_csv(path) == [TrialRecord(1, 69.54, 4), TrialRecord(2, 600.0, 31)]
    stats = tmp_path / 'r_Stats_random_a_0.4_b_8.0_g_0.9.csv'
    with pytest.raises(results.ResultsError, match='is not a Trials CSV'):
        results.read_trials_csv(stats)
    bad = tmp_path / 'bad.csv'
    bad.write_text('Trial,Duration,Number of bumps into walls\r\n1,x,2\r\n')
    with pytest.raises(results.ResultsError, match='line 2'):
        results.read_trials_csv(bad)
    with pytest.raises(results.ResultsError, match='cannot read'):
        results.read_trials_csv(tmp_path / 'missing.csv')
