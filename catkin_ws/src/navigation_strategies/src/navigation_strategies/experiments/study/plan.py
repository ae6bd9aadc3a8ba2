"""The study's runs: which specs, grouped by combination (one run per seed), run or read from the sweep cache.

The runs (every one a headless run, ``ros`` timing unless said otherwise):

* main: qlearning and randomPersist, ``main_trials`` (50) and ``long_trials`` (100) trials, ``seeds`` seeds, on
  each world of :data:`WORLDS` (the default one and the flat-ended one); a run's first k trials do not depend on
  how many follow, so the 50-trial runs are the first 50 trials of the 100-trial ones;
* timing: the same two with ``lockstep`` timing, 50 trials, ``grid_seeds`` seeds;
* alpha / beta / gamma: qlearning, ``grid_trials`` (30, the tutorial's), one parameter varied at a time from
  (0.4, 8, 0.9), ``grid_seeds`` seeds;
* variants: each alone, qlearning, ``grid_trials``, ``grid_seeds`` seeds (with randomPersist too where the variant
  changes the task or the strategies, not only the learning); then the greedy combination search
  (:func:`search_combination`) and its check on held-out seeds;
* ledger: each of the original system's mechanisms, qlearning, ``main_trials`` trials, ``grid_seeds`` seeds, at the
  value the defaults do not take (:data:`LEDGER`), and the original profile.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navigation_strategies.analysis.statistics import mean_ci
from navigation_strategies.core.contract import MECHANISMS, PROFILES, TRIAL_BLOCK, Mechanism
from navigation_strategies.engine.run import RunResult
from navigation_strategies.experiments.pool import DEFAULT_BATCH
from navigation_strategies.experiments.specs import RunSpec
from navigation_strategies.experiments.sweep import SweepPlan, load_record, result_spec, run_key, run_sweep
from navigation_strategies.io import results_csv as results
from navigation_strategies.io.results_csv import block_label

MAIN_TRIALS = 50
LONG_TRIALS = 100
GRID_TRIALS = 30
BLOCK = TRIAL_BLOCK
#: (label, RunSpec.world): the worlds of the main comparison; '' is the default world (the original bitmap's
#: walls in 1-unit pixels), entonnoir_flat the earlier geometry whose arms end in flat faces.
WORLDS = (('entonnoir', ''), ('entonnoir_flat', 'entonnoir_flat'))
DEFAULT_WORLD_LABEL = WORLDS[0][0]
MAIN_GATINGS = ('qlearning', 'randomPersist')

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


class LedgerEntry(NamedTuple):
    """A row of the ledger: the original's value of a mechanism (or the original profile) against the other value.

    ``changes``: the settings of its extra runs, from the defaults (the defaults' runs are its other side);
    ``mechanism``: the mechanism (None for the profile).
    """

    label: str
    changes: dict[str, str]
    mechanism: Mechanism | None

    @property
    def extra_runs_are_the_originals(self) -> bool:
        """The extra runs take the original's value (the defaults the other); else the defaults take it."""
        return self.mechanism is None or self.mechanism.non_default_value == self.mechanism.value

    @property
    def against(self) -> str:
        """What the original's value is measured against: ``variant=other value``, or the defaults (the profile)."""
        return 'defaults' if self.mechanism is None else f'{self.mechanism.variant}={self.mechanism.other}'


#: The ledger of the original system's mechanisms (core.contract.MECHANISMS): each alone, then all of them (the
#: original profile), qlearning, ``main_trials`` trials, ``grid_seeds`` seeds, on the same seeds as the defaults. Each
#: mechanism's effect is its original value minus its other value, whichever the default takes: the extra runs are
#: the value the defaults do not take.
LEDGER = (*(LedgerEntry(f'{m.variant}={m.value}', {m.variant: m.non_default_value}, m) for m in MECHANISMS),
          LedgerEntry('profile=original', dict(PROFILES['original']), None))
LEDGER_DEFAULTS = 'ledger defaults'
PARAMETER_GRID = (('alpha', (0.4, 0.6, 0.8)), ('beta', (0.1, 1.0, 8.0)), ('gamma', (0.1, 0.5, 0.9)))


# --------------------------------------------------------------------------- per-run values


def durations(run: RunResult, part: slice = slice(None)) -> np.ndarray:
    """The trial durations as the tutorial's tables give them (truncated to 2 decimals)."""
    return np.array(results.truncated_durations(t.duration for t in run.trials[part]))


def bumps(run: RunResult, part: slice = slice(None)) -> np.ndarray:
    return np.array([t.bumps for t in run.trials[part]], dtype=float)


FIRST = slice(0, BLOCK)
LAST = slice(-BLOCK, None)
ALL = slice(None)


def block_means(run: RunResult, values: Callable[[RunResult], np.ndarray]) -> list[float]:
    v = values(run)
    return [float(v[i:i + BLOCK].mean()) for i in range(0, len(v), BLOCK)]


def last_block_label(trials: int) -> str:
    return block_label(max(1, trials - BLOCK + 1), trials)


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

    @property
    def trials_per_run(self) -> int:
        return min((len(r.trials) for r in self.runs), default=0)

    def per_seed(self, fn) -> np.ndarray:
        return np.array([fn(r) for r in self.runs], dtype=float)

    def mean_duration(self) -> tuple[float, float, float]:
        return mean_ci(self.per_seed(lambda r: durations(r).mean()))

    def mean_bumps(self) -> tuple[float, float, float]:
        return mean_ci(self.per_seed(lambda r: bumps(r).mean()))

    def timeouts(self) -> int:
        return sum(t.timed_out for r in self.runs for t in r.trials)

    def stalls(self) -> tuple[int, int]:
        """(stall episodes, trials with a stall)."""
        return (sum(t.stalls for r in self.runs for t in r.trials),
                sum(t.stalls > 0 for r in self.runs for t in r.trials))

    def trials(self) -> int:
        return sum(len(r.trials) for r in self.runs)

    def first_last_change(self) -> np.ndarray:
        """Per seed: relative change of the median duration, last 10 vs first 10 (the tutorial's comparison)."""
        return self.per_seed(lambda r: change(np.median(durations(r, FIRST)), np.median(durations(r, LAST))))

    def pooled(self, part: slice, values=durations) -> np.ndarray:
        return np.concatenate([values(r, part) for r in self.runs])

    def seed_subset(self, seeds: Sequence[int]) -> Group:
        keep = set(seeds)
        return Group(self.label, [r for r in self.runs if r.info.seed in keep])


# --------------------------------------------------------------------------- the plan


def default_spec(trials: int, max_duration: float) -> RunSpec:
    return RunSpec(trials=trials, max_trial_duration=max_duration)


def ledger_group(label: str) -> str:
    """The label of a ledger group (its extra runs): ``ledger bumper_reading=latest``."""
    return f'ledger {label}'


def world_group(gating: str, world: str, trials: int) -> str:
    """The label of a main-comparison group: ``qlearning entonnoir_flat 100``."""
    return f'{gating} {world} {trials}'


class Plan:
    def __init__(self, seeds: int, grid_seeds: int, max_duration: float, main_trials: int = MAIN_TRIALS,
                 grid_trials: int = GRID_TRIALS, long_trials: int = LONG_TRIALS):
        self.main_trials, self.grid_trials, self.long_trials = main_trials, grid_trials, long_trials
        self.main_seeds = list(range(seeds))
        self.grid_seeds = list(range(grid_seeds))
        self.max_duration = max_duration
        base = default_spec(main_trials, max_duration)
        grid = default_spec(grid_trials, max_duration)
        self.groups: dict[str, list[RunSpec]] = {}
        self.groups['qlearning'] = [base.with_(seed=s) for s in self.main_seeds]
        self.groups['randomPersist'] = [base.with_(gating='randomPersist', seed=s) for s in self.main_seeds]
        for label, world in WORLDS:
            for gating in MAIN_GATINGS:
                for trials in self.world_trials:
                    self.groups[world_group(gating, label, trials)] = [
                        base.with_(gating=gating, world=world, trials=trials, seed=s) for s in self.main_seeds]
        for gating in MAIN_GATINGS:
            self.groups[f'{gating} lockstep'] = [base.with_(gating=gating, timing='lockstep', seed=s)
                                                 for s in self.grid_seeds]
        for name, values in PARAMETER_GRID:
            for value in values:
                self.groups[f'{name}={value:g}'] = [grid.with_(**{name: value}, seed=s) for s in self.grid_seeds]
        # The defaults at the grids' length: the first trials of the main runs (see run_groups), not run again.
        self.groups['qlearning defaults'] = [grid.with_(seed=s) for s in self.grid_seeds]
        self.groups['randomPersist defaults'] = [grid.with_(gating='randomPersist', seed=s) for s in self.grid_seeds]
        # The ledger's defaults are the first seeds of the main runs (the same specs: not run again).
        self.groups[LEDGER_DEFAULTS] = [base.with_(seed=s) for s in self.grid_seeds]
        for entry in LEDGER:
            self.groups[ledger_group(entry.label)] = [base.with_(**entry.changes, seed=s) for s in self.grid_seeds]
        for label, changes, with_random in VARIANTS:
            self.groups[f'qlearning {label}'] = [grid.with_(**changes, seed=s) for s in self.grid_seeds]
            if with_random:
                self.groups[f'randomPersist {label}'] = [grid.with_(gating='randomPersist', **changes, seed=s)
                                                         for s in self.grid_seeds]

    @property
    def world_groups(self) -> list[str]:
        """The labels of the main comparison's groups on every world."""
        return [world_group(gating, label, trials) for label, _ in WORLDS for gating in MAIN_GATINGS
                for trials in self.world_trials]

    @property
    def world_trials(self) -> tuple[int, ...]:
        """The run lengths of the main comparison on each world (the main one, then the long one)."""
        return tuple(dict.fromkeys((self.main_trials, self.long_trials)))

    def grid_specs(self, changes: dict, seeds: Sequence[int] | None = None, gating: str = 'qlearning') -> list[RunSpec]:
        grid = default_spec(self.grid_trials, self.max_duration)
        return [grid.with_(gating=gating, **changes, seed=s) for s in (self.grid_seeds if seeds is None else seeds)]

    @property
    def held_out_seeds(self) -> list[int]:
        n = len(self.grid_seeds)
        return list(range(n, 2 * n))

    def size(self) -> tuple[int, int]:
        """(distinct runs, trials) the plan asks for, before the search (runs derived from longer ones included)."""
        specs = {s for specs in self.groups.values() for s in specs}
        return len(specs), sum(s.trials for s in specs)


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


def search_combination(plan: Plan, groups: dict[str, Group], cache: Path, jobs: int, *,
                       run: bool = True, scheduler=None, batch: int = DEFAULT_BATCH) -> Search | None:
    """Greedy forward selection among ROBOT_VARIANTS on the grid seeds, then the winner on held-out seeds.

    Start from the best single variant; add the remaining variant that lowers the score most; stop when none lowers
    it. The selection is made on the grid seeds, so its score there is optimistic; the report judges it on the next
    seeds (held out), against the defaults on the same seeds.
    """
    if any(f'qlearning {label}' not in groups for label in ROBOT_VARIANTS):
        return None  # (only without running: the single variants are not all in the cache)
    known = {result_spec(r): r for grp in groups.values() for r in grp.runs if math.isfinite(r.sim_time)}
    singles = sorted((score(groups[f'qlearning {label}']), label) for label in ROBOT_VARIANTS)
    best_score, chosen = singles[0]
    steps = [(label, sc, label == chosen) for sc, label in singles]
    remaining = [label for label in ROBOT_VARIANTS if label != chosen]
    while remaining:
        candidates = {label_of({**changes_of(chosen), **changes_of(extra)}): extra for extra in remaining}
        new = run_groups({f'qlearning {c}': plan.grid_specs(changes_of(c)) for c in candidates}, cache, jobs, known,
                         run=run, scheduler=scheduler, batch=batch)
        if len(new) < len(candidates):
            return None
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
    found = run_groups(checks, cache, jobs, known, run=run, scheduler=scheduler, batch=batch)
    if len(found) < len(checks):
        return None
    groups.update(found)
    return Search(steps, chosen, held)


def _longer(spec: RunSpec, specs) -> RunSpec | None:
    """The longest spec of ``specs`` that differs from ``spec`` only by more trials (its first trials are ``spec``'s)."""
    longer = [o for o in specs if o.trials > spec.trials and o.with_(trials=spec.trials) == spec]
    return max(longer, key=lambda o: o.trials, default=None)


def truncated(result: RunResult, trials: int) -> RunResult:
    """The first ``trials`` trials of a run, as the run of that length gives them (Q-values unknown: None)."""
    info = dataclasses.replace(result.info, nb_trials=trials)
    episodes = result.contact_episodes
    if episodes is not None:
        episodes = [e for e in episodes if e.trial <= trials]
    return RunResult(info, result.timing, result.trials[:trials], None, math.nan, math.nan, 0, 0,
                     contact_episodes=episodes)


def run_order(specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The order to run ``specs`` in: the longest runs (the main comparison) first, the default world's before the
    others', each world's seed by seed (so an interrupted study leaves whole seeds behind); then the rest as given."""
    longest = max((s.trials for s in specs), default=0)

    def key(item):
        index, spec = item
        return (0, spec.world != '', spec.seed, index) if spec.trials == longest else (1, 0, 0, index)

    return [spec for _, spec in sorted(enumerate(specs), key=key)]


def run_groups(groups: dict[str, list[RunSpec]], cache: Path, jobs: int, known: dict | None = None, *,
               run: bool = True, partial: Sequence[str] = (), scheduler=None,
               batch: int = DEFAULT_BATCH) -> dict[str, Group]:
    """Runs (or reads from the cache) every spec of the groups; a spec whose trials are the first ones of a longer
    run of the plan (or of ``known``, spec -> result) is taken from that run.

    ``scheduler``: a connected Dask cluster (or None: ``jobs`` local processes). ``run=False``: only what the cache
    already holds; a group with a run missing is left out of the result, except
    the groups named in ``partial``, kept with the seeds there are (2 at least).
    """
    known = dict(known or {})
    specs = list(dict.fromkeys(s for specs in groups.values() for s in specs))
    derived = {s: _longer(s, list(specs) + list(known)) for s in specs}
    to_run = run_order([s for s in specs if derived[s] is None and s not in known])
    if to_run and run:
        done = run_sweep(SweepPlan(to_run), cache, jobs=jobs, progress=True, scheduler=scheduler, batch=batch)
        known.update(zip(SweepPlan(to_run).specs, done))
    elif to_run:
        for spec in to_run:
            record = load_record(Path(cache) / 'runs' / f'{run_key(spec)}.json')
            if record is not None:
                known[spec] = record
    for s in specs:
        if derived[s] is not None and s not in known and derived[s] in known:
            known[s] = truncated(known[derived[s]], s.trials)
    found = {}
    for label, group_specs in groups.items():
        runs = [known[s] for s in group_specs if s in known]
        if len(runs) == len(group_specs) or (label in partial and len(runs) >= 2):
            found[label] = Group(label, runs)
    return found
