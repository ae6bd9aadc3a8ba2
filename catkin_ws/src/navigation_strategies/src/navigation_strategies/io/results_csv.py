"""The run outputs of docs/outputs.md, in one place.

Shared by the live gating node (at the end of a run) and by the bag analyser,
so that both write byte-identical files for the same run. Pure: numpy and the
standard library only (no rospy, no message modules, no matplotlib).

Formats, as the tutorial's code wrote them:

* Numbers go through :func:`truncate` (2 decimals, trailing zeros and then
  the point stripped: ``69.54``, ``42.2``, ``56``), except the Q-values,
  written as Python's ``repr`` of the float (what the tutorial's
  ``csv.writer`` wrote).
* Durations are truncated first; medians and quartiles are numpy's default
  (linear) percentiles of the truncated durations, truncated again. Bump
  averages, medians and quartiles are computed from the bump counts and
  truncated.
* Statistics rows: ``All``; and when there are more than 10 trials also
  ``1 to 10`` and ``<N-9> to <N>`` (in that order, after ``All``, as the
  tutorial's code appends them). With 10 trials or fewer only ``All``. With
  no trial at all, only the header.
* ``csv.writer`` with its default dialect: ``\\r\\n`` line endings, minimal
  quoting.

Files written by :func:`write_run_outputs`, with ``<p>`` = :func:`params_tag`:

* ``<id>_Trials_<gating>_<p>.csv``  Trial,Duration,Number of bumps into walls
* ``<id>_Stats_<gating>_<p>.csv``   Trials,Median,1st Quartile,3rd Quartile
* ``<id>_Bumps_<gating>_<p>.csv``   Trials,Average,Median,1st Quartile,3rd Quartile
* ``<id>_Q-values_nbTrials_<N>_<p>.csv`` (qlearning only)
  State,Wall follower,Guidance; N = number of trials actually completed.

And by :func:`write_trial_details` (ours, not the tutorial's; the headless
runner and the gating node): ``<id>_TrialDetails_<gating>_<p>.csv``
Trial,Duration,Number of bumps into walls,Timed out,Stalls,Channel gap
(``Timed out`` and ``Channel gap`` 0 / 1; ``Channel gap`` 1: a strategy's
channel was silent for more than 0.5 s of sim time during the trial).

Use from the gating node, at the end of a run::

    from navigation_strategies.core.gating import QTable
    from navigation_strategies.io import results_csv as results
    q_table = QTable()                      # feed it as the run goes:
    q_table.record_update(state, action, next_state, value)   # each QUpdate
    q_table.record_choice(state)                               # each Choice
    ...
    results.write_run_outputs(output_dir, results.RunInfo(...),
                              [results.TrialRecord(1, 53.2, 4), ...],
                              q_table.q_values())

Feeding :class:`QTable` the same events as the published ``q_update`` and
``choice`` messages gives the same visited-state order as the analyser,
which replays those messages through the same class.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navigation_strategies.core.contract import PINNED_STATES, STRATEGY_NAMES, TRIAL_BLOCK
from navigation_strategies.core.records import RunInfo, TrialRecord, params_tag  # noqa: F401 - part of this API

TRIALS_HEADER = ('Trial', 'Duration', 'Number of bumps into walls')
STATS_HEADER = ('Trials', 'Median', '1st Quartile', '3rd Quartile')
BUMPS_HEADER = ('Trials', 'Average', 'Median', '1st Quartile', '3rd Quartile')
Q_VALUES_HEADER = ('State', *(name.capitalize() for name in STRATEGY_NAMES))  # State,Wall follower,Guidance
TRIAL_DETAILS_HEADER = (*TRIALS_HEADER, 'Timed out', 'Stalls', 'Channel gap')


class ResultsError(ValueError):
    """A results file that cannot be read back."""


def truncate(x: float) -> str:
    """The tutorial's number format: 2 decimals, then trailing zeros and the point stripped.

    >>> [truncate(v) for v in (69.5412, 42.2, 56, 0, 0.004, -0.004, -1.5)]
    ['69.54', '42.2', '56', '0', '0', '0', '-1.5']

    Rounding is ``'%.2f'``'s (of the binary value). A negative number that
    rounds to zero gives ``'0'``, not ``'-0'``.
    """
    text = f'{float(x):.2f}'
    if '.' in text:  # not for 'nan' / 'inf'
        text = text.rstrip('0').rstrip('.')
    return '0' if text == '-0' else text


class StatsRow(NamedTuple):
    """A row of the Stats file: trial block label and the duration statistics, formatted."""

    trials: str
    median: str
    first_quartile: str
    third_quartile: str


class BumpStatsRow(NamedTuple):
    """A row of the Bumps file: trial block label and the bump statistics, formatted."""

    trials: str
    average: str
    median: str
    first_quartile: str
    third_quartile: str


class TrialBlock(NamedTuple):
    """A block of trials the statistics are computed over: its label and its slice of the trial list."""

    label: str
    trials: slice


def block_label(first: int, last: int) -> str:
    """Trials ``first``..``last`` (1-based, inclusive), as the tables name them: '41 to 50'."""
    return f'{first} to {last}'


def trial_blocks(nb_trials: int) -> list[TrialBlock]:
    """``All``; plus ``1 to 10`` and ``<N-9> to <N>`` when there are more than 10 trials; nothing for 0."""
    if nb_trials <= 0:
        return []
    blocks = [TrialBlock('All', slice(None))]
    if nb_trials > TRIAL_BLOCK:
        blocks.append(TrialBlock(block_label(1, TRIAL_BLOCK), slice(None, TRIAL_BLOCK)))
        blocks.append(TrialBlock(block_label(nb_trials - TRIAL_BLOCK + 1, nb_trials), slice(-TRIAL_BLOCK, None)))
    return blocks


def truncated_durations(durations: Iterable[float]) -> list[float]:
    """The durations as the statistics see them: truncated (as text), read back as floats."""
    return [float(truncate(d)) for d in durations]


def quartiles(values: Sequence[float]) -> tuple[float, float, float]:
    """(median, 1st quartile, 3rd quartile): numpy's default (linear) percentiles, as the tutorial's tables."""
    median, first, third = np.percentile(np.asarray(values, dtype=float), [50, 25, 75])
    return float(median), float(first), float(third)


def median_quartiles(values: Sequence[float]) -> tuple[str, str, str]:
    """Median, 1st and 3rd quartile, truncated."""
    median, first, third = quartiles(values)
    return truncate(median), truncate(first), truncate(third)


def duration_stats_rows(durations: Sequence[float]) -> list[StatsRow]:
    """The Stats file's rows for these trial durations (in trial order)."""
    values = truncated_durations(durations)
    return [StatsRow(b.label, *median_quartiles(values[b.trials])) for b in trial_blocks(len(values))]


