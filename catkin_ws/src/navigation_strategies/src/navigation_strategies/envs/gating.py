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
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from navstrat_sim.contract import RADAR_SLICES
from navigation_strategies.core.contract import CHOICE_PERIOD_TICKS, N_STRATEGIES
from navigation_strategies.envs.base import NavstratEnv

#: The observation's digits: wall left, front, right (0 / 1), radar slice.
STATE_DIGITS = (2, 2, 2, RADAR_SLICES)


def state_observation(state: str) -> np.ndarray:
    """A state string ('1107') as the observation ([1, 1, 0, 7])."""
    return np.array([int(c) for c in state], dtype=np.int64)


def observation_state(observation) -> str:
    """The state string of an observation (the Q-table's key)."""
    return ''.join(str(int(d)) for d in observation)


class GatingEnv(NavstratEnv):
    """The gating problem (see the module docstring; settings in :class:`~.base.NavstratEnv`)."""

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        self.observation_space = spaces.MultiDiscrete(STATE_DIGITS)
        self.action_space = spaces.Discrete(N_STRATEGIES)
        self._state = ''

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        outcome = self._begin_episode(seed)
        self._state = outcome.state
        return state_observation(outcome.state), self._info(0) | {'tick_rewards': ()}

    def step(self, action):
        self._check_action(action)
        action = int(action)
        self.gating.action = action
        self.run.steer(action)
        start_state = self._state
        rewards = []
        terminated = truncated = False
        while True:
            outcome = self._next_tick()
            reward, terminated, truncated = self._trial_end_reward(outcome)
            rewards.append(reward)
            if terminated or truncated or outcome.state != start_state or len(rewards) >= CHOICE_PERIOD_TICKS:
                break
        self._state = outcome.state
        info = self._info(len(rewards)) | {'tick_rewards': tuple(rewards)}
        return state_observation(outcome.state), float(sum(rewards)), terminated, truncated, info
