"""The two navigation strategies of the practical, as pure functions of a perception.

`WallFollower` follows a side wall; `RadarGuidance` heads for the goal
whatever lies in between. Both turn one `Perception` (the laser scan, the radar
slice of the goal and the two bumpers) into wheel speeds, in world units per
simulation step (30 Hz), as fastsim's ``speed_left`` / ``speed_right``.

Conventions (docs/topics.md), physical sides, REP-103:

* laser beam ``i`` points at heading + (i - 100) deg: beam 0 is on the robot's
  RIGHT (-100 deg), beam 100 straight ahead, beam 199 on the LEFT (+99 deg);
  ranges are measured from the robot centre, max 3000;
* radar slice ``k`` covers bearings [45k, 45k + 45) deg counter-clockwise from
  the heading: slices 0 (front-left) and 7 (front-right) are in front, 1-2 on
  the left, 5-6 on the right, 3 (behind-left) and 4 (behind-right) behind;
* ``speed_right > speed_left`` turns left (counter-clockwise).

Every threshold and speed of the tutorial's originals (the practical's code) is a
named constant below, defined once. No ROS, no I/O: the node modules and the
headless runner convert messages to `Perception` and back.
"""

from __future__ import annotations

from collections.abc import Callable
from enum import Enum
from typing import NamedTuple

import numpy as np

from navstrat_sim.contract import LASER_BEAMS, LASER_MAX_RANGE, RADAR_SLICES
from navigation_strategies.core.contract import (
    RUN_DEFAULTS,
    STATE_FRONT_SECTOR,
    STATE_LEFT_SECTOR,
    STATE_RIGHT_SECTOR,
    VARIANTS,
    BeamSector,
)
from navigation_strategies.core.settings import check_setting

__all__ = [
    "LASER_BEAM_COUNT",
    "LASER_MAX_RANGE",
    "RADAR_SLICE_COUNT",
    "BeamSector",
    "DECISIVE_RANGE",
    "DECISIVE_RANGES",
    "Perception",
    "RadarGuidance",
    "Side",
    "StrategyError",
    "WALL_FOLLOWER_VARIANTS",
    "WallFollower",
    "WheelSpeeds",
    "checked_laser",
    "checked_radar",
    "side_wall_distances",
]

LASER_BEAM_COUNT = LASER_BEAMS
RADAR_SLICE_COUNT = RADAR_SLICES


class SectorMinima:
    """The minima of a 200-value array over a few sectors, in one numpy call (``np.minimum.reduceat``).

    The decisions take such minima at every tick; one reduction instead of a
    slice and a ``min`` per sector saves several microseconds of each 0.1 s of
    simulated time in the headless runner. Sectors must come in increasing
    order without overlapping; the minima come back in that order.
    """

    def __init__(self, *sectors: BeamSector) -> None:
        cuts = [index for sector in sectors for index in (sector.first, sector.last + 1)]
        if any(b < a for a, b in zip(cuts, cuts[1:])) or cuts[0] < 0 or cuts[-1] > LASER_BEAM_COUNT:
            msg = f"sectors must be increasing and disjoint within the scan, got {sectors}"
            raise ValueError(msg)
        if cuts[-1] == LASER_BEAM_COUNT:  # the last sector runs to the end of the array
            cuts.pop()
        self._cuts = np.array(cuts)

    def __call__(self, values: np.ndarray) -> np.ndarray:
        # Every other segment is a gap between two sectors (or a single value where they touch).
        return np.minimum.reduceat(values, self._cuts)[::2]


# --- wall follower (the original's) -------------------------------------

WF_FRONT_SECTOR = BeamSector(81, 117)
# The `fixed` variant widens the front up to the side sectors, so that an
# obstacle at 45-55 deg off the heading is no longer invisible to it.
WF_FIXED_FRONT_SECTOR = BeamSector(56, 143)
# The side sectors are the gating state's (the tutorial's code used the same beams for both).
WF_RIGHT_SECTOR = STATE_RIGHT_SECTOR
WF_LEFT_SECTOR = STATE_LEFT_SECTOR
# Side ranges are projected on the side's normal: beam 10 is -90 deg (right),
# beam 190 is +90 deg (left). The original used 189 on the left (wallFollower.py
# 119-125: variant side_beams=original); we use the true normal on both.
WF_RIGHT_NORMAL_BEAM = 10
WF_LEFT_NORMAL_BEAM = 190
WF_ORIGINAL_LEFT_NORMAL_BEAM = 189

