"""The original system's mechanisms (core.contract.MECHANISMS): each variant does what the original's line does, and
the default takes the value the mechanism's reason says. The engine and the gating node run the same code with them
(test_headless's lockstep comparison runs the original profile too); tests that read the practical's files skip when
they are absent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from navigation_strategies.core.contract import (
    CHOICE_PERIOD_TICKS,
    MECHANISMS,
    PROFILES,
    RUN_DEFAULTS,
    VARIANTS,
    DefaultReason,
)
from navigation_strategies.core.gating import GatingConfig, QLearningGating, RandomPersistGating
from navigation_strategies.core.records import RunInfo
from navigation_strategies.core.sensing import SensorLatch
from navigation_strategies.core.settings import RunConfigError, with_profile
from navigation_strategies.core.strategies import Perception, RadarGuidance, Side, WallFollower
from navigation_strategies.core.trials import GOAL_REWARD, TrialRunner
from navigation_strategies.engine.run import SCAN_REACH, SCAN_SKIP_MARGIN, HeadlessRun, scan_reach
from navigation_strategies.experiments.specs import RunSpec
from tests.helpers import ORIGINAL_PRACTICAL

REPO = Path(__file__).resolve().parents[2]
ORIGINAL = ORIGINAL_PRACTICAL
FAR = 3000.0


def scan(beams: dict[int, float] | None = None, default: float = FAR) -> np.ndarray:
    laser = np.full(200, default)
    for beam, value in (beams or {}).items():
        laser[beam] = value
    return laser


def command(strategy, beams=None, radar=2, left=False, right=False):
    return tuple(strategy.command(Perception(scan(beams), radar, left, right)))


# --------------------------------------------------------------------------- the list itself


def test_every_mechanism_is_two_values_of_its_variant_and_the_default_takes_the_one_its_reason_says():
    for m in MECHANISMS:
        assert {m.value, m.other} <= set(VARIANTS[m.variant]) and m.value != m.other
        assert m.where and m.original and m.other_does and m.why
        # the default (VARIANTS' first value) is the original's exactly where the original has it and nothing pins ours
        assert getattr(RUN_DEFAULTS, m.variant) == VARIANTS[m.variant][0] == m.default_value
        assert (m.default_value == m.value) is (m.default is DefaultReason.ORIGINAL)
        assert {m.default_value, m.non_default_value} == {m.value, m.other}
        assert m.default_why.startswith(f'{m.default}: ')
    assert {m.variant for m in MECHANISMS if m.default is DefaultReason.ORIGINAL} == {'wall_rules', 'guidance_rules'}
    assert PROFILES['original'] == {m.variant: m.value for m in MECHANISMS}
    assert PROFILES['none'] == {}


@pytest.mark.skipif(not ORIGINAL.is_dir(), reason='the practical\'s own files are not here')
def test_each_mechanism_names_lines_of_the_practicals_files_that_exist():
    for m in MECHANISMS:
        for part in m.where.split(';'):
            name, _, lines = part.strip().partition(' ')
            text = (ORIGINAL / name).read_text().splitlines()
            last = max(int(n) for n in lines.replace('(', ' ').replace(',', ' ').replace('-', ' ').split()
                       if n.isdigit())
            assert last <= len(text), f'{m.variant}: {name} has {len(text)} lines'


def test_the_docs_list_every_mechanism_with_its_lines_its_other_value_and_its_default():
    rows = {line.split(' | ')[0]: line for line in (REPO / 'docs' / 'fidelity.md').read_text().splitlines()
            if line.startswith('| `')}
    for m in MECHANISMS:
        row = rows[f'| `{m.variant}={m.value}`']
        assert f' | {m.where} | {m.original} | ' in row
        assert f'`{m.other}`: {m.other_does}' in row and f'`{m.default_value}`: {m.default_why}' in row


def test_a_profile_sets_the_variants_left_at_their_default():
    values = with_profile({'bumper_reading': 'latched', 'wall_follower': 'fixed'}, 'original')
    assert values['bumper_reading'] == 'latest' and values['choice_timer'] == 'grid'
    assert values['wall_follower'] == 'fixed'  # not a mechanism: kept
    assert with_profile({'wall_rules': 'nearest_side'}, 'original')['wall_rules'] == 'nearest_side'  # given: kept
    assert with_profile({'side_beams': 'symmetric'}, 'none') == {'side_beams': 'symmetric'}
    with pytest.raises(RunConfigError, match="unknown profile 'py2'; valid: none, original"):
        with_profile({}, 'py2')


# --------------------------------------------------------------------------- bumper_reading


def test_the_latch_ors_the_bumper_messages_and_latest_keeps_the_last_one():
    # strategy_gating.py 44-53: callback_left_bumper stores data.data; line 199 reads it at the tick.
    latched, latest = SensorLatch(), SensorLatch('latest')
    for latch in (latched, latest):
        latch.on_laser(scan(), 0.0)
        latch.on_radar([2])
        latch.on_bumpers(left=True)
        latch.on_bumpers(left=False)  # the contact ended before the tick
    assert latched.read().left_bumper is True and latched.read().left_bumper is False  # OR-ed, then cleared
    assert latest.read().left_bumper is False
    latest.on_bumpers(right=True)
    assert latest.read().right_bumper is True and latest.read().right_bumper is True  # the latest message stays


def test_a_run_reading_the_latest_bumper_sees_a_contact_only_at_the_step_it_reads():
    # ros timing: a tick reads the messages of a step 0 or 1 before its own; latched ORs every step up to the tick
    traces = {}
    for reading in VARIANTS['bumper_reading']:
        ticks = []
        run = HeadlessRun(RunInfo('b', 'guidance', nb_trials=1, seed=4, max_trial_duration=60.0,
                                  bumper_reading=reading), 'ros', trace=ticks.append)
        try:
            run.run()
        finally:
            run.close()
        traces[reading] = ticks
    pairs = list(zip(traces['latched'], traces['latest']))
    first = next(i for i, (a, b) in enumerate(pairs) if a.bumpers != b.bumpers)
    assert all((a.x, a.y) == (b.x, b.y) for a, b in pairs[:first])  # the same run up to there
    assert any(pairs[first][0].bumpers) and not any(pairs[first][1].bumpers)  # a contact after the step read
    assert sum(any(t.bumpers) for t in traces['latest']) > 0


# --------------------------------------------------------------------------- choice_timer


def timed_choices(gating, states):
    return [i + 1 for i, state in enumerate(states) if gating.tick(state).choice is not None]


def test_the_grid_timer_chooses_at_every_20th_tick_of_the_run():
    # strategy_gating.py 241, 276-278: ts += 1 at every tick; a choice when ts % 20 == 0 or the state changed
    states = ['0002'] * 14 + ['0102'] * 50
    grid = QLearningGating(GatingConfig(choice_timer='grid'), np.random.default_rng(0))
    ours = QLearningGating(GatingConfig(), np.random.default_rng(0))
    assert timed_choices(grid, states) == [1, 15, 20, 40, 60]
    assert timed_choices(ours, states) == [1, 15, 35, 55]  # 20 ticks after the last choice
    persist = RandomPersistGating(GatingConfig(gating_type='randomPersist', choice_timer='grid'),
                                  np.random.default_rng(0))
    assert timed_choices(persist, ['0002'] * 45) == [1, CHOICE_PERIOD_TICKS, 2 * CHOICE_PERIOD_TICKS]


# --------------------------------------------------------------------------- terminal=original


def test_the_original_goal_update_happens_at_the_goal_tick_from_that_ticks_state():
    # strategy_gating.py 166-195 then 278-293: rew = 1 at the goal tick, Q updated toward S_t of that tick (its
    # sensors are from before the teleport); the next tick's state differs: an update (reward 0) and a choice.
    def trial(terminal):
        runner = TrialRunner(RunInfo('t', 'qlearning', nb_trials=3, terminal=terminal), (300.0, 480.0),
                             (300.0, 40.0), np.random.default_rng(0), world_goal_radius=30.0)
        runner.begin(0.0)
        runner.tick(0.1, 300, 300, Perception(scan(), 1))
        goal = runner.tick(5.0, 300, 470, Perception(scan(), 0))
        after = runner.tick(5.1, 300, 40, Perception(scan({100: 20.0}), 2))
        return goal, after

    goal, after = trial('original')
    assert goal.trial_end is not None and goal.reset_pose is not None
    assert [(u.reward, u.state, u.next_state) for u in goal.updates] == [(GOAL_REWARD, '0001', '0000')]
    assert [(u.reward, u.state, u.next_state) for u in after.updates] == [(0.0, '0000', '0102')]
    assert after.choice is not None and after.choice.state == '0102'
    goal, after = trial(RUN_DEFAULTS.terminal)  # ours: the goal reward reaches the gating after the reset
    assert goal.updates == [] and [(u.reward, u.next_state) for u in after.updates] == [(GOAL_REWARD, '0102')]


# --------------------------------------------------------------------------- side_beams


def test_the_original_side_beams_project_the_left_side_on_beam_189():
    # wallFollower.py 119-125: cos((189 - i) deg) on beams 144-198; ours cos((190 - i) deg)
    beams = {198: 20.2}  # 20.2 cos 8 deg = 20.003 ("ok"), 20.2 cos 9 deg = 19.95 ("too close")
    ours, original = WallFollower(), WallFollower(side_beams='original')
    command(ours, beams)
    command(original, beams)
    assert (ours.last_side, ours.last_situation) == (Side.LEFT, 'ok')
    assert (original.last_side, original.last_situation) == (Side.LEFT, 'too_close')


# --------------------------------------------------------------------------- wall_rules


def test_the_original_wall_rules_turn_gently_and_curve_toward_a_lost_wall():
    # wallFollower.py 139-145 ("L TOO CLOSE": v_turn, v_fwd), 170-176 ("R TOO FAR": v_turn, v_fwd), 177-180 ("LOST
    # WALL, L": v_fwd, v_turnf); its L is beams 0-54, our right
    assert command(WallFollower(rules='original'), {10: 15.0}) == (0.9, 1.0)
    assert command(WallFollower(rules='nearest_side'), {10: 15.0}) == (0.5, 0.9)
    assert command(WallFollower(rules='original'), {190: 35.0}) == (0.9, 1.0)
    assert command(WallFollower(rules='nearest_side'), {190: 35.0}) == (0.5, 0.9)
    assert command(WallFollower(rules='original')) == (1.0, 0.5)  # lost: toward the right, followed first
    assert command(WallFollower(rules='nearest_side')) == (1.0, 1.0)


def test_the_original_wall_rules_follow_the_right_first_and_spin_away_from_it():
    # wallFollower.py 74: lastWallOnLeft = True, fastsim's left = beams 0-54; 131-134: the spin away from it
    original, nearest = WallFollower(rules='original'), WallFollower(rules='nearest_side')
    assert original.last_side is Side.RIGHT and nearest.last_side is Side.LEFT
    assert command(original, {100: 20.0}) == (-0.9, 0.9) and command(nearest, {100: 20.0}) == (0.9, -0.9)
    # 153-162: "ok" on beams 0-54 is tested before the other side's, whichever is nearer
    original, nearest = WallFollower(rules='original'), WallFollower(rules='nearest_side')
    command(original, {10: 25.0, 190: 21.0})
    command(nearest, {10: 25.0, 190: 21.0})
    assert original.last_side is Side.RIGHT and nearest.last_side is Side.LEFT


def test_the_original_wall_rules_choose_the_side_by_the_raw_ranges():
    # wallFollower.py 105-125 (distWallLMin, distWallRMin: the ranges themselves), 139-152
    beams = {50: 24.0, 190: 19.0}  # right: 24 cos 40 deg = 18.4 projected; left: 19
    original, nearest = WallFollower(rules='original'), WallFollower(rules='nearest_side')
    assert command(original, beams) == (1.0, 0.9) and original.last_side is Side.LEFT  # raw 19 < 24
    assert command(nearest, beams) == (0.5, 0.9) and nearest.last_side is Side.RIGHT  # projected 18.4 < 19


def test_the_runners_scans_reach_as_far_as_the_original_rules_read():
    # the default reach is that of the default wall follower (the original's rules)
    assert np.array_equal(SCAN_REACH, scan_reach(WallFollower().decisive_ranges))
    rng = np.random.default_rng(3)
    for side_beams in VARIANTS['side_beams']:
        strategy = WallFollower(rules='original', side_beams=side_beams)
        cut = scan_reach(strategy.decisive_ranges) - SCAN_SKIP_MARGIN
        for _ in range(3000):
            full = rng.uniform(5.0, 80.0, 200)
            short = np.where(full < cut, full, FAR)
            a = WallFollower(rules='original', side_beams=side_beams)
            b = WallFollower(rules='original', side_beams=side_beams)
            assert a.command(Perception(full, 2)) == b.command(Perception(short, 2))
            assert (a.last_side, a.last_situation) == (b.last_side, b.last_situation)


# --------------------------------------------------------------------------- guidance_rules


def test_the_original_guidance_spins_at_v_fwd():
    # radarGuidance.py 109-112 ("WALL R": v_fwd, -v_fwd), 136-139 ("BEHIND R": -v_fwd, v_fwd)
    assert command(RadarGuidance('original'), {150: 10.0}) == (1.5, -1.5)
    assert command(RadarGuidance('slow_spin'), {150: 10.0}) == (0.75, -0.75)
    assert command(RadarGuidance('original'), radar=3) == (-1.5, 1.5)
    assert command(RadarGuidance('slow_spin'), radar=3) == (-0.75, 0.75)


def test_the_original_guidance_does_not_see_beams_55_143_199_and_spins_at_both_bumpers():
    # radarGuidance.py 60-68, 89-94: range(0, 55), range(56, 143), range(144, 199); 105-116: bumper_r first
    assert command(RadarGuidance('original'), {199: 10.0}, radar=0) == (0.95 * 1.5, 1.5)
    assert command(RadarGuidance('slow_spin'), {199: 10.0}, radar=0) == (0.75, -0.75)
    assert command(RadarGuidance('original'), left=True, right=True) == (1.5, -1.5)
    assert command(RadarGuidance('slow_spin'), left=True, right=True) == (-1.5, -1.5)


# --------------------------------------------------------------------------- every variant, in a run


@pytest.mark.parametrize('profile', ['none', 'original'])
def test_a_run_records_its_mechanisms_and_names_them_in_its_id(profile):
    spec = RunSpec(gating='qlearning', trials=2, seed=1, max_trial_duration=30.0, **PROFILES[profile])
    run = HeadlessRun(spec.run_info(), 'ros')
    try:
        result = run.run()
    finally:
        run.close()
    assert len(result.trials) == 2
    for name, value in PROFILES['original'].items():
        assert getattr(result.info, name) == (value if profile == 'original' else getattr(RUN_DEFAULTS, name))
    if profile == 'original':
        assert spec.run_id == 'qlearning-start_heading_original-terminal_original-latest-grid-side_beams_original-s1'
    else:
        assert spec.run_id == 'qlearning-s1'
    other_rules = spec.with_(wall_rules='nearest_side', guidance_rules='slow_spin')
    assert other_rules.run_id.endswith('nearest_side-slow_spin-s1')
