"""Runs from the messages of recordings: trials, Q-table, trajectories, active strategy (pure; see :mod:`.bag_reader`).

From the messages of all bags, bag after bag in the order given
(:func:`assemble_runs`, :func:`analyse_bags`):

* a ``run_info`` message starts a run; another with the same ``run_id``
  (a latched re-publication, the next file of a split recording) continues
  it;
* messages before any ``run_info`` (the recorder often starts first) go to
  the run announced next; if they include trials and the next run_info
  announces another run, or none comes, they form a run of their own,
  with default parameters and a warning;
* a bag whose first message is older than the last one seen starts a new
  recording (runs recorded with sim time all start near 0), so its
  messages before its own ``run_info`` are not added to the previous run;
* trials come from the Trial messages (deduplicated by number); trial k
  spans the bag time from the end of trial k-1 (the first one: from
  ``end - duration``, not before the run's first message) to its Trial
  message; the Q-table is the replay of QUpdate messages (value = Q after
  the update), with states in first-visit order (as state or next_state of
  an update, or state of a choice: :class:`~navigation_strategies.core.gating.QTable`); the active
  strategy at a time is the one of the latest Choice message.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navstrat_sim.contract import Pose
from navigation_strategies.core.contract import (
    CHOICE_TOPIC,
    PINNED_STATES,
    NO_STRATEGY,
    Q_UPDATE_TOPIC,
    RUN_INFO_TOPIC,
    TELEPORT_JUMP,
    TRIAL_TOPIC,
)
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.bag_reader import (
    ODOM_TOPIC,
    BagAnalysisError,
    BagMessage,
    Problem,
    error_problem,
    iter_bag_messages,
    warning_problem,
)
from navigation_strategies.core.gating import QTable

@dataclass(frozen=True)
class StrategyTrack:
    """The active strategy over bag time: ``strategy[i]`` from ``times_ns[i]`` on (Choice messages)."""

    times_ns: np.ndarray  # int64, sorted
    strategy: np.ndarray  # int8, 0 wall follower, 1 guidance

    def at(self, times_ns: np.ndarray) -> np.ndarray:
        """The active strategy at each time; NO_STRATEGY before the first choice."""
        index = np.searchsorted(self.times_ns, times_ns, side='right') - 1
        active = np.full(len(times_ns), NO_STRATEGY, dtype=np.int8)
        known = index >= 0
        active[known] = self.strategy[index[known]]
        return active


@dataclass(frozen=True)
class Trajectory:
    """The robot's path during one trial, with the strategy active at each pose."""

    trial: int
    t: np.ndarray  # s since the trial's start
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    strategy: np.ndarray  # int8 per pose: 0 wall follower, 1 guidance, NO_STRATEGY unknown

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class TrialSpan:
    """A trial's bag-time interval (ns), bounds included."""

    trial: int
    start_ns: int
    end_ns: int


@dataclass
class RunRecording:
    """One run reconstructed from a recording."""

    info: RunInfo
    info_recorded: bool  # False: no run_info in the bags, parameters are defaults
    bags: tuple[Path, ...]
    trials: list[TrialRecord]
    q_values: dict[str, tuple[float, float]]  # visited-state order
    q_update_count: int
    first_messages_missing: bool  # a Q-update of a state never chosen before: the recording started late
    spans: dict[int, TrialSpan]
    odom_times_ns: np.ndarray
    odom_poses: np.ndarray  # (n, 3): x, y, theta
    strategies: StrategyTrack

    @property
    def trial_numbers(self) -> list[int]:
        return [t.trial for t in self.trials]

    def trajectory(self, trial: int) -> Trajectory:
        """The path of one trial; :class:`BagAnalysisError` for a trial the run does not have."""
        span = self.spans.get(trial)
        if span is None:
            numbers = self.trial_numbers
            have = f'{numbers[0]} to {numbers[-1]}' if numbers else 'none'
            msg = f'run {self.info.run_id} has no trial {trial} (its trials: {have})'
            raise BagAnalysisError(msg)
        lo = np.searchsorted(self.odom_times_ns, span.start_ns, side='left')
        hi = np.searchsorted(self.odom_times_ns, span.end_ns, side='right')
        times, poses = self.odom_times_ns[lo:hi], self.odom_poses[lo:hi]
        # The first samples of a trial may still show the pose before the teleport to the start.
        jumps = np.flatnonzero(np.hypot(*np.diff(poses[:, :2], axis=0).T) > TELEPORT_JUMP) if len(poses) > 1 else []
        if len(jumps) and times[jumps[0] + 1] - span.start_ns < 2 * 10**9:
            times, poses = times[jumps[0] + 1 :], poses[jumps[0] + 1 :]
        return Trajectory(
            trial=trial,
            t=(times - span.start_ns) / 1e9,
            x=poses[:, 0].copy(),
            y=poses[:, 1].copy(),
            theta=poses[:, 2].copy(),
            strategy=self.strategies.at(times),
        )

    def write_outputs(self, out_dir: str | Path) -> list[Path]:
        """The tutorial's CSVs, through the same writer as the gating node."""
        return results.write_run_outputs(out_dir, self.info, self.trials, self.q_values)


