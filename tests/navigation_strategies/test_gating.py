"""State strings, softmax, Q updates, Q-table order and the gating policies."""

from __future__ import annotations

import math
import random
import warnings

import numpy as np
import pytest

from navigation_strategies.core.contract import CHOICE_PERIOD_TICKS, GATING_TYPES, GUIDANCE, TICK_HZ, WALL_FOLLOWER

from navigation_strategies.core.gating import Choice, GatingConfig, GatingError, QTable, QUpdateRecord, draw_action, make_gating, q_update, softmax_probabilities, state_string

FAR = 100.0


def scan(beams=(), value=20.0, default=FAR) -> np.ndarray:
    laser = np.full(200, default)
    laser[list(beams)] = value
    return laser


def gating(gating_type="qlearning", seed=1, **kwargs):
    return make_gating(GatingConfig(gating_type, **kwargs), np.random.default_rng(seed))


def run(g, states, rewards=None):
    """Tick through `states`; rewards maps tick index -> reward."""
    rewards = rewards or {}
    return [g.tick(s, rewards.get(i, 0.0)) for i, s in enumerate(states)]


def choice_ticks(results) -> list[int]:
    return [i for i, r in enumerate(results) if r.choice is not None]


def update_ticks(results) -> list[int]:
    return [i for i, r in enumerate(results) if r.updates]


# --- constants ----------------------------------------------------------------


def test_timing_constants():
    assert (TICK_HZ, CHOICE_PERIOD_TICKS) == (10, 20)
    assert (WALL_FOLLOWER, GUIDANCE) == (0, 1)
    assert GATING_TYPES == ("random", "randomPersist", "wallFollower", "guidance", "qlearning")


# --- state strings ------------------------------------------------------------


@pytest.mark.parametrize("radar", range(8))
def test_open_field_state(radar):
    assert state_string(scan(), radar) == f"000{radar}"


def test_left_wall_only():
    assert state_string(scan(range(150, 161)), 3) == "1003"


def test_walls_all_around():
    assert state_string(scan(range(200), value=30), 0) == "1110"
    assert state_string(scan(range(200), value=30), 7) == "1117"


@pytest.mark.parametrize(
    ("beam", "expected"),
    [
        (0, "0010"),
        (54, "0010"),
        (55, "0000"),  # between right and front: in no sector
        (56, "0100"),
        (142, "0100"),
        (143, "0000"),  # between front and left: in no sector
        (144, "1000"),
        (198, "1000"),
        (199, "0000"),  # outside the left sector
    ],
)
def test_state_sector_bounds(beam, expected):
    assert state_string(scan([beam]), 0) == expected


def test_state_threshold_is_strict():
    assert state_string(scan([100], value=35.0), 0) == "0000"
    assert state_string(scan([100], value=34.99), 0) == "0100"


def test_state_rejects_bad_inputs():
    with pytest.raises(GatingError, match="200 ranges"):
        state_string(np.full(10, FAR), 0)
    with pytest.raises(GatingError, match="0..7"):
        state_string(scan(), 8)


# --- softmax ------------------------------------------------------------------


def test_softmax_hand_computed():
    # beta 8, Q = (0.5, 0): p(0) = 1 / (1 + e^-4)
    p = softmax_probabilities([0.5, 0.0], 8.0)
    assert p == pytest.approx([1 / (1 + math.exp(-4)), 1 - 1 / (1 + math.exp(-4))])
    assert p[0] == pytest.approx(0.98201379003)
    # beta 1, Q = (0.1, 0.2, 0.3)
    e = [math.exp(0.1), math.exp(0.2), math.exp(0.3)]
    assert softmax_probabilities([0.1, 0.2, 0.3], 1.0) == pytest.approx([x / sum(e) for x in e])
    assert softmax_probabilities([3.0, -7.0], 0.0) == pytest.approx([0.5, 0.5])


@pytest.mark.parametrize("q", [[1e3, -1e3], [-1e3, 1e3], [1e3, 1e3 - 0.1], [-1e3, -1e3]])
def test_softmax_never_overflows(q):
    # Underflow to 0 is harmless (a vanishing probability); overflow is not.
    with warnings.catch_warnings(), np.errstate(over="raise", divide="raise", invalid="raise"):
        warnings.simplefilter("error")
        p = softmax_probabilities(q, 8.0)
    assert np.all(np.isfinite(p))
    assert p.sum() == pytest.approx(1.0)


