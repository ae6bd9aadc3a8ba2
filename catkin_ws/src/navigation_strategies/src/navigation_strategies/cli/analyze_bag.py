"""``analyze_bag``: the tutorial's CSVs, plots and trajectory pictures from recorded bags; ``compare``: runs side by side.

Usage::

    analyze_bag BAG [BAG ...] [--out DIR] [--trajectories 1,96,101|all|none] [--gif] [--world WORLD] [--no-plots]
    analyze_bag compare RUN [RUN ...] [--labels L1,L2,...] [--out DIR] [--name NAME]
    compare_runs RUN [RUN ...] ...          (the same as ``analyze_bag compare``)

Also, without sourcing ROS: ``.venv/bin/python -m navigation_strategies.cli.analyze_bag ...``.

``analyze_bag`` reads the bags (one run or several, told apart by their
run_info; a run may span several bags, given in recording order) and
writes, per run, into DIR (default ``./analysis``): the tutorial's CSVs (docs/outputs.md)
(byte-identical to the gating node's), ``<id>_LearningCurve_<gating>_<p>.png``,
``<id>_Boxplots_<gating>_<p>.png`` and ``<id>_Trajectory_<k>_<gating>_<p>.png``
(and ``.gif`` with ``--gif``) for the requested trials (default: the first
and the last). It prints a summary per run on stdout.

``compare`` takes runs as bags (every run in them) or Trials CSVs, each
optionally labelled ``LABEL=PATH`` (or with ``--labels``), prints the table
of average duration and bumps per run, and writes ``<NAME>_Compare.csv``
and ``<NAME>_Compare.png`` (boxplots side by side) into DIR.

Exit status: 0 when everything was read and written (warnings, e.g. a bag
whose index was damaged but whose every record was read, are printed and
leave it 0); 1 when some input was bad (missing file, truncated bag,
unreadable records, no project topics, unknown trial, ...): whatever could
be analysed still is, and each problem is one line on stderr; 2 for a usage
error.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from navigation_strategies.io import results_csv as results
from navigation_strategies.io.bag_reader import BagAnalysisError, Problem
from navigation_strategies.io.run_assembly import RunRecording, analyse_bags
from navigation_strategies.io.results_csv import ResultsError
from navigation_strategies.core.contract import PINNED_STATES, VARIANTS, WORLD_GOAL_RADIUS
from navigation_strategies.core.records import TrialRecord

PROG = 'analyze_bag'
DEFAULT_OUT = Path('analysis')


class CliError(Exception):
    """A request the CLI cannot carry out (bad option value)."""


class _Reporter:
    """Progress on stdout, problems on stderr (one line each); remembers whether an error was reported."""

    def __init__(self, prog: str) -> None:
        self.prog = prog
        self.failed = False

    def say(self, text: str = '') -> None:
        print(text, flush=True)

    def problem(self, problem: Problem) -> None:
        if problem.severity == 'error':
            self.failed = True
        print(f'{self.prog}: {problem.severity}: {problem.message}', file=sys.stderr, flush=True)

    def error(self, message: str) -> None:
        self.problem(Problem('error', message))

    def warning(self, message: str) -> None:
        self.problem(Problem('warning', message))


# --------------------------------------------------------------------------- analyze_bag


def parse_trial_list(text: str | None) -> list[int] | str:
    """``1,96,101`` -> [1, 96, 101]; ``all``, ``none`` or None (default: first and last) as words."""
    if text is None:
        return 'default'
    text = text.strip().lower()
    if text in ('all', 'none'):
        return text
    numbers = []
    for part in text.split(','):
        part = part.strip()
        if re.fullmatch(r'\d+-\d+', part):
            first, last = (int(v) for v in part.split('-'))
            numbers.extend(range(first, last + 1))
        elif part.isdigit():
            numbers.append(int(part))
        elif part:
            msg = f'--trajectories: {part!r} is not a trial number (use e.g. 1,96,101, 1-5, all or none)'
            raise CliError(msg)
    return list(dict.fromkeys(numbers))


def _trial_list_type(text: str) -> list[int] | str:
    """argparse ``type=`` of ``--trajectories`` (its default, ``'default'``, is kept as the word)."""
    if text == 'default':
        return text
    try:
        return parse_trial_list(text)
    except CliError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix('--trajectories: ')) from None


def _trials_to_draw(run: RunRecording, request: list[int] | str) -> list[int]:
    numbers = run.trial_numbers
    if request == 'none' or not numbers:
        return []
    if request == 'all':
        return numbers
    if request == 'default':
        return list(dict.fromkeys([numbers[0], numbers[-1]]))
    return list(request)


def _output_stem(run: RunRecording, kind: str) -> str:
    return results.output_name(run.info, kind, suffix='')


def _field_for(run: RunRecording, world: str | None, reporter: _Reporter):
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    if world is not None:
        field = plots.load_field(world)  # the user's choice: its problems are errors
    else:
        field = None
        if run.info.world:
            try:
                field = plots.load_field(run.info.world)
            except plots.PlotError as err:
                reporter.warning(f'run {run.info.run_id}: {err}; drawing the default field')
        if field is None:
            field = plots.load_field()
    if run.info_recorded and run.info.goal_radius != WORLD_GOAL_RADIUS:  # (old bags: unset, the world's)
        field = field.with_goal_radius(run.info.goal_radius)
    return field


def _format_stats_line(label: str, duration: results.StatsRow, bumps: results.BumpStatsRow) -> str:
    d = f'{duration.median} [{duration.first_quartile}, {duration.third_quartile}]'
    b = f'{bumps.average:<14} {bumps.median} [{bumps.first_quartile}, {bumps.third_quartile}]'
    return f'    {label:<12} {d:<28} {b}'


def summarise(run: RunRecording) -> list[str]:
    """The summary lines of a run: trials, duration and bump statistics per block, the tutorial's Q-values."""
    info, trials = run.info, run.trials
    timed_out = sum(t.timed_out for t in trials)
    stalls = sum(t.stalls for t in trials)
    bags = ', '.join(str(b) for b in run.bags)
    lines = [
        f'run {info.run_id}: {info.gating_type} {info.params_tag} seed {info.seed}, '
        f'{len(trials)} trial(s) of {info.nb_trials} planned ({timed_out} timed out, {stalls} stall(s)) - {bags}'
    ]
    if trials:
        durations = {r.trials: r for r in results.duration_stats_rows([t.duration for t in trials])}
        bumps = {r.trials: r for r in results.bump_stats_rows([t.bumps for t in trials])}
        lines.append(f'    {"trials":<12} {"duration median [Q1, Q3] (s)":<28} bumps average  median [Q1, Q3]')
        order = [label for label in durations if label != 'All'] + ['All']
        lines.extend(_format_stats_line(label, durations[label], bumps[label]) for label in order)
    if info.gating_type == 'qlearning':
        lines.append(f'    Q-values (wall follower, guidance) after {run.q_update_count} update(s):')
        for state, wall, guidance in results.q_value_rows(run.q_values)[: len(PINNED_STATES)]:
            seen = '' if state in run.q_values else '  (never visited)'
            lines.append(f'      {state}: {float(wall):9.4f} {float(guidance):9.4f}{seen}')
    return lines


