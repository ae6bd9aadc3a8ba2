"""Runs side by side, as the tutorial's alpha / beta / gamma studies compare them: loading, labelling, the table.

A run to compare comes from a bag (each run in it) or a Trials CSV (its name gives the run id, gating type and
alpha / beta / gamma: :func:`~navigation_strategies.io.results_csv.run_info_from_name`), optionally labelled
``LABEL=PATH``. Unlabelled runs are named by the settings that differ between them (:func:`default_labels`).
:func:`write_comparison` writes ``<name>_Compare.csv`` (average duration and bumps per run) and, on request,
``<name>_Compare.png`` (boxplots side by side). Problems (a missing file, a bad bag) are returned, not raised.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from navigation_strategies.core.contract import VARIANTS
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.bag_reader import Problem, error_problem
from navigation_strategies.io.run_assembly import analyse_bags

#: The header of the comparison table (its CSV and its printed form).
COMPARE_HEADER = ('Run', 'Trials', 'Average duration', 'Average number of bumps')
#: The settings a default label may name, in the order they are named; then the run id.
LABEL_SETTINGS = ('gating_type', 'alpha', 'beta', 'gamma', 'seed', 'nb_trials', *VARIANTS, 'goal_radius',
                  'max_trial_duration', 'world')
#: What a Trials CSV's name tells of its run (the others are unknown, so never named in a label).
NAMED_SETTINGS = LABEL_SETTINGS[:4]


class LabelledRun(NamedTuple):
    """A run to compare: its label, its trials, and what it is (for default labels)."""

    label: str
    trials: list[TrialRecord]
    info: RunInfo | None
    from_csv_name: bool = False  # info from a Trials CSV's name: only id, gating type, alpha, beta, gamma


def split_label(argument: str) -> tuple[str | None, Path]:
    """``LABEL=PATH`` -> (LABEL, PATH); a plain path (even one holding ``=``, if it exists) -> (None, PATH)."""
    if '=' in argument and not Path(argument).exists():
        label, path = argument.split('=', 1)
        return label, Path(path)
    return None, Path(argument)


def load_runs(arguments: Sequence[str], labels: Sequence[str] | None = None) -> tuple[list[LabelledRun], list[Problem]]:
    """The runs of bags and Trials CSVs (``[LABEL=]PATH``; ``labels`` override in order), labelled, and the problems."""
    runs: list[LabelledRun] = []
    problems: list[Problem] = []
    for index, argument in enumerate(arguments):
        label, path = split_label(str(argument))
        if labels is not None and index < len(labels):
            label = labels[index]
        if path.suffix == '.csv':
            try:
                trials = results.read_trials_csv(path)
            except results.ResultsError as err:
                problems.append(error_problem(str(err)))
                continue
            runs.append(LabelledRun(label or '', trials, results.run_info_from_name(path), from_csv_name=True))
            continue
        analysis = analyse_bags([path])
        problems.extend(analysis.problems)
        for number, run in enumerate(analysis.runs, start=1):
            run_label = label if label and len(analysis.runs) == 1 else (f'{label} {number}' if label else '')
            runs.append(LabelledRun(run_label, run.trials, run.info))
    return default_labels(runs), problems


def _setting_text(info: RunInfo, name: str) -> str:
    value = getattr(info, name)
    if name == 'gating_type':
        return str(value)
    if name == 'world':
        return f'world={Path(str(value)).stem}'
    return f'{name}={float(value) if name in ("alpha", "beta", "gamma") else value}'


def default_labels(runs: Sequence[LabelledRun]) -> list[LabelledRun]:
    """Unlabelled runs are named by the settings that differ between the runs (gating type, alpha, ..., seed,
    variants); when those do not tell them apart, by run id; every label is distinct (``#2`` ... if needed)."""
    infos = [r.info for r in runs if r.info is not None]
    known = NAMED_SETTINGS if any(r.from_csv_name for r in runs) else LABEL_SETTINGS
    differing = [name for name in known if len({getattr(i, name) for i in infos}) > 1]

    def label_of(info: RunInfo) -> str:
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


def comparison_rows(runs: Sequence[LabelledRun]) -> list[tuple[str, str, str, str]]:
    """The comparison table, header first: per run with trials, its label, trial count, average duration and bumps."""
    rows = [COMPARE_HEADER]
    for run in runs:
        if run.trials:
            duration, bumps = results.average_duration_and_bumps(run.trials)
            rows.append((run.label, str(len(run.trials)), duration, bumps))
    return rows


def table_lines(rows: Sequence[Sequence[str]]) -> list[str]:
    """The table as aligned text lines (the label column as wide as its longest label)."""
    width = max(len(r[0]) for r in rows)
    return [f'{row[0]:<{width}}  {row[1]:>6}  {row[2]:>16}  {row[3]:>23}' for row in rows]


def write_comparison(out_dir: str | Path, name: str, runs: Sequence[LabelledRun], *, plots: bool = True) -> list[Path]:
    """``<name>_Compare.csv`` and (``plots``) ``<name>_Compare.png`` of the runs with trials, in ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = out_dir / f'{name}_Compare.csv'
    with table.open('w', newline='') as f:
        csv.writer(f).writerows(comparison_rows(runs))
    written = [table]
    if plots:
        from navigation_strategies.analysis import plots as plotting  # noqa: PLC0415

        figure = plotting.plot_comparison([(r.label, r.trials) for r in runs if r.trials], name)
        written.append(plotting.save_figure(figure, out_dir / f'{name}_Compare.png'))
    return written