def test_softmax_extreme_values():
    assert softmax_probabilities([1e3, -1e3], 8.0) == pytest.approx([1.0, 0.0])
    assert softmax_probabilities([-1e3, -1e3], 8.0) == pytest.approx([0.5, 0.5])
    assert softmax_probabilities([1e3, 1e3 - 0.1], 8.0)[0] == pytest.approx(1 / (1 + math.exp(-0.8)))


def test_softmax_rejects_non_finite():
    with pytest.raises(GatingError, match="finite"):
        softmax_probabilities([math.inf, 0.0], 8.0)
    with pytest.raises(GatingError, match="beta"):
        softmax_probabilities([0.0, 0.0], -1.0)


def test_draw_frequencies_match_probabilities():
    rng = np.random.default_rng(123)
    probabilities = softmax_probabilities([0.1, 0.0], 8.0)  # about (0.69, 0.31)
    n = 20000
    draws = np.array([draw_action(probabilities, rng) for _ in range(n)])
    # 5 standard deviations of a binomial frequency.
    tolerance = 5 * math.sqrt(probabilities[1] * probabilities[0] / n)
    assert abs(np.mean(draws == 1) - probabilities[1]) < tolerance
    assert set(draws.tolist()) == {0, 1}


def test_draw_never_picks_a_zero_probability_action():
    rng = np.random.default_rng(0)
    assert all(draw_action([0.0, 1.0], rng) == 1 for _ in range(1000))
    assert all(draw_action([1.0, 0.0], rng) == 0 for _ in range(1000))


def test_same_seed_same_draws():
    def draws(seed):
        rng = np.random.default_rng(seed)
        return [draw_action([0.4, 0.6], rng) for _ in range(200)]

    assert draws(7) == draws(7)
    assert draws(7) != draws(8)


# --- Q update -----------------------------------------------------------------


def test_q_update_sequence_hand_computed():
    q = QTable()
    alpha, gamma = 0.4, 0.9
    r1 = q_update(q, "0000", 1, 0.0, "0007", alpha, gamma)
    assert r1 == QUpdateRecord("0000", 1, 0.0, "0007", 0.0, 0.0)
    # delta = 1 + 0.9 * 0 - 0 = 1; Q = 0.4
    r2 = q_update(q, "0007", 1, 1.0, "0000", alpha, gamma)
    assert (r2.delta, r2.value) == pytest.approx((1.0, 0.4))
    # delta = 0 + 0.9 * max(Q(0007)) - 0 = 0.36; Q = 0.144
    r3 = q_update(q, "0000", 1, 0.0, "0007", alpha, gamma)
    assert (r3.delta, r3.value) == pytest.approx((0.36, 0.144))
    # delta = -1 + 0.9 * 0.4 - 0 = -0.64; Q = -0.256
    r4 = q_update(q, "0007", 0, -1.0, "0007", alpha, gamma)
    assert (r4.delta, r4.value) == pytest.approx((-0.64, -0.256))
    # Textbook terminal: delta = 1 - 0.4 = 0.6 (not 1 + 0.9 * 0.144 - 0.4); Q = 0.64
    r5 = q_update(q, "0007", 1, 1.0, "0000", alpha, gamma, bootstrap=False)
    assert (r5.delta, r5.value) == pytest.approx((0.6, 0.64))
    # Bootstrapping from the best action of the next state, here 0.64 of (0007, 1).
    r6 = q_update(q, "0000", 0, 0.0, "0007", 0.5, 0.5)
    assert (r6.delta, r6.value) == pytest.approx((0.32, 0.16))
    assert q[("0000", 0)] == pytest.approx(0.16)
    assert q[("0000", 1)] == pytest.approx(0.144)
    assert q[("0007", 0)] == pytest.approx(-0.256)
    assert q[("0007", 1)] == pytest.approx(0.64)


def test_q_update_gamma_zero_ignores_the_future():
    q = QTable()
    q[("0001", 0)] = 10.0
    record = q_update(q, "0000", 0, -1.0, "0001", 0.5, 0.0)
    assert (record.delta, record.value) == pytest.approx((-1.0, -0.5))


# --- Q table ------------------------------------------------------------------


