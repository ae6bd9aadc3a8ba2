"""The reference figures the study sets beside its own: the tutorial's tables and the original system's runs.

Both are what others measured, written here once; nothing in the study is tuned to them.
"""

from __future__ import annotations

from dataclasses import dataclass

#: What the tutorial reports (its text's tables: one run per setting, of ``trials`` trials).
TUTORIAL = {
    'trials': 50,
    'randomPersist_10': {'median': 56.28, 'q1': 36.76},
    'qlearning_runs': [
        {'first': (69.54, 54.63, 101.78), 'last': (42.22, 35.38, 54.46), 'all': (47.26, 34.44, 67.99)},
        {'first': (70.23, 37.73, 118.30), 'last': (64.03, 46.35, 70.29), 'all': (44.91, 37.01, 69.27)},
    ],
    'bumps': {'first': (4.2, 3.5, 1.25, 7), 'last': (0.4, 0, 0, 0), 'all': (2.36, 0, 0, 2.75), 'first_2': 5.4,
              'last_2': 0.5},
    'alpha': {0.4: (56.03, 3.40), 0.6: (52.36, 2.60), 0.8: (58.01, 1.97)},
    'beta': {0.1: (56.57, 8.53), 1.0: (73.23, 12.90), 8.0: (56.03, 3.40)},
    'gamma': {0.1: (145.91, 9.8), 0.5: (65.15, 5.4), 0.9: (56.07, 3.4)},
}


@dataclass(frozen=True)
class OriginalQLearning:
    """The original system's qlearning runs, with the tutorial's alpha, beta and gamma (our defaults)."""

    runs: int = 6
    run_lengths: str = 'two of 50 trials, four of 100-110'
    trials_range: tuple[int, int] = (50, 110)  # trials per run
    trials: int = 493  # after dropping 37 artefacts shorter than 1 s (a goal counted twice)
    median: tuple[float, float, float] = (52.7, 49.4, 55.2)  # pooled duration (s), 95 % bootstrap interval
    q1: float = 37.8
    q3: float = 76.1
    p90: float = 121.9
    max: float = 593.0
    bumps_mean: float = 3.5  # bumps per trial, pooled
    no_bump_share: float = 0.62  # trials without a bump
    runs_bumps_falling: int = 5  # runs whose last-10 mean bumps are below their first-10 mean
    last10_low: tuple[float, float] = (0.0, 0.5)  # last-10 mean bumps of the runs but one
    last10_low_runs: int = 5
    last10_high: float = 9.4  # ... and of the remaining run


@dataclass(frozen=True)
class OriginalRandomPersist:
    """The original system's randomPersist runs."""

    runs: int = 3
    trials_per_run: int = 10
    median: float = 73.2  # pooled over the 3 runs (s)
    run_medians: tuple[float, ...] = (56.3, 80.9, 81.2)
    bumps_mean: float = 30.0  # bumps per trial


#: The original system's recorded runs (fastsim + ROS, one student's published results of this practical, the source
#: of the tutorial's tables).
ORIGINAL_SOURCE = 'the original system\'s recorded runs (fastsim + ROS, one student\'s published results of this practical)'
ORIGINAL_QLEARNING = OriginalQLearning()
ORIGINAL_RANDOM_PERSIST = OriginalRandomPersist()
