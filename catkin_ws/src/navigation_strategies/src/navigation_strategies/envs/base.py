"""What both environments share: the run they drive tick by tick, resets, rewards, infos, rendering.

An environment owns one :class:`~navstrat_sim.simulator.Simulator` and drives a
:class:`~navigation_strategies.engine.run.HeadlessRun` on it one tick at a
time (``start`` / ``tick`` / ``next_slot``), so its ticks are the headless runner's:
the same timing models, sensor latching, strategies, rewards and trial ends. The run's
gating is replaced by :class:`AgentGating`, which applies whatever the agent chose.

Episodes are trials. ``reset(seed=s)`` starts a new run whose generators are those of
``experiment --seed s``: the trial logic (start headings) draws from the environment's
``np_random`` (seeded with ``s`` exactly as the runner seeds its generator) and the
``ros`` timing model from a generator spawned from the same seed the way the runner
spawns its own (``[s, 1]``), so its delays do not shift the heading draws. ``reset()``
after an episode ended goes on with the same run: the robot is teleported to the
start pose the trial logic drew at the trial's end and the next trial begins, as in
a headless run. ``reset()`` in the middle of an episode abandons it and starts a new
run (with the generators where they are).

Rewards are the runner's, tick by tick: -1 at a tick a bumper reads true (``bump_reward``
``tick``) or at a contact onset (``onset``), +1 at the goal, and with ``reward``
``distance`` the scaled decrease of the distance to the goal. A trial's last tick's
reward (its bumps and the goal) is what the runner hands the gating at the next tick;
here it belongs to the step that ended the trial.
"""

from __future__ import annotations

import math
import time

import gymnasium
import numpy as np

from navstrat_sim import STEP_DT
from navigation_strategies.core.contract import RUN_DEFAULTS, TICK_HZ, WALL_FOLLOWER
from navigation_strategies.core.gating import Gating, TickResult
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.trials import TickOutcome, TrialRunner, validate_run, with_goal_radius
from navigation_strategies.engine.run import HeadlessRun, import_simulator, tick_together
from navigation_strategies.engine.timing import TimingModel, check_timing

RENDER_MODES = ('rgb_array', 'human')
ENV_RUN_ID = 'gym'
#: Trials of the run an environment drives (a run never ends by itself: episodes end, not runs).
RUN_TRIALS = 2**31 - 1


class EnvError(ValueError):
    """A setting an environment cannot run with (bad world, timing model, variant value, render mode)."""


class AgentGating(Gating):
    """The gating of an environment's run: the strategy the agent chose (``action``), no choice, no learning."""

    def __init__(self, config, rng: np.random.Generator) -> None:
        super().__init__(config, rng)
        self.action = WALL_FOLLOWER  # until the agent's first action (steer() replaces it at once)

    def tick(self, state: str, reward: float = 0.0, goal_reached: bool = False) -> TickResult:
        return TickResult(self.action, None, [])


