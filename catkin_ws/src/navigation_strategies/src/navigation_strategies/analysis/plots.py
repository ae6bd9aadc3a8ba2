"""Plots of runs: learning curve, boxplots, trajectories on the field, comparisons; animated GIFs.

Every ``plot_*`` function returns a ``matplotlib.figure.Figure`` drawn on an
Agg canvas (no pyplot, no global state, no display needed), for the caller
to inspect or to :func:`save_figure`; each ``draw_*`` function draws onto an
Axes the caller gives (a notebook's, a figure of several panels), and the
``plot_*`` figures are made of them. matplotlib is imported inside the
functions only, so importing this module costs nothing.

Statistics shown are those of the CSVs (docs/outputs.md) (see :mod:`results`): durations are
truncated as in the CSVs; boxes are the trials ``1 to 10``, ``<N-9> to <N>``
and ``All`` (only ``All`` when there are 10 trials or fewer).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navstrat_sim.contract import ROBOT_RADIUS
from navigation_strategies.analysis.scene import (
    GOAL_COLOUR,
    GOAL_EDGE_COLOUR,
    START_COLOUR,
    WALL_COLOUR,
    FieldScene,
    field_scene,
    strategy_name,
)
from navigation_strategies.core.contract import GUIDANCE, NO_STRATEGY, STRATEGY_COLOURS, TELEPORT_JUMP, WALL_FOLLOWER
from navigation_strategies.core.records import TrialRecord
from navigation_strategies.io import results_csv as results

STRATEGY_LABELS = {strategy: strategy_name(strategy) for strategy in (WALL_FOLLOWER, GUIDANCE, NO_STRATEGY)}

#: The field a picture shows: the world's walls (their outlines), goal with its radius, start.
FieldPicture = FieldScene


HEADING_LENGTH = 1.8 * ROBOT_RADIUS  # the robot's heading line in the GIF
#: Box labels longer than this are wrapped onto several lines.
LABEL_WIDTH = 18


class PlotError(Exception):
    """A plot that cannot be made (bad world file, nothing to plot, writing failed)."""


# --------------------------------------------------------------------------- field


def field_from_world(world) -> FieldPicture:
    """The field picture of a ``navstrat_sim.world.World`` (every kind of wall, by its outline)."""
    return field_scene(world)


def load_field(world: str | Path | None = None) -> FieldPicture:
    """The field of a world file (or name), read with ``navstrat_sim.world.load_world``; None: the default world.

    A world that cannot be loaded raises :class:`PlotError`.
    """
    from navstrat_sim.world import DEFAULT_WORLD, WorldError, load_world  # noqa: PLC0415

    try:
        loaded = load_world(world)
    except WorldError as err:
        msg = f'cannot read world {world or DEFAULT_WORLD}: {err}'
        raise PlotError(msg) from err
    return field_from_world(loaded)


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


#: What a learning curve or a box shows: the trials' durations (truncated as the CSVs) or their bump counts.
QUANTITIES = ('duration', 'bumps')
_AXIS_LABELS = {'duration': 'trial duration (s)', 'bumps': 'bumps into walls'}


def _quantity(quantity: str) -> str:
    if quantity not in QUANTITIES:
        msg = f'unknown quantity {quantity!r} (one of {", ".join(QUANTITIES)})'
        raise PlotError(msg)
    return quantity


def _values(trials: Sequence[TrialRecord], quantity: str) -> list[float]:
    if _quantity(quantity) == 'duration':
        return results.truncated_durations(t.duration for t in trials)
    return [t.bumps for t in trials]


def draw_learning_curve(ax, trials: Sequence[TrialRecord], quantity: str = 'duration', *, label: str | None = None,
                        **style) -> None:
    """One marker per trial on ``ax``: its duration (timed-out trials crossed in red) or its bump count.

    ``label`` and ``style`` (matplotlib line properties) let several runs share one axes.
    """
    if not trials:
        msg = 'no trial to plot'
        raise PlotError(msg)
    numbers = [t.trial for t in trials]
    values = _values(trials, quantity)
    duration = quantity == 'duration'
    style = {'color': 'tab:blue' if duration else 'tab:orange', 'markersize': 4, **style}
    ax.plot(numbers, values, 'o-' if duration else 's-', label=label or quantity, **style)
    timed_out = [(t.trial, d) for t, d in zip(trials, values) if t.timed_out] if duration else []
    if timed_out:
        ax.plot(*zip(*timed_out), 'x', color='tab:red', markersize=9, label='timed out')
    if timed_out or label:
        ax.legend(loc='upper right')
    ax.set_ylabel(_AXIS_LABELS[quantity])
    ax.set_xlabel('trial')
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)


def plot_learning_curve(trials: Sequence[TrialRecord], title: str = ''):
    """Duration and bump count per trial (one marker per trial); timed-out trials crossed in red."""
    if not trials:
        msg = 'no trial to plot'
        raise PlotError(msg)
    figure, axes = _figure(8, 5.5, 2, 1, sharex=True)
    duration_axes, bump_axes = axes[:, 0]
    draw_learning_curve(duration_axes, trials, 'duration')
    draw_learning_curve(bump_axes, trials, 'bumps')
    duration_axes.set_xlabel('')
    if title:
        figure.suptitle(title)
    return figure


def box_groups(trials: Sequence[TrialRecord]) -> list[tuple[str, list[TrialRecord]]]:
    """(label, trials) of the boxes: ``1 to 10``, ``<N-9> to <N>``, ``All``; only ``All`` for N <= 10."""
    blocks = {b.label: list(trials)[b.trials] for b in results.trial_blocks(len(trials))}
    ordered = [label for label in blocks if label != 'All'] + ['All']
    return [(label, blocks[label]) for label in ordered if label in blocks]


def wrapped_label(label: str, width: int = LABEL_WIDTH) -> str:
    """A box label on lines of at most ``width`` characters (words kept whole where they fit)."""
    return '\n'.join(textwrap.wrap(label, width, break_on_hyphens=False)) or label


def _duration_and_bump_boxes(groups: Sequence[tuple[str, Sequence[TrialRecord]]], title: str, xlabel: str):
    """Two panels, durations (truncated as the CSVs) and bumps, one box per labelled group of trials.

    Long labels are wrapped and, with many boxes, turned; the figure widens with the boxes and their labels
    (never narrower than a readable two-panel figure, even for one box).
    """
    longest = max(len(line) for label, _ in groups for line in wrapped_label(label).splitlines())
    turned = len(groups) > 4 or (len(groups) > 2 and longest > 10)
    per_box = 0.6 + (0.05 if turned else 0.085) * max(longest, 8)
    figure, axes = _figure(max(7.0, 2.0 + 2 * per_box * len(groups)), 4.5 + (0.04 * longest if turned else 0), 1, 2)
    for ax, quantity in zip(axes[0], QUANTITIES):
        draw_boxes(ax, groups, quantity, xlabel=xlabel, turned=turned)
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


def draw_boxes(ax, groups: Sequence[tuple[str, Sequence[TrialRecord]]], quantity: str = 'duration', *,
               xlabel: str = '', turned: bool = False) -> None:
    """One box per labelled group of trials on ``ax`` (durations truncated as the CSVs, or bumps); ``turned``
    slants the labels (many or long ones)."""
    ax.boxplot([_values(trials, quantity) for _, trials in groups],
               tick_labels=[wrapped_label(label) for label, _ in groups])
    ax.set_ylabel(_AXIS_LABELS[quantity])
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.grid(True, axis='y', alpha=0.3)
    if turned:
        ax.tick_params(axis='x', labelrotation=30)
        for tick in ax.get_xticklabels():
            tick.set_horizontalalignment('right')
            tick.set_rotation_mode('anchor')


def draw_field(ax, field: FieldPicture) -> None:
    from matplotlib.patches import Circle, Polygon  # noqa: PLC0415

    for wall in field.walls:
        ax.add_patch(Polygon(wall.outline, closed=True, facecolor=WALL_COLOUR.hex(), edgecolor='0.2', linewidth=0.5))
    ax.add_patch(Circle(field.goal, field.goal_radius, facecolor=GOAL_COLOUR.hex(), alpha=GOAL_COLOUR.a,
                        edgecolor=GOAL_EDGE_COLOUR.hex()))
    ax.plot(*field.goal, '*', color=GOAL_EDGE_COLOUR.hex(), markersize=12, label='goal')
    ax.plot(*field.start, '^', color=START_COLOUR.hex(), markersize=9, label='start')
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
    """The legend beside the field (never over the path): goal, start, end and the strategies' colours."""
    from matplotlib.lines import Line2D  # noqa: PLC0415

    handles, labels = ax.get_legend_handles_labels()
    for strategy in (WALL_FOLLOWER, GUIDANCE, NO_STRATEGY):
        if strategy in strategies or strategy != NO_STRATEGY:
            handles.append(Line2D([], [], color=STRATEGY_COLOURS[strategy], linewidth=2.5))
            labels.append(STRATEGY_LABELS[strategy])
    ax.legend(handles, labels, loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize='small')