def test_q_table_defaults_and_order():
    q = QTable()
    assert q[("0101", 1)] == 0.0
    assert q.visited_states() == []  # reading does not visit
    assert q.ordered_states() == ["1110", "1117", "0000", "0007"]
    q.visit("0101")
    q_update(q, "0003", 0, 0.0, "0000", 0.4, 0.9)
    q_update(q, "1117", 1, -1.0, "0102", 0.4, 0.9)
    q.visit("0101")
    assert q.visited_states() == ["0101", "0003", "0000", "1117", "0102"]
    assert q.ordered_states() == ["1110", "1117", "0000", "0007", "0101", "0003", "0102"]
    assert q.action_values("1117") == pytest.approx([0.0, -0.4])


def test_q_table_replay_rebuilds_values_and_order():
    g = gating(seed=6)
    states = ["0007"] * 3 + ["0100"] * 25 + ["1110"] * 4 + ["0003"] * 30
    results = run(g, states, rewards={10: -1.0, 40: -1.0})
    rebuilt = QTable()
    for r in results:
        for u in r.updates:
            rebuilt.replay(u)
        if r.choice is not None:
            rebuilt.visit(r.choice.state)
    assert rebuilt.ordered_states() == g.q_table.ordered_states()
    assert dict(rebuilt.items()) == dict(g.q_table.items())


def test_q_table_rejects_bad_actions():
    with pytest.raises(GatingError, match="action"):
        QTable()[("0000", 2)] = 1.0


# --- configuration ------------------------------------------------------------


def test_config_defaults():
    c = GatingConfig("qlearning")
    assert (c.alpha, c.beta, c.gamma, c.terminal) == (0.4, 8.0, 0.9, "tutorial")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gating_type": "greedy"}, "unknown gating type 'greedy'; valid types: random, randomPersist, "
         "wallFollower, guidance, qlearning"),
        ({"alpha": 0.0}, r"alpha must be in \(0, 1\], got 0.0"),
        ({"alpha": 1.5}, r"alpha must be in \(0, 1\], got 1.5"),
        ({"alpha": math.nan}, "alpha must be a finite number"),
        ({"gamma": 1.0}, r"gamma must be in \[0, 1\), got 1.0"),
        ({"gamma": -0.1}, r"gamma must be in \[0, 1\)"),
        ({"beta": -1}, "beta must be >= 0, got -1.0"),
        ({"beta": math.inf}, "beta must be a finite number"),
        ({"beta": "8"}, "beta must be a finite number, got '8'"),
        ({"nb_trials": 0}, "nb_trials must be >= 1, got 0"),
        ({"nb_trials": 2.5}, "nb_trials must be an integer"),
        ({"terminal": "episodic"}, "valid variants: tutorial, textbook, original"),
    ],
)
def test_bad_config_raises_gating_error(kwargs, message):
    kwargs = {"gating_type": "qlearning", **kwargs}
    with pytest.raises(GatingError, match=message):
        GatingConfig(**kwargs)


def test_boundary_config_values_are_valid():
    GatingConfig("qlearning", alpha=1.0, beta=0.0, gamma=0.0, nb_trials=1)


def test_gating_error_is_a_value_error():
    assert issubclass(GatingError, ValueError)


def test_make_gating_wants_a_numpy_generator():
    with pytest.raises(GatingError, match="Generator"):
        make_gating(GatingConfig("random"), random.Random(1))
    with pytest.raises(GatingError, match="Generator"):
        make_gating(GatingConfig("random"), np.random.RandomState(1))


# --- qlearning hybrid timing --------------------------------------------------


def test_constant_state_chooses_every_20_ticks():
    results = run(gating(), ["0000"] * 61)
    assert choice_ticks(results) == [0, 20, 40, 60]
    # Every choice but the first comes with an update of the previous pair.
    assert update_ticks(results) == [20, 40, 60]
    assert results[0].updates == []


def test_choice_when_the_state_changes_and_timer_restarts():
    states = ["0000"] * 5 + ["0007"] * 50
    results = run(gating(), states)
    assert choice_ticks(results) == [0, 5, 25, 45]
    (update,) = results[5].updates
    assert (update.state, update.next_state, update.reward) == ("0000", "0007", 0.0)
    assert update.action == results[4].action
    assert results[5].choice.state == "0007"


