"""Synthetic recorded runs for the bag-analysis tests: known trials, Q-updates, choices and paths."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from navigation_strategies.core.contract import GUIDANCE, WALL_FOLLOWER

from navigation_strategies.core.gating import QTable

from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.io.bag_writer import RunBagWriter

ODOM_RATE = 30.0  # Hz, one pose per simulation step
CHOICE_PERIOD = 2.0  # s


@dataclass
class ExpectedRun:
    """What a synthetic run contains, to compare the analysis with."""

    info: RunInfo
    trials: list[TrialRecord]
    q_table: QTable = field(default_factory=QTable)
    odom_per_trial: dict[int, int] = field(default_factory=dict)
    strategies_per_trial: dict[int, set[int]] = field(default_factory=dict)
    end_time: float = 0.0

    @property
    def q_values(self) -> dict[str, tuple[float, float]]:
        return self.q_table.q_values()


def path_point(k: int) -> tuple[float, float]:
    """The k-th pose of a trial: up from the start (300, 40), swaying, at most 2 units per step."""
    return 300.0 + 100.0 * math.sin(k / 60.0), 40.0 + min(1.5 * k, 400.0)


def trial_records(durations, bumps, timed_out=()) -> list[TrialRecord]:
    return [
        TrialRecord(i, float(d), int(b), timed_out=i in timed_out, stalls=1 if i in timed_out else 0)
        for i, (d, b) in enumerate(zip(durations, bumps), start=1)
    ]


def write_run(
    bag: RunBagWriter,
    info: RunInfo | None,
    trials: list[TrialRecord],
    *,
    t0: float = 0.0,
    states: tuple[str, ...] = ('0000', '1110', '0007', '0102'),
    odom_before_run_info: int = 3,
) -> ExpectedRun:
    """Writes one run: odometry at 30 Hz along a line from the start, a choice (and an update) every 2 s.

    Per trial the robot starts at (300, 40) and moves up; choices alternate
    guidance / wall follower; the Q-update before each choice sets
    Q(previous state, previous action) to a known value. A teleport sample
    (the goal) opens each trial after the first, as the real recording has.
    """
    expected = ExpectedRun(info or RunInfo('', ''), trials)
    t = t0
    for i in range(odom_before_run_info):  # the recorder starts before the gating node
        bag.odom(t, 300.0, 40.0, 0.0)
        t += 1 / ODOM_RATE
    if info is not None:
        bag.run_info(t, info)
    n_choice = 0
    previous: tuple[str, int] | None = None
    for trial in trials:
        start = t
        if trial.trial > 1:
            bag.odom(start + 0.001, 300.0, 480.0, 0.0)  # still at the goal: before the teleport
        steps = int(trial.duration * ODOM_RATE)
        next_choice = start
        used = set()
        for k in range(1, steps + 1):
            now = start + (k - 0.5) / ODOM_RATE  # half a step off the trial boundaries
            if now >= next_choice:
                state = states[n_choice % len(states)]
                strategy = GUIDANCE if n_choice % 2 == 0 else WALL_FOLLOWER
                if previous is not None:
                    value = round(0.01 * (n_choice + 1) * (-1) ** n_choice, 6)
                    bag.q_update(now - 0.002, previous[0], previous[1], value, next_state=state, reward=0.0)
                    expected.q_table.record_update(previous[0], previous[1], state, value)
                bag.choice(now - 0.001, strategy, state)
                expected.q_table.record_choice(state)
                previous = (state, strategy)
                n_choice += 1
                next_choice = now + CHOICE_PERIOD
            x, y = path_point(k)
            bag.odom(now, x, y, math.pi / 2)
            used.add(previous[1])
        expected.odom_per_trial[trial.trial] = steps
        expected.strategies_per_trial[trial.trial] = used
        t = start + trial.duration
        bag.trial(t, trial)
    expected.end_time = t
    return expected


def write_run_bag(
    path: Path, info: RunInfo | None, trials: list[TrialRecord], *, legacy: bool = False, **kwargs
) -> ExpectedRun:
    with RunBagWriter(path, legacy=legacy) as bag:
        return write_run(bag, info, trials, **kwargs)


def qlearning_info(run_id: str = '20261212-093000', nb_trials: int = 12, **kwargs) -> RunInfo:
    return RunInfo(run_id, 'qlearning', alpha=0.4, beta=8.0, gamma=0.9, nb_trials=nb_trials, seed=7, **kwargs)