def bump_stats_rows(bumps: Sequence[int]) -> list[BumpStatsRow]:
    """The Bumps file's rows for these bump counts (in trial order)."""
    values = [float(b) for b in bumps]
    rows = []
    for block in trial_blocks(len(values)):
        part = values[block.trials]
        rows.append(BumpStatsRow(block.label, truncate(np.mean(part)), *median_quartiles(part)))
    return rows


def average_duration_and_bumps(trials: Sequence[TrialRecord]) -> tuple[str, str]:
    """Average (truncated) duration and average bump count over the trials, truncated (the compare tables)."""
    if not trials:
        return '', ''
    return (
        truncate(np.mean(truncated_durations(t.duration for t in trials))),
        truncate(np.mean([float(t.bumps) for t in trials])),
    )


def q_value_rows(q_values: Mapping[str, Sequence[float]] | None) -> list[tuple[str, str, str]]:
    """Rows of the Q-values file: the tutorial's 4 states first, then the others in the mapping's order.

    Values are ``repr(float(q))``; a state never visited has 0.0 for both actions.
    """
    q_values = q_values or {}
    states = list(dict.fromkeys([*PINNED_STATES, *q_values]))
    rows = []
    for state in states:
        wall, guidance = q_values.get(state, (0.0, 0.0))
        rows.append((state, repr(float(wall)), repr(float(guidance))))
    return rows


class OutputPaths(NamedTuple):
    """Where the CSVs of a run go."""

    trials: Path
    stats: Path
    bumps: Path
    q_values: Path | None  # qlearning only


def output_name(info: RunInfo, kind: str, suffix: str = '.csv') -> str:
    """``<id>_<kind>_<gating>_<p><suffix>``: the name of every per-run output but the Q-values and the bag."""
    return f'{info.run_id}_{kind}_{info.gating_type}_{info.params_tag}{suffix}'


