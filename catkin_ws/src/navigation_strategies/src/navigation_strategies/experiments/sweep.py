"""Parameter sweeps that resume: plans, run records, the tidy CSV, per-combination summaries.

Pure core (numpy; matplotlib only inside :func:`write_sweep_boxplots`). The runs
themselves go through :func:`~navigation_strategies.experiments.pool.run_many`
(this process, a local process pool, or a Dask cluster: the same results).

* A sweep (:class:`SweepPlan`, :func:`run_sweep`) stores each finished run as
  ``<out>/runs/<key>.json`` the moment its result reaches this process
  (written here, atomically, never by a worker), and skips runs whose record
  exists and was made by the same code (:func:`~navigation_strategies.experiments.specs.sources_digest`):
  an interrupted sweep resumes where it stopped; an edit of the code reruns
  everything. The key hashes the spec and the world's content. Then it writes, from the records of the plan:
  ``sweep.csv`` (tidy: one row per run and trial), ``summary.csv`` /
  ``summary.md`` (per combination: average duration and bumps, mean and
  spread over seeds; first-10 / last-10 medians pooled over seeds; timeouts,
  stalls) and ``boxplots.png``.
"""

from __future__ import annotations


import contextlib
import csv
import hashlib
import itertools
import json
import math
import os
import sys
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from navigation_strategies.analysis.statistics import mean_spread
from navigation_strategies.io import results_csv as results
from navigation_strategies.engine.run import ContactEpisode, RunResult
from navigation_strategies.experiments.pool import DEFAULT_BATCH, Interrupted, Progress, RunFailed, Task, run_many
from navigation_strategies.experiments.specs import RunSpec, sources_digest, world_digest
from navigation_strategies.core.records import TrialRecord

__all__ = ['Interrupted', 'RunFailed', 'SweepError', 'SweepPlan', 'load_record', 'run_key', 'run_sweep',
           'save_record', 'write_sweep_outputs']

RECORD_VERSION = 1
SPEC_FIELDS = tuple(f.name for f in fields(RunSpec))
#: The fields that make a combination (every spec field but the seed).
COMBINATION_FIELDS = tuple(name for name in SPEC_FIELDS if name != 'seed')
TIDY_HEADER = ('run_key', 'run_id', *SPEC_FIELDS, 'trial', 'duration', 'bumps', 'timed_out', 'stalls')


class SweepError(ValueError):
    """A sweep that cannot run (e.g. a grid with no runs)."""


# --------------------------------------------------------------------------- records


def spec_dict(spec: RunSpec) -> dict:
    return asdict(spec)


def spec_from_dict(data: dict) -> RunSpec:
    return RunSpec(**{k: data[k] for k in SPEC_FIELDS if k in data})


def run_key(spec: RunSpec) -> str:
    """A file-name-safe key unique to the spec and its world's content: ``<run_id>-<params>-n<trials>-<hash>``."""
    keyed = {**spec_dict(spec), 'world_content': world_digest(spec.world)}
    digest = hashlib.sha1(json.dumps(keyed, sort_keys=True).encode()).hexdigest()[:10]
    return f'{spec.run_id}-{results.params_tag(spec.alpha, spec.beta, spec.gamma)}-n{spec.trials}-{digest}'


def save_record(path, result: RunResult) -> None:
    spec = result_spec(result)
    record = {
        'version': RECORD_VERSION,
        'model': sources_digest(),
        'spec': spec_dict(spec),
        'run_id': result.info.run_id,
        'trials': [[t.trial, t.duration, t.bumps, bool(t.timed_out), t.stalls] for t in result.trials],
        'q_values': result.q_values,
        'sim_time': result.sim_time,
        'wall_time': result.wall_time,
        'ticks': result.ticks,
        'scans': result.scans,
    }
    if result.contact_episodes is not None:
        record['contact_episodes'] = [list(e) for e in result.contact_episodes]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    tmp.write_text(json.dumps(record))
    os.replace(tmp, path)


def load_record(path) -> RunResult | None:
    """The run stored at ``path``, or None if it is missing, unreadable or incomplete."""
    try:
        record = json.loads(Path(path).read_text())
        spec = spec_from_dict(record['spec'])
        trials = [TrialRecord(int(n), float(d), int(b), bool(to), int(st)) for n, d, b, to, st in record['trials']]
        q_values = record.get('q_values')
        if q_values is not None:
            q_values = {state: (float(v[0]), float(v[1])) for state, v in q_values.items()}
        contacts = record.get('contact_episodes')  # optional: records of older versions have none
        if contacts is not None:
            contacts = [ContactEpisode(int(n), float(t), int(k), float(x), float(y), int(s))
                        for n, t, k, x, y, s in contacts]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if record.get('version') != RECORD_VERSION or record.get('model') != sources_digest() or len(trials) != spec.trials:
        return None
    return RunResult(spec.run_info(), spec.timing, trials, q_values, float(record['sim_time']),
                     float(record['wall_time']), int(record.get('ticks', 0)), int(record.get('scans', 0)),
                     contact_episodes=contacts)


