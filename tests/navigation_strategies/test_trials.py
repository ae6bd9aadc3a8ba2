import math

import numpy as np
import pytest

from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.strategies import Perception
from navigation_strategies.core.trials import (
    BUMP_REWARD,
    GOAL_REWARD,
    STALL_SECONDS,
    RunConfigError,
    TrialRunner,
    draw_start_heading,
    validate_run,
)

GOAL, START = (300.0, 480.0), (300.0, 40.0)
OPEN = np.full(200, 100.0)  # no wall near: state '000k'


def runner(**kwargs) -> TrialRunner:
    info = RunInfo(run_id='t', **{'gating_type': 'qlearning', 'nb_trials': 3, **kwargs})
    return TrialRunner(info, GOAL, START, np.random.default_rng(0), world_goal_radius=30.0)


def see(radar=2, left=False, right=False):
    return Perception(OPEN, radar, left, right)


def test_first_trial_starts_at_the_start_with_a_drawn_heading():
    r = runner()
    pose = r.begin(0.0)
    assert (pose.x, pose.y) == START and 0 <= pose.theta < 2 * math.pi
    assert runner().begin(0.0) == pose  # same seed, same heading


@pytest.mark.parametrize(('start', 'world_later', 'later'), [
    ('', None, START),  # every trial at the world's start
    ('', (300.0, 15.0), (300.0, 15.0)),  # a fastsim sidecar's
    ('250,60', (300.0, 15.0), (250.0, 60.0)),  # the run's start setting overrides the world's
])
def test_the_first_trial_starts_at_the_worlds_start_the_later_ones_at_the_later_start(start, world_later, later):
    info = RunInfo(run_id='t', gating_type='qlearning', nb_trials=3, start=start)
    r = TrialRunner(info, GOAL, START, np.random.default_rng(0), world_goal_radius=30.0, world_later_start=world_later)
    pose = r.begin(0.0)
    assert (pose.x, pose.y) == START
    resets = []
    for trial in range(3):
        out = r.tick(10.0 * trial + 5.0, 300, 460, see())  # at the goal
        resets.append(out.reset_pose and (out.reset_pose.x, out.reset_pose.y))
    # The last trial's end resets too: the closing tick learns its reward on the state seen there.
    assert resets == [later, later, later] and not out.done
    assert r.tick(35.0, *later, see()).done


def test_goal_ends_the_trial_and_the_reward_reaches_the_gating_at_the_next_tick():
    r = runner()
    r.begin(0.0)
    out = r.tick(0.1, 300, 100, see())
    assert out.trial_end is None and out.reward == 0
    out = r.tick(12.3, 300, 480 - 29.9, see())  # within the goal radius (30)
    assert out.trial_end is not None and out.trial_end.trial == 1
    assert out.trial_end.duration == pytest.approx(12.3) and not out.trial_end.timed_out
    assert out.reset_pose is not None and (out.reset_pose.x, out.reset_pose.y) == START
    assert out.updates == [] and not out.done
    nxt = r.tick(12.4, 300, 40, see(radar=2))
    assert nxt.reward == GOAL_REWARD
    assert [u.reward for u in nxt.updates] == [GOAL_REWARD]  # one update, carrying the goal reward
    assert nxt.updates[0].next_state == '0002'  # bootstrapped from the state after the reset


def test_bump_ticks_are_counted_and_punished():
    r = runner()
    r.begin(0.0)
    r.tick(0.1, 300, 100, see())
    rewards = [r.tick(0.2 + 0.1 * i, 300, 100, see(left=True)).reward for i in range(3)]
    assert rewards == [BUMP_REWARD] * 3
    end = r.tick(1.0, 300, 470, see()).trial_end
    assert end.bumps == 3


def test_onset_bump_reward_punishes_once_per_contact():
    r = runner(bump_reward='onset')
    r.begin(0.0)
    r.tick(0.1, 300, 100, see())
    rewards = [r.tick(0.2 + 0.1 * i, 300, 100, see(right=b)).reward for i, b in enumerate([1, 1, 1, 0, 1])]
    assert rewards == [BUMP_REWARD, 0, 0, 0, BUMP_REWARD]
    assert r.tick(1.0, 300, 470, see()).trial_end.bumps == 4  # the count is the tutorial's ticks either way