#: :func:`output_name` of a Trials CSV, read backwards.
_TRIALS_NAME = re.compile(r'^(?P<id>.*)_Trials_(?P<gating>.+)_a_(?P<a>[^_]+)_b_(?P<b>[^_]+)_g_(?P<g>[^_]+)\.csv$')


def run_info_from_name(path: str | Path) -> RunInfo | None:
    """What a Trials CSV's name says of its run (id, gating type, alpha, beta, gamma; the rest defaults); None if
    the name is not one :func:`output_name` writes."""
    match = _TRIALS_NAME.match(Path(path).name)
    if not match:
        return None
    try:
        return RunInfo(match['id'], match['gating'], alpha=float(match['a']), beta=float(match['b']),
                       gamma=float(match['g']))
    except ValueError:
        return None


def bag_path(out_dir: str | Path, run_id: str, gating_type: str) -> Path:
    """``<out_dir>/<id>_<gating>.bag``: where a run's bag is recorded (the recorder node, ``experiment --bag``)."""
    return Path(out_dir) / f'{run_id}_{gating_type}.bag'


def trial_details_path(out_dir: str | Path, info: RunInfo) -> Path:
    """``<out_dir>/<id>_TrialDetails_<gating>_<p>.csv`` (headless runs: timeouts and stalls per trial)."""
    return Path(out_dir) / output_name(info, 'TrialDetails')


def output_paths(out_dir: str | Path, info: RunInfo, nb_trials_completed: int) -> OutputPaths:
    """The file names of a run with that many completed trials."""
    out_dir = Path(out_dir)
    q_values = None
    if info.gating_type == 'qlearning':
        q_values = out_dir / f'{info.run_id}_Q-values_nbTrials_{nb_trials_completed}_{info.params_tag}.csv'
    return OutputPaths(
        trials=out_dir / output_name(info, 'Trials'),
        stats=out_dir / output_name(info, 'Stats'),
        bumps=out_dir / output_name(info, 'Bumps'),
        q_values=q_values,
    )


def _write_csv(path: Path, rows: Iterable[Sequence[object]]) -> Path:
    with path.open('w', newline='') as f:
        csv.writer(f).writerows(rows)
    return path


def trial_rows(trials: Sequence[TrialRecord]) -> list[tuple[str, str, str]]:
    """Rows of the Trials file (without header)."""
    return [(str(int(t.trial)), truncate(t.duration), str(int(t.bumps))) for t in trials]


def write_run_outputs(
    out_dir: str | Path,
    info: RunInfo,
    trials: Sequence[TrialRecord],
    q_values: Mapping[str, Sequence[float]] | None = None,
) -> list[Path]:
    """Writes the CSVs of one run into ``out_dir`` (created if needed); returns their paths.

    ``trials`` in trial order. ``q_values``: ordered mapping state ->
    (Q wall follower, Q guidance) in visited order (see :class:`QTable`);
    used, and the Q-values file written, only for ``gating_type ==
    'qlearning'``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    trials = list(trials)
    paths = output_paths(out_dir, info, len(trials))
    written = [
        _write_csv(paths.trials, [TRIALS_HEADER, *trial_rows(trials)]),
        _write_csv(paths.stats, [STATS_HEADER, *duration_stats_rows([t.duration for t in trials])]),
        _write_csv(paths.bumps, [BUMPS_HEADER, *bump_stats_rows([t.bumps for t in trials])]),
    ]
    if paths.q_values is not None:
        written.append(_write_csv(paths.q_values, [Q_VALUES_HEADER, *q_value_rows(q_values)]))
    return written


def trial_details_rows(trials: Sequence[TrialRecord]) -> list[tuple[str, ...]]:
    """Rows of the TrialDetails file (without header): the Trials row, then timed out, stalls and channel gap (0 / 1)."""
    return [(*row, str(int(t.timed_out)), str(int(t.stalls)), str(int(t.channel_gap)))
            for row, t in zip(trial_rows(trials), trials)]


def write_trial_details(out_dir: str | Path, info: RunInfo, trials: Sequence[TrialRecord]) -> Path:
    """Writes ``<id>_TrialDetails_<gating>_<p>.csv`` into ``out_dir`` (created if needed); returns its path."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return _write_csv(trial_details_path(out_dir, info), [TRIAL_DETAILS_HEADER, *trial_details_rows(list(trials))])


