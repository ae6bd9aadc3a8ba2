"""Wall follower and radar guidance on hand-built scans."""

from __future__ import annotations

import math

import numpy as np
import pytest

from navigation_strategies.core.strategies import (
    GUIDANCE_V_FWD,
    GUIDANCE_V_TURN,
    WF_V_FWD,
    WF_V_TURN,
    WF_V_TURNF,
    Perception,
    RadarGuidance,
    Side,
    StrategyError,
    WallFollower,
    side_wall_distances,
)

FAR = 1000.0

SPIN_LEFT_WF = (-WF_V_TURN, WF_V_TURN)
SPIN_RIGHT_WF = (WF_V_TURN, -WF_V_TURN)
TURN_LEFT_WF = (WF_V_TURNF, WF_V_TURN)
TURN_RIGHT_WF = (WF_V_TURN, WF_V_TURNF)
STRAIGHT_WF = (WF_V_FWD, WF_V_FWD)
# The original rules (the default): gentle turns, and the curve toward the last side when the wall is lost.
GENTLE_LEFT_WF = (WF_V_TURN, WF_V_FWD)
GENTLE_RIGHT_WF = (WF_V_FWD, WF_V_TURN)
CURVE_RIGHT_WF = (WF_V_FWD, WF_V_TURNF)
CURVE_LEFT_WF = (WF_V_TURNF, WF_V_FWD)


def nearest_side(*args, **kwargs) -> WallFollower:
    """The wall follower with wall_rules=nearest_side (the tests of those rules)."""
    return WallFollower(*args, rules="nearest_side", **kwargs)


def scan(beams: dict[int, float] | None = None, default: float = FAR) -> np.ndarray:
    """200 ranges at `default`, with the given beams overridden."""
    laser = np.full(200, default)
    for beam, value in (beams or {}).items():
        laser[beam] = value
    return laser


def perceive(beams=None, radar=0, left_bumper=False, right_bumper=False) -> Perception:
    return Perception(scan(beams), radar, left_bumper, right_bumper)


def assert_speeds(actual, expected) -> None:
    assert len(actual) == 2
    assert actual == pytest.approx(expected)


# --- wall follower -----------------------------------------------------------


def test_the_nearest_side_wall_follower_starts_on_the_left_side():
    assert nearest_side().last_side is Side.LEFT


def test_front_obstacle_spins_away_from_the_initial_left_side():
    wf = nearest_side()
    assert_speeds(wf.command(perceive({100: 25})), SPIN_RIGHT_WF)
    assert wf.last_situation == "front_obstacle"


@pytest.mark.parametrize(
    ("beam", "distance", "situation", "expected", "side"),
    [
        (10, 15.0, "too_close", GENTLE_LEFT_WF, Side.RIGHT),  # away from the right wall
        (10, 25.0, "ok", STRAIGHT_WF, Side.RIGHT),
        (10, 35.0, "too_far", GENTLE_RIGHT_WF, Side.RIGHT),  # toward it
        (190, 15.0, "too_close", GENTLE_RIGHT_WF, Side.LEFT),
        (190, 25.0, "ok", STRAIGHT_WF, Side.LEFT),
        (190, 35.0, "too_far", GENTLE_LEFT_WF, Side.LEFT),
    ],
)
def test_the_default_wall_rules_bands_are_the_originals(beam, distance, situation, expected, side):
    wf = WallFollower()
    assert_speeds(wf.command(perceive({beam: distance})), expected)
    assert (wf.last_situation, wf.last_side) == (situation, side)


@pytest.mark.parametrize(("beam", "side", "expected"),
                         [(190, Side.LEFT, CURVE_LEFT_WF), (10, Side.RIGHT, CURVE_RIGHT_WF)])
def test_the_default_wall_rules_seek_a_lost_wall_toward_the_last_side(beam, side, expected):
    wf = WallFollower()
    wf.command(perceive({beam: 25}))
    assert_speeds(wf.command(perceive({beam: 45})), expected)
    assert wf.last_situation == "wall_lost"
    assert wf.last_side is side


