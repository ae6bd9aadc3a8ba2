"""The Gymnasium environments: checker, spaces, determinism, interval semantics, episode ends, frames, bad input."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import navigation_strategies.envs  # noqa: F401 - registers
from navigation_strategies.core.contract import CHOICE_PERIOD_TICKS, GUIDANCE, RUN_DEFAULTS, WALL_FOLLOWER
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.trials import BUMP_REWARD, GOAL_REWARD
from navigation_strategies.envs import GATING_ENV_ID, WHEELS_ENV_ID
from navigation_strategies.envs.agents import TutorialQLearning
from navigation_strategies.envs.gating import observation_state
from navigation_strategies.envs.wheels import StrategyPolicy
from navigation_strategies.engine.run import HeadlessRun
from navstrat_sim.world import Box, World

SHORT = 20.0  # s: max_trial_duration of the quick episodes


def open_world() -> World:
    """A small field without obstacles: the guidance reaches the goal in a few seconds."""
    walls = (Box(0, 0, 3, 200), Box(197, 0, 200, 200), Box(0, 0, 200, 3), Box(0, 197, 200, 200))
    return World('open', 200.0, 200.0, walls, (150.0, 150.0), 20.0, (50.0, 50.0))


def make(env_id=GATING_ENV_ID, **kwargs):
    return gymnasium.make(env_id, **kwargs)


def episode(env, policy, seed, limit=10_000):
    """(observations, rewards, infos, terminated, truncated) of one episode from reset(seed)."""
    observation, info = env.reset(seed=seed)
    observations, rewards, infos = [observation], [], [info]
    for _ in range(limit):
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        observations.append(observation)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            return observations, rewards, infos, terminated, truncated
    raise AssertionError('the episode did not end')


def alternate():
    steps = iter(range(10**9))
    return lambda observation: next(steps) % 2


@pytest.mark.parametrize('env_id', [GATING_ENV_ID, WHEELS_ENV_ID])
@pytest.mark.parametrize('timing', ['ros', 'lockstep'])
def test_check_env_passes(env_id, timing):
    env = make(env_id, timing=timing)
    with warnings.catch_warnings():
        warnings.filterwarnings('ignore', message='.*symmetric and normalized space.*')  # Box(-2, 2): the contract's
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_spaces_and_dtypes():
    gating = make()
    assert gating.observation_space == gymnasium.spaces.MultiDiscrete([2, 2, 2, 8])
    assert gating.action_space == gymnasium.spaces.Discrete(2)
    observation, info = gating.reset(seed=1)
    assert observation.dtype == np.int64 and observation in gating.observation_space
    assert set(info) >= {'sim_time', 'trial_time', 'bumps', 'pose', 'ticks'}
    assert info['pose'].shape == (3,) and info['ticks'] == 0
    assert observation_state(observation) == info['state']
    gating.close()

    wheels = make(WHEELS_ENV_ID)
    space = wheels.observation_space
    assert space['laser'] == gymnasium.spaces.Box(0, 3000, (200,), np.float32)
    assert space['radar'] == gymnasium.spaces.Discrete(8)
    assert space['bumpers'] == gymnasium.spaces.MultiBinary(2)
    assert wheels.action_space == gymnasium.spaces.Box(-2, 2, (2,), np.float32)
    observation, _ = wheels.reset(seed=1)
    assert observation['laser'].dtype == np.float32 and observation['bumpers'].dtype == np.int8
    assert observation in space
    assert observation['laser'].min() < 3000  # the walls are in sight somewhere
    wheels.close()


def same(a, b) -> bool:
    return gymnasium.utils.env_checker.data_equivalence(a, b)


@pytest.mark.parametrize('timing', ['ros', 'lockstep'])
def test_a_fixed_policy_gives_the_same_episode_twice_for_a_seed(timing):
    env = make(timing=timing, max_trial_duration=SHORT)
    first = episode(env, alternate(), seed=4)
    second = episode(env, alternate(), seed=4)
    other = episode(env, alternate(), seed=5)
    env.close()
    assert same(first, second)
    assert len(first[1]) > 5
    assert not same(first[2][-1]['pose'], other[2][-1]['pose'])

    wheels = make(WHEELS_ENV_ID, timing=timing, max_trial_duration=5.0)
    runs = [episode(wheels, StrategyPolicy.wall_follower(), seed=4) for _ in range(2)]
    wheels.close()
    assert same(runs[0], runs[1])
    assert len(runs[0][1]) >= 50 and runs[0][4]  # 5 s of 10 Hz ticks, then the time limit


@pytest.mark.parametrize('timing', ['ros', 'lockstep'])
def test_a_step_is_one_decision_interval(timing):
    """Every tick of a step but the last has the step's starting state; the last one changed it, or 20 ticks passed."""
    env = make(timing=timing, max_trial_duration=60.0)
    observation, _ = env.reset(seed=2)
    ticks = []
    env.unwrapped.run.trace = ticks.append
    policy = alternate()
    ends = {'state change': 0, '20 ticks': 0}
    done = False
    while not done:
        start_state = observation_state(observation)
        del ticks[:]
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        done = terminated or truncated
        states = [tick.state for tick in ticks]
        assert len(states) == info['ticks'] == len(info['tick_rewards'])
        assert states[-1] == observation_state(observation) == info['state']
        assert reward == pytest.approx(sum(info['tick_rewards']))
        assert set(states[:-1]) <= {start_state}
        assert 1 <= len(states) <= CHOICE_PERIOD_TICKS
        if not done:
            if states[-1] != start_state:
                ends['state change'] += 1
            else:
                assert len(states) == CHOICE_PERIOD_TICKS
                ends['20 ticks'] += 1
        for tick, tick_reward in zip(ticks[:-1], info['tick_rewards']):
            assert tick_reward == (BUMP_REWARD if any(tick.bumpers) else 0.0)
    assert min(ends.values()) > 0, ends
    env.close()