def _read_table(path: str | Path, header: Sequence[str], what: str) -> list[tuple[int, list[str]]]:
    """The rows after ``header`` with their line numbers; ResultsError naming the file if it is not that table."""
    path = Path(path)
    try:
        with path.open(newline='') as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        msg = f'cannot read {path}: {getattr(err, "strerror", None) or err}'
        raise ResultsError(msg) from err
    if not rows or tuple(rows[0]) != tuple(header):
        msg = f'{path} is not a {what} CSV (expected the header {",".join(header)})'
        raise ResultsError(msg)
    return list(enumerate(rows[1:], start=2))


def _trial(path: Path, line: int, row: Sequence[str], details: bool) -> TrialRecord:
    try:
        if details:
            number, duration, bumps, timed_out, stalls, channel_gap = row
            record = TrialRecord(int(number), float(duration), int(bumps), timed_out == '1', int(stalls),
                                 channel_gap == '1')
        else:
            number, duration, bumps = row
            record = TrialRecord(int(number), float(duration), int(bumps))
    except ValueError as err:
        msg = f'{path}, line {line}: not a trial row ({",".join(row)})'
        raise ResultsError(msg) from err
    if not math.isfinite(record.duration):
        msg = f'{path}, line {line}: duration is not a finite number'
        raise ResultsError(msg)
    return record


def read_trials_csv(path: str | Path) -> list[TrialRecord]:
    """Reads a Trials CSV back (durations as written, i.e. truncated; timeouts unknown, so False).

    Raises :class:`ResultsError` naming the file (and line) when it is not a readable Trials CSV.
    """
    return [_trial(Path(path), line, row, False) for line, row in _read_table(path, TRIALS_HEADER, 'Trials')]


def read_trial_details_csv(path: str | Path) -> list[TrialRecord]:
    """Reads a TrialDetails CSV back: the trials with their timeouts, stalls and channel gaps."""
    return [_trial(Path(path), line, row, True)
            for line, row in _read_table(path, TRIAL_DETAILS_HEADER, 'TrialDetails')]


def read_q_values_csv(path: str | Path) -> dict[str, tuple[float, float]]:
    """Reads a Q-values CSV back: state -> (Q wall follower, Q guidance), in the file's order (the tutorial's four
    states first, listed even when never visited)."""
    values = {}
    for line, row in _read_table(path, Q_VALUES_HEADER, 'Q-values'):
        try:
            state, wall, guidance = row
            values[state] = (float(wall), float(guidance))
        except ValueError as err:
            msg = f'{path}, line {line}: not a Q-values row ({",".join(row)})'
            raise ResultsError(msg) from err
    return values


class ResultsRun(NamedTuple):
    """A run read back from its CSVs: what their names say of it, its trials, its Q-values (qlearning), the files."""

    info: RunInfo  # run id, gating type, alpha, beta, gamma (the other settings are not in the names)
    trials: list[TrialRecord]
    q_values: dict[str, tuple[float, float]] | None
    files: list[Path]


def read_results_dir(directory: str | Path) -> list[ResultsRun]:
    """Every run whose Trials CSV lies in ``directory``, in name order, read back with its TrialDetails (timeouts,
    stalls) and Q-values CSVs when they are there. ResultsError for a directory or file that cannot be read."""
    directory = Path(directory)
    if not directory.is_dir():
        msg = f'{directory} is not a directory of results'
        raise ResultsError(msg)
    runs = []
    for trials_path in sorted(directory.glob('*_Trials_*.csv')):
        info = run_info_from_name(trials_path)
        if info is None:
            continue
        files = [trials_path]
        details = trial_details_path(directory, info)
        if details.exists():
            trials = read_trial_details_csv(details)
            files.append(details)
        else:
            trials = read_trials_csv(trials_path)
        q_values = None
        if info.gating_type == 'qlearning':
            q_path = output_paths(directory, info, len(trials)).q_values
            if q_path.exists():
                q_values = read_q_values_csv(q_path)
                files.append(q_path)
        runs.append(ResultsRun(info, trials, q_values, files))
    return runs
