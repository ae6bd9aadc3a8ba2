"""Strategy gating: which strategy drives the robot, tick after tick.

The gating runs at 10 Hz (`TICK_HZ`). At every tick it is given the state
string (`state_string`), the reward of the tick and whether the goal was
reached, and answers with the strategy to apply (`WALL_FOLLOWER` or
`GUIDANCE`), the choice it made at this tick if any, and the Q-value updates
it did. Five gating types (docs/topics.md):

* ``random``: a uniformly drawn strategy at every tick;
* ``randomPersist``: a uniformly drawn strategy kept 2 s (20 ticks);
* ``wallFollower`` / ``guidance``: always that strategy;
* ``qlearning``: the tutorial's Q-learning with hybrid timing and softmax
  choices (see `QLearningGating`).

All randomness comes from an injected `numpy.random.Generator`, so a run is
deterministic for a given seed. The original's quirks are not reproduced:
the 2 s timer counts ticks since the last choice (not ``ts % 20``; variant
``choice_timer='grid'`` does as the original, strategy_gating.py 241, 253-254,
276-278), the softmax subtracts the maximum (never overflows) and always
returns an action.

Pure Python and numpy: no ROS. The gating node converts to and from messages.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from navigation_strategies.core.contract import (
    CHOICE_PERIOD_TICKS,
    GATING_TYPES,
    GUIDANCE,
    N_STRATEGIES,
    PINNED_STATES,
    RUN_DEFAULTS,
    STATE_FRONT_SECTOR,
    STATE_LEFT_SECTOR,
    STATE_RIGHT_SECTOR,
    STATE_WALL_THRESHOLD,
    STRATEGY_NAMES,
    TICK_HZ,
    WALL_FOLLOWER,
)

from navigation_strategies.core.settings import check_setting
from navigation_strategies.core.strategies import ScanMemo, SectorMinima, checked_laser, checked_radar

__all__ = [
    "CHOICE_PERIOD_TICKS",
    "GATING_TYPES",
    "GUIDANCE",
    "N_STRATEGIES",
    "PINNED_STATES",
    "STATE_WALL_THRESHOLD",
    "STRATEGY_NAMES",
    "TICK_HZ",
    "WALL_FOLLOWER",
    "Choice",
    "FixedGating",
    "Gating",
    "GatingConfig",
    "GatingError",
    "QLearningGating",
    "QTable",
    "QUpdateRecord",
    "RandomGating",
    "RandomPersistGating",
    "TickResult",
    "draw_action",
    "make_gating",
    "q_update",
    "softmax_probabilities",
    "state_string",
]

_STATE_MINIMA = SectorMinima(STATE_RIGHT_SECTOR, STATE_FRONT_SECTOR, STATE_LEFT_SECTOR)

class GatingError(ValueError):
    """A gating configuration or input the gating cannot work with."""


def state_string(laser: np.ndarray, radar_slice: int) -> str:
    """The 4-character state: walls left / front / right, then the radar slice.

    Each of the first three characters is '1' when a range of that sector
    (left 144-198, front 56-142, right 0-54, inclusive) is below
    `STATE_WALL_THRESHOLD`, else '0'. Beams 55, 143 and 199 are in no sector.
    E.g. '1110' (walls all around, goal front-left), '0007'.
    """
    ranges = checked_laser(laser, GatingError)
    radar_slice = checked_radar(radar_slice, GatingError)
    return f"{_state_walls(ranges)}{radar_slice}"


def _walls_of(ranges: np.ndarray) -> str:
    """The state's first three characters: walls left / front / right."""
    right, front, left = (_STATE_MINIMA(ranges) < STATE_WALL_THRESHOLD).tolist()  # (plain bools: every tick)
    return f"{int(left)}{int(front)}{int(right)}"


_state_walls = ScanMemo(_walls_of)


# --- softmax --------------------------------------------------------------