class NavstratEnv(gymnasium.Env):
    """The base of Gating-v0 and Wheels-v0 (see the module docstring); subclasses define the spaces and ``step``."""

    metadata = {'render_modes': list(RENDER_MODES), 'render_fps': TICK_HZ}
    #: The runner casts only what decisions read (no scan far from every wall, short beams); an observation of
    #: ranges needs the full scans.
    skip_far_scans = True

    def __init__(
        self,
        world=None,
        timing: str = RUN_DEFAULTS.timing,
        goal_radius: float = RUN_DEFAULTS.goal_radius,
        max_trial_duration: float = RUN_DEFAULTS.max_trial_duration,
        bump_reward: str = RUN_DEFAULTS.bump_reward,
        wall_follower: str = RUN_DEFAULTS.wall_follower,
        side_beams: str = RUN_DEFAULTS.side_beams,
        wall_rules: str = RUN_DEFAULTS.wall_rules,
        guidance_rules: str = RUN_DEFAULTS.guidance_rules,
        start_heading: str = RUN_DEFAULTS.start_heading,
        reward: str = RUN_DEFAULTS.reward,
        render_mode: str | None = None,
        _shares: NavstratEnv | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            msg = f'unknown render mode {render_mode!r}; valid: {", ".join(RENDER_MODES)}'
            raise EnvError(msg)
        check_timing(timing, EnvError)
        from navstrat_sim.world import WorldError, load_world  # noqa: PLC0415

        try:  # (the vector env's sub-envs have the first one's settings: its world, loaded once)
            self.world = load_world(world) if _shares is None else _shares.world
        except WorldError as err:
            raise EnvError(str(err)) from err
        self.timing = timing
        self.render_mode = render_mode
        self.info = RunInfo(
            ENV_RUN_ID, 'wallFollower', nb_trials=RUN_TRIALS, goal_radius=goal_radius,
            max_trial_duration=max_trial_duration, bump_reward=bump_reward, wall_follower=wall_follower,
            side_beams=side_beams, wall_rules=wall_rules, guidance_rules=guidance_rules, start_heading=start_heading,
            reward=reward, world=str(self.world.source or self.world.name),
        )
        try:
            validate_run(self.info)
            self.info = with_goal_radius(self.info, self.world.goal_radius)  # 0: the world's
        except ValueError as err:
            raise EnvError(str(err)) from err
        if math.dist(self.world.start, self.world.goal) <= self.info.goal_radius:
            msg = f'the start of world {self.world.name!r} is within goal_radius {self.info.goal_radius:g} of its goal'
            raise EnvError(msg)
        if max_trial_duration < 1.0 / TICK_HZ:
            msg = f'max_trial_duration must be at least one tick ({1.0 / TICK_HZ:g} s), got {max_trial_duration!r}'
            raise EnvError(msg)
        simulator = import_simulator()
        try:  # (``_shares``: the vector env's first sub-env, whose pybullet client every sub-env's robot shares)
            self.sim = simulator.Simulator(self.world, gui=render_mode == 'human', laser_threads=1,
                                           shares=None if _shares is None else _shares.sim)
        except simulator.SimulatorError as err:
            raise EnvError(str(err)) from err
        self.run: HeadlessRun | None = None
        self.gating: AgentGating | None = None
        self._timing_rng: np.random.Generator | None = None
        self._outcome: TickOutcome | None = None  # the last tick's
        self._episode_over = True  # no episode yet: step() needs a reset()
        self._trail: list[tuple[float, float, int]] = []  # poses of the episode and the strategy driving (rendering)
        self._renderer = None
        self._wall_start = 0.0

    # -- the run --------------------------------------------------------------------

    def _new_run(self) -> None:
        """A new run on the simulator, its trial logic drawing from np_random and its gating the agent's."""
        self.sim.steps = 0  # the timing models count steps from the run's start
        run = HeadlessRun(self.info, self.timing, world=self.world, skip_far_scans=self.skip_far_scans, _sim=self.sim)
        runner = TrialRunner(self.info, self.world.goal, self.world.start, self.np_random,
                             world_goal_radius=self.world.goal_radius, world_later_start=self.world.later_start)
        self.gating = runner.gating = AgentGating(runner.gating_config, self.np_random)
        run.runner = runner
        run.model = TimingModel(self.timing, self._timing_rng, run.p_late, run.p_old)
        self.run = run

    def _ticked(self, outcome: TickOutcome) -> TickOutcome:
        """After each tick of the run (its ``outcome``): kept for the next one, and the trail and window follow."""
        self._outcome = outcome
        if self.render_mode is not None:
            x, y, _ = self.sim.pose
            self._trail.append((x, y, self.gating.action))
            if self.render_mode == 'human':  # the window follows the simulated time
                delay = self.sim.time - (time.perf_counter() - self._wall_start)
                if delay > 0:
                    time.sleep(delay)
        return outcome

    def _next_slot(self):
        """The slot of the run's next tick."""
        return self.run.next_slot(self._outcome)

    def _begin_episode(self, seed: int | None):
        """Resets as the module docstring says (a generator of ticks, see :func:`drive`); returns the episode's
        first tick's outcome."""
        if self.timing == 'ros' and (seed is not None or self._timing_rng is None):
            base = self.np_random_seed
            if base < 0:  # np_random was set directly: spawn from it
                base = int(self.np_random.integers(2**63))
            self._timing_rng = np.random.default_rng([base, 1])
        self._trail = []
        self._wall_start = time.perf_counter() - self.sim.time
        if seed is not None or self.run is None or not self._episode_over or self._outcome is None:
            self._new_run()
            self._wall_start = time.perf_counter()
            outcome = self._ticked((yield self.run.start()))
        else:
            outcome = self._ticked((yield self._next_slot()))  # teleported to the next trial's start
        self._episode_over = False
        return outcome

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return drive([self], [self._resetting(seed, options)])[0]

    def step(self, action):
        return drive([self], [self._stepping(action)])[0]

    def _resetting(self, seed: int | None, options: dict | None):
        """reset() as a generator of the ticks it needs (:func:`drive` runs it); returns reset()'s result."""
        raise NotImplementedError

    def _stepping(self, action):
        """step() as a generator of the ticks it needs (:func:`drive` runs it); returns step()'s result."""
        raise NotImplementedError

    def _check_action(self, action) -> None:
        if self._episode_over:
            msg = 'the episode is over (or never began): call reset() before step()'
            raise gymnasium.error.ResetNeeded(msg)
        if not self.action_space.contains(action):
            msg = f'action {action!r} is outside the action space {self.action_space}'
            raise gymnasium.error.InvalidAction(msg)

    def _trial_end_reward(self, outcome: TickOutcome) -> tuple[float, bool, bool]:
        """The reward of a tick, and terminated / truncated."""
        record = outcome.trial_end
        if record is None:
            return outcome.reward, False, False
        self._episode_over = True
        return self.run.runner.pending_reward, not record.timed_out, record.timed_out

    def _info(self, ticks: int) -> dict:
        outcome = self._outcome
        record = outcome.trial_end
        now = self.sim.steps * STEP_DT
        # the trial that ended at this step, or the one running (never None here: the run is not over)
        trial, trial_time, bumps = ((record.trial, record.duration, record.bumps) if record is not None
                                    else self.run.runner.progress(now))
        return {
            'sim_time': now,
            'trial_time': trial_time,
            'bumps': bumps,
            'pose': np.array(self.sim.pose, dtype=np.float64),
            'ticks': ticks,
            'trial': trial,
            'state': outcome.state,
        }

    # -- rendering ------------------------------------------------------------------

    @property
    def frame_shape(self) -> tuple[int, int, int]:
        """The shape of the ``rgb_array`` frames."""
        from navigation_strategies.envs.render import frame_shape  # noqa: PLC0415

        return frame_shape(self.world)

    def render(self):
        if self.render_mode == 'rgb_array':
            if self._renderer is None:
                from navigation_strategies.envs.render import FieldRenderer  # noqa: PLC0415

                self._renderer = FieldRenderer(self.world, self.info.goal_radius)
            return self._renderer.frame(self.sim.pose, self._trail)
        return None  # human: the pybullet window shows the robot as it moves

    def close(self) -> None:
        if self.sim is not None:
            self.sim.close()
            self.sim = None


def drive(envs, ticking) -> list:
    """Runs each environment's generator of ticks (``_resetting`` / ``_stepping``) to its end, the ticks of every
    environment still going done together (:func:`~navigation_strategies.engine.run.tick_together`: one ray batch);
    their results. A generator yields the slot of each tick it needs and is sent the tick's outcome. One
    environment's step (``step()``) is this with one; the vector environment's, with its sub-environments.
    """
    results: list = [None] * len(envs)
    slots = {}
    for index, generator in enumerate(ticking):
        try:
            slots[index] = next(generator)
        except StopIteration as end:
            results[index] = end.value
    while slots:
        going = list(slots)
        outcomes = tick_together([envs[i].run for i in going], [slots[i] for i in going])
        for index, outcome in zip(going, outcomes):
            try:
                slots[index] = ticking[index].send(outcome)
            except StopIteration as end:
                results[index] = end.value
                del slots[index]
    return results
