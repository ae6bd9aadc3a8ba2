"""The statistics of the study, the sweep summaries and the benchmarks, on scipy.stats (pure: numpy, scipy).

Every interval is a two-sided 95 % interval (``LEVEL``) and is returned as
``(estimate, low, high)``; an interval that cannot be computed (too few
values) has NaN bounds, never an exception.

* :func:`t_quantile_975`, :func:`mean_ci`, :func:`mean_spread`: the mean of
  independent values (one per seed) and its Student t interval;
* :func:`welch_interval`: the difference of two means, Welch's t interval
  (unequal variances);
* :func:`bootstrap_over_runs`: a statistic of the values pooled over runs
  (e.g. the median trial duration of every seed's trials), with a percentile
  bootstrap interval that resamples whole runs (seeds), since the trials of a
  run are not independent; seeded, so a report is reproducible;
* :func:`proportion_ci`: a count out of n with its exact (Clopper-Pearson)
  interval;
* :func:`central_range`, :func:`within`: descriptive helpers for the
  tutorial's tables (whose :func:`quartiles` are the results CSVs').
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy import stats

from navigation_strategies.io.results_csv import quartiles  # the tutorial's definition, as the Stats files use it

LEVEL = 0.95
#: Bootstrap resamples (the study's intervals move by less than their last printed digit beyond this).
BOOTSTRAP_RESAMPLES = 2000

Interval = tuple[float, float, float]
#: A statistic of pooled values: ``statistic(values, axis=-1)`` reduces along that axis (np.median, np.mean, ...).
Statistic = Callable[..., float | np.ndarray]
_NAN_INTERVAL = (math.nan, math.nan)


def t_quantile_975(df: float) -> float:
    """Student's t 97.5 % quantile with ``df`` degrees of freedom (the half-width factor of a 95 % interval)."""
    return float(stats.t.ppf(0.5 + LEVEL / 2, df))


def mean_ci(values: Sequence[float]) -> Interval:
    """Mean and its 95 % t interval (the values independent, e.g. one per seed); NaN bounds below 2 values."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return (math.nan, *_NAN_INTERVAL)
    mean = float(values.mean())
    if len(values) < 2:
        return (mean, *_NAN_INTERVAL)
    half = t_quantile_975(len(values) - 1) * float(values.std(ddof=1)) / math.sqrt(len(values))
    return mean, mean - half, mean + half


def mean_spread(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean, sample standard deviation (0 for one value) and the 95 % t half-width of the mean (NaN for one)."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return math.nan, math.nan, math.nan
    mean = float(values.mean())
    if len(values) == 1:
        return mean, 0.0, math.nan
    sd = float(values.std(ddof=1))
    return mean, sd, t_quantile_975(len(values) - 1) * sd / math.sqrt(len(values))


def welch_interval(a: Sequence[float], b: Sequence[float]) -> Interval:
    """mean(a) - mean(b) with Welch's 95 % t interval (independent samples, unequal variances)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if len(a) < 2 or len(b) < 2:
        diff = float(a.mean() - b.mean()) if len(a) and len(b) else math.nan
        return (diff, *_NAN_INTERVAL)
    result = stats.ttest_ind(a, b, equal_var=False)
    low, high = result.confidence_interval(LEVEL)
    return float(a.mean() - b.mean()), float(low), float(high)


def _pooled(runs: Sequence[np.ndarray], indices: np.ndarray, statistic: Statistic) -> np.ndarray:
    """The statistic of each resample's pooled values: ``indices`` (resamples x runs) picks runs, whose values are
    pooled in that order. Runs of one length are pooled in one array (resamples x values) and the statistic runs along
    its last axis once; runs of different lengths, one resample at a time."""
    picked = indices.astype(int)
    if len({len(r) for r in runs}) == 1:
        pooled = np.stack(runs)[picked]  # resamples x runs x values
        return np.asarray(statistic(pooled.reshape(*picked.shape[:-1], -1), axis=-1))
    rows = picked.reshape(-1, picked.shape[-1])
    values = [statistic(np.concatenate([runs[i] for i in row]), axis=-1) for row in rows]
    return np.asarray(values, dtype=float).reshape(picked.shape[:-1])


