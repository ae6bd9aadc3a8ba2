"""Trial bookkeeping: rewards, goal and timeout, resets, bump and stall counts (pure, no ROS).

One :class:`TrialRunner` is the whole run logic that the gating node and the
headless runner share: give it each 10 Hz tick's time, pose and perception,
and it says which strategy drives, what was learned, when a trial ended and
where to teleport the robot.

Per tick (:meth:`TrialRunner.tick`):

==========================  ==================================================
in                          ``now`` (s, sim time), robot centre ``x, y``,
                            :class:`~navigation_strategies.core.strategies.Perception`
                            (bumpers latched since the previous tick)
reward                      -1 at a tick a bumper reads true (``bump_reward``
                            ``tick``), or once per contact onset (``onset``);
                            +1 when the centre is within ``goal_radius`` of
                            the goal; with ``reward`` ``distance`` also
                            ``DISTANCE_REWARD_SCALE`` x the decrease of the
                            distance to the goal
goal / timeout tick         the trial ends (:class:`TrialRecord`; a timed-out
                            trial's duration is ``max_trial_duration``), the robot
                            is sent to the later trials' start with a new heading
                            (``TickOutcome.reset_pose``); the gating is not
                            run at this tick, and the goal reward reaches it
                            at the next tick, with the state seen after the
                            reset (the ``terminal`` variant's ``tutorial``;
                            ``original``: the gating runs at the goal tick
                            with the goal reward and that tick's state)
after the last trial        the same reset, and one more tick on the state seen
                            after it: the gating learns the last trial's reward
                            as it learned every other's (an update, no choice),
                            then ``done`` (``original``, at the goal: done at
                            the goal tick, which learned the reward already)
out                         :class:`TickOutcome`
==========================  ==================================================

The bump count of a trial is the number of ticks a bumper read true, as the
tutorial counted, whatever ``bump_reward`` says (so variants stay comparable).
A *stall* is ``STALL_SECONDS`` without ``STALL_DISTANCE`` of progress and no
contact; each such episode counts once. :meth:`TrialRunner.mark_channel_gap`
flags the current trial as affected by a strategy channel that fell silent
(a dying node in the graph; :class:`~navigation_strategies.core.sensing.ChannelWatch`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import NamedTuple

import numpy as np

from navstrat_sim.contract import Pose
from navigation_strategies.core.contract import WALL_FOLLOWER, WORLD_GOAL_RADIUS
from navigation_strategies.core.gating import Choice, GatingConfig, QUpdateRecord, make_gating, state_string
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.core.settings import CHECKS, RunConfigError, check_setting, parse_start  # noqa: F401 - RunConfigError: raised here
from navigation_strategies.core.strategies import Perception

BUMP_REWARD = -1.0
GOAL_REWARD = 1.0
STALL_SECONDS = 5.0
STALL_DISTANCE = 5.0  # world units the robot must move within STALL_SECONDS


class TickOutcome(NamedTuple):
    action: int  # the strategy whose speeds drive the robot until the next tick
    state: str  # S(t), this tick's state
    reward: float  # the reward given to the gating at this tick
    choice: Choice | None
    updates: list[QUpdateRecord]
    trial_end: TrialRecord | None  # the trial that ended at this tick
    reset_pose: Pose | None  # where to teleport the robot (a new trial starts)
    done: bool  # nb_trials are complete


class TrialProgress(NamedTuple):
    """The running trial so far (the gating node's progress line, the envs' info)."""

    trial: int  # 1-based
    elapsed: float  # s of sim time since the trial started
    bumps: int


def validate_run(info: RunInfo) -> GatingConfig:
    """Checks every setting of a run (RunConfigError with the shared message); returns the gating's configuration."""
    for f in fields(RunInfo):
        if f.name in CHECKS:
            check_setting(f.name, getattr(info, f.name))
    return GatingConfig(gating_type=info.gating_type, alpha=info.alpha, beta=info.beta, gamma=info.gamma,
                        terminal=info.terminal, nb_trials=info.nb_trials, choice_timer=info.choice_timer)