def _run_info_from_message(message) -> RunInfo:
    defaults = RunInfo(run_id='', gating_type='')
    values = {}
    for name in RunInfo.__dataclass_fields__:
        value = getattr(message, name, getattr(defaults, name))
        kind = type(getattr(defaults, name))
        values[name] = kind(value)
    return RunInfo(**values)


def _trial_from_message(message) -> TrialRecord:
    return TrialRecord(
        trial=int(message.trial),
        duration=float(message.duration),
        bumps=int(message.bumps),
        timed_out=bool(message.timed_out),
        stalls=int(getattr(message, 'stalls', 0)),
    )


class _QEvent(NamedTuple):
    time_ns: int
    state: str
    action: int | None  # None: a choice
    next_state: str
    value: float


@dataclass
class _RunBuilder:
    """Collects the messages of one run; ``info`` None until its run_info is seen."""

    info: RunInfo | None
    bags: list[Path] = field(default_factory=list)
    first_time_ns: int | None = None
    trials: dict[int, tuple[TrialRecord, int]] = field(default_factory=dict)
    q_events: list[_QEvent] = field(default_factory=list)
    q_update_count: int = 0
    choice_times: list[int] = field(default_factory=list)
    choice_strategies: list[int] = field(default_factory=list)
    odom_times: list[int] = field(default_factory=list)
    odom_poses: list[Pose] = field(default_factory=list)
    duplicate_trials: int = 0

    def touch(self, bag: Path, time_ns: int) -> None:
        if bag not in self.bags:
            self.bags.append(bag)
        if self.first_time_ns is None or time_ns < self.first_time_ns:
            self.first_time_ns = time_ns

    def add(self, bag: Path, message: BagMessage) -> None:
        self.touch(bag, message.time_ns)
        topic, time_ns, body = message
        if topic == ODOM_TOPIC:
            self.odom_times.append(time_ns)
            self.odom_poses.append(body)
        elif topic == TRIAL_TOPIC:
            self._add_trial(_trial_from_message(body), time_ns)
        elif topic == Q_UPDATE_TOPIC:
            self.q_update_count += 1
            self.q_events.append(
                _QEvent(time_ns, str(body.state), int(body.action), str(body.next_state), float(body.value))
            )
        elif topic == CHOICE_TOPIC:
            self.q_events.append(_QEvent(time_ns, str(body.state), None, '', 0.0))
            self.choice_times.append(time_ns)
            self.choice_strategies.append(int(body.strategy))

    def _add_trial(self, trial: TrialRecord, end_ns: int) -> None:
        if trial.trial in self.trials:
            self.duplicate_trials += 1
        else:
            self.trials[trial.trial] = (trial, end_ns)

    def absorb(self, other: _RunBuilder) -> None:
        """Takes the messages of ``other`` (recorded without a run_info before this run's) as its own."""
        for bag in other.bags:
            self.touch(bag, other.first_time_ns)
        for trial, end_ns in other.trials.values():
            self._add_trial(trial, end_ns)
        self.duplicate_trials += other.duplicate_trials
        self.q_events += other.q_events
        self.q_update_count += other.q_update_count
        self.choice_times += other.choice_times
        self.choice_strategies += other.choice_strategies
        self.odom_times += other.odom_times
        self.odom_poses += other.odom_poses

    def has_trials_or_learning(self) -> bool:
        return bool(self.trials or self.q_update_count)

    def build(self, fallback_id: str) -> RunRecording:
        info = self.info
        if info is None:
            gating = 'qlearning' if self.q_update_count else 'unknown'
            info = RunInfo(run_id=fallback_id, gating_type=gating, nb_trials=len(self.trials))
        trials_by_number = dict(sorted(self.trials.items()))
        spans: dict[int, TrialSpan] = {}
        previous: tuple[int, int] | None = None  # (number, end)
        run_start = self.first_time_ns or 0
        for number, (trial, end_ns) in trials_by_number.items():
            if previous is not None and previous[0] == number - 1:
                start_ns = previous[1]
            else:
                start_ns = max(run_start, end_ns - round(trial.duration * 1e9))
            spans[number] = TrialSpan(number, start_ns, end_ns)
            previous = (number, end_ns)
        q_table = QTable()
        update_before_its_choice = False  # the node chooses in a state before it updates it
        for event in sorted(self.q_events, key=lambda e: e.time_ns):  # stable: ties keep bag order
            if event.action is None:
                q_table.record_choice(event.state)
            else:
                update_before_its_choice = update_before_its_choice or not q_table.has_visited(event.state)
                q_table.record_update(event.state, event.action, event.next_state, event.value)
        odom_times = np.asarray(self.odom_times, dtype=np.int64)
        odom_order = np.argsort(odom_times, kind='stable')
        choice_times = np.asarray(self.choice_times, dtype=np.int64)
        choice_order = np.argsort(choice_times, kind='stable')
        return RunRecording(
            info=info,
            info_recorded=self.info is not None,
            bags=tuple(self.bags),
            trials=[trial for trial, _ in trials_by_number.values()],
            q_values=q_table.q_values(),
            q_update_count=self.q_update_count,
            first_messages_missing=update_before_its_choice,
            spans=spans,
            odom_times_ns=odom_times[odom_order],
            odom_poses=np.asarray(self.odom_poses, dtype=float).reshape(-1, 3)[odom_order],
            strategies=StrategyTrack(
                choice_times[choice_order], np.asarray(self.choice_strategies, dtype=np.int8)[choice_order]
            ),
        )