def test_timeout_ends_the_trial_without_goal_reward():
    r = runner(max_trial_duration=5.0)
    r.begin(0.0)
    r.tick(0.1, 300, 100, see())
    out = r.tick(4.95, 300, 100, see())
    assert out.trial_end is None  # not yet
    out = r.tick(5.0333, 300, 100, see())  # the first tick at or after the limit ends it ...
    assert out.trial_end.timed_out and out.trial_end.duration == 5.0  # ... and the trial lasted the limit
    assert r.tick(5.1, 300, 40, see(radar=3)).reward == 0


def test_run_is_done_after_nb_trials_and_a_closing_tick_that_gives_the_last_goal_reward():
    r = runner(nb_trials=2)
    r.begin(0.0)
    r.tick(0.5, 300, 40, see())
    assert not r.tick(1.0, 300, 470, see()).done
    assert [u.reward for u in r.tick(1.0, 300, 40, see(radar=3)).updates] == [1.0]  # trial 1's goal, after the reset
    r.tick(1.5, 300, 40, see())
    last = r.tick(2.0, 300, 470, see())  # the last trial ends: the robot goes back to the start all the same
    assert last.trial_end.trial == 2 and last.reset_pose is not None and not last.done
    closing = r.tick(2.0, 300, 40, see(radar=3))  # on the state after the reset, as every trial's goal reward
    assert closing.done and closing.reward == 1.0 and closing.choice is None and closing.trial_end is None
    assert [u.reward for u in closing.updates] == [1.0]
    assert [t.trial for t in r.trials] == [1, 2] and r.progress(2.0) is None


def test_distance_reward_shapes_by_progress():
    r = runner(reward='distance')
    r.begin(0.0)
    r.tick(0.1, 300, 100, see())
    out = r.tick(0.2, 300, 144, see())  # 44 units closer; the whole approach is worth the goal reward
    assert out.reward == pytest.approx(44 / 440)


def test_stall_is_counted_once_per_episode():
    r = runner()
    r.begin(0.0)
    t = 0.0
    for _ in range(int(3 * STALL_SECONDS / 0.1)):
        t += 0.1
        r.tick(t, 300, 100, see())  # not moving, no contact
    r.tick(t + 0.1, 300, 200, see())  # progress
    end = r.tick(t + 0.2, 300, 470, see()).trial_end
    assert end.stalls == 1


def test_original_start_heading_is_zero_or_pi():
    rng = np.random.default_rng(1)
    headings = {draw_start_heading(rng, 'original') for _ in range(200)}
    assert headings == {0.0, math.pi}


@pytest.mark.parametrize('field, value, words', [
    ('gating_type', 'bogus', 'valid types: random, randomPersist, wallFollower, guidance, qlearning'),
    ('alpha', 0.0, 'alpha must be in (0, 1]'),
    ('gamma', 1.0, 'gamma must be in [0, 1)'),
    ('beta', -1.0, 'beta must be >= 0'),
    ('nb_trials', 0, 'nb_trials must be >= 1'),
    ('bump_reward', 'always', "unknown bump_reward 'always'"),
    ('wall_follower', 'clever', "unknown wall_follower 'clever'"),
    ('start_heading', 'north', "unknown start_heading 'north'"),
    ('reward', 'money', "unknown reward 'money'"),
    ('goal_radius', -3.0, "goal_radius must be a number > 0 (or 0: the world file's), got -3.0"),
    ('seed', -1, 'seed must be an integer >= 0, got -1'),
])
def test_bad_settings_are_refused_with_a_clear_message(field, value, words):
    info = RunInfo(run_id='t', gating_type='qlearning', nb_trials=3)
    with pytest.raises(RunConfigError) as err:
        validate_run(RunInfo(**{**info.__dict__, field: value}))
    assert words in str(err.value)