def softmax_probabilities(q_values: Sequence[float] | np.ndarray, beta: float) -> np.ndarray:
    """p(a) = exp(beta Q(a)) / sum_j exp(beta Q(j)), computed without overflow.

    The maximum is subtracted before exponentiating: the largest term is
    exp(0) = 1, so neither the terms nor their sum can overflow and the sum
    is at least 1 (never a division by zero).
    """
    # Plain floats: for the two strategies this is several times faster than
    # numpy's per-call overhead, and it runs at every choice.
    try:
        q = [float(value) for value in q_values]
    except (TypeError, ValueError):
        q = []
    if not q:
        msg = f"q_values must be a non-empty 1-D sequence of numbers, got {q_values!r}"
        raise GatingError(msg)
    if not all(math.isfinite(value) for value in q):
        msg = f"q_values must be finite, got {q}"
        raise GatingError(msg)
    if not (math.isfinite(beta) and beta >= 0):
        msg = f"beta must be finite and >= 0, got {beta}"
        raise GatingError(msg)
    q_max = max(q)
    weights = [math.exp(beta * (value - q_max)) for value in q]
    total = math.fsum(weights)
    return np.array([weight / total for weight in weights])


def draw_action(probabilities: Sequence[float] | np.ndarray, rng: np.random.Generator) -> int:
    """Draw an action index with the given probabilities, from one `rng.random()`.

    Inverse transform: the first action whose cumulative probability exceeds
    a uniform draw in [0, 1). An action of probability 0 is never drawn.
    """
    uniform = rng.random()
    cumulative = 0.0
    last = -1
    for index, probability in enumerate(probabilities):
        cumulative += float(probability)
        if uniform < cumulative:
            return index
        if probability > 0:
            last = index
    # Rounding can leave the cumulative sum a hair below 1: the last action
    # of non-zero probability then takes the remainder.
    if last < 0:
        msg = f"probabilities must sum to 1, got {list(probabilities)}"
        raise GatingError(msg)
    return last


# --- Q-table and update ---------------------------------------------------


class QTable:
    """Q(state, action) values, 0.0 by default, remembering first-visit order.

    Keys are ``(state, action)`` pairs, action in 0..n_actions-1. A state is
    *visited* when it is seen as S(t-dt) or S(t) in an update (`q_update`
    visits both, S(t-dt) first) or as the state of a choice; storing a value
    also visits its state. Reading a value does not, so writing the CSV does
    not change the order it writes.
    """

    def __init__(self, n_actions: int = N_STRATEGIES) -> None:
        self.n_actions = n_actions
        self._values: dict[tuple[str, int], float] = {}
        # A dict keeps insertion order: it is the first-visit order.
        self._visited: dict[str, None] = {}

    def _check_key(self, key: tuple[str, int]) -> tuple[str, int]:
        state, action = key
        if not 0 <= action < self.n_actions:
            msg = f"action must be in 0..{self.n_actions - 1}, got {action}"
            raise GatingError(msg)
        return state, int(action)

    def __getitem__(self, key: tuple[str, int]) -> float:
        return self._values.get(self._check_key(key), 0.0)

    def __setitem__(self, key: tuple[str, int], value: float) -> None:
        state, action = self._check_key(key)
        self.visit(state)
        self._values[(state, action)] = float(value)

    def __contains__(self, key: object) -> bool:
        return key in self._values

    def __len__(self) -> int:
        return len(self._values)

    def __iter__(self) -> Iterator[tuple[str, int]]:
        return iter(self._values)

    def items(self) -> Iterator[tuple[tuple[str, int], float]]:
        """The stored (state, action) -> value pairs, in storage order."""
        return iter(self._values.items())

    def visit(self, state: str) -> None:
        """Record that `state` was seen (only its first visit counts)."""
        self._visited.setdefault(state, None)

    def has_visited(self, state: str) -> bool:
        return state in self._visited

    def visited_states(self) -> list[str]:
        """The visited states, in first-visit order."""
        return list(self._visited)

    def ordered_states(self) -> list[str]:
        """`PINNED_STATES` first, then every other visited state in first-visit order.

        This is the row order of the Q-values CSV (docs/outputs.md); the
        pinned states are listed even when never visited (their values 0).
        """
        return list(PINNED_STATES) + [s for s in self._visited if s not in PINNED_STATES]

    def record_update(self, state: str, action: int, next_state: str, value: float) -> None:
        """Re-apply a recorded update (a QUpdate message, or a `q_update` result as it is published).

        Visits S(t-dt) then S(t) and stores the recorded value, as `q_update`
        did; recording the updates and the choices (`record_choice`) in the
        order they happened rebuilds the same values and the same state order
        (what the node, the headless runner and the bag analyser write the
        Q-values CSV from).
        """
        visited = self._visited
        visited.setdefault(state, None)
        visited.setdefault(next_state, None)
        self._values[self._check_key((state, action))] = float(value)

    def replay(self, record: QUpdateRecord) -> None:
        """`record_update` from a :class:`QUpdateRecord`."""
        self.record_update(record.state, record.action, record.next_state, record.value)

    def record_choice(self, state: str) -> None:
        """A choice was made in `state` (it visits the state)."""
        self.visit(state)

    def q_values(self) -> dict[str, tuple[float, ...]]:
        """state -> (Q wall follower, Q guidance), for every visited state in first-visit order."""
        return {state: tuple(self.action_value_list(state)) for state in self._visited}

    def best_value(self, state: str) -> float:
        """max_a Q(state, a)."""
        return max(self._values.get((state, a), 0.0) for a in range(self.n_actions))

    def action_value_list(self, state: str) -> list[float]:
        """[Q(state, 0), ..., Q(state, n_actions - 1)] as plain floats."""
        return [self._values.get((state, a), 0.0) for a in range(self.n_actions)]

    def action_values(self, state: str) -> np.ndarray:
        """[Q(state, 0), ..., Q(state, n_actions - 1)]."""
        return np.array(self.action_value_list(state))


