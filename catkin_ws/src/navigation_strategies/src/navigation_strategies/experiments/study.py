"""``make study``: the tutorial's whole analysis, reproduced headless over many seeds, into ``study/REPORT.md``.

Usage::

    python -m navigation_strategies.experiments.study [--out study] [--cache results/study-cache] [--jobs N | --scheduler ADDRESS]
                                          [--seeds 20] [--grid-seeds 6] [--max-trial-duration 300]

Every run is a headless run (:mod:`navigation_strategies.experiments.headless`, ``ros``
timing unless said otherwise) stored as a sweep record in the cache, so a
second ``make study`` only regenerates the report (and an interrupted one
resumes). The runs:

* main: qlearning and randomPersist, 50 trials, ``--seeds`` seeds (20);
* timing: the same two with ``lockstep`` timing, ``--grid-seeds`` seeds;
* alpha / beta / gamma: qlearning, 30 trials (the tutorial's), one parameter
  varied at a time from (0.4, 8, 0.9), ``--grid-seeds`` seeds;
* variants (DESIGN.md section 5): each alone, qlearning, 50 trials,
  ``--grid-seeds`` seeds (with randomPersist too where the variant changes
  the task or the strategies, not only the learning); then the combination
  of every variant that lowered the mean trial duration on its own.

Nothing here is tuned to the tutorial's numbers: the report states what the
runs give, beside what the tutorial reports.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navigation_strategies.io import results_csv as results
from navigation_strategies.experiments.cluster import ClusterError, connect, scheduler_address
from navigation_strategies.experiments.headless import P_LATE, P_OLD, RunResult
from navigation_strategies.experiments.specs import RunSpec
from navigation_strategies.core.contract import PINNED_STATES
from navigation_strategies.experiments.sweep import SweepPlan, result_spec, run_sweep, t_quantile_975

MAIN_TRIALS = 50
GRID_TRIALS = 30
BLOCK = 10
BOOTSTRAP = 2000

#: What the tutorial reports (seed/000_f58bb5bb78ee5e1e.txt).
TUTORIAL = {
    'randomPersist_10': {'median': 56.28, 'q1': 36.76},
    'qlearning_runs': [
        {'first': (69.54, 54.63, 101.78), 'last': (42.22, 35.38, 54.46), 'all': (47.26, 34.44, 67.99)},
        {'first': (70.23, 37.73, 118.30), 'last': (64.03, 46.35, 70.29), 'all': (44.91, 37.01, 69.27)},
    ],
    'bumps': {'first': (4.2, 3.5, 1.25, 7), 'last': (0.4, 0, 0, 0), 'all': (2.36, 0, 0, 2.75), 'first_2': 5.4,
              'last_2': 0.5},
    'alpha': {0.4: (56.03, 3.40), 0.6: (52.36, 2.60), 0.8: (58.01, 1.97)},
    'beta': {0.1: (56.57, 8.53), 1.0: (73.23, 12.90), 8.0: (56.03, 3.40)},
    'gamma': {0.1: (145.91, 9.8), 0.5: (65.15, 5.4), 0.9: (56.07, 3.4)},
}

#: Variants of the robot and its learning (combined in the search); the others change the task itself.
ROBOT_VARIANTS = ('bump_reward=onset', 'wall_follower=fixed', 'terminal=textbook', 'reward=distance')
#: Variants that change what randomPersist does too.
TASK_KEYS = ('wall_follower', 'start_heading', 'goal_radius')

#: (label, changes from the default spec, also run with randomPersist?)
VARIANTS = (
    ('bump_reward=onset', {'bump_reward': 'onset'}, False),
    ('wall_follower=fixed', {'wall_follower': 'fixed'}, True),
    ('start_heading=original', {'start_heading': 'original'}, True),
    ('terminal=textbook', {'terminal': 'textbook'}, False),
    ('reward=distance', {'reward': 'distance'}, False),
    ('goal_radius=50', {'goal_radius': 50.0}, True),
)


# --------------------------------------------------------------------------- statistics


def durations(run: RunResult, part: slice = slice(None)) -> np.ndarray:
    return np.array(results.truncated_durations(t.duration for t in run.trials[part]))


def bumps(run: RunResult, part: slice = slice(None)) -> np.ndarray:
    return np.array([t.bumps for t in run.trials[part]], dtype=float)


def ci_mean(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean and its 95 % t confidence interval (over independent runs)."""
    values = np.asarray(values, dtype=float)
    mean = float(values.mean())
    if len(values) < 2:
        return mean, math.nan, math.nan
    half = t_quantile_975(len(values) - 1) * float(values.std(ddof=1)) / math.sqrt(len(values))
    return mean, mean - half, mean + half


def bootstrap_ci(runs_values: Sequence[np.ndarray], statistic, seed: int = 0) -> tuple[float, float, float]:
    """The statistic of the pooled values and a 95 % percentile bootstrap CI, resampling runs (seeds)."""
    rng = np.random.default_rng(seed)
    pooled = np.concatenate(runs_values)
    estimate = float(statistic(pooled))
    n = len(runs_values)
    draws = []
    for _ in range(BOOTSTRAP):
        pick = rng.integers(n, size=n)
        draws.append(statistic(np.concatenate([runs_values[i] for i in pick])))
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return estimate, float(lo), float(hi)


def quartiles(values) -> tuple[float, float, float]:
    median, q1, q3 = np.percentile(np.asarray(values, dtype=float), [50, 25, 75])
    return float(median), float(q1), float(q3)


def fmt(x: float, digits: int = 1) -> str:
    if x is None or not math.isfinite(x):
        return 'n/a'
    return f'{x:.{digits}f}'


def fmt_ci(est: tuple[float, float, float], digits: int = 1) -> str:
    return f'{fmt(est[0], digits)} [{fmt(est[1], digits)}, {fmt(est[2], digits)}]'


def pct(x: float) -> str:
    return 'n/a' if not math.isfinite(x) else f'{100 * x:+.0f} %'


def block_means(run: RunResult, values) -> list[float]:
    v = values(run)
    return [float(v[i:i + BLOCK].mean()) for i in range(0, len(v), BLOCK)]


def change(first: float, last: float) -> float:
    return (last - first) / first if first > 0 else math.nan


@dataclass
class Group:
    """The runs of one combination (one per seed)."""

    label: str
    runs: list[RunResult]

    @property
    def n(self) -> int:
        return len(self.runs)

    def per_seed(self, fn) -> np.ndarray:
        return np.array([fn(r) for r in self.runs], dtype=float)

    def mean_duration(self) -> tuple[float, float, float]:
        return ci_mean(self.per_seed(lambda r: durations(r).mean()))

    def mean_bumps(self) -> tuple[float, float, float]:
        return ci_mean(self.per_seed(lambda r: bumps(r).mean()))

    def timeouts(self) -> int:
        return sum(t.timed_out for r in self.runs for t in r.trials)

    def stalls(self) -> tuple[int, int]:
        """(stall episodes, trials with a stall)."""
        return (sum(t.stalls for r in self.runs for t in r.trials),
                sum(t.stalls > 0 for r in self.runs for t in r.trials))

    def trials(self) -> int:
        return sum(len(r.trials) for r in self.runs)

    def sim_time(self) -> float:
        return sum(r.sim_time for r in self.runs if math.isfinite(r.sim_time))

    def first_last_change(self) -> np.ndarray:
        """Per seed: relative change of the median duration, last 10 vs first 10 (the tutorial's comparison)."""
        return self.per_seed(lambda r: change(np.median(durations(r, slice(0, BLOCK))),
                                              np.median(durations(r, slice(-BLOCK, None)))))

    def pooled(self, part: slice, values=durations) -> np.ndarray:
        return np.concatenate([values(r, part) for r in self.runs])


