"""``navstrat/Gating-v0``: the tutorial's decision problem, one decision interval per step.

The observation is the gating's state (``state_string``'s digits: wall left, front,
right, then the goal's radar slice); the action picks the strategy that drives, the
wall follower (0) or the radar guidance (1). A step is one interval of the tutorial's
hybrid timing: the chosen strategy drives, tick after tick, until the state changes,
``CHOICE_PERIOD_TICKS`` (20) ticks have passed, or the trial ends; the observation
returned is the state at the interval's last tick, where the next choice is made, as
the Q-learning gating chooses. The reward is the sum of the ticks' rewards over the
interval (``info['tick_rewards']`` lists them, for learners that update per tick as the
tutorial's does).

The tutorial's gating keeps its 20-tick timer across trials: when a trial's first state
is the one its last choice was made in, it keeps the action until the timer runs out.
An agent that does the same passes ``reset(options={'choice_state': s,
'ticks_since_choice': k})`` (the state its current action was chosen in, the ticks
since): if the new trial's first state is ``s``, the first interval then ends after
``20 - k`` ticks instead of 20 (or at a state change, or at the trial's end).
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from navstrat_sim.contract import RADAR_SLICES
from navigation_strategies.core.contract import CHOICE_PERIOD_TICKS, N_STRATEGIES
from navigation_strategies.envs.base import EnvError, NavstratEnv

#: The observation's digits: wall left, front, right (0 / 1), radar slice.
STATE_DIGITS = (2, 2, 2, RADAR_SLICES)


def state_observation(state: str) -> np.ndarray:
    """A state string ('1107') as the observation ([1, 1, 0, 7])."""
    return np.array([int(c) for c in state], dtype=np.int64)


def observation_state(observation) -> str:
    """The state string of an observation (the Q-table's key)."""
    return ''.join(str(int(d)) for d in observation)


RESET_OPTIONS = ('choice_state', 'ticks_since_choice')


def _carried_timer(options: dict | None) -> tuple[str, int] | None:
    """The (state, ticks since choice) of ``reset``'s options, checked; None without them."""
    if not options:
        return None
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown or set(options) != set(RESET_OPTIONS):
        msg = f'reset options must be {" and ".join(RESET_OPTIONS)} (both), got {sorted(options)}'
        raise EnvError(msg)
    state, ticks = options['choice_state'], options['ticks_since_choice']
    valid_state = isinstance(state, str) and len(state) == len(STATE_DIGITS) and all(
        c.isdigit() and int(c) < n for c, n in zip(state, STATE_DIGITS))
    if not valid_state or not isinstance(ticks, (int, np.integer)) or isinstance(ticks, bool) or ticks < 0:
        msg = f'choice_state must be a state string such as "0007" and ticks_since_choice an integer >= 0, got {state!r}, {ticks!r}'
        raise EnvError(msg)
    return state, int(ticks)


class GatingEnv(NavstratEnv):
    """The gating problem (see the module docstring; settings in :class:`~.base.NavstratEnv`)."""

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        self.observation_space = spaces.MultiDiscrete(STATE_DIGITS)
        self.action_space = spaces.Discrete(N_STRATEGIES)
        self._state = ''
        self._interval_limit = CHOICE_PERIOD_TICKS  # ticks of the next step at most

    def _resetting(self, seed: int | None, options: dict | None):
        carried = _carried_timer(options)
        gymnasium.Env.reset(self, seed=seed)
        outcome = yield from self._begin_episode(seed)
        self._state = outcome.state
        self._interval_limit = CHOICE_PERIOD_TICKS
        if carried is not None and carried[0] == outcome.state and carried[1] < CHOICE_PERIOD_TICKS:
            self._interval_limit = max(1, CHOICE_PERIOD_TICKS - carried[1])
        return state_observation(outcome.state), self._info(0) | {'tick_rewards': ()}

    def _stepping(self, action):
        self._check_action(action)
        action = int(action)
        self.gating.action = action
        self.run.steer(action)
        start_state = self._state
        rewards = []
        terminated = truncated = False
        while True:
            outcome = self._ticked((yield self._next_slot()))
            reward, terminated, truncated = self._trial_end_reward(outcome)
            rewards.append(reward)
            if terminated or truncated or outcome.state != start_state or len(rewards) >= self._interval_limit:
                break
        self._interval_limit = CHOICE_PERIOD_TICKS
        self._state = outcome.state
        info = self._info(len(rewards)) | {'tick_rewards': tuple(rewards)}
        return state_observation(outcome.state), float(sum(rewards)), terminated, truncated, info