WF_FRONT_OBSTACLE_DISTANCE = 30.0
WF_TOO_CLOSE_DISTANCE = 20.0
WF_OK_DISTANCE = 30.0
WF_TOO_FAR_DISTANCE = 40.0  # at or beyond this a side wall is ignored

WF_V_FWD = 1.0
WF_V_TURN = 0.9
WF_V_TURNF = 0.5
# The original's rules (wallFollower.py 131-184) steer with these: (v_turn, v_fwd) a gentle turn to correct the
# distance, (v_fwd, v_turnf) the curve toward the side last followed when every wall is lost; wall_rules=nearest_side
# turns with (v_turnf, v_turn).

WALL_FOLLOWER_VARIANTS = VARIANTS["wall_follower"]

# --- radar guidance (the original's) ------------------------------------

GUIDANCE_V_FWD = 1.5
GUIDANCE_V_TURN = 0.75
GUIDANCE_VEER_FACTOR = 0.95  # slower wheel when the goal is in a front slice
GUIDANCE_OBSTACLE_DISTANCE = 13.0
# The original's sectors (radarGuidance.py 60-68): range(0, 55), range(56, 143), range(144, 199), so beams 55, 143
# and 199 are in none; front is +/-44 deg around the heading.
GUIDANCE_RIGHT_SECTOR = BeamSector(0, 54)
GUIDANCE_FRONT_SECTOR = STATE_FRONT_SECTOR
GUIDANCE_LEFT_SECTOR = BeamSector(144, 198)
# guidance_rules=slow_spin: the three sectors tile the whole scan, so that no close obstacle goes unseen.
GUIDANCE_TILING_RIGHT_SECTOR = BeamSector(0, 55)
GUIDANCE_TILING_LEFT_SECTOR = BeamSector(143, 199)


class StrategyError(ValueError):
    """A perception or a strategy setting the strategies cannot work with."""


class Side(str, Enum):  # (enum.StrEnum is Python 3.11's; the pip install runs on 3.10 too)
    """A side of the robot, physical (REP-103), as followed by the wall follower."""

    LEFT = "left"
    RIGHT = "right"

    def __str__(self) -> str:
        return self.value


class WheelSpeeds(NamedTuple):
    """Wheel speeds in world units per simulation step; a plain 2-tuple."""

    speed_left: float
    speed_right: float


class Perception(NamedTuple):
    """What a strategy sees at one decision.

    Attributes:
        laser: the 200 ranges (beam i at heading + (i - 100) deg).
        radar: the goal's radar slice, 0..7.
        left_bumper: the left bumper read true since the previous decision.
        right_bumper: likewise for the right bumper.
    """

    laser: np.ndarray
    radar: int
    left_bumper: bool = False
    right_bumper: bool = False


_FLOAT = np.dtype(float)
_SCAN_SHAPE = (LASER_BEAM_COUNT,)


class ScanMemo:
    """``compute(ranges)``, kept for the last read-only scan it was asked about: a scan that cannot change (the
    headless runner's far scan, one array tick after tick) is computed once; any other scan at every call."""

    def __init__(self, compute: Callable[[np.ndarray], object]) -> None:
        self._compute = compute
        self._last: tuple[np.ndarray | None, object] = (None, None)  # (one attribute: threads share a memo, e.g.
        # a Dask worker's batches, and must never see one scan beside another's value)

    def __call__(self, ranges: np.ndarray):
        scan, value = self._last
        if ranges is scan:
            return value
        value = self._compute(ranges)
        if not ranges.flags.writeable:
            self._last = (ranges, value)
        return value


