"""What a view of a run shows, as plain shapes: the field, the robot, its trail and the status line.

Pure (numpy-free, no rospy, no messages): the viz node turns these into RViz
markers, the pictures (:mod:`navigation_strategies.analysis.plots`) draw the
same field from :func:`field_scene`, and the colours of every view come from
here (the strategies' from ``core.contract.STRATEGY_COLOURS``).

=====================  =======================================================
field                  :func:`field_scene` of a ``navstrat_sim.world.World``:
                       each wall's outline (and its oriented box when it is a
                       box or a thick segment), goal, reward radius, start
:func:`field_markers`  floor, one marker per wall at true size (oriented CUBE,
                       or TRIANGLE_LIST for a polygon), the goal's reward disc
                       (translucent), the start pose
:func:`robot_markers`  the robot disc (radius ``ROBOT_RADIUS``) coloured by the
                       active strategy, and its heading arrow
:class:`LiveView`      what the view knows of a run while it is played: the
                       trial's trail (cleared at a teleport), trial k/N, trial
                       time, bumps, strategy, state and its Q-values
=====================  =======================================================

Everything is in the ``odom`` frame (the field's frame, world units).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

from navstrat_sim import contract as sim
from navstrat_sim.contract import ODOM_FRAME, ROBOT_RADIUS, rgba
from navigation_strategies.core.contract import (
    N_STRATEGIES,
    NO_STRATEGY,
    STRATEGY_COLOURS,
    STRATEGY_NAMES,
    TELEPORT_JUMP,
    TICK_HZ,
)

Point = tuple[float, float]


class Colour(NamedTuple):
    """RGBA, each in [0, 1]."""

    r: float
    g: float
    b: float
    a: float = 1.0

    @classmethod
    def from_hex(cls, text: str, alpha: float = 1.0) -> Colour:
        return cls(*rgba(text, alpha))

    def hex(self) -> str:
        return '#' + ''.join(f'{round(c * 255):02x}' for c in self[:3])


#: The strategies' colours (and grey before any choice), as RGBA.
STRATEGY_RGBA = {strategy: Colour.from_hex(text) for strategy, text in STRATEGY_COLOURS.items()}
#: The field's colours (the simulator's, so the pybullet window draws the same).
WALL_COLOUR = Colour.from_hex(sim.WALL_COLOUR)
FLOOR_COLOUR = Colour.from_hex(sim.FLOOR_COLOUR)
GOAL_COLOUR = Colour.from_hex(sim.GOAL_COLOUR, 0.4)  # translucent: the reward radius
START_COLOUR = Colour.from_hex(sim.START_COLOUR, 0.8)
GOAL_EDGE_COLOUR = Colour.from_hex('#daa520')  # goldenrod: the pictures' goal mark and its radius's edge
TEXT_COLOUR = Colour.from_hex('#ffffff')  # above the field, on RViz's dark background
HEADING_COLOUR = Colour.from_hex('#000000')

WALL_HEIGHT = 20.0  # drawn height of the walls (world units); the view is from above
TRAIL_SPACING = 2.0  # world units between two trail points
TRAIL_WIDTH = 2.5
STATUS_HEIGHT = 13.0  # text height (world units)
STATUS_MARGIN = 36.0  # the status text's centre above the field's top edge (it has up to three lines)


def strategy_colour(strategy: int | None) -> Colour:
    return STRATEGY_RGBA.get(NO_STRATEGY if strategy is None else strategy, STRATEGY_RGBA[NO_STRATEGY])


def strategy_name(strategy: int | None) -> str:
    return STRATEGY_NAMES[strategy] if strategy is not None and 0 <= strategy < N_STRATEGIES else 'no choice yet'


# --------------------------------------------------------------------------- field


@dataclass(frozen=True)
class OrientedBox:
    """A rectangle at true size: centre, full length (along yaw) and width, yaw (rad)."""

    cx: float
    cy: float
    length: float
    width: float
    yaw: float


@dataclass(frozen=True)
class WallShape:
    """One wall: its outline (counter-clockwise corners) and, for boxes and thick segments, its oriented box."""

    outline: tuple[Point, ...]
    box: OrientedBox | None = None


@dataclass(frozen=True)
class FieldScene:
    """The field of a world: size, walls, goal with its reward radius, start (world units, x right, y up)."""

    name: str
    width: float
    height: float
    walls: tuple[WallShape, ...]
    goal: Point
    goal_radius: float
    start: Point

    def with_goal_radius(self, radius: float) -> FieldScene:
        return replace(self, goal_radius=float(radius))


def _counter_clockwise(points) -> tuple[Point, ...]:
    points = tuple((float(x), float(y)) for x, y in points)
    area = sum(x1 * y2 - x2 * y1 for (x1, y1), (x2, y2) in zip(points, points[1:] + points[:1]))
    return points if area >= 0 else points[::-1]


def wall_shape(wall) -> WallShape:
    """A wall of any kind the world module has: boxes and segments have a ``rectangle()``, others an ``outline()``."""
    rectangle = getattr(wall, 'rectangle', None)
    if rectangle is not None:
        r = rectangle()
        box = OrientedBox(r.cx, r.cy, 2 * r.half_length, 2 * r.half_width, r.yaw)
        return WallShape(_counter_clockwise(r.corners()), box)
    outline = getattr(wall, 'outline', None)
    if outline is None:
        msg = f'a wall of unknown shape: {wall!r}'
        raise ValueError(msg)
    return WallShape(_counter_clockwise(outline()))


def field_scene(world) -> FieldScene:
    """The :class:`FieldScene` of a ``navstrat_sim.world.World``."""
    return FieldScene(
        name=str(world.name),
        width=float(world.width),
        height=float(world.height),
        walls=tuple(wall_shape(w) for w in world.walls),
        goal=(float(world.goal[0]), float(world.goal[1])),
        goal_radius=float(world.goal_radius),
        start=(float(world.start[0]), float(world.start[1])),
    )


# --------------------------------------------------------------------------- markers


@dataclass(frozen=True)
class MarkerSpec:
    """One RViz marker, message-free: ``kind`` is a ``visualization_msgs/Marker`` type name (CUBE, ARROW, ...).

    ``scale`` as the Marker message means it for that type (CUBE / CYLINDER: full sizes; ARROW: length, shaft
    and head diameters; LINE_STRIP: x = line width; TEXT: z = text height); ``points`` (x, y, z) and
    ``colours`` (one per point) for strips and triangle lists.
    """

    ns: str
    id: int
    kind: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    colour: Colour = WALL_COLOUR
    points: tuple[tuple[float, float, float], ...] = ()
    colours: tuple[Colour, ...] = ()
    text: str = ''
    frame: str = ODOM_FRAME


def _fan(outline: tuple[Point, ...], z: float) -> tuple[tuple[float, float, float], ...]:
    """The triangles (as a flat list of corners) of a convex outline, fanned from its first corner."""
    first = outline[0]
    points = []
    for a, b in zip(outline[1:], outline[2:]):
        points += [(*first, z), (*a, z), (*b, z)]
    return tuple(points)


def field_markers(scene: FieldScene) -> list[MarkerSpec]:
    """The floor, every wall at true size, the goal's reward disc and the start."""
    markers = [
        MarkerSpec('floor', 0, 'CUBE', (scene.width / 2, scene.height / 2, -1.0), 0.0, (scene.width, scene.height, 1.0),
                   FLOOR_COLOUR),
    ]
    for index, wall in enumerate(scene.walls):
        if wall.box is not None:
            b = wall.box
            markers.append(MarkerSpec('walls', index, 'CUBE', (b.cx, b.cy, WALL_HEIGHT / 2), b.yaw,
                                      (b.length, b.width, WALL_HEIGHT), WALL_COLOUR))
        else:
            markers.append(MarkerSpec('walls', index, 'TRIANGLE_LIST', scale=(1.0, 1.0, 1.0), colour=WALL_COLOUR,
                                      points=_fan(wall.outline, WALL_HEIGHT)))
    diameter = 2 * scene.goal_radius
    markers.append(MarkerSpec('goal', 0, 'CYLINDER', (*scene.goal, 0.5), 0.0, (diameter, diameter, 1.0), GOAL_COLOUR))
    start = 2 * ROBOT_RADIUS
    markers.append(MarkerSpec('start', 0, 'CYLINDER', (*scene.start, 0.5), 0.0, (start, start, 1.0), START_COLOUR))
    return markers