def test_the_goal_terminates_and_the_time_limit_truncates():
    env = make(world=open_world(), timing='lockstep', max_trial_duration=60.0)
    _, rewards, infos, terminated, truncated = episode(env, lambda observation: GUIDANCE, seed=0)
    assert terminated and not truncated
    assert rewards[-1] == pytest.approx(sum(infos[-1]['tick_rewards']))
    assert infos[-1]['tick_rewards'][-1] in (GOAL_REWARD, GOAL_REWARD + BUMP_REWARD)  # the goal tick's reward
    assert all(r <= 0 for info in infos[1:] for r in info['tick_rewards'][:-1]) and infos[-1]['trial_time'] < 60.0
    x, y, _ = infos[-1]['pose']
    assert np.hypot(x - 150.0, y - 150.0) <= 20.0  # at the goal (the world's goal radius), not yet teleported
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.unwrapped.step(GUIDANCE)
    # The next episode goes on with the run: the next trial, from the start.
    observation, info = env.reset()
    assert info['trial'] == 2 and info['trial_time'] == 0.0
    assert info['sim_time'] == infos[-1]['sim_time']  # lockstep: the reset tick is at the teleport's boundary
    assert tuple(info['pose'][:2]) == (50.0, 50.0)
    env.close()

    limited = make(timing='ros', max_trial_duration=3.0)
    _, _, infos, terminated, truncated = episode(limited, lambda observation: WALL_FOLLOWER, seed=0)
    assert truncated and not terminated
    assert 3.0 <= infos[-1]['trial_time'] < 3.0 + 0.2
    limited.close()


@pytest.mark.parametrize(('timing', 'world', 'seed', 'trials', 'kept'), [
    ('lockstep', None, 6, 3, 0),  # the tutorial's field: bumps, updates inside intervals
    ('ros', None, 4, 3, 1),  # and a trial begins in the state of the last choice
    ('lockstep', 'open', 0, 4, 1),  # a trial begins in the state of the last choice: the timer carries over
    ('ros', 'open', 16, 4, 1),  # (seeds where that happens)
])
def test_the_tutorial_agent_runs_the_headless_runners_trials(timing, world, seed, trials, kept):
    """Same seed, same decisions, same draws: the trials and Q-values of `experiment`."""
    world = open_world() if world == 'open' else None
    env = make(timing=timing, max_trial_duration=120.0, world=world)
    observation, _ = env.reset(seed=seed)
    agent = TutorialQLearning(env.unwrapped.np_random)
    agent.run_trials(env, observation, trials)
    mine = env.unwrapped.run.runner.trials
    env.close()
    info = RunInfo(f'qlearning-s{seed}', 'qlearning', nb_trials=trials, seed=seed, max_trial_duration=120.0)
    run = HeadlessRun(info, timing=timing, world=world)
    result = run.run()
    run.close()
    assert mine == result.trials
    assert {state: tuple(agent.q_table.action_value_list(state)) for state in result.q_values} == result.q_values
    assert agent.kept_at_reset == kept
    if world is None:
        assert sum(t.bumps for t in mine) > 0