def assemble_runs(messages: Iterable[tuple[Path, BagMessage]], problems: list[Problem]) -> list[RunRecording]:
    """Splits the messages of one or more bags into runs (see the module doc for the rules)."""
    announced: dict[str, _RunBuilder] = {}  # by run_id
    order: list[_RunBuilder] = []  # every run, in order of appearance
    current: _RunBuilder | None = None
    current_bag: Path | None = None
    latest_time: int | None = None

    def close_unannounced(builder: _RunBuilder | None) -> None:
        if builder is not None and builder.info is None and builder.has_trials_or_learning():
            order.append(builder)

    for bag, message in messages:
        if bag != current_bag:
            current_bag = bag
            if latest_time is not None and message.time_ns < latest_time:
                # time went back: a new recording, whose messages before its run_info are not the previous run's
                close_unannounced(current)
                current = None
        latest_time = message.time_ns if latest_time is None else max(latest_time, message.time_ns)
        if message.topic != RUN_INFO_TOPIC:
            if current is None:
                current = _RunBuilder(None)
            current.add(bag, message)
            continue
        info = _run_info_from_message(message.message)
        target = announced.get(info.run_id)
        if target is None:
            target = announced[info.run_id] = _RunBuilder(info)
            if current is not None and current.info is None and current.trials:
                close_unannounced(current)  # trials before a new run's run_info: another, unannounced run
                current = None
            order.append(target)
        elif target.info != info:
            problems.append(warning_problem(f'run {info.run_id}: run_info messages disagree; the first one is used'))
        if current is not None and current.info is None:
            target.absorb(current)  # recorded before its run_info
        target.touch(bag, message.time_ns)
        current = target
    close_unannounced(current)

    runs = []
    for builder in order:
        fallback_id = builder.bags[0].name.split('.')[0] if builder.bags else 'run'
        run = builder.build(fallback_id)
        if not run.info_recorded:
            problems.append(
                warning_problem(
                    f'{", ".join(str(b) for b in builder.bags)}: trial messages but no run_info; analysed as one run '
                    f'with run id {run.info.run_id!r}, gating type {run.info.gating_type!r} and default parameters '
                    f'({run.info.params_tag})'
                )
            )
        if run.first_messages_missing and run.info.gating_type == 'qlearning':
            problems.append(
                warning_problem(
                    f'run {run.info.run_id}: the recording misses the first learning messages (a Q-update of a state '
                    'never chosen before; a re-recording made without `rosbag play -d 3`?): the Q-values may differ '
                    "from the node's"
                )
            )
        if builder.duplicate_trials:
            problems.append(
                warning_problem(f'run {run.info.run_id}: {builder.duplicate_trials} repeated trial message(s) ignored')
            )
        numbers = run.trial_numbers
        if not numbers:
            problems.append(warning_problem(f'run {run.info.run_id}: no finished trial in the recording'))
        elif numbers != list(range(1, len(numbers) + 1)):
            problems.append(
                warning_problem(
                    f'run {run.info.run_id}: the recording has {len(numbers)} trials, numbered {numbers[0]} to '
                    f'{numbers[-1]}, not 1 to {len(numbers)} (some are missing); the statistics use those recorded'
                )
            )
        runs.append(run)
    return runs