def result_spec(result: RunResult) -> RunSpec:
    info = result.info
    shared = {f.name: getattr(info, f.name) for f in fields(RunSpec) if hasattr(info, f.name)}
    return RunSpec(**{**shared, 'gating': info.gating_type, 'timing': result.timing, 'trials': info.nb_trials})


# --------------------------------------------------------------------------- sweeps


@dataclass
class SweepPlan:
    """The runs of a sweep, in a fixed order (duplicates removed)."""

    specs: list[RunSpec]

    def __post_init__(self) -> None:
        self.specs = list(dict.fromkeys(self.specs))

    @classmethod
    def grid(cls, axes: dict[str, Sequence], seeds: Sequence[int]) -> SweepPlan:
        """The product of the value lists of ``axes`` (RunSpec field -> values) and the seeds."""
        for name, values in axes.items():
            if name not in SPEC_FIELDS or name == 'seed':
                msg = f'cannot sweep over {name!r}'
                raise SweepError(msg)
            if len(values) == 0:
                msg = f'the grid yields no runs: no value for {name.replace("_", "-")}'
                raise SweepError(msg)
        if len(seeds) == 0:
            msg = 'the grid yields no runs: no seed'
            raise SweepError(msg)
        names = list(axes)
        specs = [RunSpec(**dict(zip(names, values)), seed=seed)
                 for values in itertools.product(*(axes[n] for n in names)) for seed in seeds]
        return cls(specs)

    def __len__(self) -> int:
        return len(self.specs)


def run_sweep(plan: SweepPlan, out_dir, *, jobs: int = 1, progress: bool = True, run_csvs: bool = False,
              stream=None, scheduler=None, batch: int = DEFAULT_BATCH) -> list[RunResult]:
    """Runs the plan's missing runs (resuming), then returns every run's result, in plan order.

    ``scheduler``: a Dask scheduler address or a connected
    :class:`~navigation_strategies.experiments.cluster.Cluster` (then ``jobs`` is not used);
    :class:`~navigation_strategies.experiments.cluster.ClusterError` if it cannot be used (nothing run).
    ``batch``: runs advancing together in each process or task (:func:`~.pool.run_many`).
    """
    if not plan.specs:
        msg = 'the grid yields no runs'
        raise SweepError(msg)
    out_dir = Path(out_dir)
    runs_dir = out_dir / 'runs'
    keys = [run_key(spec) for spec in plan.specs]
    found: dict[str, RunResult] = {}
    tasks = []
    for index, (spec, key) in enumerate(zip(plan.specs, keys)):
        record = load_record(runs_dir / f'{key}.json')
        if record is not None:
            found[key] = record
        else:
            tasks.append(Task(index, spec, out_dir=runs_dir if run_csvs else None))
    if progress and found:
        (stream or sys.stderr).write(f'sweep: {len(found)} of {len(plan.specs)} runs already done in {runs_dir}; '
                                     f'{len(tasks)} to run\n')

    def store(task: Task, result: RunResult) -> None:
        if result.complete:
            save_record(runs_dir / f'{keys[task.index]}.json', result)

    with contextlib.ExitStack() as stack:
        cluster = scheduler
        if isinstance(scheduler, str):
            cluster = None
            if tasks:  # connect only when there is something to run
                from navigation_strategies.experiments.cluster import connect  # noqa: PLC0415

                cluster = stack.enter_context(connect(scheduler))
                if progress:
                    (stream or sys.stderr).write(f'sweep: {cluster.describe()}\n')
        bar = Progress(sum(t.spec.trials for t in tasks), len(tasks), enabled=progress and bool(tasks),
                       stream=stream, label='sweep: ')
        try:
            new = run_many(tasks, jobs, bar, on_result=store, cluster=cluster, batch=batch)
        finally:
            bar.close()
    for task, result in zip(tasks, new):
        found[keys[task.index]] = result
    return [found[key] for key in keys]


def tidy_rows(plan_results: Sequence[RunResult]) -> list[list]:
    rows = []
    for result in plan_results:
        spec = result_spec(result)
        values = spec_dict(spec)
        key = run_key(spec)
        for t in result.trials:
            rows.append([key, spec.run_id, *(values[f] for f in SPEC_FIELDS), t.trial, results.truncate(t.duration),
                         t.bumps, int(t.timed_out), t.stalls])
    return rows


