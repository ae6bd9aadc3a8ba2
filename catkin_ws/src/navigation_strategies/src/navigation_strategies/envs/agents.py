"""The tutorial's Q-learning as an agent on ``navstrat/Gating-v0``.

:class:`TutorialQLearning` learns what the ``qlearning`` gating learns, with its pieces
(``QTable``, ``softmax_probabilities``, ``draw_action``, ``q_update``), from what the
environment gives: a choice at each step, and the updates the gating does at its ticks,
replayed from ``info['tick_rewards']``:

* at a tick inside the interval with a non-zero reward (a bump), Q(s, a) is updated
  with that reward and S(t) = s (the state has not changed: the interval would have
  ended);
* at the interval's last tick, Q(s, a) is updated with its reward and the new state,
  then a choice is drawn by softmax (beta) in the new state;
* a trial's last tick is not a gating tick: its reward (its bumps, +1 at the goal) is
  learned at the next trial's first tick, bootstrapping from the state seen after the
  reset (``terminal`` ``tutorial``; ``textbook``: no bootstrap at the goal, and after a
  timeout nothing is learned across the reset); the last trial's, after one more
  reset (:meth:`TutorialQLearning.finish`), as the runners' closing tick learns it.

As in the tutorial, S(t-dt), a(t-dt) and the 20-tick timer carry over from one trial
to the next: at a trial's first tick the agent keeps the previous action (no draw)
when the state is the one it was chosen in and 20 ticks have not passed, and
:meth:`TutorialQLearning.reset_options` tells the environment the rest of the timer
(``env.reset(options=agent.reset_options())``), so that the first interval ends where
the gating would choose again. With ``terminal`` ``textbook`` the gating drives its old
action one more tick after a goal before it chooses; the agent chooses at once.

Drawing from the environment's ``np_random`` (pass ``env.unwrapped.np_random`` after
``reset(seed=s)``) makes the agent draw the very numbers the gating of
``experiment --seed s`` draws.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from navigation_strategies.core.contract import CHOICE_PERIOD_TICKS, RUN_DEFAULTS
from navigation_strategies.core.gating import GatingConfig, QTable, draw_action, q_update, softmax_probabilities


class TutorialQLearning:
    """Q-learning with softmax choices and hybrid timing, fed by Gating-v0 (see the module docstring)."""

    def __init__(self, rng: np.random.Generator, alpha: float = RUN_DEFAULTS.alpha, beta: float = RUN_DEFAULTS.beta,
                 gamma: float = RUN_DEFAULTS.gamma, terminal: str = RUN_DEFAULTS.terminal) -> None:
        self.config = GatingConfig('qlearning', alpha=alpha, beta=beta, gamma=gamma, terminal=terminal)  # checks them
        self.rng = rng
        self.q_table = QTable()
        self.state: str | None = None  # S(t-dt): the state the current action was chosen in
        self.action: int | None = None
        self.ticks_since_choice = 0
        self.kept_at_reset = 0  # trials whose first tick kept the previous trial's action
        self._pending: tuple[float, bool] | None = None  # a trial's last reward, and whether it was the goal

    def _choose(self, state: str) -> int:
        self.q_table.visit(state)
        probabilities = softmax_probabilities(self.q_table.action_value_list(state), self.config.beta)
        self.action = draw_action(probabilities, self.rng)
        self.ticks_since_choice = 0
        return self.action

    def _update(self, reward: float, next_state: str, bootstrap: bool = True) -> None:
        q_update(self.q_table, self.state, self.action, reward, next_state, self.config.alpha, self.config.gamma,
                 bootstrap=bootstrap)

    def _inner_ticks(self, rewards: Sequence[float]) -> None:
        """The gating ticks of an interval before its last one: updates at the bumps."""
        for reward in rewards:
            if reward != 0.0:
                self._update(reward, self.state)
            self.ticks_since_choice += 1

    def reset_options(self) -> dict | None:
        """Gating-v0's reset options carrying the choice timer into the next trial (None: nothing to carry)."""
        if self.state is None or self.action is None or self.config.terminal != 'tutorial':
            return None
        return {'choice_state': self.state, 'ticks_since_choice': self.ticks_since_choice}

    def _learn_trial_end(self, state: str) -> tuple[bool, bool]:
        """The last trial's end learned at the tick after its reset, in ``state``: (choice due, it was the goal)."""
        pending, self._pending = self._pending, None
        reward, goal = pending if pending is not None else (0.0, False)
        choice_due = self.ticks_since_choice >= CHOICE_PERIOD_TICKS or state != self.state
        if choice_due or reward != 0.0 or goal:
            self._update(reward, state, bootstrap=not (goal and self.config.terminal == 'textbook'))
        return choice_due, goal

    def begin(self, state: str) -> int:
        """The first tick of an episode (after ``reset``): learns the last trial's end, returns the action."""
        if self.state is None or self.action is None:
            self._pending = None
            action = self._choose(state)
        else:
            choice_due, goal = self._learn_trial_end(state)
            if choice_due or (goal and self.config.terminal == 'textbook'):
                action = self._choose(state)
            else:
                action = self.action
                self.kept_at_reset += 1
        self.state = state
        self.ticks_since_choice += 1
        return action

    def step(self, tick_rewards: Sequence[float], state: str) -> int:
        """After a step that did not end the episode: learns the interval, returns the next action."""
        self._inner_ticks(tick_rewards[:-1])
        self._update(tick_rewards[-1], state)
        action = self._choose(state)
        self.state = state
        self.ticks_since_choice += 1
        return action

    def finish(self, state: str) -> None:
        """After the run's last episode, on the state seen after one more ``reset``: learns that episode's end as
        :meth:`begin` would, without a choice (the runners' closing tick: their Q-values hold the last reward)."""
        if self.state is not None and self.action is not None:
            self._learn_trial_end(state)

    def end(self, tick_rewards: Sequence[float], terminated: bool) -> None:
        """After the step that ended the episode (goal: ``terminated``; time limit otherwise)."""
        self._inner_ticks(tick_rewards[:-1])
        self._pending = (tick_rewards[-1], terminated)
        if not terminated and self.config.terminal == 'textbook':
            self.state = None  # a timeout ends the episode: nothing is learned across the reset
        # (the trial's last tick is no gating tick: the timer does not count it)

    def run_trials(self, env, observation, trials: int) -> int:
        """Runs ``trials`` episodes of ``env`` (a Gating-v0 already reset, ``observation`` its first); returns the steps.

        Between episodes the environment is reset with :meth:`reset_options` (the run goes on, as the gating's); after
        the last one too, once, for :meth:`finish` to learn its end (the environment is left at the next episode).
        """
        from navigation_strategies.envs.gating import observation_state  # noqa: PLC0415 - it imports gymnasium

        steps = 0
        for trial in range(trials):
            if trial:
                observation, _ = env.reset(options=self.reset_options())
            action = self.begin(observation_state(observation))
            while True:
                observation, _, terminated, truncated, info = env.step(action)
                steps += 1
                if terminated or truncated:
                    self.end(info['tick_rewards'], terminated)
                    break
                action = self.step(info['tick_rewards'], observation_state(observation))
        if trials:
            observation, _ = env.reset(options=self.reset_options())
            self.finish(observation_state(observation))
        return steps