class BagAnalysis(NamedTuple):
    """The runs found in a set of bags, and the problems met."""

    runs: list[RunRecording]
    problems: list[Problem]


def analyse_bags(paths: Sequence[str | Path]) -> BagAnalysis:
    """Reads the bags (in the order given) and reconstructs their runs; never raises for bad input.

    Identical paths given twice are read once. No run at all adds an error.
    """
    problems: list[Problem] = []
    unique_paths = list(dict.fromkeys(Path(p) for p in paths))
    runs = assemble_runs(iter_bag_messages(unique_paths, problems), problems)
    if not runs and not any(p.severity == 'error' for p in problems):
        problems.append(
            error_problem(
                f'no run found in {", ".join(str(p) for p in unique_paths)}: '
                f'no {RUN_INFO_TOPIC} and no {TRIAL_TOPIC} message'
            )
        )
    return BagAnalysis(runs, problems)


def summary_lines(run: RunRecording) -> list[str]:
    """The summary of a run: trials, duration and bump statistics per block, the tutorial's Q-values."""
    info, trials = run.info, run.trials
    timed_out = sum(t.timed_out for t in trials)
    stalls = sum(t.stalls for t in trials)
    bags = ', '.join(str(b) for b in run.bags)
    lines = [
        f'run {info.run_id}: {info.gating_type} {info.params_tag} seed {info.seed}, '
        f'{len(trials)} trial(s) of {info.nb_trials} planned ({timed_out} timed out, {stalls} stall(s)) - {bags}'
    ]
    if trials:
        durations = {r.trials: r for r in results.duration_stats_rows([t.duration for t in trials])}
        bumps = {r.trials: r for r in results.bump_stats_rows([t.bumps for t in trials])}
        lines.append(f'    {"trials":<12} {"duration median [Q1, Q3] (s)":<28} bumps average  median [Q1, Q3]')
        for label in [label for label in durations if label != 'All'] + ['All']:
            d, b = durations[label], bumps[label]
            duration = f'{d.median} [{d.first_quartile}, {d.third_quartile}]'
            lines.append(f'    {label:<12} {duration:<28} {b.average:<14} {b.median} [{b.first_quartile}, '
                         f'{b.third_quartile}]')
    if info.gating_type == 'qlearning':
        lines.append(f'    Q-values (wall follower, guidance) after {run.q_update_count} update(s):')
        for state, wall, guidance in results.q_value_rows(run.q_values)[: len(PINNED_STATES)]:
            seen = '' if state in run.q_values else '  (never visited)'
            lines.append(f'      {state}: {float(wall):9.4f} {float(guidance):9.4f}{seen}')
    return lines