def test_the_choice_timer_carries_over_a_reset_when_asked():
    # The nearest_side wall follower drives straight where no wall is near: the start's state holds for 20 ticks.
    env = make(timing='lockstep', wall_rules='nearest_side')
    observation, _ = env.reset(seed=3)
    state = observation_state(observation)
    _, _, _, _, plain = env.step(WALL_FOLLOWER)
    observation, _ = env.reset(seed=3, options={'choice_state': state, 'ticks_since_choice': 15})
    assert observation_state(observation) == state
    _, _, _, _, carried = env.step(WALL_FOLLOWER)
    assert plain['ticks'] == CHOICE_PERIOD_TICKS and carried['ticks'] == 5  # the rest of the timer
    env.reset(seed=3, options={'choice_state': '1110', 'ticks_since_choice': 15})  # not this trial's first state
    _, _, _, _, other = env.step(WALL_FOLLOWER)
    assert same(other, plain)
    for options in ({'choice_state': state}, {'choice_state': '0009', 'ticks_since_choice': 1},
                    {'choice_state': state, 'ticks_since_choice': -1}, {'speed': 2}):
        with pytest.raises(ValueError, match='choice_state|reset options'):
            env.reset(options=options)
    env.close()


def test_the_wall_follower_policy_on_wheels_drives_as_the_wall_follower_on_gating():
    gating = make(timing='lockstep', max_trial_duration=SHORT)
    wheels = make(WHEELS_ENV_ID, timing='lockstep', max_trial_duration=SHORT)
    gating_run = episode(gating, lambda observation: WALL_FOLLOWER, seed=3)
    wheels_run = episode(wheels, StrategyPolicy.wall_follower(), seed=3)
    assert same(gating_run[2][-1]['pose'], wheels_run[2][-1]['pose'])
    assert gating_run[2][-1]['bumps'] == wheels_run[2][-1]['bumps']
    assert sum(gating_run[1]) == pytest.approx(sum(wheels_run[1]))
    gating.close()
    wheels.close()


#: Every strategy variant at its non-default value.
OTHER_STRATEGIES = {'wall_follower': 'fixed', 'side_beams': 'original', 'wall_rules': 'nearest_side',
                    'guidance_rules': 'slow_spin'}


@pytest.mark.parametrize('strategy', [WALL_FOLLOWER, GUIDANCE])
def test_the_strategy_variants_reach_the_strategies_and_the_policies_take_them(strategy):
    default = make(timing='lockstep', max_trial_duration=SHORT)
    default.reset(seed=3)
    run = default.unwrapped.run
    assert (run.wall_follower.variant, run.wall_follower.side_beams, run.wall_follower.rules, run.guidance.rules) == \
        (RUN_DEFAULTS.wall_follower, RUN_DEFAULTS.side_beams, RUN_DEFAULTS.wall_rules, RUN_DEFAULTS.guidance_rules)
    default.close()
    gating = make(timing='lockstep', max_trial_duration=SHORT, **OTHER_STRATEGIES)
    wheels = make(WHEELS_ENV_ID, timing='lockstep', max_trial_duration=SHORT, **OTHER_STRATEGIES)
    gating_run = episode(gating, lambda observation: strategy, seed=3)
    run = gating.unwrapped.run
    assert (run.wall_follower.variant, run.wall_follower.side_beams, run.wall_follower.rules, run.guidance.rules) == \
        tuple(OTHER_STRATEGIES.values())
    policy = (StrategyPolicy.wall_follower('fixed', side_beams='original', rules='nearest_side')
              if strategy == WALL_FOLLOWER else StrategyPolicy.guidance('slow_spin'))
    wheels_run = episode(wheels, policy, seed=3)
    assert same(gating_run[2][-1]['pose'], wheels_run[2][-1]['pose'])
    assert sum(gating_run[1]) == pytest.approx(sum(wheels_run[1]))
    gating.close()
    wheels.close()