def checked_laser(laser: np.ndarray, error: type[ValueError] = StrategyError) -> np.ndarray:
    """The 200 ranges as a float array; anything else raises ``error`` (the caller module's error class)."""
    if type(laser) is np.ndarray and laser.dtype == _FLOAT and laser.shape == _SCAN_SHAPE:  # (every decision asks)
        return laser
    ranges = np.asarray(laser, dtype=float)
    if ranges.shape != (LASER_BEAM_COUNT,):
        msg = f"laser must hold {LASER_BEAM_COUNT} ranges, got shape {ranges.shape}"
        raise error(msg)
    return ranges


def checked_radar(radar: int, error: type[ValueError] = StrategyError) -> int:
    """The radar slice as an int 0..7; anything else raises ``error``."""
    if type(radar) is int and 0 <= radar < RADAR_SLICE_COUNT:  # (the common case first: every decision asks)
        return radar
    # bool is an int subclass but never a meaningful slice.
    if isinstance(radar, bool) or not isinstance(radar, (int, np.integer)):
        msg = f"radar slice must be an int 0..{RADAR_SLICE_COUNT - 1}, got {radar!r}"
        raise error(msg)
    if not 0 <= radar < RADAR_SLICE_COUNT:
        msg = f"radar slice must be in 0..{RADAR_SLICE_COUNT - 1}, got {radar}"
        raise error(msg)
    return int(radar)


def _normal_projection_weights(sector: BeamSector, normal_beam: int) -> np.ndarray:
    # Beams are 1 deg apart, so beam i makes (i - normal) deg with the normal.
    offsets_deg = np.arange(sector.first, sector.last + 1) - normal_beam
    return np.cos(np.radians(offsets_deg))


def projection_weights(side_beams: str = RUN_DEFAULTS.side_beams) -> np.ndarray:
    """The side projections over the whole scan (1 outside the side sectors, so the front ranges stay as they are)."""
    left_normal = WF_ORIGINAL_LEFT_NORMAL_BEAM if side_beams == "original" else WF_LEFT_NORMAL_BEAM
    weights = np.ones(LASER_BEAM_COUNT)
    weights[WF_RIGHT_SECTOR.beams] = _normal_projection_weights(WF_RIGHT_SECTOR, WF_RIGHT_NORMAL_BEAM)
    weights[WF_LEFT_SECTOR.beams] = _normal_projection_weights(WF_LEFT_SECTOR, left_normal)
    weights.setflags(write=False)
    return weights


_PROJECTION_WEIGHTS = projection_weights()


def decisive_ranges(side_beams: str = RUN_DEFAULTS.side_beams, wall_rules: str = RUN_DEFAULTS.wall_rules
                    ) -> np.ndarray:
    """Per beam, the longest range a decision of these variants compares (with either wall follower front sector).

    The guidance's obstacle distance on every beam, the wall follower's front distance on its front sector, and
    on the side sectors its too-far distance over the beam's projection weight (a side range counts while
    range * weight < too-far); the original's rules also compare the sides' raw minimum ranges, so there every beam
    of a side sector counts up to the sector's longest such range.
    """
    weights = projection_weights(side_beams)
    ranges = np.full(LASER_BEAM_COUNT, GUIDANCE_OBSTACLE_DISTANCE)
    for front in (WF_FRONT_SECTOR, WF_FIXED_FRONT_SECTOR):
        ranges[front.beams] = np.maximum(ranges[front.beams], WF_FRONT_OBSTACLE_DISTANCE)
    for side in (WF_RIGHT_SECTOR, WF_LEFT_SECTOR):
        side_ranges = WF_TOO_FAR_DISTANCE / weights[side.beams]
        if wall_rules == "original":
            side_ranges = np.full_like(side_ranges, side_ranges.max())
        ranges[side.beams] = np.maximum(ranges[side.beams], side_ranges)
    ranges.setflags(write=False)
    return ranges


#: Per beam, the longest laser range that any strategy decision tells from ``LASER_MAX_RANGE``: a scan whose ranges
#: beyond these all read ``LASER_MAX_RANGE`` gives the same commands. (Every decision compares sector minima with a
#: distance; a side range is projected, so it counts up to ``WF_TOO_FAR_DISTANCE`` over its projection weight, about
#: 58 at the side sectors' ends.)
DECISIVE_RANGES = decisive_ranges()
#: The longest of them: a scan whose every range is beyond it gives the commands of a scan of nothing but the max range.
DECISIVE_RANGE = float(DECISIVE_RANGES.max())