def test_front_obstacle_spins_away_from_the_last_followed_right_side():
    wf = WallFollower()
    wf.command(perceive({10: 25}))  # following a right wall, ok
    assert wf.last_side is Side.RIGHT
    # A front obstacle plus a nearer left wall: the spin still turns away
    # from the last followed side, and does not change it.
    assert_speeds(wf.command(perceive({100: 25, 190: 15})), SPIN_LEFT_WF)
    assert wf.last_side is Side.RIGHT


@pytest.mark.parametrize(
    ("distance", "situation", "expected"),
    [
        (15.0, "too_close", TURN_RIGHT_WF),  # away from the left wall
        (25.0, "ok", STRAIGHT_WF),
        (35.0, "too_far", TURN_LEFT_WF),  # toward the left wall
    ],
)
def test_left_wall_bands(distance, situation, expected):
    wf = nearest_side(initial_side=Side.RIGHT)
    assert_speeds(wf.command(perceive({190: distance})), expected)
    assert wf.last_situation == situation
    assert wf.last_side is Side.LEFT


@pytest.mark.parametrize(
    ("distance", "situation", "expected"),
    [
        (15.0, "too_close", TURN_LEFT_WF),  # away from the right wall
        (25.0, "ok", STRAIGHT_WF),
        (35.0, "too_far", TURN_RIGHT_WF),  # toward the right wall
    ],
)
def test_right_wall_bands(distance, situation, expected):
    wf = nearest_side()
    assert_speeds(wf.command(perceive({10: distance})), expected)
    assert wf.last_situation == situation
    assert wf.last_side is Side.RIGHT


@pytest.mark.parametrize(("rules", "too_far", "lost"), [("original", GENTLE_LEFT_WF, CURVE_LEFT_WF),
                                                      ("nearest_side", TURN_LEFT_WF, STRAIGHT_WF)])
@pytest.mark.parametrize("initial", [Side.LEFT, Side.RIGHT])
def test_band_boundaries_are_strict(initial, rules, too_far, lost):
    wf = WallFollower(initial_side=initial, rules=rules)
    assert_speeds(wf.command(perceive({190: 20.0})), STRAIGHT_WF)  # 20 is ok, not too close
    assert_speeds(wf.command(perceive({190: 30.0})), too_far)  # 30 is too far, not ok
    assert_speeds(wf.command(perceive({190: 40.0})), lost)
    assert wf.last_situation == "wall_lost"  # 40 is ignored


@pytest.mark.parametrize(("beam", "side"), [(190, Side.LEFT), (10, Side.RIGHT)])
def test_wall_lost_goes_straight_and_keeps_the_last_side(beam, side):
    wf = nearest_side()
    wf.command(perceive({beam: 25}))
    assert_speeds(wf.command(perceive({beam: 45})), STRAIGHT_WF)
    assert wf.last_situation == "wall_lost"
    assert wf.last_side is side


def test_nearer_side_wall_is_followed():
    wf = nearest_side()
    # Left at 25 (ok), right at 15 (too close): the right one is followed.
    assert_speeds(wf.command(perceive({190: 25, 10: 15})), TURN_LEFT_WF)
    assert wf.last_side is Side.RIGHT


@pytest.mark.parametrize(("initial", "expected"), [(Side.LEFT, TURN_RIGHT_WF), (Side.RIGHT, TURN_LEFT_WF)])
def test_equal_side_distances_keep_the_last_side(initial, expected):
    wf = nearest_side(initial_side=initial)
    assert_speeds(wf.command(perceive({190: 15, 10: 15})), expected)  # too close: turn away
    assert wf.last_side is initial


def test_side_ranges_are_projected_on_the_side_normal():
    # A range of 25 along the normal (beam 190) is "ok"; the same range at
    # beam 150 (40 deg ahead of the normal) is 25 cos 40 = 19.15: "too close".
    left, _ = side_wall_distances(scan({150: 25}))
    assert left == pytest.approx(25 * math.cos(math.radians(40)))
    wf = nearest_side()
    assert_speeds(wf.command(perceive({190: 25})), STRAIGHT_WF)
    assert_speeds(wf.command(perceive({150: 25})), TURN_RIGHT_WF)
    assert wf.last_situation == "too_close"
    # Right side: beam 40 is 30 deg from the normal beam 10: 36 cos 30 = 31.2 -> too far.
    _, right = side_wall_distances(scan({40: 36}))
    assert right == pytest.approx(36 * math.cos(math.radians(30)))
    assert_speeds(wf.command(perceive({40: 36})), TURN_RIGHT_WF)
    assert wf.last_situation == "too_far"
    # Behind the normal too: beam 0 is 10 deg behind beam 10.
    _, right = side_wall_distances(scan({0: 22}))
    assert right == pytest.approx(22 * math.cos(math.radians(10)))