@pytest.mark.parametrize('env_id', [GATING_ENV_ID, WHEELS_ENV_ID])
def test_rgb_array_frames_have_the_declared_shape(env_id):
    env = make(env_id, render_mode='rgb_array', max_trial_duration=SHORT)
    env.reset(seed=0)
    first = env.render()
    shape = env.unwrapped.frame_shape
    assert shape == (600, 600, 3)
    assert first.shape == shape and first.dtype == np.uint8
    for _ in range(10):
        env.step(env.action_space.sample())
    later = env.render()
    assert later.shape == shape and not np.array_equal(first, later)  # the robot moved, its trail is drawn
    env.close()
    small = make(env_id, render_mode='rgb_array', world=open_world())
    small.reset(seed=0)
    assert small.render().shape == small.unwrapped.frame_shape == (600, 600, 3)
    small.close()


def test_human_mode_runs_without_a_display(monkeypatch):
    monkeypatch.delenv('DISPLAY', raising=False)
    env = make(render_mode='human', timing='lockstep', max_trial_duration=1.0)
    env.reset(seed=0)
    assert env.render() is None
    env.close()


def test_bad_settings_and_actions_are_refused_clearly():
    with pytest.raises(TypeError, match='colour'):
        make(colour='red')
    with pytest.raises(ValueError, match="unknown bump_reward 'often'; valid: tick, onset"):
        make(bump_reward='often')
    with pytest.raises(ValueError, match="unknown wall_rules 'ours'; valid: original, nearest_side"):
        make(WHEELS_ENV_ID, wall_rules='ours')
    with pytest.raises(ValueError, match="unknown guidance_rules 'ours'; valid: original, slow_spin"):
        make(guidance_rules='ours')
    with pytest.raises(ValueError, match="unknown timing model 'fast'"):
        make(WHEELS_ENV_ID, timing='fast')
    with pytest.raises(ValueError, match='goal_radius must be a number > 0'):
        make(goal_radius=-1)
    with pytest.raises(ValueError, match='cannot read world file'):
        make(world='/nonexistent/world.yaml')
    env = make()
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(0)  # before reset
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.unwrapped.step(0)
    env.reset(seed=0)
    for action in (2, -1, 0.5, 'wall'):
        with pytest.raises(gymnasium.error.InvalidAction):
            env.unwrapped.step(action)
    env.close()
    wheels = make(WHEELS_ENV_ID)
    wheels.reset(seed=0)
    for action in ([3.0, 0.0], [np.nan, 0.0], [1.0], 'fast'):
        with pytest.raises(gymnasium.error.InvalidAction):
            wheels.unwrapped.step(action)
    wheels.unwrapped.step(np.array([1.0, 1.0]))  # float64 within the bounds is fine
    wheels.close()


def test_nothing_is_imported_for_rendering_until_a_frame_is_asked_for():
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    script = (
        "import sys, gymnasium, navigation_strategies.envs\n"
        "env = gymnasium.make('navstrat/Gating-v0', render_mode='rgb_array', max_trial_duration=5.0)\n"
        "env.reset(seed=0); env.step(0)\n"
        "drawing = ('PIL', 'matplotlib', 'navigation_strategies.envs.render')\n"
        "print(sorted(m for m in drawing if m in sys.modules))\n"
        "env.render()\n"
        "print(sorted(m for m in drawing if m in sys.modules))\n"
    )
    lines = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, check=True).stdout.split('\n')
    assert lines[0] == '[]'
    assert lines[1] == "['PIL', 'navigation_strategies.envs.render']"  # Pillow draws the frames, not matplotlib


