"""What the analysis of a recorded run writes: the tutorial's CSVs, its learning curve, boxplots and trajectories.

:func:`write_run_analysis` writes, into one directory, the run's CSVs (byte-identical to the gating node's),
``<id>_LearningCurve_<gating>_<p>.png``, ``<id>_Boxplots_<gating>_<p>.png`` and
``<id>_Trajectory_<k>_<gating>_<p>.png`` (``.gif`` too on request) for the trials asked for. What could not be
drawn is returned as problems (one line each); everything else is still written.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from navigation_strategies.core.contract import WORLD_GOAL_RADIUS
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.bag_reader import BagAnalysisError, Problem, error_problem, warning_problem
from navigation_strategies.io.run_assembly import RunRecording

#: ``trajectories`` words: the first and the last trial, every trial, none.
DEFAULT_TRIALS, ALL_TRIALS, NO_TRIALS = 'default', 'all', 'none'


def trials_to_draw(run: RunRecording, request: Sequence[int] | str) -> list[int]:
    """The trial numbers a request means for this run (a list of numbers, or one of the words above)."""
    numbers = run.trial_numbers
    if request == NO_TRIALS or not numbers:
        return []
    if request == ALL_TRIALS:
        return numbers
    if request == DEFAULT_TRIALS:
        return list(dict.fromkeys([numbers[0], numbers[-1]]))
    return list(request)


def field_for(run: RunRecording, world: str | None, problems: list[Problem]):
    """The field to draw the run on: ``world`` if given (its problems raise), else the run's own, else the default."""
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    if world is not None:
        field = plots.load_field(world)  # the user's choice: its problems are errors
    else:
        field = None
        if run.info.world:
            try:
                field = plots.load_field(run.info.world)
            except plots.PlotError as err:
                problems.append(warning_problem(f'run {run.info.run_id}: {err}; drawing the default field'))
        if field is None:
            field = plots.load_field()
    if run.info_recorded and run.info.goal_radius != WORLD_GOAL_RADIUS:  # (old bags: unset, the world's)
        field = field.with_goal_radius(run.info.goal_radius)
    return field


def write_run_analysis(run: RunRecording, out_dir: str | Path, *, plots: bool = True,
                       trajectories: Sequence[int] | str = DEFAULT_TRIALS, world: str | None = None,
                       gif: bool = False) -> tuple[list[Path], list[Problem]]:
    """Writes the run's CSVs and (``plots``) pictures into ``out_dir``; returns what was written and the problems."""
    from navigation_strategies.analysis import plots as plotting  # noqa: PLC0415

    out_dir = Path(out_dir)
    problems: list[Problem] = []
    written = run.write_outputs(out_dir)
    if not plots or not run.trials:
        return written, problems

    def stem(kind: str) -> str:
        return results.output_name(run.info, kind, suffix='')

    title = plotting.summary_title(run.info, run.trials)
    written.append(plotting.save_figure(plotting.plot_learning_curve(run.trials, title),
                                        out_dir / f'{stem("LearningCurve")}.png'))
    written.append(plotting.save_figure(plotting.plot_boxplots(run.trials, title), out_dir / f'{stem("Boxplots")}.png'))
    wanted = trials_to_draw(run, trajectories)
    if not wanted:
        return written, problems
    try:
        field = field_for(run, world, problems)
    except plotting.PlotError as err:
        problems.append(error_problem(f'run {run.info.run_id}: no trajectory picture: {err}'))
        return written, problems
    for number in wanted:
        try:
            trajectory = run.trajectory(number)
        except BagAnalysisError as err:
            problems.append(error_problem(str(err)))
            continue
        if len(trajectory) == 0:
            problems.append(warning_problem(f'run {run.info.run_id}, trial {number}: no odometry recorded, '
                                            'no trajectory picture'))
            continue
        record = next((t for t in run.trials if t.trial == number), None)
        title = plotting.trajectory_title(run.info.run_id, record, trajectory)
        path = out_dir / f'{stem(f"Trajectory_{number}")}.png'
        written.append(plotting.save_figure(plotting.plot_trajectory(field, trajectory, title), path))
        if gif:
            try:
                written.append(plotting.animate_trajectory(field, trajectory, path.with_suffix('.gif'), title=title))
            except plotting.PlotError as err:
                problems.append(warning_problem(f'run {run.info.run_id}: {err}'))
    return written, problems