def side_wall_distances(laser: np.ndarray) -> tuple[float, float]:
    """(left, right) distances to the side walls, projected on the side normals.

    Each is min over the side sector of range_i * cos((i - normal) deg), i.e.
    the distance from the robot centre to a straight wall along that side.
    """
    return _side_distances(checked_laser(laser))


_SIDE_MINIMA = SectorMinima(WF_RIGHT_SECTOR, WF_LEFT_SECTOR)
# The original rules' bands of a side beam's projected range: [0, 20) too close, [20, 30) ok, [30, 40) too far.
_WF_BAND_BOUNDS = np.array([WF_TOO_CLOSE_DISTANCE, WF_OK_DISTANCE, WF_TOO_FAR_DISTANCE])
_WF_SIDE_BEAMS = np.r_[WF_RIGHT_SECTOR.beams, WF_LEFT_SECTOR.beams]
_WF_SIDE_BAND_OFFSET = np.repeat([0, 4], [WF_RIGHT_SECTOR.last + 1 - WF_RIGHT_SECTOR.first,
                                         WF_LEFT_SECTOR.last + 1 - WF_LEFT_SECTOR.first])


# The original rules' speeds (made once: a wall-following tick picks one). Moving away from the right wall is a left
# turn: (v_turn, v_fwd); toward it, (v_fwd, v_turn); a lost wall is sought with (v_fwd, v_turnf) on the right.
_WF_AWAY_RIGHT = _WF_TOWARD_LEFT = WheelSpeeds(WF_V_TURN, WF_V_FWD)
_WF_AWAY_LEFT = _WF_TOWARD_RIGHT = WheelSpeeds(WF_V_FWD, WF_V_TURN)
_WF_STRAIGHT = WheelSpeeds(WF_V_FWD, WF_V_FWD)
_WF_SEEK_RIGHT, _WF_SEEK_LEFT = WheelSpeeds(WF_V_FWD, WF_V_TURNF), WheelSpeeds(WF_V_TURNF, WF_V_FWD)


def _side_distances(ranges: np.ndarray) -> tuple[float, float]:
    right, left = _SIDE_MINIMA(ranges * _PROJECTION_WEIGHTS)
    return float(left), float(right)


def _spin_left(speed: float) -> WheelSpeeds:
    """Spin in place counter-clockwise."""
    return WheelSpeeds(-speed, speed)


def _spin_right(speed: float) -> WheelSpeeds:
    """Spin in place clockwise."""
    return WheelSpeeds(speed, -speed)


def _spin_away_from(side: Side, speed: float) -> WheelSpeeds:
    return _spin_right(speed) if side is Side.LEFT else _spin_left(speed)


