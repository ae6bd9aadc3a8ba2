"""``import navstrat``'s sweep: its batch option (the facade's other names run in the wheel's venv, test_packaging)."""

import pytest

import navstrat

TINY = {'trials': [2], 'max_trial_duration': [120.0]}


@pytest.mark.parametrize('batch', [0, -1, 1.5, True, '2'])
def test_sweep_refuses_a_batch_that_is_not_a_whole_number_of_runs_before_running(tmp_path, batch):
    with pytest.raises(ValueError, match='batch must be a whole number of runs'):
        navstrat.sweep(tmp_path / 'out', seeds=[0], batch=batch, **TINY)
    assert not (tmp_path / 'out').exists()


def test_sweep_gives_the_same_runs_whatever_the_batch(tmp_path):
    alone = navstrat.sweep(tmp_path / 'one', seeds=[0, 1, 2], jobs=1, batch=1, **TINY)
    together = navstrat.sweep(tmp_path / 'three', seeds=[0, 1, 2], jobs=1, batch=3, **TINY)
    assert [r.info.seed for r in together] == [0, 1, 2]
    assert [r.trials for r in together] == [r.trials for r in alone]
    assert [r.q_values for r in together] == [r.q_values for r in alone]
    assert len({tuple(t.duration for t in r.trials) for r in alone}) > 1  # three different runs, not one thrice