class QUpdateRecord(NamedTuple):
    """One Q-value update, the content of a QUpdate message."""

    state: str  # S(t-dt)
    action: int  # a(t-dt)
    reward: float
    next_state: str  # S(t)
    delta: float  # prediction error
    value: float  # Q(state, action) after the update


def q_update(
    q: QTable,
    state: str,
    action: int,
    reward: float,
    next_state: str,
    alpha: float,
    gamma: float,
    bootstrap: bool = True,
) -> QUpdateRecord:
    """One Q-learning update of Q(state, action), in place.

    delta = reward + gamma * max_a Q(next_state, a) - Q(state, action), the
    gamma term left out when ``bootstrap`` is False (a terminal transition);
    then Q(state, action) += alpha * delta.
    """
    q.visit(state)
    q.visit(next_state)
    future = gamma * q.best_value(next_state) if bootstrap else 0.0
    current = q[(state, action)]
    delta = reward + future - current
    value = current + alpha * delta
    q[(state, action)] = value
    return QUpdateRecord(state, int(action), float(reward), next_state, float(delta), value)


# --- configuration --------------------------------------------------------


@dataclass(frozen=True)
class GatingConfig:
    """Gating settings, validated at construction (GatingError on a bad value).

    Every default is the tutorial's choice, from :data:`RUN_DEFAULTS`; each
    value is checked by :func:`~navigation_strategies.core.settings.check_setting`
    (the messages every entry point shows).

    Attributes:
        gating_type: one of `GATING_TYPES`.
        alpha: learning rate, in (0, 1].
        beta: softmax inverse temperature, finite and >= 0.
        gamma: discount factor, in [0, 1).
        terminal: 'tutorial' (the goal update bootstraps from the state given
            at the goal tick, the one seen after the reset) or 'textbook'
            (the goal update does not bootstrap).
        nb_trials: number of trials of the run, >= 1 (the gating itself does
            not count trials; validated here so a run fails at start).
        choice_timer: 'since_choice' (a timed choice 20 ticks after the last
            choice) or 'grid' (at every 20th tick of the run, the original's
            ``ts % 20 == 0`` with ``ts`` counting the gating's ticks from 1).
    """

    gating_type: str = RUN_DEFAULTS.gating_type
    alpha: float = RUN_DEFAULTS.alpha
    beta: float = RUN_DEFAULTS.beta
    gamma: float = RUN_DEFAULTS.gamma
    terminal: str = RUN_DEFAULTS.terminal
    nb_trials: int = RUN_DEFAULTS.nb_trials
    choice_timer: str = RUN_DEFAULTS.choice_timer

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, check_setting(f.name, getattr(self, f.name), GatingError))