def trajectory_title(run_id: str, record: TrialRecord | None, trajectory) -> str:
    """``<run> trial 7: 42.1 s, 3 bumps`` (``, timed out`` when it did); the recorded time without a Trial."""
    if record is None:
        duration = trajectory.t[-1] if len(trajectory) else 0.0
        return f'{run_id} trial {trajectory.trial}: {duration:.1f} s (not finished)'
    bumps = f'{record.bumps} bump{"" if record.bumps == 1 else "s"}'
    ending = ', timed out' if record.timed_out else ''
    return f'{run_id} trial {record.trial}: {record.duration:.1f} s, {bumps}{ending}'


def plot_trajectory(field: FieldPicture, trajectory, title: str = ''):
    """The path of one trial on the field, coloured by the active strategy (wall follower vs guidance)."""
    figure, axes = _figure(8.5, 6.5)
    draw_trajectory(axes[0, 0], field, trajectory, title)
    return figure


def draw_trajectory(ax, field: FieldPicture, trajectory, title: str = '') -> None:
    """The field and one trial's path on ``ax``, coloured by the active strategy, the legend beside the field."""
    from matplotlib.collections import LineCollection  # noqa: PLC0415

    draw_field(ax, field)
    segments, strategies = path_segments(trajectory)
    colours = [STRATEGY_COLOURS.get(int(s), STRATEGY_COLOURS[NO_STRATEGY]) for s in strategies]
    ax.add_collection(LineCollection(segments, colors=colours, linewidths=2.0, label='_path'))
    if len(trajectory):
        ax.plot(trajectory.x[-1], trajectory.y[-1], 'o', color='black', markersize=5, label='end')
    _strategy_legend(ax, strategies)
    ax.set_title(title or f'trial {trajectory.trial}')


