"""The study report's reading of the graph-vs-headless benchmark numbers."""

from navigation_strategies.experiments.study import graph_lines


def row(gating, low, high):
    return {'gating': gating, 'trials': [60, 60], 'median': [47.0, 49.0], 'mean': [54.0, 61.0],
            'mean_difference': [(low + high) / 2, low, high], 'bumps': [3.5, 5.1], 'timeouts': [0, 0]}


def test_an_interval_including_zero_reads_as_agreement_and_one_excluding_it_as_a_difference():
    lines = graph_lines({'rtf': 20, 'rows': [row('qlearning', -17.7, 4.4), row('randomPersist', 12.0, 30.0)]})
    assert lines[0].startswith('qlearning: graph - headless mean duration -6.6 [-17.7, +4.4] s over 60 / 60 trials')
    assert 'agree within the noise' in lines[0]
    assert 'differ (the interval excludes 0)' in lines[1]


def test_the_bump_difference_is_read_too_when_the_benchmark_stored_it():
    stored = row('randomPersist', -14.1, 25.4) | {'bumps_difference': [14.9, -7.1, 36.8]}
    (line,) = graph_lines({'rtf': 20, 'rows': [stored]})
    assert line.endswith('bumps per trial 3.5 vs 5.1 (+14.9 [-7.1, +36.8], within the noise).')


def test_no_benchmark_numbers_no_reading():
    assert graph_lines(None) == []