def test_wheels_observations_hold_real_scans_far_from_the_walls():
    env = make(WHEELS_ENV_ID, world=open_world(), timing='lockstep')
    observation, _ = env.reset(seed=0)  # (50, 50) in a 200 x 200 field: every wall farther than the runner's skip
    assert observation['laser'].max() < 300  # the walls are seen, not the far scan a skipped one reads
    env.close()


# --------------------------------------------------------------------------- the native vector environments


def single_stream(env_id, seed, actions, **settings):
    """What one environment gives for ``actions`` from reset(seed), reset() after each episode (NEXT_STEP autoreset:
    the step after an episode's end resets instead, its action ignored, reward 0)."""
    env = make(env_id, **settings)
    try:
        observation, info = env.reset(seed=seed)
        stream, done = [(observation, 0.0, False, False, info)], False
        for action in actions:
            if done:
                observation, info = env.reset()
                reward, terminated, truncated = 0.0, False, False
            else:
                observation, reward, terminated, truncated, info = env.step(action)
            stream.append((observation, reward, terminated, truncated, info))
            done = terminated or truncated
        return stream
    finally:
        env.close()


def same_observation(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_observation(a[k], b[k]) for k in a)
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize(('env_id', 'timing'), [(GATING_ENV_ID, 'ros'), (WHEELS_ENV_ID, 'lockstep'),
                                                (WHEELS_ENV_ID, 'ros')])
def test_each_sub_env_of_the_vector_env_gives_the_single_envs_episodes(env_id, timing):
    k, seed, steps = 3, 11, 90 if env_id == GATING_ENV_ID else 160
    settings = {'timing': timing, 'max_trial_duration': 6.0, 'world': open_world()}
    rng = np.random.default_rng(seed)
    if env_id == GATING_ENV_ID:
        actions = rng.integers(0, 2, size=(steps, k))
    else:
        actions = rng.uniform(0.0, 2.0, size=(steps, k, 2)).astype(np.float32)
    vector = gymnasium.make_vec(env_id, num_envs=k, vectorization_mode='vector_entry_point', **settings)
    try:
        assert vector.metadata['autoreset_mode'] == gymnasium.vector.AutoresetMode.NEXT_STEP
        observations, infos = vector.reset(seed=seed)
        streams = [(observations, np.zeros(k), np.zeros(k, bool), np.zeros(k, bool), infos)]
        for step_actions in actions:
            observations, rewards, terminations, truncations, infos = vector.step(step_actions)
            streams.append((observations, rewards, terminations, truncations, infos))
    finally:
        vector.close()
    ends = 0
    alone = [single_stream(env_id, seed + index, actions[:, index], **settings) for index in range(k)]
    for index in range(k):
        ends += sum(t or u for _, _, t, u, _ in alone[index])
        for step, ((observations, rewards, terminations, truncations, _), single) in enumerate(zip(streams,
                                                                                                   alone[index])):
            sub = ({key: value[index] for key, value in observations.items()} if isinstance(observations, dict)
                   else observations[index])
            assert same_observation(sub, single[0]), (index, step)
            assert (rewards[index], terminations[index], truncations[index]) == single[1:4], (index, step)
    for step, (*_, infos) in enumerate(streams):  # the infos Gymnasium's own VectorEnv builds of the single envs'
        expected = {}
        for index in range(k):
            expected = vector._add_info(expected, alone[index][step][4], index)
        assert list(infos) == list(expected), step
        for key, value in expected.items():
            assert infos[key].dtype == value.dtype and infos[key].shape == value.shape, (step, key)
            assert all(np.array_equal(a, b) for a, b in zip(infos[key], value)), (step, key)
    assert ends >= k  # episodes ended (and were reset) in every sub-env, at different steps


def test_vector_env_bad_sizes_are_refused_clearly():
    from navigation_strategies.envs.base import EnvError

    for bad in (0, -2, 1.5):
        with pytest.raises(EnvError, match='num_envs must be an integer >= 1'):
            gymnasium.make_vec(GATING_ENV_ID, num_envs=bad, vectorization_mode='vector_entry_point')
    with pytest.raises(EnvError, match='does not render'):
        gymnasium.make_vec(GATING_ENV_ID, num_envs=2, vectorization_mode='vector_entry_point', render_mode='rgb_array')