def test_a_straight_wall_gives_its_perpendicular_distance():
    # A straight wall at 26 on the left: range_i = 26 / cos((i - 190) deg).
    beams = {i: 26 / math.cos(math.radians(i - 190)) for i in range(144, 199)}
    left, right = side_wall_distances(scan(beams))
    assert left == pytest.approx(26)
    assert right == pytest.approx(FAR * math.cos(math.radians(44)))  # far default, projected


@pytest.mark.parametrize("beam", [81, 100, 117])
def test_original_front_sector_bounds_are_inclusive(beam):
    wf = WallFollower()
    wf.command(perceive({beam: 29}))
    assert wf.last_situation == "front_obstacle"


@pytest.mark.parametrize("beam", [56, 80, 118, 143])
def test_original_has_blind_beams_between_front_and_sides(beam):
    wf = WallFollower()
    assert_speeds(wf.command(perceive({beam: 15})), CURVE_RIGHT_WF)  # nothing seen: the lost wall sought
    assert wf.last_situation == "wall_lost"


@pytest.mark.parametrize("beam", [56, 80, 118, 143])
def test_fixed_front_sector_is_wider(beam):
    wf = WallFollower("fixed", initial_side=Side.LEFT)
    assert_speeds(wf.command(perceive({beam: 15})), SPIN_RIGHT_WF)
    assert wf.last_situation == "front_obstacle"


def test_front_threshold_is_strict():
    wf = WallFollower()
    wf.command(perceive({100: 30}))
    assert wf.last_situation == "wall_lost"


def test_original_ignores_the_bumpers():
    wf = WallFollower()
    assert_speeds(wf.command(perceive(left_bumper=True, right_bumper=True)), CURVE_RIGHT_WF)
    assert wf.last_situation == "wall_lost"


def test_fixed_spins_away_from_a_bumped_side_first():
    wf = WallFollower("fixed", initial_side=Side.RIGHT)
    # Left bumper, even with a right wall too close: spin right, left becomes the side.
    assert_speeds(wf.command(perceive({10: 15}, left_bumper=True)), SPIN_RIGHT_WF)
    assert wf.last_situation == "bumper"
    assert wf.last_side is Side.LEFT
    # The following front obstacle keeps turning the same way.
    assert_speeds(wf.command(perceive({100: 20})), SPIN_RIGHT_WF)
    assert_speeds(wf.command(perceive(right_bumper=True)), SPIN_LEFT_WF)
    assert wf.last_side is Side.RIGHT


def test_fixed_head_on_bump_spins_away_from_the_last_side():
    wf = WallFollower("fixed", initial_side=Side.LEFT)
    assert_speeds(wf.command(perceive(left_bumper=True, right_bumper=True)), SPIN_RIGHT_WF)
    assert wf.last_side is Side.LEFT


@pytest.mark.parametrize(("rules", "initial"), [("original", Side.RIGHT), ("nearest_side", Side.LEFT)])
def test_reset_restores_the_initial_side(rules, initial):
    wf = WallFollower(rules=rules)
    assert wf.last_side is initial
    wf.command(perceive({190 if initial is Side.RIGHT else 10: 25}))
    assert wf.last_side is not initial
    wf.reset()
    assert wf.last_side is initial


