"""Plots of runs: learning curve, boxplots, trajectories on the field, comparisons; animated GIFs.

Every ``plot_*`` function returns a ``matplotlib.figure.Figure`` drawn on an
Agg canvas (no pyplot, no global state, no display needed), for the caller
to inspect or to :func:`save_figure`. matplotlib is imported inside the
functions only, so importing this module costs nothing.

Statistics shown are those of the CSVs (docs/outputs.md) (see :mod:`results`): durations are
truncated as in the CSVs; boxes are the trials ``1 to 10``, ``<N-9> to <N>``
and ``All`` (only ``All`` when there are 10 trials or fewer).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navigation_strategies.io import results_csv as results
from navigation_strategies.core.contract import GUIDANCE, STRATEGY_NAMES, WALL_FOLLOWER

#: Colours of the path by active strategy (and before any choice).
from navigation_strategies.core.records import TrialRecord

#: Colours of the path by active strategy (and before any choice).
STRATEGY_COLOURS = {WALL_FOLLOWER: 'tab:orange', GUIDANCE: 'tab:blue', -1: 'tab:gray'}
STRATEGY_LABELS = {WALL_FOLLOWER: STRATEGY_NAMES[WALL_FOLLOWER], GUIDANCE: STRATEGY_NAMES[GUIDANCE], -1: 'no choice yet'}
#: A step longer than this between two poses is a teleport: the path is not drawn across it.
TELEPORT_JUMP = 30.0


class PlotError(Exception):
    """A plot that cannot be made (bad world file, nothing to plot, writing failed)."""


# --------------------------------------------------------------------------- field


@dataclass(frozen=True)
class FieldPicture:
    """What the field picture shows: size, walls as polygons, goal, start (world units, x right, y up)."""

    width: float
    height: float
    walls: tuple[tuple[tuple[float, float], ...], ...]  # each wall: its corners
    goal: tuple[float, float]
    goal_radius: float
    start: tuple[float, float]
    name: str = ''

    def with_goal_radius(self, radius: float) -> FieldPicture:
        return FieldPicture(self.width, self.height, self.walls, self.goal, float(radius), self.start, self.name)


def _box_corners(xmin: float, ymin: float, xmax: float, ymax: float) -> tuple[tuple[float, float], ...]:
    return ((xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax))


def _segment_corners(x1: float, y1: float, x2: float, y2: float, thickness: float) -> tuple[tuple[float, float], ...]:
    """The rectangle of a thick segment with flat ends, along its centre line."""
    length = math.hypot(x2 - x1, y2 - y1)
    nx, ny = -(y2 - y1) / length * thickness / 2, (x2 - x1) / length * thickness / 2
    return ((x1 + nx, y1 + ny), (x2 + nx, y2 + ny), (x2 - nx, y2 - ny), (x1 - nx, y1 - ny))


def default_field() -> FieldPicture:
    """The default world's field (worlds/entonnoir.yaml: the U as the original bitmap's outlines), for when no world
    file can be read."""
    return FieldPicture(
        width=600.0,
        height=600.0,
        walls=(
            _box_corners(0, 0, 3, 600),
            _box_corners(594, 0, 600, 600),
            _box_corners(0, 0, 600, 4),
            _box_corners(0, 595, 600, 600),
            ((242, 288), (242, 289), (227, 289), (223, 285), (202, 257), (152, 190), (139, 172), (138, 170),
             (138, 163), (140, 161), (147, 161), (149, 163), (156, 172), (177, 200), (227, 267), (240, 285)),
            ((454, 160), (456, 162), (456, 169), (454, 173), (437, 199), (388, 272), (377, 288), (376, 289),
             (361, 289), (361, 288), (364, 283), (381, 257), (430, 184), (445, 162), (447, 160)),
            ((227, 289), (375, 289), (375, 290), (372, 296), (368, 301), (366, 303), (300, 303), (238, 302),
             (236, 301), (234, 299), (230, 294), (227, 290)),
        ),
        goal=(300.0, 480.0),
        goal_radius=30.0,
        start=(300.0, 40.0),
        name='entonnoir',
    )


def field_from_world(world) -> FieldPicture:
    """A FieldPicture of a ``navstrat_sim.world.World`` (each wall's outline: boxes, thick segments, polygons)."""
    walls = []
    outlines = world.outlines() if hasattr(world, 'outlines') else None
    for index, wall in enumerate(world.walls):
        if outlines is not None:
            walls.append(tuple((float(x), float(y)) for x, y in outlines[index]))
            continue
        if all(hasattr(wall, a) for a in ('xmin', 'ymin', 'xmax', 'ymax')):
            walls.append(_box_corners(wall.xmin, wall.ymin, wall.xmax, wall.ymax))
        elif all(hasattr(wall, a) for a in ('x1', 'y1', 'x2', 'y2', 'thickness')):
            walls.append(_segment_corners(wall.x1, wall.y1, wall.x2, wall.y2, wall.thickness))
        else:
            msg = f'world {getattr(world, "name", "")!r}: a wall of unknown shape ({wall!r})'
            raise PlotError(msg)
    return FieldPicture(
        width=float(world.width),
        height=float(world.height),
        walls=tuple(walls),
        goal=(float(world.goal[0]), float(world.goal[1])),
        goal_radius=float(world.goal_radius),
        start=(float(world.start[0]), float(world.start[1])),
        name=str(getattr(world, 'name', '')),
    )


def load_field(world: str | Path | None = None) -> FieldPicture:
    """The field of a world file (or name), read with ``navstrat_sim.world.load_world``.

    With ``world`` None: the default world, or :func:`default_field` when
    navstrat_sim is not importable or its default world cannot be read. A
    world that is named but cannot be loaded raises :class:`PlotError`.
    """
    try:
        from navstrat_sim.world import load_world  # noqa: PLC0415
    except ImportError as err:
        if world is None:
            return default_field()
        msg = f'cannot read world {world}: navstrat_sim is not importable ({err})'
        raise PlotError(msg) from err
    try:
        return field_from_world(load_world() if world is None else load_world(world))
    except Exception as err:  # WorldError, or a world module that differs from what is expected
        if world is None:
            return default_field()
        msg = f'cannot read world {world}: {err}'
        raise PlotError(msg) from err


# --------------------------------------------------------------------------- figures


def _figure(width: float, height: float, rows: int = 1, cols: int = 1, **subplot_kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    figure = Figure(figsize=(width, height), layout='constrained')
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, cols, squeeze=False, **subplot_kw)
    return figure, axes


def save_figure(figure, path: str | Path, dpi: int = 100) -> Path:
    """Writes the figure (format from the suffix, e.g. .png) and returns the path."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(path, dpi=dpi)
    except OSError as err:
        msg = f'cannot write {path}: {err.strerror or err}'
        raise PlotError(msg) from err
    return path


def plot_learning_curve(trials: Sequence[TrialRecord], title: str = ''):
    """Duration and bump count per trial (one marker per trial); timed-out trials crossed in red."""
    if not trials:
        msg = 'no trial to plot'
        raise PlotError(msg)
    figure, axes = _figure(8, 5.5, 2, 1, sharex=True)
    duration_axes, bump_axes = axes[:, 0]
    numbers = [t.trial for t in trials]
    durations = results.truncated_durations(t.duration for t in trials)
    duration_axes.plot(numbers, durations, 'o-', color='tab:blue', markersize=4, label='duration')
    timed_out = [(t.trial, d) for t, d in zip(trials, durations) if t.timed_out]
    if timed_out:
        duration_axes.plot(*zip(*timed_out), 'x', color='tab:red', markersize=9, label='timed out')
        duration_axes.legend(loc='upper right')
    duration_axes.set_ylabel('trial duration (s)')
    duration_axes.set_ylim(bottom=0)
    bump_axes.plot(numbers, [t.bumps for t in trials], 's-', color='tab:orange', markersize=4)
    bump_axes.set_ylabel('bumps into walls')
    bump_axes.set_xlabel('trial')
    bump_axes.set_ylim(bottom=0)
    for ax in (duration_axes, bump_axes):
        ax.grid(True, alpha=0.3)
    if title:
        figure.suptitle(title)
    return figure


def box_groups(trials: Sequence[TrialRecord]) -> list[tuple[str, list[TrialRecord]]]:
    """(label, trials) of the boxes: ``1 to 10``, ``<N-9> to <N>``, ``All``; only ``All`` for N <= 10."""
    blocks = {b.label: list(trials)[b.trials] for b in results.trial_blocks(len(trials))}
    ordered = [label for label in blocks if label != 'All'] + ['All']
    return [(label, blocks[label]) for label in ordered if label in blocks]


def _duration_and_bump_boxes(groups: Sequence[tuple[str, Sequence[TrialRecord]]], title: str, xlabel: str):
    """Two panels, durations (truncated as the CSVs) and bumps, one box per labelled group of trials."""
    figure, axes = _figure(3 + 1.6 * len(groups), 4.5, 1, 2)
    labels = [label for label, _ in groups]
    durations = [results.truncated_durations(t.duration for t in trials) for _, trials in groups]
    bumps = [[t.bumps for t in trials] for _, trials in groups]
    for ax, data, ylabel in ((axes[0, 0], durations, 'trial duration (s)'), (axes[0, 1], bumps, 'bumps into walls')):
        ax.boxplot(data, tick_labels=labels)
        ax.set_ylabel(ylabel)
        if xlabel:
            ax.set_xlabel(xlabel)
        ax.grid(True, axis='y', alpha=0.3)
        ax.tick_params(axis='x', labelrotation=20 if len(groups) > 3 else 0)
    if title:
        figure.suptitle(title)
    return figure


def plot_boxplots(trials: Sequence[TrialRecord], title: str = ''):
    """Boxplots of trial durations and bump counts: first 10 vs last 10 vs all trials."""
    if not trials:
        msg = 'no trial to plot'
        raise PlotError(msg)
    return _duration_and_bump_boxes(box_groups(trials), title, 'trials')


def plot_comparison(runs: Sequence[tuple[str, Sequence[TrialRecord]]], title: str = ''):
    """Side-by-side boxplots of durations and bumps, one box per labelled run (the alpha/beta/gamma studies)."""
    runs = [(label, list(trials)) for label, trials in runs if trials]
    if not runs:
        msg = 'no run with trials to compare'
        raise PlotError(msg)
    return _duration_and_bump_boxes(runs, title, '')


def draw_field(ax, field: FieldPicture) -> None:
    from matplotlib.patches import Circle, Polygon  # noqa: PLC0415

    for corners in field.walls:
        ax.add_patch(Polygon(corners, closed=True, facecolor='0.35', edgecolor='0.2', linewidth=0.5))
    ax.add_patch(Circle(field.goal, field.goal_radius, facecolor='gold', alpha=0.35, edgecolor='goldenrod'))
    ax.plot(*field.goal, '*', color='goldenrod', markersize=12, label='goal')
    ax.plot(*field.start, '^', color='tab:green', markersize=9, label='start')
    ax.set_xlim(0, field.width)
    ax.set_ylim(0, field.height)
    ax.set_aspect('equal')
    ax.set_xlabel('x')
    ax.set_ylabel('y')


def path_segments(trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Segments (n, 2, 2) between consecutive poses, without teleport jumps, and each one's strategy."""
    points = np.column_stack([trajectory.x, trajectory.y])
    if len(points) < 2:
        return np.zeros((0, 2, 2)), np.zeros(0, dtype=np.int8)
    segments = np.stack([points[:-1], points[1:]], axis=1)
    keep = np.hypot(*(points[1:] - points[:-1]).T) <= TELEPORT_JUMP
    return segments[keep], np.asarray(trajectory.strategy[:-1])[keep]


def _strategy_legend(ax, strategies: np.ndarray) -> None:
    from matplotlib.lines import Line2D  # noqa: PLC0415

    handles, labels = ax.get_legend_handles_labels()
    for strategy in (WALL_FOLLOWER, GUIDANCE, -1):
        if strategy in strategies or strategy != -1:
            handles.append(Line2D([], [], color=STRATEGY_COLOURS[strategy], linewidth=2.5))
            labels.append(STRATEGY_LABELS[strategy])
    ax.legend(handles, labels, loc='upper left', fontsize='small', framealpha=0.8)


def plot_trajectory(field: FieldPicture, trajectory, title: str = ''):
    """The path of one trial on the field, coloured by the active strategy (wall follower vs guidance)."""
    from matplotlib.collections import LineCollection  # noqa: PLC0415

    figure, axes = _figure(6.5, 6.5)
    ax = axes[0, 0]
    draw_field(ax, field)
    segments, strategies = path_segments(trajectory)
    colours = [STRATEGY_COLOURS.get(int(s), 'tab:gray') for s in strategies]
    ax.add_collection(LineCollection(segments, colors=colours, linewidths=2.0, label='_path'))
    if len(trajectory):
        ax.plot(trajectory.x[-1], trajectory.y[-1], 'o', color='black', markersize=5, label='end')
    _strategy_legend(ax, strategies)
    ax.set_title(title or f'trial {trajectory.trial}')
    return figure


def animate_trajectory(
    field: FieldPicture, trajectory, path: str | Path, *, title: str = '', fps: int = 12, max_frames: int = 90
) -> Path:
    """An animated GIF of the trial: the path grows, coloured by strategy, the robot drawn as a disc.

    The field is drawn once; each frame redraws only the path, the robot and
    the title on it (Agg blitting), and Pillow writes the frames.
    """
    from matplotlib.collections import LineCollection  # noqa: PLC0415
    from matplotlib.patches import Circle  # noqa: PLC0415
    from PIL import Image  # noqa: PLC0415

    if len(trajectory) < 2:
        msg = f'trial {trajectory.trial}: too few poses to animate'
        raise PlotError(msg)
    figure, axes = _figure(5, 5)
    figure.set_dpi(80)
    ax = axes[0, 0]
    draw_field(ax, field)
    segments, strategies = path_segments(trajectory)
    colours = [STRATEGY_COLOURS.get(int(s), 'tab:gray') for s in strategies]
    _strategy_legend(ax, strategies)
    base_title = title or f'trial {trajectory.trial}'
    ax.set_title(f'{base_title}  t = {trajectory.t[-1]:.1f} s')
    lines = LineCollection([], linewidths=2.0, animated=True)
    ax.add_collection(lines)
    robot = Circle((trajectory.x[0], trajectory.y[0]), 10, facecolor='white', edgecolor='black', animated=True)
    ax.add_patch(robot)
    ax.title.set_animated(True)
    canvas = figure.canvas
    canvas.draw()  # the layout, once, and the static background
    figure.set_layout_engine('none')
    background = canvas.copy_from_bbox(figure.bbox)

    keep = np.hypot(np.diff(trajectory.x), np.diff(trajectory.y)) <= TELEPORT_JUMP
    drawn = np.concatenate([[0], np.cumsum(keep)])  # segments drawn once the first k poses are shown
    frames = []
    for end in np.unique(np.linspace(1, len(trajectory), min(max_frames, len(trajectory))).astype(int)):
        canvas.restore_region(background)
        count = drawn[end - 1]
        lines.set_segments(segments[:count])
        lines.set_colors(colours[:count])
        robot.center = (trajectory.x[end - 1], trajectory.y[end - 1])
        ax.title.set_text(f'{base_title}  t = {trajectory.t[end - 1]:.1f} s')
        for artist in (lines, robot, ax.title):
            ax.draw_artist(artist)
        width, height = canvas.get_width_height()
        frame = Image.frombuffer('RGBA', (width, height), bytes(canvas.buffer_rgba()), 'raw', 'RGBA', 0, 1)
        frames.append(frame.convert('RGB'))
    # one palette for all frames (from the last, which shows every colour): much faster than one per frame
    palette = frames[-1].quantize(colors=64)
    frames = [frame.quantize(palette=palette, dither=Image.Dither.NONE) for frame in frames]
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        frames[0].save(
            path, format='GIF', save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0
        )
    except OSError as err:
        msg = f'cannot write {path}: {err.strerror or err}'
        raise PlotError(msg) from err
    return path


def summary_title(info, trials: Sequence[TrialRecord]) -> str:
    """A figure title naming the run: id, gating type, parameters, trial count."""
    return (
        f'{info.run_id}  {info.gating_type}  alpha={float(info.alpha)} beta={float(info.beta)} '
        f'gamma={float(info.gamma)}  ({len(trials)} trials)'
    )


__all__ = [
    'FieldPicture',
    'PlotError',
    'animate_trajectory',
    'box_groups',
    'default_field',
    'field_from_world',
    'load_field',
    'path_segments',
    'plot_boxplots',
    'plot_comparison',
    'plot_learning_curve',
    'plot_trajectory',
    'save_figure',
    'summary_title',
]