# --------------------------------------------------------------------------- the runs


def default_spec(trials: int, max_duration: float) -> RunSpec:
    return RunSpec(trials=trials, max_trial_duration=max_duration)


class Plan:
    def __init__(self, seeds: int, grid_seeds: int, max_duration: float, main_trials: int = MAIN_TRIALS,
                 grid_trials: int = GRID_TRIALS):
        self.main_trials, self.grid_trials = main_trials, grid_trials
        self.main_seeds = list(range(seeds))
        self.grid_seeds = list(range(grid_seeds))
        self.max_duration = max_duration
        base = default_spec(main_trials, max_duration)
        grid = default_spec(grid_trials, max_duration)
        self.groups: dict[str, list[RunSpec]] = {}
        self.groups['qlearning'] = [base.with_(seed=s) for s in self.main_seeds]
        self.groups['randomPersist'] = [base.with_(gating='randomPersist', seed=s) for s in self.main_seeds]
        for gating in ('qlearning', 'randomPersist'):
            self.groups[f'{gating} lockstep'] = [base.with_(gating=gating, timing='lockstep', seed=s)
                                                 for s in self.grid_seeds]
        for name, values in (('alpha', (0.4, 0.6, 0.8)), ('beta', (0.1, 1.0, 8.0)), ('gamma', (0.1, 0.5, 0.9))):
            for value in values:
                self.groups[f'{name}={value:g}'] = [grid.with_(**{name: value}, seed=s) for s in self.grid_seeds]
        # The defaults at the grids' length: the first trials of the main runs (a run's first k trials do not
        # depend on how many follow), so they are not run again.
        self.groups['qlearning defaults'] = [grid.with_(seed=s) for s in self.grid_seeds]
        self.groups['randomPersist defaults'] = [grid.with_(gating='randomPersist', seed=s) for s in self.grid_seeds]
        for label, changes, with_random in VARIANTS:
            self.groups[f'qlearning {label}'] = [grid.with_(**changes, seed=s) for s in self.grid_seeds]
            if with_random:
                self.groups[f'randomPersist {label}'] = [grid.with_(gating='randomPersist', **changes, seed=s)
                                                         for s in self.grid_seeds]

    def grid_specs(self, changes: dict, seeds: Sequence[int] | None = None, gating: str = 'qlearning') -> list[RunSpec]:
        grid = default_spec(self.grid_trials, self.max_duration)
        return [grid.with_(gating=gating, **changes, seed=s) for s in (self.grid_seeds if seeds is None else seeds)]

    @property
    def held_out_seeds(self) -> list[int]:
        n = len(self.grid_seeds)
        return list(range(n, 2 * n))


def changes_of(label: str) -> dict:
    changes = {}
    for part in label.split(' + '):
        key, value = part.split('=')
        changes[key] = float(value) if key == 'goal_radius' else value
    return changes


def label_of(changes: dict) -> str:
    order = [v.split('=')[0] for v in ROBOT_VARIANTS]
    keys = sorted(changes, key=lambda k: order.index(k) if k in order else len(order))
    return ' + '.join(f'{k}={changes[k]:g}' if isinstance(changes[k], float) else f'{k}={changes[k]}' for k in keys)


def score(group: Group) -> float:
    """Mean over seeds of each run's mean trial duration (lower is better)."""
    return float(group.per_seed(lambda r: durations(r).mean()).mean())


@dataclass
class Search:
    """The greedy combination search and its check on held-out seeds."""

    steps: list  # (combination label, score on the grid seeds, kept?)
    chosen: str
    held_out: list[int]


def search_combination(plan: Plan, groups: dict[str, Group], cache: Path, jobs: int, scheduler=None) -> Search:
    """Greedy forward selection among ROBOT_VARIANTS on the grid seeds, then the winner on held-out seeds.

    Start from the best single variant; add the remaining variant that lowers the score most; stop when none lowers
    it. The selection is made on the grid seeds, so its score there is optimistic; the report judges it on the next
    seeds (held out), against the defaults on the same seeds.
    """
    known = {result_spec(r): r for grp in groups.values() for r in grp.runs if math.isfinite(r.sim_time)}
    singles = sorted((score(groups[f'qlearning {label}']), label) for label in ROBOT_VARIANTS)
    best_score, chosen = singles[0]
    steps = [(label, sc, label == chosen) for sc, label in singles]
    remaining = [label for label in ROBOT_VARIANTS if label != chosen]
    while remaining:
        candidates = {label_of({**changes_of(chosen), **changes_of(extra)}): extra for extra in remaining}
        new = run_groups({f'qlearning {c}': plan.grid_specs(changes_of(c)) for c in candidates}, cache, jobs, known,
                         scheduler=scheduler)
        groups.update(new)
        known.update({result_spec(r): r for grp in new.values() for r in grp.runs})
        scored = sorted((score(groups[f'qlearning {c}']), c) for c in candidates)
        top_score, top = scored[0]
        improved = top_score < best_score
        steps += [(c, sc, improved and c == top) for sc, c in scored]
        if not improved:
            break
        best_score, chosen = top_score, top
        remaining.remove(candidates[top])
    held = plan.held_out_seeds
    task = {k: v for k, v in changes_of(chosen).items() if k in TASK_KEYS}
    checks = {
        'held-out qlearning defaults': plan.grid_specs({}, held),
        'held-out randomPersist defaults': plan.grid_specs({}, held, 'randomPersist'),
        f'held-out qlearning {chosen}': plan.grid_specs(changes_of(chosen), held),
    }
    if task:
        checks[f'held-out randomPersist {label_of(task)}'] = plan.grid_specs(task, held, 'randomPersist')
    groups.update(run_groups(checks, cache, jobs, known, scheduler=scheduler))
    return Search(steps, chosen, held)


def _longer(spec: RunSpec, specs) -> RunSpec | None:
    """A spec of the plan that differs from ``spec`` only by more trials (its first trials are ``spec``'s)."""
    for other in specs:
        if other.trials > spec.trials and other.with_(trials=spec.trials) == spec:
            return other
    return None


def truncated(result: RunResult, trials: int) -> RunResult:
    """The first ``trials`` trials of a run, as the run of that length gives them (Q-values unknown: None)."""
    info = dataclasses.replace(result.info, nb_trials=trials)
    return RunResult(info, result.timing, result.trials[:trials], None, math.nan, math.nan, 0, 0)


def run_groups(groups: dict[str, list[RunSpec]], cache: Path, jobs: int, known: dict | None = None,
               scheduler=None) -> dict[str, Group]:
    """Runs (or reads from the cache) every spec of the groups; a spec whose trials are the first ones of a longer
    run of the plan (or of ``known``, spec -> result) is taken from that run."""
    known = dict(known or {})
    specs = list(dict.fromkeys(s for specs in groups.values() for s in specs))
    derived = {s: _longer(s, list(specs) + list(known)) for s in specs}
    to_run = [s for s in specs if derived[s] is None and s not in known]
    if to_run:
        done = run_sweep(SweepPlan(to_run), cache, jobs=jobs, progress=True, scheduler=scheduler)
        known.update(zip(SweepPlan(to_run).specs, done))
    for s in specs:
        if derived[s] is not None and s not in known:
            known[s] = truncated(known[derived[s]], s.trials)
    return {label: Group(label, [known[s] for s in specs]) for label, specs in groups.items()}