class WallFollower:
    """Follows a side wall, as the tutorial's wall follower (wallFollower.py 74, 101-184).

    Priorities, first match wins. A side is too close, ok or too far when one of
    its beams is, projected on the side's normal (``p``); ``last`` is the side
    last followed, and each row but the spin and the lost wall follows its side:

    =============================================  ============  ============
    situation                                      right side    left side
    =============================================  ============  ============
    bumper (``fixed`` only; see below)             spin away from the bumped side
    front obstacle (a front range < 30)            spin away from ``last``:
                                                   (-0.9, +0.9)  (+0.9, -0.9)
    too close (a p < 20): turn away                (0.9, 1)      (1, 0.9)
    ok (a p in [20, 30)): straight                 (1, 1)        (1, 1)
    too far (a p in [30, 40)): turn toward         (1, 0.9)      (0.9, 1)
    wall lost (every p >= 40): curve toward        (1, 0.5)      (0.5, 1)
    ``last``
    =============================================  ============  ============

    Speeds are (speed_left, speed_right): spins use +/- v_turn (0.9), the
    distance corrections v_turn on one wheel and v_fwd (1) on the other, the
    curve v_turnf (0.5) on the inner wheel. The right side (the original's
    "left", beams 0-54) comes first in each row; when both sides are too close
    (or both too far, neither ok) the one whose raw, unprojected minimum range
    is shorter wins. The front-obstacle spin does not change ``last``, so a
    corner is turned consistently; initially ``last`` is RIGHT (the original's
    ``lastWallOnLeft = True``).

    Variant ``rules='nearest_side'``: the nearer projected side distance ``d``
    (within 40; a tie keeps ``last``) decides the side and its band: too close
    (d < 20) turns away with (0.9, 0.5) / (0.5, 0.9), ok goes straight, too far
    (d < 40) turns toward with (0.5, 0.9) / (0.9, 0.5), and a lost wall goes
    straight (1, 1); initially ``last`` is LEFT.

    Variant ``'fixed'`` (docs/topics.md): a bumper that reads true comes
    first: left bumper only -> spin right, right bumper only -> spin left (and
    that side becomes ``last``, so the next front-obstacle spin does not undo
    the turn); both bumpers (head-on) -> spin away from ``last``. Its front
    sector is beams 56-143 instead of 81-117. (Beam 55 stays in no sector, as
    the side sectors are those of the original.)

    Variant ``side_beams='original'``: the left side is projected on beam 189 (89 deg), as the original did.

    After each `command`, ``last_situation`` names the row applied:
    'bumper', 'front_obstacle', 'too_close', 'ok', 'too_far' or 'wall_lost'.
    """

    def __init__(self, variant: str = RUN_DEFAULTS.wall_follower, initial_side: Side | None = None, *,
                 side_beams: str = RUN_DEFAULTS.side_beams, rules: str = RUN_DEFAULTS.wall_rules) -> None:
        check_setting("wall_follower", variant, StrategyError)
        self.variant = variant
        self.side_beams = check_setting("side_beams", side_beams, StrategyError)
        self.rules = check_setting("wall_rules", rules, StrategyError)
        self.front_sector = WF_FIXED_FRONT_SECTOR if variant == "fixed" else WF_FRONT_SECTOR
        self._minima = SectorMinima(WF_RIGHT_SECTOR, self.front_sector, WF_LEFT_SECTOR)
        self._weights = projection_weights(self.side_beams)
        #: per beam, the longest range this wall follower's decisions compare (the headless runner's scan reach)
        self.decisive_ranges = decisive_ranges(self.side_beams, self.rules)
        if initial_side is None:
            # The original's lastWallOnLeft = True (wallFollower.py 74) is fastsim's left: beams 0-54, our right.
            initial_side = Side.RIGHT if self.rules == "original" else Side.LEFT
        self._initial_side = Side(initial_side)
        self.last_side = self._initial_side
        self.last_situation = ""
        self._scan_features = ScanMemo(self._features)

    def reset(self) -> None:
        """Forget the followed side (back to the initial one)."""
        self.last_side = self._initial_side
        self.last_situation = ""

    def command(self, p: Perception) -> WheelSpeeds:
        """The wheel speeds for this perception (updates the side memory)."""
        ranges = checked_laser(p.laser)
        checked_radar(p.radar)

        if self.variant == "fixed" and (p.left_bumper or p.right_bumper):
            self.last_situation = "bumper"
            if not (p.left_bumper and p.right_bumper):
                self.last_side = Side.LEFT if p.left_bumper else Side.RIGHT
            return _spin_away_from(self.last_side, WF_V_TURN)

        right, front, left, bands = self._scan_features(ranges)
        if front < WF_FRONT_OBSTACLE_DISTANCE:
            self.last_situation = "front_obstacle"
            return _spin_away_from(self.last_side, WF_V_TURN)
        if self.rules == "original":
            return self._original_rules(*bands)
        return self._nearest_side_rules(left, right)

    def _features(self, ranges: np.ndarray) -> tuple:
        """What the rules read of a scan: the projected right and left distances, the front's plain minimum, and for
        the original rules the bands that occur on each side and the sides' raw minima (None otherwise)."""
        # Projected side distances and the front's plain ranges (weight 1 there) in one reduction.
        projected = ranges * self._weights
        right, front, left = self._minima(projected).tolist()
        bands = None
        if front >= WF_FRONT_OBSTACLE_DISTANCE and self.rules == "original":
            # Each side beam's band (0 too close, 1 ok, 2 too far, 3 beyond), the left side's counted from 4: the
            # bands that occur on each side in a few numpy calls (not a comparison per band and side: a tick's cost).
            occurs = np.zeros(8, dtype=bool)
            occurs[_WF_BAND_BOUNDS.searchsorted(projected[_WF_SIDE_BEAMS], side="right") + _WF_SIDE_BAND_OFFSET] = True
            bands = (*occurs.tolist(), *_SIDE_MINIMA(ranges).tolist())
        return right, front, left, bands

    def _nearest_side_rules(self, left: float, right: float) -> WheelSpeeds:
        """wall_rules=nearest_side: the nearer projected side distance decides the side and its band."""
        if min(left, right) >= WF_TOO_FAR_DISTANCE:
            self.last_situation = "wall_lost"
            return WheelSpeeds(WF_V_FWD, WF_V_FWD)

        if left != right:
            self.last_side = Side.LEFT if left < right else Side.RIGHT
        distance = left if self.last_side is Side.LEFT else right
        toward_left = self.last_side is Side.LEFT
        # A left turn is (v_turnf, v_turn), a right turn (v_turn, v_turnf).
        turn_left = WheelSpeeds(WF_V_TURNF, WF_V_TURN)
        turn_right = WheelSpeeds(WF_V_TURN, WF_V_TURNF)

        if distance < WF_TOO_CLOSE_DISTANCE:
            self.last_situation = "too_close"
            return turn_right if toward_left else turn_left
        if distance < WF_OK_DISTANCE:
            self.last_situation = "ok"
            return WheelSpeeds(WF_V_FWD, WF_V_FWD)
        self.last_situation = "too_far"
        return turn_left if toward_left else turn_right

    def _original_rules(self, close_r: bool, ok_r: bool, far_r: bool, _beyond_r: bool, close_l: bool, ok_l: bool,
                        far_l: bool, _beyond_l: bool, d_r: float, d_l: float) -> WheelSpeeds:
        """wallFollower.py 101-184 with physical sides: its "L" (beams 0-54) is our right, its "R" our left.

        Each side's band flags come from its beams one by one (a beam is too close < 20, else ok < 30, else too far
        < 40; :meth:`_features`), the side is chosen by the raw minimum ranges (``d_r``, ``d_l``), and the checks
        run in the original's order.
        """
        rows = (
            (close_r and (not close_l or d_r < d_l), Side.RIGHT, "too_close", _WF_AWAY_RIGHT),
            (close_l and (not close_r or d_r > d_l), Side.LEFT, "too_close", _WF_AWAY_LEFT),
            (ok_r, Side.RIGHT, "ok", _WF_STRAIGHT),
            (ok_l, Side.LEFT, "ok", _WF_STRAIGHT),
            (far_r and (not far_l or d_r < d_l), Side.RIGHT, "too_far", _WF_TOWARD_RIGHT),
            (far_l and (not far_r or d_r > d_l), Side.LEFT, "too_far", _WF_TOWARD_LEFT),
        )
        for applies, side, situation, speeds in rows:
            if applies:
                self.last_side, self.last_situation = side, situation
                return speeds
        self.last_situation = "wall_lost"
        # The lost wall is sought on the side last followed.
        return _WF_SEEK_RIGHT if self.last_side is Side.RIGHT else _WF_SEEK_LEFT