def test_bad_inputs_raise_strategy_error():
    with pytest.raises(StrategyError, match="unknown wall_follower .*; valid: original, fixed"):
        WallFollower("improved")
    with pytest.raises(StrategyError, match="unknown wall_rules 'ours'; valid: original, nearest_side"):
        WallFollower(rules="ours")
    with pytest.raises(StrategyError, match="unknown guidance_rules 'ours'; valid: original, slow_spin"):
        RadarGuidance("ours")
    with pytest.raises(StrategyError, match="200 ranges"):
        WallFollower().command(Perception(np.full(199, FAR), 0))
    with pytest.raises(StrategyError, match="0..7"):
        RadarGuidance().command(Perception(scan(), 8))
    with pytest.raises(StrategyError, match="0..7"):
        RadarGuidance().command(Perception(scan(), -1))


# --- radar guidance ----------------------------------------------------------

V, T = GUIDANCE_V_FWD, GUIDANCE_V_TURN
#: Each guidance_rules value's spin speed (the original spins at v_fwd) and its side sectors' bounds.
SPIN = {"original": V, "slow_spin": T}
SIDE_BEAMS = {"original": ((0, 54), (144, 198)), "slow_spin": ((0, 55), (143, 199))}
GUIDANCE_RULES = pytest.mark.parametrize("rules", list(SPIN))


@GUIDANCE_RULES
@pytest.mark.parametrize(
    ("radar", "expected"),
    [
        (0, (0.95 * V, V)),  # front-left: veer left
        (7, (V, 0.95 * V)),  # front-right: veer right
        (1, (T, V)),  # left: turn left
        (2, (T, V)),
        (5, (V, T)),  # right: turn right
        (6, (V, T)),
        (3, (-1, 1)),  # behind-left: spin left (times the spin speed)
        (4, (1, -1)),  # behind-right: spin right
    ],
)
def test_guidance_steers_by_radar_slice(rules, radar, expected):
    if radar in (3, 4):
        expected = tuple(SPIN[rules] * e for e in expected)
    assert_speeds(RadarGuidance(rules).command(perceive(radar=radar)), expected)


@GUIDANCE_RULES
@pytest.mark.parametrize("beam", [56, 100, 142])
def test_guidance_backs_up_from_a_front_obstacle(rules, beam):
    g = RadarGuidance(rules)
    assert_speeds(g.command(perceive({beam: 12}, radar=0)), (-V, -V))
    assert g.last_situation == "back_up"


def test_guidance_obstacle_threshold_is_strict():
    assert_speeds(RadarGuidance().command(perceive({100: 13}, radar=7)), (V, 0.95 * V))


@GUIDANCE_RULES
@pytest.mark.parametrize("where", ["first", "middle", "last"])
def test_guidance_spins_right_away_from_a_left_obstacle(rules, where):
    first, last = SIDE_BEAMS[rules][1]
    beam = {"first": first, "middle": 170, "last": last}[where]
    assert_speeds(RadarGuidance(rules).command(perceive({beam: 12}, radar=1)), (SPIN[rules], -SPIN[rules]))


@GUIDANCE_RULES
@pytest.mark.parametrize("where", ["first", "middle", "last"])
def test_guidance_spins_left_away_from_a_right_obstacle(rules, where):
    first, last = SIDE_BEAMS[rules][0]
    beam = {"first": first, "middle": 30, "last": last}[where]
    assert_speeds(RadarGuidance(rules).command(perceive({beam: 12}, radar=6)), (-SPIN[rules], SPIN[rules]))


@pytest.mark.parametrize("beam", [55, 143, 199])
def test_the_default_guidance_does_not_see_the_beams_between_its_sectors(beam):
    g = RadarGuidance()
    assert_speeds(g.command(perceive({beam: 5}, radar=0)), (0.95 * V, V))
    assert g.last_situation == "goal_front"


@pytest.mark.parametrize(("rules", "both"), [("original", (V, -V)), ("slow_spin", (-V, -V))])
def test_guidance_bumpers(rules, both):
    g, spin = RadarGuidance(rules), SPIN[rules]
    assert_speeds(g.command(perceive(radar=0, left_bumper=True)), (spin, -spin))
    assert_speeds(g.command(perceive(radar=0, right_bumper=True)), (-spin, spin))
    assert_speeds(g.command(perceive(radar=0, left_bumper=True, right_bumper=True)), both)