# --------------------------------------------------------------------------- figures


def _figure(width, height, rows=1, cols=1, **kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    figure = Figure(figsize=(width, height), layout='constrained')
    FigureCanvasAgg(figure)
    return figure, figure.subplots(rows, cols, squeeze=False, **kw)


def save(figure, path: Path) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=80)
    return path.name


def plot_learning_curves(groups: Sequence[Group], path: Path, styles=None) -> str:
    figure, axes = _figure(9, 4, 1, 2)
    for g in groups:
        for ax, values in ((axes[0, 0], durations), (axes[0, 1], bumps)):
            per_seed = np.array([block_means(r, values) for r in g.runs])
            blocks = per_seed.shape[1]
            stats = [ci_mean(per_seed[:, b]) for b in range(blocks)]
            x = np.arange(1, blocks + 1) * BLOCK - BLOCK / 2 + 0.5
            mean = [s[0] for s in stats]
            ax.errorbar(x, mean, yerr=[[m - s[1] for m, s in zip(mean, stats)], [s[2] - m for m, s in zip(mean, stats)]],
                        marker='o', capsize=4, label=f'{g.label} ({g.n} seeds)', **(styles or {}).get(g.label, {}))
    for ax, ylabel in ((axes[0, 0], 'mean trial duration (s)'), (axes[0, 1], 'mean bumps per trial')):
        ax.set_xlabel('trials (blocks of 10)')
        ax.set_ylabel(ylabel)
        ax.set_xticks([5.5 + 10 * b for b in range(blocks)], [f'{10 * b + 1}-{10 * b + 10}' for b in range(blocks)])
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    figure.suptitle('Learning curves: block means over seeds, 95 % t confidence intervals')
    return save(figure, path)


def plot_first_last(groups: Sequence[Group], path: Path) -> str:
    figure, axes = _figure(6, 4)
    ax = axes[0, 0]
    data = [100 * g.first_last_change() for g in groups]
    ax.boxplot(data, tick_labels=[g.label for g in groups])
    rng = np.random.default_rng(0)
    for i, d in enumerate(data, start=1):
        ax.plot(i + rng.uniform(-0.08, 0.08, len(d)), d, 'o', color='tab:blue', alpha=0.5, markersize=4)
    ax.axhline(0, color='gray', lw=1)
    ax.axhline(100 * change(69.54, 42.22), color='tab:red', ls='--', lw=1, label='tutorial run 1 (-39 %)')
    ax.axhline(100 * change(70.23, 64.03), color='tab:orange', ls='--', lw=1, label='tutorial run 2 (-9 %)')
    ax.set_ylabel('median duration, last 10 vs first 10 (%)')
    ax.legend(fontsize=8)
    ax.grid(True, axis='y', alpha=0.3)
    figure.suptitle('The tutorial\'s first-10 / last-10 comparison, one point per seed')
    return save(figure, path)


def plot_q_values(group: Group, path: Path) -> str:
    figure, axes = _figure(6, 3.5)
    ax = axes[0, 0]
    width = 0.38
    for action, (name, colour) in enumerate((('wall follower', 'tab:orange'), ('guidance', 'tab:blue'))):
        values = np.array([[(r.q_values or {}).get(s, (0.0, 0.0))[action] for s in PINNED_STATES] for r in group.runs])
        x = np.arange(len(PINNED_STATES)) + (action - 0.5) * width
        ax.bar(x, values.mean(axis=0), width, yerr=values.std(axis=0, ddof=1), capsize=4, color=colour, label=name)
    ax.set_xticks(np.arange(len(PINNED_STATES)), PINNED_STATES)
    ax.axhline(0, color='gray', lw=1)
    ax.set_ylabel(f'Q after the last trial (mean ± SD over seeds)')
    ax.legend(fontsize=8)
    ax.grid(True, axis='y', alpha=0.3)
    return save(figure, path)


def plot_boxes(groups: Sequence[Group], path: Path, title: str) -> str:
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    figure = plots.plot_comparison([(g.label, [t for r in g.runs for t in r.trials]) for g in groups], title)
    return save(figure, path)


def plot_variants(rows: Sequence[tuple[str, tuple, tuple | None]], path: Path) -> str:
    figure, axes = _figure(8, 0.9 + 0.45 * len(rows))
    ax = axes[0, 0]
    y = np.arange(len(rows))[::-1]
    for offset, index, colour, name in ((0.15, 1, 'tab:blue', 'qlearning'), (-0.15, 2, 'tab:gray', 'randomPersist')):
        for yy, row in zip(y, rows):
            est = row[index]
            if est is None:
                continue
            ax.errorbar(est[0], yy + offset, xerr=[[est[0] - est[1]], [est[2] - est[0]]], fmt='o', color=colour,
                        capsize=3, label=name if yy == y[0] or (index == 2 and row is rows[1]) else None)
    ax.set_yticks(y, [r[0] for r in rows])
    ax.set_xlabel('mean trial duration (s), 95 % CI over seeds')
    ax.grid(True, axis='x', alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), fontsize=8)
    return save(figure, path)


# --------------------------------------------------------------------------- the report


