"""Native vector environments: K sub-environments on the batched engine, their ticks done together.

``gymnasium.make_vec("navstrat/Gating-v0", num_envs=K, vectorization_mode="vector_entry_point")`` (and
``Wheels-v0``) gives a :class:`NavstratVectorEnv`: K environments of the same settings whose robots share one
pybullet client, each stepping as the single environment does (:func:`~.base.drive`: every tick that some
sub-environment still needs is done in one round, every scan of the round cast in one ray batch). A Gating-v0
step lasts a different number of ticks in each sub-environment (until its state changes, 20 ticks, or its trial
ends): the rounds go on until the last one's interval is over.

=====================  =======================================================================================
``reset(seed=s)``      sub-environment i is reset with seed ``s + i`` (a list: one seed each; None: no new seeds)
                       and gives the episode the single environment gives for that seed
``step(actions)``      ``actions[i]`` for sub-environment i; observations, rewards, terminations, truncations
                       stacked (K first), infos as Gymnasium's dict of arrays with ``_key`` masks
autoreset              Gymnasium's ``NEXT_STEP`` mode (``metadata["autoreset_mode"]``): after a step that ends
                       sub-environment i's episode, the next ``step`` ignores ``actions[i]`` and resets it
                       instead (``reset()`` without a seed: the same run's next trial, as the single
                       environment's ``reset()`` after an episode), giving its first observation with reward 0,
                       not terminated, not truncated
rendering              none (``render_mode`` is refused: render a single environment)
=====================  =======================================================================================

Each sub-environment's episode stream is exactly that of a single environment reset with the same seed and then
``reset()`` after each episode, given the same actions (tests/navigation_strategies/test_envs.py).
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array

from navigation_strategies.envs.base import EnvError, NavstratEnv, drive


class NavstratVectorEnv(VectorEnv):
    """``num_envs`` environments of ``env_class`` with the same ``settings``, stepped together (module docstring)."""

    metadata = {'autoreset_mode': AutoresetMode.NEXT_STEP, 'render_modes': []}

    def __init__(self, env_class: type[NavstratEnv], num_envs: int, **settings) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            msg = f'num_envs must be an integer >= 1, got {num_envs!r}'
            raise EnvError(msg)
        if settings.get('render_mode') is not None:
            msg = f'a vector environment does not render (render_mode {settings["render_mode"]!r}): render a single one'
            raise EnvError(msg)
        first = env_class(**settings)
        self.envs: list[NavstratEnv] = [first]
        try:
            self.envs += [env_class(**settings, _shares=first) for _ in range(int(num_envs) - 1)]
        except BaseException:
            self.close()
            raise
        self.num_envs = int(num_envs)
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, self.num_envs)
        self.action_space = batch_space(first.action_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                msg = f'reset needs one seed per sub-environment ({self.num_envs}), got {len(seeds)}'
                raise EnvError(msg)
        results = drive(self.envs, [env._resetting(s, options) for env, s in zip(self.envs, seeds)])
        self._autoreset[:] = False
        return self._stack([observation for observation, _ in results]), self._stacked_infos([i for _, i in results])

    def step(self, actions):
        ticking = [env._resetting(None, None) if self._autoreset[index] else env._stepping(actions[index])
                   for index, env in enumerate(self.envs)]
        results = drive(self.envs, ticking)
        rewards = np.zeros(self.num_envs)
        terminations = np.zeros(self.num_envs, dtype=bool)
        truncations = np.zeros(self.num_envs, dtype=bool)
        observations, infos = [], []
        for index, result in enumerate(results):
            if self._autoreset[index]:
                observation, info = result
            else:
                observation, rewards[index], terminations[index], truncations[index], info = result
            observations.append(observation)
            infos.append(info)
        self._autoreset = terminations | truncations
        return self._stack(observations), rewards, terminations, truncations, self._stacked_infos(infos)

    def _stacked_infos(self, infos: list[dict]) -> dict:
        """The sub-environments' infos as Gymnasium's dict of arrays with ``_key`` masks, as ``VectorEnv._add_info``
        builds it sub-environment by sub-environment, built key by key (every sub-environment gives every key)."""
        stacked = {}
        for key, first in infos[0].items():
            values = [info[key] for info in infos]
            if type(first) in (int, float, bool) or isinstance(first, np.number):
                array = np.array(values, dtype=type(first))
            elif isinstance(first, np.ndarray):
                array = np.array(values, dtype=first.dtype)
            else:  # (tuples, strings: an object array, one value each)
                array = np.empty(self.num_envs, dtype=object)
                for index, value in enumerate(values):
                    array[index] = value
            stacked[key] = array
            stacked[f'_{key}'] = np.ones(self.num_envs, dtype=bool)
        return stacked

    def _stack(self, observations: list):
        """The sub-environments' observations stacked (a new array: a caller may keep the last one)."""
        space = self.single_observation_space
        return concatenate(space, observations, create_empty_array(space, self.num_envs))

    def close_extras(self, **kwargs) -> None:
        for env in self.envs[::-1]:  # the robots sharing the first one's client first
            env.close()


def gating_vector_env(num_envs: int = 1, **settings) -> NavstratVectorEnv:
    """``navstrat/Gating-v0``'s vector entry point."""
    from navigation_strategies.envs.gating import GatingEnv  # noqa: PLC0415

    return NavstratVectorEnv(GatingEnv, num_envs, **settings)


def wheels_vector_env(num_envs: int = 1, **settings) -> NavstratVectorEnv:
    """``navstrat/Wheels-v0``'s vector entry point."""
    from navigation_strategies.envs.wheels import WheelsEnv  # noqa: PLC0415

    return NavstratVectorEnv(WheelsEnv, num_envs, **settings)