def test_back_and_forth_states_choose_at_every_change():
    states = ["0000", "0001", "0001", "0000", "1000"]
    results = run(gating(), states)
    assert choice_ticks(results) == [0, 1, 3, 4]


def test_non_zero_reward_updates_without_a_choice_and_is_consumed():
    g = gating()
    results = run(g, ["0000"] * 25, rewards={7: -1.0})
    assert choice_ticks(results) == [0, 20]
    assert update_ticks(results) == [7, 20]
    (bump,) = results[7].updates
    a0 = results[0].action
    assert bump == QUpdateRecord("0000", a0, -1.0, "0000", -1.0, -0.4)
    assert results[7].action == a0  # the action is kept
    # The timed update at tick 20 does not see the reward again:
    # delta = 0 + 0.9 * max(-0.4, 0) - (-0.4) = 0.4; Q = -0.4 + 0.4 * 0.4 = -0.24.
    (timed,) = results[20].updates
    assert (timed.state, timed.action, timed.reward) == ("0000", a0, 0.0)
    assert (timed.delta, timed.value) == pytest.approx((0.4, -0.24))


def test_reward_at_a_choice_tick_gives_one_update():
    results = run(gating(), ["0000"] * 3 + ["0100"] * 3, rewards={3: -1.0})
    assert update_ticks(results) == [3]
    (update,) = results[3].updates
    assert (update.state, update.next_state, update.reward) == ("0000", "0100", -1.0)
    assert results[3].choice is not None


def test_first_tick_only_chooses_and_drops_its_reward():
    g = gating()
    first = g.tick("0000", -1.0)
    assert first.updates == []
    assert first.choice == Choice(first.action, "0000")
    assert len(g.q_table) == 0


def test_action_persists_between_choices():
    results = run(gating(seed=5), ["0000"] * 20 + ["0001"] * 20)
    assert {r.action for r in results[:20]} == {results[0].action}
    assert {r.action for r in results[20:]} == {results[20].action}


def test_choices_follow_the_softmax_of_the_current_state():
    g = gating()
    g.q_table[("0000", GUIDANCE)] = 100.0
    g.q_table[("0007", WALL_FOLLOWER)] = 100.0
    results = run(g, ["0000", "0007", "0000", "0007"] * 25)
    for r in results:
        assert r.choice is not None
        assert r.choice.strategy == (GUIDANCE if r.choice.state == "0000" else WALL_FOLLOWER)


def test_beta_zero_chooses_uniformly():
    g = gating(beta=0.0, seed=3)
    g.q_table[("0000", GUIDANCE)] = 100.0
    results = run(g, ["0000", "0001"] * 2000)
    share = np.mean([r.action for r in results])
    assert abs(share - 0.5) < 0.05


def test_updates_are_written_to_the_q_table():
    g = gating()
    results = run(g, ["0000"] * 10 + ["0003"] * 30, rewards={15: -1.0, 33: -1.0})
    for r in results:
        for u in r.updates:
            assert isinstance(u, QUpdateRecord)
    last = results[33].updates[0]
    assert g.q_table[(last.state, last.action)] == pytest.approx(last.value)
    assert g.q_table.visited_states() == ["0000", "0003"]


def test_goal_update_tutorial_bootstraps_from_the_state_after_reset():
    g = gating(terminal="tutorial")
    g.q_table[("0005", GUIDANCE)] = 0.5  # value of the state seen after the reset
    first = g.tick("0000")
    goal = g.tick("0005", 1.0, goal_reached=True)
    (update,) = goal.updates
    assert (update.state, update.action, update.next_state) == ("0000", first.action, "0005")
    assert update.delta == pytest.approx(1 + 0.9 * 0.5)
    assert update.value == pytest.approx(0.4 * 1.45)
    assert goal.choice is not None and goal.choice.state == "0005"  # the state changed
    g.reset_trial()  # carries everything over
    after = g.tick("0005")
    assert after.choice is None and after.updates == []


def test_goal_update_tutorial_same_state_keeps_the_action():
    g = gating(terminal="tutorial")
    first = g.tick("0007")
    goal = g.tick("0007", 1.0, goal_reached=True)
    assert goal.choice is None and goal.action == first.action
    assert goal.updates[0].delta == pytest.approx(1.0)