def tutorial_table(title: str, rows: Sequence[tuple[str, ...]], header: Sequence[str]) -> list[str]:
    lines = [f'**{title}**', '', '| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(row) + ' |' for row in rows]
    return [*lines, '']


def within(value: float, sample: Sequence[float]) -> bool:
    lo, hi = np.percentile(np.asarray(sample, dtype=float), [2.5, 97.5])
    return lo <= value <= hi


def percentile_range(sample) -> str:
    lo, hi = np.percentile(np.asarray(sample, dtype=float), [2.5, 97.5])
    return f'{lo:.1f} to {hi:.1f}'


def write_report(out: Path, g: dict[str, Group], plan: Plan, search: Search | None, meta: dict) -> Path:
    q, rp = g['qlearning'], g['randomPersist']
    L: list[str] = []
    add = L.append
    unique = {id(r): r for x in g.values() for r in x.runs if math.isfinite(r.sim_time)}
    total_sim = sum(r.sim_time for r in unique.values())
    total_runs = len(unique)
    run_wall = sum(r.wall_time for r in unique.values())
    add('# navstrat study: the tutorial\'s analysis, headless, over many seeds')
    add('')
    add(f'Generated by `make study` (`python -m navigation_strategies.experiments.study`) on {meta["date"]}: {total_runs} runs, '
        f'{sum(len(r.trials) for r in unique.values())} trials, {total_sim / 3600:.1f} h of simulated time, which '
        f'took {run_wall / 60:.0f} min of compute (the runs\' own wall times: about {run_wall / 60 / 2:.0f} min on this '
        f'2-core machine with 2 processes, {total_sim / run_wall:.0f} simulated s per s per process). This invocation '
        f'computed {meta["ran"]} runs in {meta["wall"] / 60:.1f} min; the others came from the cache '
        f'(`{meta["cache"]}`; delete it to recompute everything).')
    add('')
    add('Set-up. Every run is the headless runner (`rosrun navigation_strategies experiment`): the same simulator, '
        'strategies and gating code as the ROS nodes, with the `ros` timing model (section 7 of DESIGN.md) unless a '
        'table says `lockstep`. Defaults as the tutorial: alpha 0.4, beta 8, gamma 0.9, goal radius 30, '
        'start heading uniform in [0, 2 pi). **`max_trial_duration` is lowered to '
        f'{plan.max_duration:g} s for the whole study** (the default is 600 s) to bound the simulated time; a trial '
        'that reaches it counts with that duration, and the timeouts are reported. '
        f'Main comparison: {q.n} seeds x {plan.main_trials} trials per gating; parameter and variant grids: '
        f'{len(plan.grid_seeds)} seeds each. Seeds are 0..n-1; the numbers below are for those seeds, '
        'and are not tuned to anything. Intervals are 95 % intervals: "t CI" of a mean over seeds (each seed is one '
        'independent run), "bootstrap CI" resamples seeds.')
    add('')

    # ---- headline
    qd, rd = q.mean_duration(), rp.mean_duration()
    diff = q.per_seed(lambda r: durations(r).mean()) - rp.per_seed(lambda r: durations(r).mean())
    diff_ci = ci_mean(diff)
    qc, rc = q.first_last_change(), rp.first_last_change()
    qlast = ci_mean(q.per_seed(lambda r: durations(r, slice(-BLOCK, None)).mean()))
    rlast = ci_mean(rp.per_seed(lambda r: durations(r, slice(-BLOCK, None)).mean()))
    q_blocks = np.array([block_means(r, durations) for r in q.runs])
    r_blocks = np.array([block_means(r, durations) for r in rp.runs])
    q_learn = ci_mean(q_blocks[:, -1] - q_blocks[:, 0])
    r_learn = ci_mean(r_blocks[:, -1] - r_blocks[:, 0])
    add('## Headline findings')
    add('')
    beats = diff_ci[2] < 0
    add(f'1. **Q-learning vs randomPersist.** Mean trial duration over {plan.main_trials} trials: qlearning '
        f'{fmt_ci(qd)} s, randomPersist {fmt_ci(rd)} s (t CI over {q.n} seeds); paired by seed, qlearning minus '
        f'randomPersist = {fmt_ci(diff_ci)} s: qlearning is '
        + ('**faster** (the interval excludes 0).' if beats else
           ('**slower** (the interval excludes 0).' if diff_ci[1] > 0 else '**not distinguishable** (the interval contains 0).'))
        + f' Bumps per trial: qlearning {fmt_ci(q.mean_bumps(), 2)}, randomPersist {fmt_ci(rp.mean_bumps(), 2)}.')
    learns = q_learn[2] < 0
    add(f'2. **Improvement over trials.** Block of trials 41-50 minus block 1-10 (mean duration, per seed): '
        f'qlearning {fmt_ci(q_learn)} s, randomPersist (which does not learn: the chance level) {fmt_ci(r_learn)} s. '
        + ('Q-learning improves beyond chance.' if learns and not r_learn[2] < 0 else
           ('Both decrease, so the decrease is not specific to learning.' if learns else
            'Q-learning shows no improvement that its interval can tell from zero.')))
    add(f'3. **The tutorial\'s single-run comparison is mostly noise.** The tutorial found the median of the last 10 '
        f'trials 39 % (run 1) and 9 % (run 2) below the first 10. Per seed we get a median change of '
        f'{pct(np.median(qc))} for qlearning (seeds with a decrease: {int((qc < 0).sum())}/{q.n}; '
        f'with a decrease of 39 % or more: {int((qc <= -0.39).sum())}/{q.n}) and {pct(np.median(rc))} for '
        f'randomPersist ({int((rc < 0).sum())}/{rp.n} decrease, {int((rc <= -0.39).sum())}/{rp.n} by 39 % or more) '
        '- a 10-trial median moves that much between blocks by chance alone.')
    add(f'4. **Timing model.** ' + timing_sentence(g))
    add('5. **Variants.** ' + variant_sentence(g, search))
    add('')
    add('Details, with the tutorial\'s numbers beside ours, follow.')
    add('')

    # ---- randomPersist
    add('## 1. randomPersist (tutorial question 1)')
    add('')
    first10 = [np.median(durations(r, slice(0, BLOCK))) for r in rp.runs]
    firstq1 = [np.percentile(durations(r, slice(0, BLOCK)), 25) for r in rp.runs]
    pooled = quartiles(rp.pooled(slice(0, BLOCK)))
    add('The tutorial ran 10 trials once: median 56.28 s, 1st quartile 36.76 s.')
    add('')
    add('| | median (s) | 1st quartile (s) | 3rd quartile (s) |')
    add('|---|---|---|---|')
    add('| tutorial, 1 run of 10 trials | 56.28 | 36.76 | - |')
    add(f'| ours, trials 1-10 pooled over {rp.n} seeds | {fmt(pooled[0], 2)} | {fmt(pooled[1], 2)} | {fmt(pooled[2], 2)} |')
    add(f'| ours, single runs of 10 trials: 95 % range over seeds | {percentile_range(first10)} | '
        f'{percentile_range(firstq1)} | |')
    add(f'| ours, all {plan.main_trials} trials pooled | {" | ".join(fmt(v, 2) for v in quartiles(rp.pooled(slice(None))))} |')
    add('')
    verdict = 'agrees' if within(56.28, first10) else 'does not agree'
    add(f'The tutorial\'s 10-trial median {verdict} with the range of our single 10-trial runs '
        f'({percentile_range(first10)} s). Timeouts: {rp.timeouts()} of {rp.trials()} trials.')
    add('')

    # ---- qlearning first/last
    add('## 2. Q-learning: first 10 vs last 10 trials (tutorial question 4)')
    add('')
    head = ('Trials', 'Median', '1st Quartile', '3rd Quartile')
    t1, t2 = TUTORIAL['qlearning_runs']
    L.extend(tutorial_table('Tutorial, run 1 (50 trials)', [
        ('1 to 10', *map(str, t1['first'])), ('41 to 50', *map(str, t1['last'])), ('All', *map(str, t1['all']))], head))
    L.extend(tutorial_table('Tutorial, run 2 (50 trials)', [
        ('1 to 10', *map(str, t2['first'])), ('41 to 50', *map(str, t2['last'])), ('All', *map(str, t2['all']))], head))
    rows = []
    for name, part in (('1 to 10', slice(0, BLOCK)), ('41 to 50', slice(-BLOCK, None)), ('All', slice(None))):
        rows.append((name, *(fmt(v, 2) for v in quartiles(q.pooled(part)))))
    L.extend(tutorial_table(f'Ours, qlearning, {q.n} seeds pooled (computed as the tutorial computes them, '
                            f'on {q.n * BLOCK} trials per block)', rows, head))
    rows = []
    for name, part in (('1 to 10', slice(0, BLOCK)), ('41 to 50', slice(-BLOCK, None)), ('All', slice(None))):
        rows.append((name, *(fmt(v, 2) for v in quartiles(rp.pooled(part)))))
    L.extend(tutorial_table(f'Ours, randomPersist (no learning), {rp.n} seeds pooled', rows, head))
    first_med = [np.median(durations(r, slice(0, BLOCK))) for r in q.runs]
    last_med = [np.median(durations(r, slice(-BLOCK, None))) for r in q.runs]
    add('Single runs, as the tutorial did them: the 95 % range over our seeds of a run\'s median of trials 1-10 is '
        f'{percentile_range(first_med)} s (tutorial: 69.54, 70.23 - '
        f'{"inside" if within(69.54, first_med) and within(70.23, first_med) else "not both inside"}), of trials 41-50 '
        f'{percentile_range(last_med)} s (tutorial: 42.22, 64.03 - '
        f'{"inside" if within(42.22, last_med) and within(64.03, last_med) else "not both inside"}).')
    add('')
    med_first = bootstrap_ci([durations(r, slice(0, BLOCK)) for r in q.runs], np.median)
    med_last = bootstrap_ci([durations(r, slice(-BLOCK, None)) for r in q.runs], np.median, seed=1)
    rmed_first = bootstrap_ci([durations(r, slice(0, BLOCK)) for r in rp.runs], np.median, seed=2)
    rmed_last = bootstrap_ci([durations(r, slice(-BLOCK, None)) for r in rp.runs], np.median, seed=3)
    add('Pooled medians with bootstrap CIs (resampling seeds):')
    add('')
    add('| gating | median trials 1-10 (s) | median trials 41-50 (s) | change of the median, per seed (median over seeds) |')
    add('|---|---|---|---|')
    add(f'| qlearning | {fmt_ci(med_first)} | {fmt_ci(med_last)} | {pct(np.median(qc))} |')
    add(f'| randomPersist (chance level) | {fmt_ci(rmed_first)} | {fmt_ci(rmed_last)} | {pct(np.median(rc))} |')
    add('')
    add(f'![first vs last 10]({plot_first_last([q, rp], out / "first_last.png")})')
    add('')

    # ---- learning curve
    add('## 3. Learning curve by blocks of 10 trials')
    add('')
    add(f'![learning curves]({plot_learning_curves([q, rp, g["qlearning lockstep"], g["randomPersist lockstep"]], out / "learning_curve.png", styles={"qlearning lockstep": {"ls": "--", "alpha": 0.7}, "randomPersist lockstep": {"ls": "--", "alpha": 0.7}})})')
    add('')
    add('| block | qlearning mean duration (s), t CI | randomPersist mean duration (s), t CI | qlearning bumps | randomPersist bumps |')
    add('|---|---|---|---|---|')
    qb_bumps = np.array([block_means(r, bumps) for r in q.runs])
    rb_bumps = np.array([block_means(r, bumps) for r in rp.runs])
    for b in range(q_blocks.shape[1]):
        add(f'| {BLOCK * b + 1}-{BLOCK * b + BLOCK} | {fmt_ci(ci_mean(q_blocks[:, b]))} | {fmt_ci(ci_mean(r_blocks[:, b]))} | '
            f'{fmt_ci(ci_mean(qb_bumps[:, b]), 2)} | {fmt_ci(ci_mean(rb_bumps[:, b]), 2)} |')
    add('')
    add(f'Last block minus first block, per seed: qlearning {fmt_ci(q_learn)} s, randomPersist {fmt_ci(r_learn)} s; '
        f'last block, qlearning {fmt_ci(qlast)} s vs randomPersist {fmt_ci(rlast)} s.')
    add('')
    add('Within the first block (does the advantage appear at once?):')
    add('')
    add('| trials | qlearning mean duration (s), t CI | randomPersist mean duration (s), t CI |')
    add('|---|---|---|')
    for name, part in (('1', slice(0, 1)), ('2-3', slice(1, 3)), ('4-6', slice(3, 6)), ('7-10', slice(6, 10))):
        add(f'| {name} | {fmt_ci(ci_mean(q.per_seed(lambda r: durations(r, part).mean())))} | '
            f'{fmt_ci(ci_mean(rp.per_seed(lambda r: durations(r, part).mean())))} |')
    add('')

    # ---- bumps
    add('## 4. Bumps into walls')
    add('')
    tb = TUTORIAL['bumps']
    add('| | average 1-10 | average 41-50 | average all | median 1-10 | median 41-50 |')
    add('|---|---|---|---|---|---|')
    add(f'| tutorial run 1 | {tb["first"][0]} | {tb["last"][0]} | {tb["all"][0]} | {tb["first"][1]} | {tb["last"][1]} |')
    add(f'| tutorial run 2 | {tb["first_2"]} | {tb["last_2"]} | - | - | - |')
    for grp in (q, rp):
        first_b, last_b, all_b = (grp.pooled(p, bumps) for p in (slice(0, BLOCK), slice(-BLOCK, None), slice(None)))
        add(f'| ours, {grp.label} ({grp.n} seeds pooled) | {fmt(first_b.mean(), 2)} | {fmt(last_b.mean(), 2)} | '
            f'{fmt(all_b.mean(), 2)} | {fmt(np.median(first_b), 1)} | {fmt(np.median(last_b), 1)} |')
    all_q = np.sort(q.pooled(slice(None), bumps))[::-1]
    top = max(1, len(all_q) // 20)
    add('')
    add(f'Bump counts are very skewed: {100 * np.mean(all_q == 0):.0f} % of qlearning\'s trials have none, and the '
        f'{top} trials with the most bumps (5 %) hold {100 * all_q[:top].sum() / max(1, all_q.sum()):.0f} % of all its '
        'bumps (trials where the robot keeps pushing into a wall); averages follow those few trials, medians do not.')
    per_seed_first = q.per_seed(lambda r: bumps(r, slice(0, BLOCK)).mean())
    per_seed_last = q.per_seed(lambda r: bumps(r, slice(-BLOCK, None)).mean())
    add('')
    bump_change = ci_mean(per_seed_last - per_seed_first)
    rbump_change = ci_mean(rp.per_seed(lambda r: bumps(r, slice(-BLOCK, None)).mean() - bumps(r, slice(0, BLOCK)).mean()))
    add(f'Per seed, qlearning\'s average bumps go from {fmt_ci(ci_mean(per_seed_first), 2)} (trials 1-10) to '
        f'{fmt_ci(ci_mean(per_seed_last), 2)} (41-50): change {fmt_ci(bump_change, 2)}; randomPersist\'s change '
        f'{fmt_ci(rbump_change, 2)}. The tutorial saw 4.2 -> 0.4 and 5.4 -> 0.5; the single-run range of our '
        f'qlearning first-10 averages is {percentile_range(per_seed_first)} and of the last-10 averages '
        f'{percentile_range(per_seed_last)} '
        f'({"both tutorial runs inside" if all(within(v, s) for v, s in ((4.2, per_seed_first), (5.4, per_seed_first), (0.4, per_seed_last), (0.5, per_seed_last))) else "not all tutorial values inside"}).')
    add('')

    # ---- Q values
    add(f'## 5. Q-values of 1110, 1117, 0000, 0007 after {plan.main_trials} trials')
    add('')
    add(f'![Q-values]({plot_q_values(q, out / "q_values.png")})')
    add('')
    add('| state | Q(wall follower) mean ± SD | Q(guidance) mean ± SD | seeds preferring the wall follower | seeds that visited it |')
    add('|---|---|---|---|---|')
    for state in PINNED_STATES:
        values = np.array([(r.q_values or {}).get(state, (0.0, 0.0)) for r in q.runs])
        visited = sum(state in (r.q_values or {}) for r in q.runs)
        prefer = int((values[:, 0] > values[:, 1]).sum())
        add(f'| {state} | {fmt(values[:, 0].mean(), 3)} ± {fmt(values[:, 0].std(ddof=1), 3)} | '
            f'{fmt(values[:, 1].mean(), 3)} ± {fmt(values[:, 1].std(ddof=1), 3)} | {prefer}/{q.n} | {visited}/{q.n} |')
    add('')
    add('The tutorial (four 100-trial runs) saw the wall follower preferred in 1110 / 1117 (goal ahead, walls '
        'around) and no clear preference, sometimes the wall follower, in 0000 / 0007 (goal ahead, no wall). '
        + q_sentence(q))
    add('')

    # ---- alpha beta gamma
    add(f'## 6. alpha, beta, gamma ({plan.grid_trials} trials per run, {len(plan.grid_seeds)} seeds)')
    add('')
    for name in ('alpha', 'beta', 'gamma'):
        groups = [g[k] for k in g if k.startswith(f'{name}=')]
        add(f'### {name}')
        add('')
        add(f'| {name} | tutorial: ave. duration | tutorial: ave. bumps | ours: ave. duration, t CI | ours: ave. bumps, t CI | '
            'ours: single-run range of ave. duration | tutorial inside? | timeouts |')
        add('|---|---|---|---|---|---|---|---|')
        for grp in groups:
            value = float(grp.label.split('=')[1])
            tut = TUTORIAL[name][value]
            per_seed = grp.per_seed(lambda r: durations(r).mean())
            add(f'| {value:g} | {tut[0]} | {tut[1]} | {fmt_ci(grp.mean_duration())} | {fmt_ci(grp.mean_bumps(), 2)} | '
                f'{percentile_range(per_seed)} | {"yes" if within(tut[0], per_seed) else "no"} | {grp.timeouts()} |')
        add('')
        add(param_sentence(name, groups))
        add('')
        add(f'![{name}]({plot_boxes(groups, out / f"{name}.png", f"{name} (others at 0.4 / 8 / 0.9): pooled trials")})')
        add('')

    # ---- variants
    add(f'## 7. Variants (DESIGN.md section 5), qlearning, {plan.grid_trials} trials, {len(plan.grid_seeds)} seeds')
    add('')
    base = g['qlearning defaults']
    add('| variant | qlearning mean duration (s), t CI | minus defaults (paired) | last 10 mean (s) | bumps | '
        'randomPersist, same task | qlearning minus randomPersist (paired) | timeouts | stall episodes |')
    add('|---|---|---|---|---|---|---|---|---|')
    rows_plot = []
    for label in ['defaults'] + [v[0] for v in VARIANTS]:
        grp = g[f'qlearning {label}']
        rgrp = random_baseline(g, label)
        own_random = label == 'defaults' or rgrp is not g['randomPersist defaults']
        last = ci_mean(grp.per_seed(lambda r: durations(r, slice(-BLOCK, None)).mean()))
        vs = '-' if label == 'defaults' else fmt_ci(paired(grp, base))
        add(f'| {label} | {fmt_ci(grp.mean_duration())} | {vs} | {fmt_ci(last)} | {fmt_ci(grp.mean_bumps(), 2)} | '
            f'{fmt_ci(rgrp.mean_duration()) if own_random else "(unchanged)"} | {fmt_ci(paired(grp, rgrp))} | '
            f'{grp.timeouts()} | {grp.stalls()[0]} |')
        rows_plot.append((label, grp.mean_duration(), rgrp.mean_duration() if own_random else None))
    add('')
    add(f'![variants]({plot_variants(rows_plot, out / "variants.png")})')
    add('')
    add('`wall_follower`, `start_heading` and `goal_radius` change what randomPersist does too (a bigger goal is '
        'reached sooner by anyone), so randomPersist was run with them; the other variants change only the learning, '
        'and the randomPersist column is the default one.')
    add('')
    if search is not None:
        add(f'**Combination search.** Among the robot / learning variants ({", ".join(ROBOT_VARIANTS)}; '
            '`start_heading` and `goal_radius` change the task, so they are not combined): start from the single '
            'variant with the lowest mean duration, add the one that lowers it most, stop when none does. Scores '
            f'(mean duration over seeds {plan.grid_seeds[0]}-{plan.grid_seeds[-1]}):')
        add('')
        add('| combination | mean duration (s) | kept |')
        add('|---|---|---|')
        for label, sc, kept in search.steps:
            add(f'| {label} | {fmt(sc)} | {"yes" if kept else ""} |')
        add('')
        add(f'The scores above chose the combination, so they flatter it; the held-out seeds '
            f'{search.held_out[0]}-{search.held_out[-1]} judge it:')
        add('')
        add('| on held-out seeds | mean duration (s), t CI | bumps | timeouts | stall episodes |')
        add('|---|---|---|---|---|')
        keys = [f'held-out qlearning {search.chosen}', 'held-out qlearning defaults', 'held-out randomPersist defaults']
        task_random = random_baseline(g, search.chosen, 'held-out ')
        if task_random.label not in keys:
            keys.append(task_random.label)
        for key in keys:
            grp = g[key]
            add(f'| {key[len("held-out "):]} | {fmt_ci(grp.mean_duration())} | {fmt_ci(grp.mean_bumps(), 2)} | '
                f'{grp.timeouts()} | {grp.stalls()[0]} |')
        add('')
    add(variant_sentence(g, search))
    add('')

    # ---- timing
    add('## 8. Timing models: ros vs lockstep')
    add('')
    add('| gating, timing | seeds | mean duration (s), t CI | median (s) | bumps | timeouts | stall episodes (trials) |')
    add('|---|---|---|---|---|---|---|')
    for key in ('qlearning', 'qlearning lockstep', 'randomPersist', 'randomPersist lockstep'):
        grp = g[key]
        if 'lockstep' not in key:
            grp = Group(key, [r for r in grp.runs if r.info.seed in plan.grid_seeds])
        stalls = grp.stalls()
        add(f'| {key if "lockstep" in key else key + " ros"} | {grp.n} | {fmt_ci(grp.mean_duration())} | '
            f'{fmt(np.median(grp.pooled(slice(None))), 2)} | {fmt_ci(grp.mean_bumps(), 2)} | {grp.timeouts()} | '
            f'{stalls[0]} ({stalls[1]}) |')
    add('')
    add(timing_sentence(g))
    add('')
    add(f'![timing]({plot_boxes([g["qlearning"], g["qlearning lockstep"], g["randomPersist"], g["randomPersist lockstep"]], out / "timing.png", "ros vs lockstep timing")})')
    add('')
    add(f'The `ros` model: a node wakes on a fixed 0.1 s grid, one simulation step late with probability {P_LATE:g} '
        f'(so ticks are 2 / 3 / 4 steps apart), and reads data 2 steps old with probability {P_OLD:g} (else 1); '
        'the gating applies the channel values the strategies published at their previous tick; both probabilities '
        'were measured on bags of the ROS graph (see `navigation_strategies/headless.py`). `lockstep`: exactly 3 '
        'steps per tick, fresh data.')
    add('')
    if meta.get('graph'):
        add('## 9. ROS graph vs headless')
        add('')
        add('From `bench/bench_graph_vs_headless.py --record --markdown study/graph_vs_headless.md` (the ROS graph and '
            'the headless `ros` model on the same seeds and trials; the timing lines are measured in the graph\'s '
            'bags, from the nodes\' tick reports on `/simu_fastsim/tick_done`):')
        add('')
        add(meta['graph'])
        add('')
        if meta.get('graph_rtf1'):
            add('The same timing measured in a graph run at real time (`--rtf 1 --trials 3 --seeds 0 --markdown '
                'study/graph_timing_rtf1.md`; too few trials for its durations to mean much):')
            add('')
            add('\n'.join(line for line in meta['graph_rtf1'].splitlines() if line.startswith('- ')))
            add('')
        for line in graph_lines(meta.get('graph_numbers')):
            add(f'- {line}')
        add('')
        add('How the graph keeps the timing of real time at any factor: the simulator does not step past a /clock at '
            'which a node\'s tick is due until the node has reported it done and its speed commands have arrived '
            '(the tick barrier, `navstrat_sim/tick_barrier.py`); each tick acts on a scan of the previous step or '
            'newer; and every node publishes without Nagle\'s algorithm, which had held messages back ~40 ms of wall '
            'time (24 steps at factor 20; before these changes the graph\'s trials at factor 20 were about twice '
            'as long as at real time). What the `ros` model simplifies, as the timing lines show: it draws one data '
            'age for all three nodes (the previous step with p 0.4), where the graph\'s gating mostly reads the scan '
            'of its own /clock and the strategies the previous one; and it always applies the strategies\' previous '
            'tick, where in the graph it depends on the nodes\' start-up phases and on which node the scheduler runs '
            'first at a shared /clock.')
        add('')
    add('## Where we agree with the tutorial, and where not')
    add('')
    for line in agreement_lines(g, plan):
        add(f'- {line}')
    if meta.get('graph_numbers'):
        rows = meta['graph_numbers']['rows']
        agree = all(r['mean_difference'][1] <= 0 <= r['mean_difference'][2] for r in rows)
        add(f'- headless runner vs the ROS graph at real_time_factor {meta["graph_numbers"]["rtf"]:g} (DESIGN.md '
            f'section 7 asks that they agree): mean trial durations {"agree within the noise" if agree else "differ"} '
            f'for {", ".join(r["gating"] for r in rows)}, see section 9.')
    add('')
    add('Reproduce: `make study` (the cache makes a second run instant; delete the cache to recompute). '
        'Single runs: `rosrun navigation_strategies experiment --gating qlearning --trials 50 --seed 0`; '
        'grids: `rosrun navigation_strategies sweep --alpha 0.4,0.6,0.8 --trials 30 --seeds 8`.')
    path = out / 'REPORT.md'
    path.write_text('\n'.join(L) + '\n')
    return path


def graph_lines(numbers: dict | None) -> list[str]:
    """The reading of the graph-vs-headless table, from the numbers the benchmark stored beside it."""
    if not numbers:
        return []
    lines = []
    for r in numbers['rows']:
        diff, low, high = r['mean_difference']
        verdict = ('agree within the noise (the interval includes 0)' if low <= 0 <= high
                   else 'differ (the interval excludes 0)')
        line = (f'{r["gating"]}: graph - headless mean duration {diff:+.1f} [{low:+.1f}, {high:+.1f}] s over '
                f'{r["trials"][0]} / {r["trials"][1]} trials: {verdict}; bumps per trial {r["bumps"][0]:.1f} vs '
                f'{r["bumps"][1]:.1f}')
        if 'bumps_difference' in r:
            b, b_low, b_high = r['bumps_difference']
            line += f' ({b:+.1f} [{b_low:+.1f}, {b_high:+.1f}], {"within" if b_low <= 0 <= b_high else "beyond"} the noise)'
        lines.append(line + '.')
    return lines


def q_sentence(q: Group) -> str:
    parts = []
    for state in PINNED_STATES:
        values = np.array([(r.q_values or {}).get(state, (0.0, 0.0)) for r in q.runs])
        diff = ci_mean(values[:, 0] - values[:, 1])
        if diff[1] > 0:
            parts.append(f'{state}: wall follower preferred (Q difference {fmt_ci(diff, 3)})')
        elif diff[2] < 0:
            parts.append(f'{state}: guidance preferred (Q difference {fmt_ci(diff, 3)})')
        else:
            parts.append(f'{state}: no clear preference (Q difference {fmt_ci(diff, 3)})')
    return 'Ours (Q(wall follower) - Q(guidance), t CI over seeds): ' + '; '.join(parts) + '.'


def param_sentence(name: str, groups: Sequence[Group]) -> str:
    means = [(float(grp.label.split('=')[1]), grp.mean_duration()) for grp in groups]
    best = min(means, key=lambda m: m[1][0])
    worst = max(means, key=lambda m: m[1][0])
    separated = best[1][2] < worst[1][1]
    tut = TUTORIAL[name]
    tut_best = min(tut, key=lambda k: tut[k][0])
    return (f'Ours: lowest mean duration at {name} = {best[0]:g}, highest at {worst[0]:g}; '
            + ('their intervals do not overlap.' if separated else 'their intervals overlap: with these seeds the '
               f'{name} values cannot be told apart on duration.')
            + f' Tutorial: lowest at {tut_best:g} (one run each).')


def timing_sentence(g: dict[str, Group]) -> str:
    seeds = {r.info.seed for r in g['qlearning lockstep'].runs}
    parts = []
    for gating in ('qlearning', 'randomPersist'):
        ros = Group(gating, [r for r in g[gating].runs if r.info.seed in seeds])
        lock = g[f'{gating} lockstep']
        diff = ci_mean(lock.per_seed(lambda r: durations(r).mean()) - ros.per_seed(lambda r: durations(r).mean()))
        parts.append(f'{gating}: lockstep minus ros = {fmt_ci(diff)} s, stall episodes {lock.stalls()[0]} (lockstep) vs '
                     f'{ros.stalls()[0]} (ros), timeouts {lock.timeouts()} vs {ros.timeouts()}')
    return 'Mean trial duration, same seeds: ' + '; '.join(parts) + '.'


def paired(a: Group, b: Group) -> tuple[float, float, float]:
    """Mean over seeds of (a's run mean duration - b's), t CI; the runs are paired by seed."""
    assert [r.info.seed for r in a.runs] == [r.info.seed for r in b.runs]
    return ci_mean(a.per_seed(lambda r: durations(r).mean()) - b.per_seed(lambda r: durations(r).mean()))


def random_baseline(g: dict[str, Group], label: str, prefix: str = '') -> Group:
    """randomPersist on the same task as the qlearning variant ``label`` (only the task variants change it)."""
    task = {k: v for k, v in changes_of(label).items() if k in TASK_KEYS} if label != 'defaults' else {}
    return g[f'{prefix}randomPersist {label_of(task)}'] if task else g[f'{prefix}randomPersist defaults']


def variant_sentence(g: dict[str, Group], search: Search | None) -> str:
    base = g['qlearning defaults']
    lower, higher, same = [], [], []
    for label, _, _ in VARIANTS:
        d = paired(g[f'qlearning {label}'], base)
        (lower if d[2] < 0 else higher if d[1] > 0 else same).append(f'{label} ({fmt_ci(d)} s)')
    text = ('Mean trial duration of qlearning with one variant minus with the defaults (paired by seed, t CI): '
            + (f'lower beyond noise: {", ".join(lower)}; ' if lower else 'no variant is lower beyond noise; ')
            + (f'higher: {", ".join(higher)}; ' if higher else '')
            + (f'not distinguishable: {", ".join(same)}' if same else '')).rstrip('; ') + '. '
    if search is not None:
        chosen = g[f'held-out qlearning {search.chosen}']
        defaults = g['held-out qlearning defaults']
        d = paired(chosen, defaults)
        gap = paired(chosen, random_baseline(g, search.chosen, 'held-out '))
        verdict = ('it is faster than the defaults there' if d[2] < 0 else
                   'it is slower than the defaults there' if d[1] > 0 else
                   'it cannot be told from the defaults there')
        text += (f'The greedy search over the robot/learning variants picked **{search.chosen}**; on the '
                 f'{len(search.held_out)} held-out seeds its mean duration is {fmt_ci(chosen.mean_duration())} s vs '
                 f'{fmt_ci(defaults.mean_duration())} s for the defaults (paired difference {fmt_ci(d)} s: {verdict}), '
                 f'and {fmt_ci(gap)} s relative to randomPersist on the same task.')
    return text


def agreement_lines(g: dict[str, Group], plan: Plan) -> list[str]:
    q, rp = g['qlearning'], g['randomPersist']
    lines = []
    first10 = [np.median(durations(r, slice(0, BLOCK))) for r in rp.runs]
    lines.append(f'randomPersist 10-trial median (tutorial 56.28 s): '
                 f'{"agrees" if within(56.28, first10) else "disagrees"} - our single runs range {percentile_range(first10)} s.')
    qd, rd = q.mean_duration(), rp.mean_duration()
    diff = ci_mean(q.per_seed(lambda r: durations(r).mean()) - rp.per_seed(lambda r: durations(r).mean()))
    lines.append('qlearning shorter than randomPersist overall (tutorial: yes, 47.26 / 44.91 vs 56.28 medians): '
                 + ('agrees' if diff[2] < 0 else 'does not agree') + f' (mean durations {fmt(qd[0])} vs {fmt(rd[0])} s, '
                 f'paired difference {fmt_ci(diff)} s).')
    q_blocks = np.array([block_means(r, durations) for r in q.runs])
    r_blocks = np.array([block_means(r, durations) for r in rp.runs])
    ql, rl = ci_mean(q_blocks[:, -1] - q_blocks[:, 0]), ci_mean(r_blocks[:, -1] - r_blocks[:, 0])
    lines.append('improvement from the first to the last 10 trials (tutorial: -39 % and -9 % in the median): '
                 + ('we see a learning effect beyond chance' if ql[2] < 0 and not rl[2] < 0 else
                    'we do not see an improvement beyond chance') + f' (blocks 41-50 minus 1-10: qlearning {fmt_ci(ql)} s, '
                 f'randomPersist {fmt_ci(rl)} s).')
    fb = q.per_seed(lambda r: bumps(r, slice(0, BLOCK)).mean())
    lb = q.per_seed(lambda r: bumps(r, slice(-BLOCK, None)).mean())
    bc = ci_mean(lb - fb)
    lines.append('bumps fall over the trials (tutorial: 4.2 -> 0.4): '
                 + ('agrees in direction' if bc[2] < 0 else 'does not agree') + f' (ours {fmt(fb.mean(), 2)} -> '
                 f'{fmt(lb.mean(), 2)}, change {fmt_ci(bc, 2)}).')
    for name in ('alpha', 'beta', 'gamma'):
        groups = [g[k] for k in g if k.startswith(f'{name}=')]
        inside = [float(grp.label.split('=')[1]) for grp in groups
                  if within(TUTORIAL[name][float(grp.label.split('=')[1])][0], grp.per_seed(lambda r: durations(r).mean()))]
        lines.append(f'{name} study: the tutorial\'s average durations lie within the range of our single runs for '
                     f'{name} = {", ".join(f"{v:g}" for v in inside) if inside else "none of the values"} '
                     f'(of {", ".join(grp.label.split("=")[1] for grp in groups)}); ' + param_sentence(name, groups))
    return lines


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='study', description=__doc__.splitlines()[0])
    parser.add_argument('--out', default='study')
    parser.add_argument('--cache', default='results/study-cache')
    parser.add_argument('--jobs', type=int, default=None, help='local processes (default: the number of cores)')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help='run on the Dask scheduler at ADDRESS (default $DASK_SCHEDULER_ADDRESS if set)')
    parser.add_argument('--seeds', type=int, default=20)
    parser.add_argument('--grid-seeds', type=int, default=6)
    parser.add_argument('--max-trial-duration', type=float, default=300.0)
    parser.add_argument('--main-trials', type=int, default=MAIN_TRIALS, help=argparse.SUPPRESS)  # quick checks only
    parser.add_argument('--grid-trials', type=int, default=GRID_TRIALS, help=argparse.SUPPRESS)
    parser.add_argument('--graph', default=None,
                        help='a Markdown fragment to include (default: <out>/graph_vs_headless.md if it exists, as '
                             'bench/bench_graph_vs_headless.py --record --markdown writes it)')
    args = parser.parse_args(argv)
    try:
        scheduler = scheduler_address(args.scheduler)
        if scheduler is not None and args.jobs is not None:
            raise ClusterError('--jobs and a Dask scheduler exclude each other')
        cluster = connect(scheduler) if scheduler is not None else None
    except ClusterError as err:
        print(f'study: error: {err}', file=sys.stderr)
        return 2
    args.jobs = args.jobs or os.cpu_count() or 1
    with cluster or contextlib.nullcontext():
        return _study(args, cluster)