def test_guidance_front_obstacle_comes_before_the_sides():
    assert_speeds(RadarGuidance().command(perceive({100: 11, 150: 11, 20: 11}, radar=3)), (-V, -V))


def test_commands_are_plain_float_pairs():
    left, right = WallFollower().command(perceive())
    assert isinstance(left, float) and isinstance(right, float)
    assert RadarGuidance().command(perceive(radar=2)) == (T, V)


# --- SectorMinima ------------------------------------------------------------

@pytest.mark.parametrize('sectors', [
    ((0, 54), (56, 142), (144, 198)),   # gaps between the sectors
    ((0, 55), (56, 142), (143, 199)),   # touching, and running to the last beam
    ((0, 54), (81, 117), (144, 198)),
    ((10, 10), (199, 199)),              # single beams
])
def test_sector_minima_equal_the_minima_of_each_slice(sectors):
    from navigation_strategies.core.contract import BeamSector
    from navigation_strategies.core.strategies import SectorMinima

    rng = np.random.default_rng(5)
    beam_sectors = [BeamSector(*s) for s in sectors]
    minima = SectorMinima(*beam_sectors)
    for _ in range(50):
        values = rng.uniform(0, 100, 200)
        expected = [values[s.beams].min() for s in beam_sectors]
        assert list(minima(values)) == expected


@pytest.mark.parametrize('sectors', [((56, 142), (0, 54)), ((0, 60), (50, 100)), ((150, 200),)])
def test_sector_minima_refuse_unordered_overlapping_or_outside_sectors(sectors):
    from navigation_strategies.core.contract import BeamSector
    from navigation_strategies.core.strategies import SectorMinima

    with pytest.raises(ValueError, match='increasing and disjoint'):
        SectorMinima(*(BeamSector(*s) for s in sectors))


# --- the decisive range: what lets the headless runner skip a scan ----------------------------------------


def _decisions(scan, radar, left_bumper, right_bumper):
    """Every decision taken from one scan: every wall follower variant and rules from each side memory, the guidance
    of either rules, the state."""
    from navigation_strategies.core.contract import VARIANTS  # noqa: PLC0415
    from navigation_strategies.core.gating import state_string  # noqa: PLC0415

    p = Perception(scan, radar, left_bumper, right_bumper)
    out = [*(RadarGuidance(rules).command(p) for rules in VARIANTS['guidance_rules']), state_string(scan, radar)]
    for variant in VARIANTS['wall_follower']:
        for rules in VARIANTS['wall_rules']:
            for side in Side:
                follower = WallFollower(variant, initial_side=side, rules=rules)
                out += [follower.command(p), follower.last_side]
    return out


def test_ranges_beyond_the_decisive_range_decide_as_the_max_range():
    from navigation_strategies.core.contract import STATE_WALL_THRESHOLD  # noqa: PLC0415
    from navigation_strategies.core.strategies import DECISIVE_RANGE, LASER_MAX_RANGE  # noqa: PLC0415

    limit = max(DECISIVE_RANGE, STATE_WALL_THRESHOLD)
    far = np.full(200, LASER_MAX_RANGE)
    rng = np.random.default_rng(0)
    for _ in range(200):
        # Ranges just beyond the limit (the hardest case) and anywhere farther.
        scan = np.where(rng.random(200) < 0.5, limit + rng.uniform(0, 1e-3, 200), rng.uniform(limit, 3000, 200))
        radar, left, right = int(rng.integers(8)), bool(rng.integers(2)), bool(rng.integers(2))
        assert _decisions(scan, radar, left, right) == _decisions(far, radar, left, right)


def test_the_decisive_range_is_tight():
    """A single range just inside it, on the side beam of the smallest projection weight, changes a decision."""
    from navigation_strategies.core.strategies import _PROJECTION_WEIGHTS, DECISIVE_RANGE, LASER_MAX_RANGE  # noqa: PLC0415

    far = np.full(200, LASER_MAX_RANGE)
    scan = far.copy()
    scan[int(np.argmin(_PROJECTION_WEIGHTS))] = DECISIVE_RANGE - 1e-6
    assert _decisions(scan, 0, False, False) != _decisions(far, 0, False, False)