def write_tidy_csv(path, plan_results: Sequence[RunResult]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(TIDY_HEADER)
        writer.writerows(tidy_rows(plan_results))
    return path


# --------------------------------------------------------------------------- per-combination tables


def combination_of(spec: RunSpec) -> tuple:
    return tuple(getattr(spec, f) for f in COMBINATION_FIELDS)


def varying_fields(specs: Iterable[RunSpec]) -> list[str]:
    specs = list(specs)
    return [f for f in COMBINATION_FIELDS if len({getattr(s, f) for s in specs}) > 1]


def combination_label(spec: RunSpec, varying: Sequence[str]) -> str:
    if not varying:
        return spec.gating
    parts = []
    for name in varying:
        value = getattr(spec, name)
        short = {'alpha': 'a', 'beta': 'b', 'gamma': 'g', 'max_trial_duration': 'T', 'goal_radius': 'r'}.get(name)
        parts.append(f'{short}={value:g}' if short else str(value))
    return ' '.join(parts)


@dataclass
class CombinationSummary:
    label: str
    spec: RunSpec  # the first seed's
    seeds: int
    avg_duration: tuple[float, float, float]  # per-run averages: mean, sd, CI half-width
    avg_bumps: tuple[float, float, float]
    first10_median: float  # pooled over seeds
    last10_median: float
    timeouts: int
    stalls: int
    trials: list[TrialRecord]  # pooled


def summarise(plan_results: Sequence[RunResult]) -> list[CombinationSummary]:
    groups: dict[tuple, list[RunResult]] = {}
    specs = {}
    for result in plan_results:
        spec = result_spec(result)
        key = combination_of(spec)
        groups.setdefault(key, []).append(result)
        specs.setdefault(key, spec)
    varying = varying_fields(specs.values())
    summaries = []
    for key, runs in groups.items():
        spec = specs[key]
        per_run_duration = [np.mean(results.truncated_durations(t.duration for t in r.trials)) for r in runs]
        per_run_bumps = [np.mean([t.bumps for t in r.trials]) for r in runs]
        first = [d for r in runs for d in results.truncated_durations(t.duration for t in r.trials[:10])]
        last = [d for r in runs for d in results.truncated_durations(t.duration for t in r.trials[-10:])]
        summaries.append(CombinationSummary(
            label=combination_label(spec, varying),
            spec=spec,
            seeds=len(runs),
            avg_duration=mean_spread(per_run_duration),
            avg_bumps=mean_spread(per_run_bumps),
            first10_median=float(np.median(first)) if first else math.nan,
            last10_median=float(np.median(last)) if last else math.nan,
            timeouts=sum(t.timed_out for r in runs for t in r.trials),
            stalls=sum(t.stalls for r in runs for t in r.trials),
            trials=[t for r in runs for t in r.trials],
        ))
    return summaries


SUMMARY_HEADER = ('Combination', 'Seeds', 'Trials per run', 'Ave. trial duration (mean over seeds)', 'SD', '95% CI +/-',
                  'Ave. number of bumps (mean over seeds)', 'SD', '95% CI +/-', 'Median 1 to 10 (pooled)',
                  'Median last 10 (pooled)', 'Timeouts', 'Stalls')


def _fmt(value: float) -> str:
    return '' if not math.isfinite(value) else results.truncate(value)


def summary_rows(summaries: Sequence[CombinationSummary]) -> list[list[str]]:
    return [[s.label, str(s.seeds), str(s.spec.trials), *(_fmt(v) for v in s.avg_duration),
             *(_fmt(v) for v in s.avg_bumps), _fmt(s.first10_median), _fmt(s.last10_median), str(s.timeouts),
             str(s.stalls)] for s in summaries]


def write_summary(out_dir, summaries: Sequence[CombinationSummary]) -> list[Path]:
    out_dir = Path(out_dir)
    csv_path = out_dir / 'summary.csv'
    with csv_path.open('w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(SUMMARY_HEADER)
        writer.writerows(summary_rows(summaries))
    md_path = out_dir / 'summary.md'
    md_path.write_text(markdown_summary(summaries))
    return [csv_path, md_path]


def markdown_summary(summaries: Sequence[CombinationSummary]) -> str:
    lines = ['| Combination | Seeds | Ave. trial duration (s) | Ave. bumps | Median 1-10 | Median last 10 | Timeouts | Stalls |',
             '|---|---|---|---|---|---|---|---|']
    for s in summaries:
        d, b = s.avg_duration, s.avg_bumps
        lines.append(f'| {s.label} | {s.seeds} | {_fmt(d[0])} ± {_fmt(d[1])} | {_fmt(b[0])} ± {_fmt(b[1])} | '
                     f'{_fmt(s.first10_median)} | {_fmt(s.last10_median)} | {s.timeouts} | {s.stalls} |')
    lines.append('')
    lines.append('Averages: mean over seeds of each run\'s average, ± the standard deviation across seeds. '
                 'Medians: of the pooled first / last 10 trials of every seed.')
    return '\n'.join(lines) + '\n'


def write_sweep_boxplots(path, summaries: Sequence[CombinationSummary], title: str = '') -> Path:
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    figure = plots.plot_comparison([(s.label, s.trials) for s in summaries], title)
    return plots.save_figure(figure, path, dpi=80)


def write_sweep_outputs(out_dir, plan_results: Sequence[RunResult], *, plots_too: bool = True) -> list[Path]:
    out_dir = Path(out_dir)
    written = [write_tidy_csv(out_dir / 'sweep.csv', plan_results)]
    summaries = summarise(plan_results)
    written += write_summary(out_dir, summaries)
    if plots_too:
        written.append(write_sweep_boxplots(out_dir / 'boxplots.png', summaries))
    return written