def _write_run(run: RunRecording, args, trajectories: list[int] | str, reporter: _Reporter) -> list[Path]:
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    out_dir = args.out
    written = run.write_outputs(out_dir)
    if args.no_plots or not run.trials:
        return written
    title = plots.summary_title(run.info, run.trials)
    written.append(
        plots.save_figure(plots.plot_learning_curve(run.trials, title), out_dir / f'{_output_stem(run, "LearningCurve")}.png')
    )
    written.append(
        plots.save_figure(plots.plot_boxplots(run.trials, title), out_dir / f'{_output_stem(run, "Boxplots")}.png')
    )
    wanted = _trials_to_draw(run, trajectories)
    if not wanted:
        return written
    try:
        field = _field_for(run, args.world, reporter)
    except plots.PlotError as err:
        reporter.error(f'run {run.info.run_id}: no trajectory picture: {err}')
        return written
    for number in wanted:
        try:
            trajectory = run.trajectory(number)
        except BagAnalysisError as err:
            reporter.error(str(err))
            continue
        if len(trajectory) == 0:
            reporter.warning(f'run {run.info.run_id}, trial {number}: no odometry recorded, no trajectory picture')
            continue
        record = next((t for t in run.trials if t.trial == number), None)
        title = plots.trajectory_title(run.info.run_id, record, trajectory)
        stem = _output_stem(run, f'Trajectory_{number}')
        written.append(plots.save_figure(plots.plot_trajectory(field, trajectory, title), out_dir / f'{stem}.png'))
        if args.gif:
            try:
                written.append(plots.animate_trajectory(field, trajectory, out_dir / f'{stem}.gif', title=title))
            except plots.PlotError as err:
                reporter.warning(f'run {run.info.run_id}: {err}')
    return written


