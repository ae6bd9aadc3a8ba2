"""Plots: the figure objects show what they should (boxes, one point per trial, path coloured by strategy)."""

from __future__ import annotations

import numpy as np
import pytest

from navigation_strategies.analysis import plots
from navstrat_sim.world import load_world
from navigation_strategies.io.run_assembly import Trajectory
from navigation_strategies.core.contract import GUIDANCE, WALL_FOLLOWER
from navigation_strategies.core.records import TrialRecord


def make_trials(n: int, timed_out=()) -> list[TrialRecord]:
    return [TrialRecord(i, 30.0 + (i * 7) % 50 + 0.004, i % 5, timed_out=i in timed_out) for i in range(1, n + 1)]


def make_trajectory(strategies: list[int], jump_at: int | None = None) -> Trajectory:
    n = len(strategies)
    x = 300.0 + np.arange(n, dtype=float)
    y = 40.0 + 2.0 * np.arange(n, dtype=float)
    if jump_at is not None:
        x[jump_at:] += 200.0
    return Trajectory(
        trial=3, t=np.arange(n) / 30.0, x=x, y=y, theta=np.zeros(n), strategy=np.asarray(strategies, dtype=np.int8)
    )


def box_count(ax) -> int:
    return len([label.get_text() for label in ax.get_xticklabels()])


def test_learning_curve_has_one_point_per_trial():
    trials = make_trials(23, timed_out={4, 9})
    figure = plots.plot_learning_curve(trials, 'run')
    duration_ax, bump_ax = figure.axes
    duration_line, timeout_markers = duration_ax.get_lines()
    assert list(duration_line.get_xdata()) == list(range(1, 24))
    assert list(duration_line.get_ydata()) == [float(f'{t.duration:.2f}'.rstrip('0').rstrip('.')) for t in trials]
    assert list(timeout_markers.get_xdata()) == [4, 9]
    (bump_line,) = bump_ax.get_lines()
    assert list(bump_line.get_xdata()) == list(range(1, 24))
    assert list(bump_line.get_ydata()) == [t.bumps for t in trials]
    assert figure.get_suptitle() == 'run'


def test_boxplots_first_10_last_10_all():
    figure = plots.plot_boxplots(make_trials(30))
    duration_ax, bump_ax = figure.axes
    for ax in (duration_ax, bump_ax):
        assert [label.get_text() for label in ax.get_xticklabels()] == ['1 to 10', '21 to 30', 'All']
    # the median lines drawn (matplotlib colours them C1) are those of the trial blocks, truncated durations
    trials = make_trials(30)
    durations = [float(f'{t.duration:.2f}') for t in trials]
    for ax, values in ((duration_ax, durations), (bump_ax, [t.bumps for t in trials])):
        medians = [line.get_ydata()[0] for line in ax.get_lines() if line.get_color() == 'C1']
        assert medians == [np.median(values[:10]), np.median(values[-10:]), np.median(values)]


def test_boxplots_with_10_trials_or_fewer_have_one_box():
    for n in (1, 10):
        figure = plots.plot_boxplots(make_trials(n))
        assert [box_count(ax) for ax in figure.axes] == [1, 1]
        assert figure.axes[0].get_xticklabels()[0].get_text() == 'All'


def test_box_groups_overlap_for_11_to_19_trials():
    groups = plots.box_groups(make_trials(12))
    assert [(label, [t.trial for t in trials][:1]) for label, trials in groups] == [
        ('1 to 10', [1]), ('3 to 12', [3]), ('All', [1]),
    ]


def test_comparison_has_one_box_per_run():
    runs = [('alpha=0.4', make_trials(30)), ('alpha=0.6', make_trials(30)), ('alpha=0.8', make_trials(12))]
    figure = plots.plot_comparison(runs, 'alpha')
    assert [[label.get_text() for label in ax.get_xticklabels()] for ax in figure.axes] == [
        ['alpha=0.4', 'alpha=0.6', 'alpha=0.8']
    ] * 2


def test_nothing_to_plot_is_a_plot_error():
    with pytest.raises(plots.PlotError):
        plots.plot_learning_curve([])
    with pytest.raises(plots.PlotError):
        plots.plot_boxplots([])
    with pytest.raises(plots.PlotError):
        plots.plot_comparison([('empty', [])])