def _percentile_interval(statistic_of_indices: Callable[..., np.ndarray], runs: int, seed: int,
                         resamples: int) -> tuple[float, float]:
    """scipy.stats.bootstrap's 95 % percentile interval of a statistic of resampled run indices (vectorized: all
    resamples in one call; the same resamples as one call per resample, drawn from the same seed)."""
    result = stats.bootstrap((np.arange(runs),), statistic_of_indices, n_resamples=resamples, confidence_level=LEVEL,
                             method='percentile', vectorized=True, rng=np.random.default_rng(seed))
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def bootstrap_over_runs(runs: Sequence[Sequence[float]], statistic: Statistic = np.median,
                        seed: int = 0, resamples: int = BOOTSTRAP_RESAMPLES) -> Interval:
    """The statistic of the values pooled over the runs, and its 95 % percentile bootstrap interval.

    A resample draws len(runs) runs with replacement and pools their values (the trials of one run are not
    independent; the runs are). NaN bounds with fewer than 2 runs. ``statistic(values, axis=-1)`` reduces along an
    axis, as numpy's reductions do.
    """
    arrays = [np.asarray(r, dtype=float) for r in runs]
    if not arrays:
        return (math.nan, *_NAN_INTERVAL)
    estimate = float(statistic(np.concatenate(arrays), axis=-1))
    if len(arrays) < 2:
        return (estimate, *_NAN_INTERVAL)

    def pooled_statistic(indices: np.ndarray, axis: int) -> np.ndarray:
        return _pooled(arrays, np.moveaxis(indices, axis, -1), statistic)

    return (estimate, *_percentile_interval(pooled_statistic, len(arrays), seed, resamples))


def paired_difference_over_runs(runs_a: Sequence[Sequence[float]], runs_b: Sequence[Sequence[float]],
                                statistic: Statistic = np.median, seed: int = 0,
                                resamples: int = BOOTSTRAP_RESAMPLES) -> Interval:
    """statistic(pooled a) - statistic(pooled b) and its 95 % percentile bootstrap interval, runs paired by index.

    ``runs_a[i]`` and ``runs_b[i]`` are runs of the same seed: a resample draws seed indices with replacement and
    takes both runs of each (what the seed decides is shared, so the interval is that of the setting's effect).
    """
    a = [np.asarray(r, dtype=float) for r in runs_a]
    b = [np.asarray(r, dtype=float) for r in runs_b]
    if len(a) != len(b) or not a:
        return (math.nan, *_NAN_INTERVAL)
    estimate = float(statistic(np.concatenate(a), axis=-1) - statistic(np.concatenate(b), axis=-1))
    if len(a) < 2:
        return (estimate, *_NAN_INTERVAL)

    def difference(indices: np.ndarray, axis: int) -> np.ndarray:
        picked = np.moveaxis(indices, axis, -1)
        return _pooled(a, picked, statistic) - _pooled(b, picked, statistic)

    return (estimate, *_percentile_interval(difference, len(a), seed, resamples))


def proportion_ci(count: int, n: int) -> Interval:
    """count / n and its exact (Clopper-Pearson) 95 % interval."""
    if n <= 0:
        return (math.nan, *_NAN_INTERVAL)
    interval = stats.binomtest(int(count), int(n)).proportion_ci(LEVEL, method='exact')
    return count / n, float(interval.low), float(interval.high)


def central_range(values: Sequence[float]) -> tuple[float, float]:
    """The central 95 % of the values (2.5th and 97.5th percentiles): where a single run falls."""
    low, high = np.percentile(np.asarray(values, dtype=float), [100 * (1 - LEVEL) / 2, 100 * (1 + LEVEL) / 2])
    return float(low), float(high)


def within(value: float, values: Sequence[float]) -> bool:
    """True if ``value`` lies in the central 95 % of ``values``."""
    low, high = central_range(values)
    return low <= value <= high


def contains(interval: Interval, value: float) -> bool:
    """True if the interval (estimate, low, high) contains ``value``."""
    return interval[1] <= value <= interval[2]


def overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """True if the ranges (low, high) a and b share a point."""
    return a[0] <= b[1] and b[0] <= a[1]