def analyze_main(argv: Sequence[str], reporter: _Reporter) -> int:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description='The tutorial\'s CSVs (Trials, Stats, Bumps, Q-values), learning curve, boxplots and trajectory '
        'pictures from ROS1 bags of navstrat runs. `analyze_bag compare -h` for comparisons of runs.',
    )
    parser.add_argument('bags', nargs='+', type=Path, metavar='BAG', help='ROS1 bag(s), in recording order')
    parser.add_argument('--out', type=Path, default=DEFAULT_OUT, help='output directory (default: ./analysis)')
    parser.add_argument(
        '--trajectories', metavar='TRIALS', default='default', type=_trial_list_type,
        help='trials to draw: e.g. 1,96,101 or 1-5, all, none (default: the first and the last)',
    )
    parser.add_argument('--gif', action='store_true', help='also an animated GIF of each drawn trajectory')
    parser.add_argument('--world', default=None, help='world file (or name) for the field picture (default: the run\'s)')
    parser.add_argument('--no-plots', action='store_true', help='CSVs only')
    args = parser.parse_args(argv)
    trajectories = args.trajectories

    reporter.say(f'reading {len(args.bags)} bag(s)...')
    analysis = analyse_bags(args.bags)
    for problem in analysis.problems:
        reporter.problem(problem)
    if not analysis.runs:
        reporter.error('nothing to analyse')
        return 1
    for run in analysis.runs:
        reporter.say()
        for line in summarise(run):
            reporter.say(line)
        written = _write_run(run, args, trajectories, reporter)
        reporter.say(f'    wrote {len(written)} file(s) in {args.out}/: ' + ', '.join(p.name for p in written))
    return 1 if reporter.failed else 0


# --------------------------------------------------------------------------- compare


class LabelledRun(NamedTuple):
    """A run to compare: its label, its trials, and what it is (for default labels)."""

    label: str
    trials: list[TrialRecord]
    info: results.RunInfo | None
    from_csv_name: bool = False  # info from a Trials CSV's name: only id, gating type, alpha, beta, gamma


_TRIALS_CSV_NAME = re.compile(r'^(?P<id>.*)_Trials_(?P<gating>.+)_a_(?P<a>[^_]+)_b_(?P<b>[^_]+)_g_(?P<g>[^_]+)\.csv$')


def _info_from_csv_name(path: Path) -> results.RunInfo | None:
    match = _TRIALS_CSV_NAME.match(path.name)
    if not match:
        return None
    try:
        return results.RunInfo(
            match['id'], match['gating'], alpha=float(match['a']), beta=float(match['b']), gamma=float(match['g'])
        )
    except ValueError:
        return None


def _split_label(argument: str) -> tuple[str | None, Path]:
    if '=' in argument and not Path(argument).exists():
        label, path = argument.split('=', 1)
        return label, Path(path)
    return None, Path(argument)


def _load_compared(arguments: Sequence[str], labels: list[str] | None, reporter: _Reporter) -> list[LabelledRun]:
    runs: list[LabelledRun] = []
    for index, argument in enumerate(arguments):
        label, path = _split_label(argument)
        if labels is not None and index < len(labels):
            label = labels[index]
        if path.suffix == '.csv':
            try:
                trials = results.read_trials_csv(path)
            except ResultsError as err:
                reporter.error(str(err))
                continue
            runs.append(LabelledRun(label or '', trials, _info_from_csv_name(path), from_csv_name=True))
            continue
        analysis = analyse_bags([path])
        for problem in analysis.problems:
            reporter.problem(problem)
        for number, run in enumerate(analysis.runs, start=1):
            run_label = label if label and len(analysis.runs) == 1 else (f'{label} {number}' if label else '')
            runs.append(LabelledRun(run_label, run.trials, run.info))
    return _default_labels(runs)


#: The settings a default label may name, in the order they are named; then the run id.
LABEL_SETTINGS = ('gating_type', 'alpha', 'beta', 'gamma', 'seed', 'nb_trials', *VARIANTS, 'goal_radius',
                  'max_trial_duration', 'world')


def _setting_text(info: results.RunInfo, name: str) -> str:
    value = getattr(info, name)
    if name == 'gating_type':
        return str(value)
    if name == 'world':
        return f'world={Path(str(value)).stem}'
    return f'{name}={float(value) if name in ("alpha", "beta", "gamma") else value}'


def _default_labels(runs: list[LabelledRun]) -> list[LabelledRun]:
    """Unlabelled runs are named by the settings that differ between the runs (gating type, alpha, ..., seed,
    variants); when those do not tell them apart, by run id; every label is distinct (``#2`` ... if needed)."""
    infos = [r.info for r in runs if r.info is not None]
    known = LABEL_SETTINGS[:4] if any(r.from_csv_name for r in runs) else LABEL_SETTINGS
    differing = [name for name in known if len({getattr(i, name) for i in infos}) > 1]

    def label_of(info: results.RunInfo) -> str:
        return ' '.join(_setting_text(info, n) for n in differing) if differing else info.run_id

    by_settings = [label_of(r.info) if not r.label and r.info is not None else r.label for r in runs]
    ambiguous = {label for label in by_settings if label and by_settings.count(label) > 1}
    labelled, seen = [], set()
    for index, (run, label) in enumerate(zip(runs, by_settings), start=1):
        if not run.label and run.info is not None and label in ambiguous and run.info.run_id not in label:
            label = f'{label} {run.info.run_id}'.strip()
        label = label or f'run {index}'
        base, copy = label, 2
        while label in seen:
            label, copy = f'{base} #{copy}', copy + 1
        seen.add(label)
        labelled.append(run._replace(label=label))
    return labelled


