"""``navstrat/Wheels-v0``: below the strategies, one 10 Hz tick per step.

The observation is what a strategy node reads at a tick: the 200 laser ranges (float32,
as ``LaserScan`` carries them), the goal's radar slice and both bumpers (latched since
the previous tick). The action is the pair of wheel speeds (left, right) in world units
per simulation step, driven from this tick until the next one (3 simulation steps; 2 to 4
under the ``ros`` timing model, whose ticks jitter as the ROS graph's do). Rewards,
episode ends and resets are Gating-v0's.

:class:`StrategyPolicy` turns the shipped strategies into policies on it::

    env = gymnasium.make('navstrat/Wheels-v0')
    policy = StrategyPolicy.wall_follower()
    observation, info = env.reset(seed=0)
    observation, reward, terminated, truncated, info = env.step(policy(observation))
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import gymnasium
import numpy as np
from gymnasium import spaces

from navstrat_sim.contract import LASER_BEAMS, LASER_MAX_RANGE, RADAR_SLICES
from navigation_strategies.core.contract import RUN_DEFAULTS
from navigation_strategies.core.strategies import Perception, RadarGuidance, WallFollower
from navigation_strategies.envs.base import NavstratEnv

#: The largest wheel speed an action may ask for (units per step; the strategies stay below it).
WHEEL_SPEED_LIMIT = 2.0


def perception_observation(perception: Perception) -> dict:
    """A tick's perception as a Wheels-v0 observation."""
    return {
        'laser': np.asarray(perception.laser, dtype=np.float32),
        'radar': int(perception.radar),
        'bumpers': np.array([perception.left_bumper, perception.right_bumper], dtype=np.int8),
    }


def observation_perception(observation: dict) -> Perception:
    """A Wheels-v0 observation as the strategies' perception."""
    left, right = (bool(b) for b in observation['bumpers'])
    return Perception(np.asarray(observation['laser'], dtype=float), int(observation['radar']), left, right)


class StrategyPolicy:
    """A shipped strategy as a Wheels-v0 policy: observation -> wheel speeds (float32 action).

    The wall follower has a memory (the side it follows): use one policy per episode
    stream, or call :meth:`reset` between unrelated episodes.
    """

    def __init__(self, make_strategy: Callable[[], object]) -> None:
        self._make_strategy = make_strategy
        self.strategy = make_strategy()

    @classmethod
    def wall_follower(cls, variant: str = RUN_DEFAULTS.wall_follower, *, side_beams: str = RUN_DEFAULTS.side_beams,
                      rules: str = RUN_DEFAULTS.wall_rules) -> StrategyPolicy:
        """The wall follower an environment made with ``wall_follower=variant``, ``side_beams``, ``wall_rules=rules``
        runs (action 0 on Gating-v0)."""
        return cls(partial(WallFollower, variant, side_beams=side_beams, rules=rules))

    @classmethod
    def guidance(cls, rules: str = RUN_DEFAULTS.guidance_rules) -> StrategyPolicy:
        """The radar guidance an environment made with ``guidance_rules=rules`` runs (action 1 on Gating-v0)."""
        return cls(partial(RadarGuidance, rules))

    def reset(self) -> None:
        """A fresh strategy (the wall follower forgets its side)."""
        self.strategy = self._make_strategy()

    def __call__(self, observation: dict) -> np.ndarray:
        return np.array(self.strategy.command(observation_perception(observation)), dtype=np.float32)


class WheelsEnv(NavstratEnv):
    """Wheel speeds in, sensors out (see the module docstring; settings in :class:`~.base.NavstratEnv`)."""

    skip_far_scans = False  # the observation holds the real ranges at every tick

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        self.observation_space = spaces.Dict({
            'laser': spaces.Box(0.0, LASER_MAX_RANGE, (LASER_BEAMS,), np.float32),
            'radar': spaces.Discrete(RADAR_SLICES),
            'bumpers': spaces.MultiBinary(2),
        })
        self.action_space = spaces.Box(-WHEEL_SPEED_LIMIT, WHEEL_SPEED_LIMIT, (2,), np.float32)

    def _resetting(self, seed: int | None, options: dict | None):
        gymnasium.Env.reset(self, seed=seed)
        yield from self._begin_episode(seed)
        return perception_observation(self.run.perception), self._info(0)

    def _stepping(self, action):
        try:
            speeds = np.asarray(action, dtype=np.float32)  # the speed messages are Float32
        except (TypeError, ValueError):
            speeds = action
        self._check_action(speeds)
        left, right = (float(v) for v in speeds)
        self.run.speeds = (left, right)
        outcome = self._ticked((yield self._next_slot()))
        reward, terminated, truncated = self._trial_end_reward(outcome)
        return perception_observation(self.run.perception), float(reward), terminated, truncated, self._info(1)
