"""analysis/statistics.py against values computed by hand (formulas and printed tables)."""

import math

import numpy as np
import pytest

from navigation_strategies.analysis import statistics as st


def test_t_quantiles_are_the_printed_table_values():
    for df, value in ((1, 12.706), (4, 2.776), (10, 2.228), (19, 2.093), (30, 2.042), (120, 1.980)):
        assert st.t_quantile_975(df) == pytest.approx(value, abs=5e-4)


def test_mean_ci_of_one_to_five():
    # mean 3, s = sqrt(2.5), half-width t(4) * s / sqrt(5) = 2.7764 * 0.70711 = 1.9632
    mean, low, high = st.mean_ci([1, 2, 3, 4, 5])
    assert mean == 3
    assert (low, high) == pytest.approx((3 - 1.9632, 3 + 1.9632), abs=1e-4)


def test_mean_ci_of_one_value_has_no_interval_and_of_none_no_mean():
    mean, low, high = st.mean_ci([7.0])
    assert mean == 7.0 and math.isnan(low) and math.isnan(high)
    assert all(math.isnan(v) for v in st.mean_ci([]))


def test_mean_spread_gives_the_sd_and_the_half_width():
    # mean 5, s = sqrt(32 / 7) = 2.13809, half-width t(7) * s / sqrt(8) = 2.36462 * 0.75593 = 1.78750
    mean, sd, half = st.mean_spread([2, 4, 4, 4, 5, 5, 7, 9])
    assert (mean, sd, half) == pytest.approx((5.0, 2.13809, 1.78750), abs=1e-4)
    assert st.mean_spread([3.0])[:2] == (3.0, 0.0) and math.isnan(st.mean_spread([3.0])[2])


def test_welch_interval_by_hand():
    # means 2.5 and 6; variances of the means 1.6667/4 = 0.41667 and 10/5 = 2; se = sqrt(2.41667) = 1.55456;
    # Welch-Satterthwaite df = 2.41667^2 / (0.41667^2/3 + 2^2/4) = 5.5211; t(5.5211) = 2.49982
    diff, low, high = st.welch_interval([1, 2, 3, 4], [2, 4, 6, 8, 10])
    assert diff == -3.5
    assert (low, high) == pytest.approx((-3.5 - 2.49982 * 1.55456, -3.5 + 2.49982 * 1.55456), abs=2e-3)


def test_welch_interval_needs_two_values_on_each_side():
    diff, low, high = st.welch_interval([1.0], [2.0, 3.0])
    assert diff == -1.5 and math.isnan(low) and math.isnan(high)


def test_bootstrap_resamples_whole_runs_and_is_reproducible():
    runs = [[1, 2], [3, 4], [5, 6]]
    estimate, low, high = st.bootstrap_over_runs(runs, np.median, seed=5)
    assert estimate == 3.5  # the median of the six pooled values
    # a resample of runs pools whole runs: its median lies between all-first-run (1.5) and all-last-run (5.5)
    assert 1.5 <= low < estimate < high <= 5.5
    assert st.bootstrap_over_runs(runs, np.median, seed=5) == (estimate, low, high)


def test_bootstrap_of_identical_runs_has_no_spread_and_of_one_run_no_interval():
    assert st.bootstrap_over_runs([[2, 4], [2, 4], [2, 4]], np.mean) == (3.0, 3.0, 3.0)
    estimate, low, high = st.bootstrap_over_runs([[2, 4]], np.mean)
    assert estimate == 3.0 and math.isnan(low) and math.isnan(high)


RESAMPLES = 300  # fewer than the study's: the same resamples either way, a test of a few tenths of a second


def _one_resample_at_a_time(runs_a, runs_b, statistic, seed):
    """scipy.stats.bootstrap calling the statistic once per resample (vectorized=False), on the pooled values as the
    statistics module pools them (the runs of b subtracted when given)."""
    from scipy import stats  # noqa: PLC0415

    def pooled(runs, indices):
        return statistic(np.concatenate([np.asarray(runs[i], dtype=float) for i in indices.astype(int)]))

    def resampled(indices):
        return pooled(runs_a, indices) - (pooled(runs_b, indices) if runs_b else 0.0)

    result = stats.bootstrap((np.arange(len(runs_a)),), resampled, n_resamples=RESAMPLES,
                             confidence_level=st.LEVEL, method='percentile', vectorized=False,
                             rng=np.random.default_rng(seed))
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


@pytest.mark.parametrize('statistic', [np.median, np.mean, lambda values, axis=-1: np.percentile(values, 90, axis=axis)])
@pytest.mark.parametrize('ragged', [False, True])
def test_the_vectorized_bootstrap_gives_the_intervals_of_one_resample_at_a_time_to_the_last_bit(statistic, ragged):
    rng = np.random.default_rng(4)
    runs_a = [np.round(rng.exponential(40.0, 12 + (k if ragged else 0)), 1) for k in range(5)]
    runs_b = [np.round(rng.exponential(40.0, len(r)), 1) for r in runs_a]
    _, *interval = st.bootstrap_over_runs(runs_a, statistic, seed=3, resamples=RESAMPLES)
    assert tuple(interval) == _one_resample_at_a_time(runs_a, None, statistic, seed=3)
    _, *difference = st.paired_difference_over_runs(runs_a, runs_b, statistic, seed=3, resamples=RESAMPLES)
    assert tuple(difference) == _one_resample_at_a_time(runs_a, runs_b, statistic, seed=3)


def test_exact_proportion_intervals():
    share, low, high = st.proportion_ci(5, 6)
    assert share == pytest.approx(5 / 6)
    assert high == pytest.approx(0.975 ** (1 / 6), abs=1e-9)  # upper bound for x = n - 1: p^6 = 1 - alpha/2
    assert low == pytest.approx(0.35876, abs=1e-4)
    share, low, high = st.proportion_ci(0, 10)
    assert (share, low) == (0.0, 0.0)
    assert high == pytest.approx(1 - 0.025 ** (1 / 10), abs=1e-9)  # x = 0: 1 - (alpha/2)^(1/n)


def test_quartiles_and_central_range_are_linear_percentiles():
    assert st.quartiles([1, 2, 3, 4]) == (2.5, 1.75, 3.25)
    assert st.central_range(range(41)) == pytest.approx((1.0, 39.0))
    assert st.within(39.0, range(41)) and not st.within(39.5, range(41))


def test_interval_helpers():
    assert st.contains((1.0, 0.5, 2.0), 2.0) and not st.contains((1.0, 0.5, 2.0), 2.1)
    assert st.overlap((0, 1), (1, 2)) and not st.overlap((0, 1), (1.5, 2))