def _study(args, cluster) -> int:
    out, cache = Path(args.out), Path(args.cache)
    plan = Plan(args.seeds, args.grid_seeds, args.max_trial_duration, args.main_trials, args.grid_trials)
    start = time.monotonic()
    before = len(list((cache / 'runs').glob('*.json'))) if (cache / 'runs').exists() else 0
    total = sum(len(s) for s in plan.groups.values())
    where = f'{args.jobs} jobs' if cluster is None else cluster.describe()
    print(f'study: {total} runs (+ the combination search) into {cache}; {where}', flush=True)
    try:
        groups = run_groups(plan.groups, cache, args.jobs, scheduler=cluster)
        search = search_combination(plan, groups, cache, args.jobs, scheduler=cluster)
    except KeyboardInterrupt:
        print('study: interrupted; finished runs are kept in the cache, run again to resume', file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - a one-line report for the Makefile
        if err.__class__.__name__ == 'Interrupted':
            print('study: interrupted; finished runs are kept in the cache, run again to resume', file=sys.stderr)
            return 130
        raise
    after = len(list((cache / 'runs').glob('*.json')))
    graph_path = Path(args.graph) if args.graph else out / 'graph_vs_headless.md'
    graph = graph_path.read_text() if graph_path.exists() else None
    numbers_path = graph_path.with_suffix('.json')
    rtf1_path = graph_path.with_name('graph_timing_rtf1.md')
    meta = {'date': time.strftime('%Y-%m-%d'), 'ran': after - before, 'wall': time.monotonic() - start,
            'jobs': args.jobs, 'cache': str(cache), 'graph': graph,
            'graph_numbers': json.loads(numbers_path.read_text()) if graph and numbers_path.exists() else None,
            'graph_rtf1': rtf1_path.read_text() if graph and rtf1_path.exists() else None}
    out.mkdir(parents=True, exist_ok=True)
    path = write_report(out, groups, plan, search, meta)
    print(f'study: wrote {path} and its figures in {out}/ ({(time.monotonic() - start) / 60:.1f} min)', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