def robot_markers(pose: tuple[float, float, float], strategy: int | None) -> list[MarkerSpec]:
    """The robot disc, coloured by the active strategy, and an arrow along its heading."""
    x, y, theta = pose
    diameter = 2 * ROBOT_RADIUS
    return [
        MarkerSpec('robot', 0, 'CYLINDER', (x, y, WALL_HEIGHT / 4), theta, (diameter, diameter, WALL_HEIGHT / 2),
                   strategy_colour(strategy)),
        MarkerSpec('robot', 1, 'ARROW', (x, y, WALL_HEIGHT / 2 + 1), theta, (1.6 * ROBOT_RADIUS, 4.0, 4.0),
                   HEADING_COLOUR),
    ]


def trail_marker(points: list[tuple[float, float, int | None]]) -> MarkerSpec | None:
    """The trail as a LINE_STRIP, each point coloured by the strategy active there; None below two points."""
    if len(points) < 2:
        return None
    return MarkerSpec('trail', 0, 'LINE_STRIP', scale=(TRAIL_WIDTH, 0.0, 0.0), colour=STRATEGY_RGBA[NO_STRATEGY],
                      points=tuple((x, y, 1.0) for x, y, _ in points),
                      colours=tuple(strategy_colour(s) for _, _, s in points))