def compare_main(argv: Sequence[str], reporter: _Reporter, prog: str = f'{PROG} compare') -> int:
    parser = argparse.ArgumentParser(
        prog=prog,
        description='Average duration and bumps per run, and boxplots side by side (the tutorial\'s alpha / beta / '
        'gamma studies). A RUN is a bag (each run in it) or a Trials CSV, optionally LABEL=PATH.',
    )
    parser.add_argument('runs', nargs='+', metavar='RUN', help='bag or Trials CSV, optionally LABEL=PATH')
    parser.add_argument('--labels', default=None, help='comma-separated labels, in the order of the runs')
    parser.add_argument('--out', type=Path, default=DEFAULT_OUT, help='output directory (default: ./analysis)')
    parser.add_argument('--name', default='comparison', help='output file prefix (default: comparison)')
    parser.add_argument('--no-plots', action='store_true', help='table and CSV only')
    args = parser.parse_args(argv)
    labels = [label.strip() for label in args.labels.split(',')] if args.labels else None
    if labels is not None and len(labels) != len(args.runs):
        what = ('the last run(s) get default labels' if len(labels) < len(args.runs)
                else f'the last {len(labels) - len(args.runs)} label(s) are not used')
        reporter.warning(f'--labels gives {len(labels)} label(s) for {len(args.runs)} run(s): {what}')

    runs = _load_compared(args.runs, labels, reporter)
    runs_with_trials = [r for r in runs if r.trials]
    for run in runs:
        if not run.trials:
            reporter.warning(f'{run.label}: no trial, left out')
    if not runs_with_trials:
        reporter.error('nothing to compare')
        return 1
    rows = [('Run', 'Trials', 'Average duration', 'Average number of bumps')]
    for run in runs_with_trials:
        duration, bumps = results.average_duration_and_bumps(run.trials)
        rows.append((run.label, str(len(run.trials)), duration, bumps))
    width = max(len(r[0]) for r in rows)
    for row in rows:
        reporter.say(f'{row[0]:<{width}}  {row[1]:>6}  {row[2]:>16}  {row[3]:>23}')
    import csv  # noqa: PLC0415

    args.out.mkdir(parents=True, exist_ok=True)
    table = args.out / f'{args.name}_Compare.csv'
    with table.open('w', newline='') as f:
        csv.writer(f).writerows(rows)
    written = [table]
    if not args.no_plots:
        from navigation_strategies.analysis import plots  # noqa: PLC0415

        figure = plots.plot_comparison([(r.label, r.trials) for r in runs_with_trials], args.name)
        written.append(plots.save_figure(figure, args.out / f'{args.name}_Compare.png'))
    reporter.say(f'wrote {", ".join(str(p) for p in written)}')
    return 1 if reporter.failed else 0


# --------------------------------------------------------------------------- entry points


def _run(function, argv: Sequence[str], prog: str) -> int:
    reporter = _Reporter(prog)
    try:
        return function(argv, reporter)
    except SystemExit as exit_:  # argparse: usage errors (2) and --help (0)
        return int(exit_.code or 0)
    except KeyboardInterrupt:
        print(f'{prog}: interrupted', file=sys.stderr)
        return 130
    except (BagAnalysisError, ResultsError, CliError, OSError) as err:
        detail = f'{err.strerror}: {err.filename}' if isinstance(err, OSError) and err.strerror else str(err)
        print(f'{prog}: error: {detail}', file=sys.stderr)
        return 1
    except Exception as err:  # never a traceback for the user; NAVSTRAT_DEBUG=1 shows it
        if os.environ.get('NAVSTRAT_DEBUG'):
            raise
        name = type(err).__name__
        print(f'{prog}: error: {name}: {err} (internal error; NAVSTRAT_DEBUG=1 shows the traceback)', file=sys.stderr)
        return 1


def main(argv: Sequence[str] | None = None) -> int:
    """``analyze_bag BAG ...`` or ``analyze_bag compare RUN ...``; exits with the status unless argv is given."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] == 'compare':
        status = _run(compare_main, args[1:], f'{PROG} compare')
    else:
        status = _run(analyze_main, args, PROG)
    if argv is None:
        sys.exit(status)
    return status


def main_compare(argv: Sequence[str] | None = None) -> int:
    """``compare_runs RUN ...`` (the same as ``analyze_bag compare``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    status = _run(lambda a, r: compare_main(a, r, 'compare_runs'), args, 'compare_runs')
    if argv is None:
        sys.exit(status)
    return status


if __name__ == '__main__':
    main()