def test_goal_update_textbook_does_not_bootstrap_and_restarts():
    g = gating(terminal="textbook")
    g.q_table[("0005", GUIDANCE)] = 0.5
    first = g.tick("0000")
    goal = g.tick("0005", 1.0, goal_reached=True)
    (update,) = goal.updates
    assert update.delta == pytest.approx(1.0)
    assert update.value == pytest.approx(0.4)
    assert goal.choice is None and goal.action == first.action
    g.reset_trial()  # after a goal: nothing more to end
    results = [g.tick("0005") for _ in range(25)]
    # The next trial starts like a run: a choice without update, then the timer.
    assert choice_ticks(results) == [0, 20]
    assert update_ticks(results) == [20]


def test_goal_reached_updates_even_with_zero_reward():
    g = gating()
    g.tick("0000")
    assert len(g.tick("0000", 0.0, goal_reached=True).updates) == 1


def test_textbook_reset_trial_drops_the_pending_pair():
    g = gating(terminal="textbook")
    run(g, ["0000"] * 10)
    g.reset_trial()  # e.g. a timeout: no transition across the teleport
    after = g.tick("0003", -1.0)
    assert after.updates == []
    assert after.choice == Choice(after.action, "0003")


def test_tutorial_reset_trial_keeps_the_pending_pair_and_timer():
    g = gating(terminal="tutorial")
    run(g, ["0000"] * 10)
    g.reset_trial()
    results = run(g, ["0000"] * 11)
    # Timer carried over: the choice falls 20 ticks after the one at tick 0.
    assert choice_ticks(results) == [10]


def test_qlearning_is_deterministic_for_a_seed():
    states = (["0000"] * 7 + ["0100"] * 3 + ["1110"] * 30 + ["0007"] * 25) * 4
    rewards = {i: -1.0 for i in range(0, len(states), 13)}

    def trace(seed):
        return [(r.action, r.choice, r.updates) for r in run(gating(seed=seed), states, rewards)]

    assert trace(11) == trace(11)
    assert trace(11) != trace(12)


def test_qlearning_rejects_non_finite_rewards():
    g = gating()
    g.tick("0000")
    with pytest.raises(GatingError, match="reward"):
        g.tick("0000", math.nan)


# --- the other gating types ---------------------------------------------------


def test_random_chooses_at_every_tick():
    results = run(gating("random", seed=2), ["0000"] * 2000)
    assert choice_ticks(results) == list(range(2000))
    assert all(r.updates == [] and r.choice.strategy == r.action for r in results)
    assert abs(np.mean([r.action for r in results]) - 0.5) < 0.05


def test_random_persist_keeps_its_choice_20_ticks():
    g = gating("randomPersist", seed=4)
    states = ["0000", "0100", "1117"] * 34  # state changes do not matter
    results = run(g, states)
    assert choice_ticks(results) == [0, 20, 40, 60, 80, 100]
    for start in range(0, 100, 20):
        assert {r.action for r in results[start : start + 20]} == {results[start].action}
    assert all(r.updates == [] for r in results)
    assert g.q_table is None


def test_random_persist_timer_runs_across_a_trial_reset():
    g = gating("randomPersist")
    run(g, ["0000"] * 5)
    g.reset_trial()
    assert choice_ticks(run(g, ["0000"] * 20)) == [15]


def test_random_persist_draws_both_strategies_uniformly():
    results = run(gating("randomPersist", seed=9), ["0000"] * 20 * 1000)
    choices = [r.choice.strategy for r in results if r.choice is not None]
    assert len(choices) == 1000
    assert abs(np.mean(choices) - 0.5) < 0.06


@pytest.mark.parametrize(("gating_type", "strategy"), [("wallFollower", WALL_FOLLOWER), ("guidance", GUIDANCE)])
def test_fixed_gatings(gating_type, strategy):
    results = run(gating(gating_type), ["0000", "0100"] * 30, rewards={3: -1.0})
    assert {r.action for r in results} == {strategy}
    assert choice_ticks(results) == [0]
    assert results[0].choice == Choice(strategy, "0000")


@pytest.mark.parametrize("gating_type", ["random", "randomPersist"])
def test_random_gatings_are_deterministic_for_a_seed(gating_type):
    def actions(seed):
        return [r.action for r in run(gating(gating_type, seed=seed), ["0000"] * 400)]

    assert actions(3) == actions(3)
    assert actions(3) != actions(4)