# --- gating policies ------------------------------------------------------


class Choice(NamedTuple):
    """A new strategy choice, the content of a Choice message."""

    strategy: int
    state: str


class TickResult(NamedTuple):
    """What the gating decided at one tick."""

    action: int  # the strategy to apply at this tick
    choice: Choice | None  # the choice made at this tick, if any
    updates: list[QUpdateRecord]  # the Q updates done at this tick (qlearning only)


class Gating(ABC):
    """The interface of every gating type: one `tick` per 10 Hz cycle.

    ``action`` is the strategy currently applied (None before the first
    tick); ``q_table`` is the Q-table for ``qlearning``, None otherwise.
    """

    q_table: QTable | None = None

    def __init__(self, config: GatingConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self.action: int | None = None
        self._grid_timer = config.choice_timer == "grid"
        self._ticks = 0  # the gating's ticks so far (the original's ts)
        self._ticks_since_choice = 0

    def _timer_due(self) -> bool:
        """The 2 s timer, counted at this tick: since the last choice, or on the run's 20-tick grid."""
        self._ticks += 1
        if self._grid_timer:
            return self._ticks % CHOICE_PERIOD_TICKS == 0
        return self._ticks_since_choice >= CHOICE_PERIOD_TICKS

    @abstractmethod
    def tick(self, state: str, reward: float = 0.0, goal_reached: bool = False) -> TickResult:
        """Decide the strategy for this tick.

        Args:
            state: the state string of this tick (`state_string`).
            reward: the reward of this tick (0.0 most of the time).
            goal_reached: the goal was reached at this tick; the node has
                already reset the robot and passes the state seen after it.
        """

    def reset_trial(self) -> None:
        """Called once a trial has ended (after its last tick); default: nothing."""


class RandomGating(Gating):
    """``random``: a uniformly drawn strategy at every tick (a choice each tick)."""

    def tick(self, state: str, reward: float = 0.0, goal_reached: bool = False) -> TickResult:
        self.action = int(self.rng.integers(N_STRATEGIES))
        return TickResult(self.action, Choice(self.action, state), [])


class RandomPersistGating(Gating):
    """``randomPersist``: a uniform draw kept `CHOICE_PERIOD_TICKS` ticks (2 s).

    The first tick draws; then a new draw every 20 ticks counted from the last
    draw. A trial reset does not restart the timer (the tutorial's tick
    counter ran across trials).
    """

    def tick(self, state: str, reward: float = 0.0, goal_reached: bool = False) -> TickResult:
        choice = None
        timer_due = self._timer_due()
        if self.action is None or timer_due:
            self.action = int(self.rng.integers(N_STRATEGIES))
            self._ticks_since_choice = 0
            choice = Choice(self.action, state)
        self._ticks_since_choice += 1
        return TickResult(self.action, choice, [])


class FixedGating(Gating):
    """``wallFollower`` / ``guidance``: always the same strategy.

    The choice is reported once, at the first tick; the generator is unused.
    """

    def __init__(self, config: GatingConfig, rng: np.random.Generator, strategy: int) -> None:
        super().__init__(config, rng)
        self.strategy = strategy

    def tick(self, state: str, reward: float = 0.0, goal_reached: bool = False) -> TickResult:
        choice = None if self.action is not None else Choice(self.strategy, state)
        self.action = self.strategy
        return TickResult(self.action, choice, [])


class QLearningGating(Gating):
    """``qlearning``: the tutorial's Q-learning gating with hybrid timing.

    At each tick, with S(t) the state given and S(t-dt) the previous tick's:

    * a new **choice** when `CHOICE_PERIOD_TICKS` (20) ticks have passed since
      the last choice, or as soon as S(t) differs from S(t-dt); the choice is
      drawn by softmax over Q(S(t), .) with beta and restarts the 20-tick
      timer;
    * a Q **update** of Q(S(t-dt), a(t-dt)) at each choice (before it), at
      each tick with a non-zero reward, and at a goal tick (one update per
      tick at most). Since each non-zero reward is consumed by an update at
      its own tick, rewards never accumulate between updates: an update's
      reward is its tick's reward (0 at a choice without reward).
      Between choices the state is constant (a change forces a choice), so
      S(t-dt) is also the state the current action was chosen in.
    * the very first tick has no S(t-dt), a(t-dt): it only chooses, and a
      reward given at it is dropped (there is nothing to credit).

    Terminal variants, for the goal tick (``goal_reached=True``):

    * ``'tutorial'``: the goal update bootstraps from the state given, the one
      the node saw after the reset, as the tutorial did. S(t-dt), a(t-dt) and
      the timer carry over into the next trial; `reset_trial` does nothing.
    * ``'textbook'``: the goal update does not bootstrap and ends the
      episode: the next tick, like the first one of a run, only chooses and
      restarts the timer. `reset_trial` (called after a timeout, or after the
      goal tick, where it changes nothing more) ends the episode likewise, so
      no transition is learned across the teleport.
    """

    def __init__(self, config: GatingConfig, rng: np.random.Generator) -> None:
        super().__init__(config, rng)
        self.q_table = QTable(N_STRATEGIES)
        self._previous_state: str | None = None  # S(t-dt); None: nothing to credit

    def _choose(self, state: str) -> Choice:
        self.q_table.visit(state)
        probabilities = softmax_probabilities(self.q_table.action_value_list(state), self.config.beta)
        self.action = draw_action(probabilities, self.rng)
        self._ticks_since_choice = 0
        return Choice(self.action, state)

    def tick(self, state: str, reward: float = 0.0, goal_reached: bool = False) -> TickResult:
        reward = float(reward)
        if not math.isfinite(reward):
            msg = f"reward must be finite, got {reward}"
            raise GatingError(msg)
        updates: list[QUpdateRecord] = []
        choice = None
        previous_state = self._previous_state
        timer_due = self._timer_due()

        if previous_state is None or self.action is None:
            choice = self._choose(state)
        else:
            choice_due = timer_due or state != previous_state
            if choice_due or reward != 0.0 or goal_reached:
                terminal = goal_reached and self.config.terminal == "textbook"
                updates.append(
                    q_update(
                        self.q_table,
                        previous_state,
                        self.action,
                        reward,
                        state,
                        self.config.alpha,
                        self.config.gamma,
                        bootstrap=not terminal,
                    )
                )
                if terminal:
                    # The episode is over: the action keeps driving this tick,
                    # the next tick starts afresh with a choice.
                    self._previous_state = None
                    return TickResult(self.action, None, updates)
            if choice_due:
                choice = self._choose(state)

        self._previous_state = state
        self._ticks_since_choice += 1
        return TickResult(self.action, choice, updates)

    def reset_trial(self) -> None:
        """End of a trial: ends the episode with 'textbook', nothing with 'tutorial'."""
        if self.config.terminal == "textbook":
            self._previous_state = None


def make_gating(config: GatingConfig, rng: np.random.Generator) -> Gating:
    """The gating policy of ``config.gating_type``, drawing from ``rng``."""
    if not isinstance(config, GatingConfig):
        msg = f"config must be a GatingConfig, got {type(config).__name__}"
        raise GatingError(msg)
    if not isinstance(rng, np.random.Generator):
        msg = f"rng must be a numpy.random.Generator, got {type(rng).__name__}"
        raise GatingError(msg)
    if config.gating_type == "random":
        return RandomGating(config, rng)
    if config.gating_type == "randomPersist":
        return RandomPersistGating(config, rng)
    if config.gating_type == "wallFollower":
        return FixedGating(config, rng, WALL_FOLLOWER)
    if config.gating_type == "guidance":
        return FixedGating(config, rng, GUIDANCE)
    return QLearningGating(config, rng)