def status_marker(scene: FieldScene, text: str) -> MarkerSpec:
    """The status line, centred just above the field's top edge."""
    return MarkerSpec('status', 0, 'TEXT_VIEW_FACING', (scene.width / 2, scene.height + STATUS_MARGIN, WALL_HEIGHT),
                      0.0, (1.0, 1.0, STATUS_HEIGHT), TEXT_COLOUR, text=text)


# --------------------------------------------------------------------------- the live view


@dataclass
class LiveView:
    """What a view knows of a run from its messages (odometry, choices, Q-updates, bumpers, trials, run_info).

    Times are sim seconds (``/clock``, live or from ``rosbag play --clock``). The trail is the current
    trial's path, a point every ``TRAIL_SPACING`` units or at a change of strategy; an odometry jump longer
    than ``TELEPORT_JUMP`` is a teleport: a new trail. Bumps count the gating's ticks (``TICK_HZ``) in which
    a bumper read true, as the Trial message does, and take the Trial message's count when it arrives.
    """

    nb_trials: int | None = None
    trial: int = 1
    trial_start: float | None = None
    pose: tuple[float, float, float] | None = None
    strategy: int | None = None
    state: str = ''
    q_values: dict[str, list[float]] = field(default_factory=dict)
    bumps: int = 0
    last_trial_end: str = ''
    trail: list[tuple[float, float, int | None]] = field(default_factory=list)
    teleports: int = 0
    now: float = 0.0
    _bump_ticks: set[int] = field(default_factory=set)

    def on_run_info(self, nb_trials: int) -> None:
        self.nb_trials = int(nb_trials)

    def on_odom(self, now: float, x: float, y: float, theta: float) -> None:
        self.now = now
        if self.trial_start is None:
            self.trial_start = now
        previous = self.pose
        self.pose = (x, y, theta)
        if previous is not None and math.dist(previous[:2], (x, y)) > TELEPORT_JUMP:
            self.teleports += 1
            self.trail = []
        if not self.trail or math.dist(self.trail[-1][:2], (x, y)) >= TRAIL_SPACING or self.trail[-1][2] != self.strategy:
            self.trail.append((x, y, self.strategy))

    def on_choice(self, now: float, strategy: int, state: str) -> None:
        self.now = max(self.now, now)
        self.strategy = int(strategy)
        self.state = state

    def on_q_update(self, state: str, action: int, value: float) -> None:
        if 0 <= action < N_STRATEGIES:
            self.q_values.setdefault(state, [0.0] * N_STRATEGIES)[action] = float(value)

    def on_bumper(self, now: float, pressed: bool) -> None:
        if pressed and self.trial_start is not None:
            self._bump_ticks.add(math.floor(now * TICK_HZ))
            self.bumps = len(self._bump_ticks)

    def on_trial(self, now: float, trial: int, duration: float, bumps: int, timed_out: bool) -> None:
        """A trial ended: the next one starts now (the robot is teleported next)."""
        self.last_trial_end = f'trial {trial} {"timed out" if timed_out else "reached the goal"} in {duration:.1f} s, {bumps} bumps'
        self.trial = int(trial) + 1
        self.trial_start = now
        self.bumps = 0
        self._bump_ticks = set()

    def trial_time(self) -> float:
        return 0.0 if self.trial_start is None else max(0.0, self.now - self.trial_start)

    def status_text(self) -> str:
        """Up to three lines: ``trial 3/50   t 42.1 s   bumps 5   wall follower``, the state and its Q-values,
        and how the last trial ended."""
        if self.nb_trials and self.trial > self.nb_trials:
            lines = [f'run finished: {self.nb_trials} trials']
        else:
            total = f'/{self.nb_trials}' if self.nb_trials else ''
            lines = ['   '.join((f'trial {self.trial}{total}', f't {self.trial_time():.1f} s', f'bumps {self.bumps}',
                                 strategy_name(self.strategy)))]
        if self.state:
            wall, guidance = self.q_values.get(self.state, [0.0] * N_STRATEGIES)
            lines.append(f'state {self.state}   Q wall follower {wall:.3f}   guidance {guidance:.3f}')
        if self.last_trial_end:
            lines.append(f'last: {self.last_trial_end}')
        return '\n'.join(lines)