def with_goal_radius(info: RunInfo, world_goal_radius: float) -> RunInfo:
    """``info`` with the goal radius the run uses: its own, or the world's when it says ``WORLD_GOAL_RADIUS``."""
    if info.goal_radius != WORLD_GOAL_RADIUS:
        return info
    return replace(info, goal_radius=check_setting('goal_radius', world_goal_radius))


def later_start_refused(point: tuple[float, float]) -> str:
    """What a run says when the robot does not fit at its later trials' start (refused before the first trial)."""
    return f'the trials after the first cannot start at ({point[0]:g}, {point[1]:g}): outside the field or the robot ' \
           'overlaps a wall there'


def draw_start_heading(rng: np.random.Generator, variant: str) -> float:
    """``uniform`` in [0, 2 pi); ``original``: 0 or pi, what Python 2's randrange(360)/2*pi drew."""
    if variant == 'original':
        return math.pi * int(rng.integers(2))
    return float(rng.uniform(0.0, 2 * math.pi))


@dataclass
class _TrialCounters:
    start_time: float
    bumps: int = 0
    stalls: int = 0
    anchor: tuple[float, float, float] | None = None  # (time, x, y) where progress was last seen
    stalled: bool = False
    channel_gap: bool = False


@dataclass
class TrialRunner:
    """The run logic of one run: gating, trials, rewards (see the module docstring).

    ``world_goal_radius``: the world file's ``goal.radius``, used when ``info.goal_radius`` is
    ``WORLD_GOAL_RADIUS`` (unset); ``info`` then becomes the run's settings with the radius used.
    ``start``: the first trial's start (the world's); the later trials start at ``info.start`` if set, else at
    ``world_later_start`` (the world's, e.g. a fastsim sidecar's), else at ``start`` too (:attr:`later_start`).
    """

    info: RunInfo
    goal: tuple[float, float]
    start: tuple[float, float]
    rng: np.random.Generator
    world_goal_radius: float | None = None
    world_later_start: tuple[float, float] | None = None
    trials: list[TrialRecord] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.gating_config = validate_run(self.info)
        if self.info.goal_radius == WORLD_GOAL_RADIUS:
            if self.world_goal_radius is None:
                msg = "goal_radius is unset (the world's) but no world goal radius was given"
                raise RunConfigError(msg)
            self.info = with_goal_radius(self.info, self.world_goal_radius)
        self.gating = make_gating(self.gating_config, self.rng)
        self._counters: _TrialCounters | None = None
        self._pending_reward = 0.0
        self._pending_goal = False
        self._closing = False  # the last trial ended: one more tick gives the gating its reward
        self._bumping = False
        self._last_distance: float | None = None
        self.later_start = parse_start(self.info.start) or self.world_later_start or self.start
        start_to_goal = math.dist(self.start, self.goal)
        self.distance_reward_scale = 1.0 / start_to_goal if start_to_goal > 0 else 0.0

    @property
    def q_table(self):
        return self.gating.q_table

    @property
    def done(self) -> bool:
        return len(self.trials) >= self.info.nb_trials

    @property
    def pending_reward(self) -> float:
        """The reward the gating is given at the next tick (after a trial's last tick: that tick's reward and the goal's)."""
        return self._pending_reward

    def progress(self, now: float) -> TrialProgress | None:
        """The running trial's number, time and bumps so far (None before begin() and once the run is done)."""
        if self._counters is None or self.done:
            return None
        return TrialProgress(len(self.trials) + 1, now - self._counters.start_time, self._counters.bumps)

    def begin(self, now: float) -> Pose:
        """Starts the first trial; returns the start pose to teleport to."""
        return self._new_trial(now)

    def _new_trial(self, now: float) -> Pose:
        self._counters = _TrialCounters(start_time=now)
        self._last_distance = None
        self._bumping = False
        start = self.later_start if self.trials else self.start
        return Pose(*start, draw_start_heading(self.rng, self.info.start_heading))

    def _end_trial(self, now: float, timed_out: bool) -> TrialRecord:
        c = self._counters
        # A timed-out trial lasted the limit: not the limit plus where the tick grid happened to fall.
        duration = self.info.max_trial_duration if timed_out else now - c.start_time
        record = TrialRecord(len(self.trials) + 1, duration, c.bumps, timed_out, c.stalls, c.channel_gap,
                             start=c.start_time, end=now)
        self.trials.append(record)
        return record

    def mark_channel_gap(self) -> int | None:
        """Flags the current trial as affected by a silent strategy channel; returns its number (None: no trial)."""
        if self._counters is None or self.done:
            return None
        self._counters.channel_gap = True
        return len(self.trials) + 1

    def _track_stall(self, now: float, x: float, y: float, contact: bool) -> None:
        c = self._counters
        if contact or c.anchor is None or math.dist((x, y), c.anchor[1:]) >= STALL_DISTANCE:
            c.anchor = (now, x, y)
            c.stalled = False
        elif not c.stalled and now - c.anchor[0] >= STALL_SECONDS:
            c.stalls += 1
            c.stalled = True

    def tick(self, now: float, x: float, y: float, perception: Perception) -> TickOutcome:
        if self._counters is None:
            msg = 'TrialRunner.tick before begin()'
            raise RunConfigError(msg)
        if self._closing:
            return self._closing_tick(perception)
        c = self._counters
        contact = bool(perception.left_bumper or perception.right_bumper)
        reward = self._pending_reward
        goal_reached, self._pending_goal = self._pending_goal, False
        self._pending_reward = 0.0
        if contact:
            c.bumps += 1
            if self.info.bump_reward == 'tick' or not self._bumping:
                reward += BUMP_REWARD
        self._bumping = contact
        distance = math.dist((x, y), self.goal)
        if self.info.reward == 'distance' and self._last_distance is not None:
            reward += self.distance_reward_scale * (self._last_distance - distance)
        self._last_distance = distance
        self._track_stall(now, x, y, contact)
        state = state_string(perception.laser, perception.radar)

        at_goal = distance <= self.info.goal_radius
        timed_out = not at_goal and now - c.start_time >= self.info.max_trial_duration
        if at_goal and self.info.terminal == 'original':
            # strategy_gating.py 166-195, 278-293: the +1 is learned at the goal tick itself, from this tick's state
            # (its sensors are from before the teleport); the tick after the reset learns the step across it.
            reward += GOAL_REWARD
            result = self.gating.tick(state, reward, False)
            record = self._end_trial(now, False)
            reset = None if self.done else self._new_trial(now)
            return TickOutcome(result.action, state, reward, result.choice, result.updates, record, reset, self.done)
        if at_goal or timed_out:
            record = self._end_trial(now, timed_out)
            # The gating learns of it at the next tick, from the state after the reset.
            self._pending_reward = reward + (GOAL_REWARD if at_goal else 0.0)
            self._pending_goal = at_goal
            if timed_out:
                self.gating.reset_trial()
            if self.done:  # the reset all the same: the closing tick reads the state after it
                self._closing = True
                reset = Pose(*self.later_start, draw_start_heading(self.rng, self.info.start_heading))
            else:
                reset = self._new_trial(now)
            action = self.gating.action if self.gating.action is not None else WALL_FOLLOWER
            return TickOutcome(action, state, 0.0, None, [], record, reset, False)

        result = self.gating.tick(state, reward, goal_reached)
        return TickOutcome(result.action, state, reward, result.choice, result.updates, None, None, False)

    def _closing_tick(self, perception: Perception) -> TickOutcome:
        """The tick after the last trial: its reward reaches the gating, then the run is done (no choice is kept)."""
        reward, goal_reached = self._pending_reward, self._pending_goal
        self._pending_reward, self._pending_goal, self._closing = 0.0, False, False
        state = state_string(perception.laser, perception.radar)
        result = self.gating.tick(state, reward, goal_reached)
        return TickOutcome(result.action, state, reward, None, result.updates, None, None, True)