def animate_trajectory(
    field: FieldPicture, trajectory, path: str | Path, *, title: str = '', fps: int = 12, max_frames: int = 90
) -> Path:
    """An animated GIF of the trial: the path grows, coloured by strategy, the robot drawn as a disc with its heading.

    The field is drawn once; each frame redraws only the path, the robot and
    the title on it (Agg blitting), and Pillow writes the frames.
    """
    from matplotlib.collections import LineCollection  # noqa: PLC0415
    from matplotlib.patches import Circle  # noqa: PLC0415
    from PIL import Image  # noqa: PLC0415

    if len(trajectory) < 2:
        msg = f'trial {trajectory.trial}: too few poses to animate'
        raise PlotError(msg)
    figure, axes = _figure(6.5, 5)
    figure.set_dpi(80)
    ax = axes[0, 0]
    draw_field(ax, field)
    segments, strategies = path_segments(trajectory)
    colours = [STRATEGY_COLOURS.get(int(s), STRATEGY_COLOURS[NO_STRATEGY]) for s in strategies]
    _strategy_legend(ax, strategies)
    base_title = title or f'trial {trajectory.trial}'
    ax.set_title(f'{base_title}  t = {trajectory.t[-1]:.1f} s')
    lines = LineCollection([], linewidths=2.0, animated=True)
    ax.add_collection(lines)
    robot = Circle((trajectory.x[0], trajectory.y[0]), ROBOT_RADIUS, facecolor='white', edgecolor='black',
                   animated=True)
    ax.add_patch(robot)
    (heading,) = ax.plot([], [], '-', color='black', linewidth=1.5, animated=True)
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
        x, y, theta = trajectory.x[end - 1], trajectory.y[end - 1], trajectory.theta[end - 1]
        robot.center = (x, y)
        heading.set_data([x, x + HEADING_LENGTH * np.cos(theta)], [y, y + HEADING_LENGTH * np.sin(theta)])
        ax.title.set_text(f'{base_title}  t = {trajectory.t[end - 1]:.1f} s')
        for artist in (lines, robot, heading, ax.title):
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
    'draw_boxes',
    'draw_field',
    'draw_learning_curve',
    'draw_trajectory',
    'field_from_world',
    'load_field',
    'path_segments',
    'plot_boxplots',
    'plot_comparison',
    'plot_learning_curve',
    'plot_trajectory',
    'save_figure',
    'summary_title',
    'trajectory_title',
]