_GUIDANCE_MINIMA = {"original": SectorMinima(GUIDANCE_RIGHT_SECTOR, GUIDANCE_FRONT_SECTOR, GUIDANCE_LEFT_SECTOR),
                    "slow_spin": SectorMinima(GUIDANCE_TILING_RIGHT_SECTOR, GUIDANCE_FRONT_SECTOR,
                                              GUIDANCE_TILING_LEFT_SECTOR)}


class RadarGuidance:
    """Heads for the goal by its radar slice, as the tutorial's guidance (radarGuidance.py 60-143).

    Priorities, first match wins (sectors: front beams 56-142, left 144-198,
    right 0-54, as the original's; beams 55, 143 and 199 are in none):

    ===========================================  ====================  ===========
    situation                                    (left, right)         manoeuvre
    ===========================================  ====================  ===========
    a front range < 13                           (-1.5, -1.5)          back up
    a left range < 13, or the left bumper        (+1.5, -1.5)          spin right
    a right range < 13, or the right bumper      (-1.5, +1.5)          spin left
    goal slice 0 (front-left)                    (0.95*1.5, 1.5)       veer left
    goal slice 7 (front-right)                   (1.5, 0.95*1.5)       veer right
    goal slice 1 or 2 (left)                     (0.75, 1.5)           turn left
    goal slice 5 or 6 (right)                    (1.5, 0.75)           turn right
    goal slice 3 (behind-left)                   (-1.5, +1.5)          spin left
    goal slice 4 (behind-right)                  (+1.5, -1.5)          spin right
    ===========================================  ====================  ===========

    Backing up and every spin use v_fwd (1.5), the side turns v_turn (0.75) on
    the inner wheel. Both bumpers at once spin right, as the left bumper alone
    does (the original tests that bumper, its "right" one, first). It has no
    memory.

    Variant ``rules='slow_spin'``: every spin at v_turn (0.75), the sectors
    tiling the scan (right 0-55, left 143-199), and both bumpers (a head-on
    contact) back up like a front obstacle.

    After each `command`, ``last_situation`` names the row applied:
    'back_up', 'avoid_left', 'avoid_right', 'goal_front', 'goal_side' or
    'goal_behind'.
    """

    def __init__(self, rules: str = RUN_DEFAULTS.guidance_rules) -> None:
        self.rules = check_setting("guidance_rules", rules, StrategyError)
        self._minima = _GUIDANCE_MINIMA[self.rules]
        # radarGuidance.py 109-116, 136-143: every spin at v_fwd
        self._spin = GUIDANCE_V_FWD if self.rules == "original" else GUIDANCE_V_TURN
        self.last_situation = ""

    def reset(self) -> None:
        """Nothing to forget; for symmetry with `WallFollower`."""
        self.last_situation = ""

    def command(self, p: Perception) -> WheelSpeeds:
        """The wheel speeds for this perception."""
        ranges = checked_laser(p.laser)
        radar = checked_radar(p.radar)
        v_fwd, v_turn, spin = GUIDANCE_V_FWD, GUIDANCE_V_TURN, self._spin
        right, front, left = self._minima(ranges)
        # Both bumpers: the original tests its "right" bumper (our left) first and spins; slow_spin backs up (head-on).
        head_on = p.left_bumper and p.right_bumper and self.rules == "slow_spin"

        if front < GUIDANCE_OBSTACLE_DISTANCE or head_on:
            self.last_situation = "back_up"
            return WheelSpeeds(-v_fwd, -v_fwd)
        if p.left_bumper or left < GUIDANCE_OBSTACLE_DISTANCE:
            self.last_situation = "avoid_left"
            return _spin_away_from(Side.LEFT, spin)
        if p.right_bumper or right < GUIDANCE_OBSTACLE_DISTANCE:
            self.last_situation = "avoid_right"
            return _spin_away_from(Side.RIGHT, spin)

        if radar == 0:
            self.last_situation = "goal_front"
            return WheelSpeeds(GUIDANCE_VEER_FACTOR * v_fwd, v_fwd)
        if radar == 7:
            self.last_situation = "goal_front"
            return WheelSpeeds(v_fwd, GUIDANCE_VEER_FACTOR * v_fwd)
        if radar in (1, 2):
            self.last_situation = "goal_side"
            return WheelSpeeds(v_turn, v_fwd)
        if radar in (5, 6):
            self.last_situation = "goal_side"
            return WheelSpeeds(v_fwd, v_turn)
        self.last_situation = "goal_behind"
        # Slice 3 is behind-left: spinning left faces the goal sooner.
        return _spin_left(spin) if radar == 3 else _spin_right(spin)