def test_trajectory_on_the_field_coloured_by_strategy():
    from matplotlib.collections import LineCollection
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Circle, Polygon

    field = plots.load_field()
    strategies = [GUIDANCE] * 5 + [WALL_FOLLOWER] * 4 + [GUIDANCE] * 3
    figure = plots.plot_trajectory(field, make_trajectory(strategies, jump_at=10), 'trial 3')
    (ax,) = figure.axes
    walls = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(walls) == len(load_world().walls)
    (goal,) = [p for p in ax.patches if isinstance(p, Circle)]
    assert goal.center == (300.0, 480.0) and goal.radius == 30.0
    (path,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    segments = path.get_segments()
    assert len(segments) == len(strategies) - 1 - 1  # no segment across the jump
    colours = [tuple(c) for c in path.get_colors()]
    expected = [plots.STRATEGY_COLOURS[s] for i, s in enumerate(strategies[:-1]) if i != 9]
    assert colours == [to_rgba(c) for c in expected]
    legend = [text.get_text() for text in ax.get_legend().get_texts()]
    assert {'goal', 'start', 'wall follower', 'guidance'} <= set(legend)
    assert 'no choice yet' not in legend
    assert ax.get_xlim() == (0.0, 600.0) and ax.get_ylim() == (0.0, 600.0)
    assert ax.get_title() == 'trial 3'


def test_trajectory_before_any_choice_is_grey_and_in_the_legend():
    figure = plots.plot_trajectory(plots.load_field(), make_trajectory([-1, -1, GUIDANCE, GUIDANCE]))
    legend = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    assert 'no choice yet' in legend


def test_the_field_picture_is_the_worlds_walls_by_their_outlines(tmp_path):
    world = tmp_path / 'w.yaml'
    world.write_text('field: {width: 400, height: 300}\n'
                     'walls: [{box: [0, 0, 10, 300]}, {segment: [100, 100, 200, 100], thickness: 10}]\n'
                     'goal: {x: 350, y: 250, radius: 25}\nstart: {x: 50, y: 50}\n')
    field = plots.load_field(world)
    assert (field.width, field.height, field.goal, field.goal_radius, field.start) == (
        400.0, 300.0, (350.0, 250.0), 25.0, (50.0, 50.0))
    box, segment = (sorted(w.outline) for w in field.walls)
    assert np.allclose(box, [(0, 0), (0, 300), (10, 0), (10, 300)])
    assert np.allclose(segment, [(100, 95), (100, 105), (200, 95), (200, 105)])
    figure = plots.plot_trajectory(field, make_trajectory([GUIDANCE] * 3))
    assert figure.axes[0].get_xlim() == (0.0, 400.0)


def test_the_legend_is_beside_the_field_not_over_the_path():
    figure = plots.plot_trajectory(plots.load_field(), make_trajectory([GUIDANCE] * 5 + [WALL_FOLLOWER] * 5))
    figure.canvas.draw()
    (ax,) = figure.axes
    legend_box = ax.get_legend().get_window_extent()
    assert legend_box.x0 >= ax.get_window_extent().x1  # right of the field
    assert legend_box.x1 <= figure.bbox.x1 + 1  # and inside the picture


def test_trajectory_titles_say_time_bumps_and_timed_out():
    trajectory = make_trajectory([GUIDANCE] * 4)
    assert plots.trajectory_title('r1', TrialRecord(3, 600.0, 12, timed_out=True), trajectory) == \
        'r1 trial 3: 600.0 s, 12 bumps, timed out'
    assert plots.trajectory_title('r1', TrialRecord(3, 42.06, 1), trajectory) == 'r1 trial 3: 42.1 s, 1 bump'
    assert plots.trajectory_title('r1', None, trajectory) == 'r1 trial 3: 0.1 s (not finished)'


def test_the_gif_draws_the_heading(tmp_path):
    from PIL import Image

    def last_frame(theta: float) -> np.ndarray:
        trajectory = make_trajectory([GUIDANCE] * 4)
        trajectory.theta[:] = theta
        gif = plots.animate_trajectory(plots.load_field(), trajectory, tmp_path / f'{theta}.gif', max_frames=2)
        with Image.open(gif) as image:
            image.seek(image.n_frames - 1)
            return np.asarray(image.convert('L'), dtype=int)

    # the same path, heading east vs west: only the heading line differs
    assert (np.abs(last_frame(0.0) - last_frame(np.pi)) > 60).sum() > 10


def test_comparison_labels_are_wrapped_and_one_run_keeps_a_readable_figure():
    long = 'qlearning alpha=0.4 beta=8.0 gamma=0.9 seed=12'
    figure = plots.plot_comparison([(long, make_trials(12))], 'one')
    assert figure.get_figwidth() >= 7.0
    (label,) = figure.axes[0].get_xticklabels()
    assert label.get_text() == plots.wrapped_label(long) and max(map(len, label.get_text().splitlines())) <= 18
    many = plots.plot_comparison([(f'{long} {i}', make_trials(12)) for i in range(6)], 'many')
    many.canvas.draw()
    assert many.axes[0].get_xticklabels()[0].get_rotation() == 30
    boxes = [t.get_window_extent() for t in many.axes[0].get_xticklabels()]
    assert all(a.x1 <= b.x1 for a, b in zip(boxes, boxes[1:]))  # in order, inside the figure
    assert many.get_figwidth() > figure.get_figwidth()


def test_unreadable_world_is_a_plot_error(tmp_path):
    pytest.importorskip('navstrat_sim.world')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('field: [1, 2]\n')
    with pytest.raises(plots.PlotError, match='cannot read world'):
        plots.load_field(bad)
    assert plots.load_field().with_goal_radius(50).goal_radius == 50.0


def test_a_bug_in_the_world_loader_is_not_a_plot_error(monkeypatch):
    import navstrat_sim.world

    def broken(world=None):
        raise TypeError('a bug')

    monkeypatch.setattr(navstrat_sim.world, 'load_world', broken)
    with pytest.raises(TypeError, match='a bug'):
        plots.load_field('entonnoir')


def test_figures_are_saved_and_animated_gif_has_frames(tmp_path):
    from PIL import Image

    trajectory = make_trajectory([GUIDANCE] * 20 + [WALL_FOLLOWER] * 20)
    png = plots.save_figure(plots.plot_trajectory(plots.load_field(), trajectory), tmp_path / 'sub' / 't.png')
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    gif = plots.animate_trajectory(plots.load_field(), trajectory, tmp_path / 't.gif', max_frames=8)
    with Image.open(gif) as image:
        assert image.format == 'GIF'
        assert image.n_frames == 8


def test_a_single_pose_cannot_be_animated(tmp_path):
    with pytest.raises(plots.PlotError, match='too few poses'):
        plots.animate_trajectory(plots.load_field(), make_trajectory([GUIDANCE]), tmp_path / 'one.gif')
