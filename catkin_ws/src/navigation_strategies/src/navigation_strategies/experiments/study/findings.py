"""The study's numbers, computed once: the headline, the sections and the agreement list all read them from here.

Pure (numpy, scipy through :mod:`navigation_strategies.analysis.statistics`).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from navigation_strategies.analysis.statistics import (
    bootstrap_over_runs,
    central_range,
    contains,
    mean_ci,
    overlap,
    paired_difference_over_runs,
    proportion_ci,
    within,
)
from navigation_strategies.core.contract import GUIDANCE, WALL_FOLLOWER
from navigation_strategies.experiments.study.contacts import Locator
from navigation_strategies.experiments.study.plan import (
    ALL,
    BLOCK,
    FIRST,
    LAST,
    MAIN_GATINGS,
    WORLDS,
    LEDGER,
    LEDGER_DEFAULTS,
    Group,
    Plan,
    block_means,
    bumps,
    durations,
    ledger_group,
    world_group,
)
from navigation_strategies.experiments.study.reference import (
    ORIGINAL_QLEARNING,
    ORIGINAL_RANDOM_PERSIST,
    TUTORIAL,
)

Interval = tuple[float, float, float]


def fmt(x: float | None, digits: int = 1) -> str:
    if x is None or not math.isfinite(x):
        return 'n/a'
    return f'{x:.{digits}f}'


def fmt_ci(est: Interval, digits: int = 1) -> str:
    return f'{fmt(est[0], digits)} [{fmt(est[1], digits)}, {fmt(est[2], digits)}]'


def fmt_pct_ci(est: Interval) -> str:
    return f'{fmt(100 * est[0], 0)} % [{fmt(100 * est[1], 0)}, {fmt(100 * est[2], 0)}]'


def pct(x: float) -> str:
    return 'n/a' if not math.isfinite(x) else f'{100 * x:+.0f} %'


def percentile_range(sample) -> str:
    low, high = central_range(sample)
    return f'{low:.1f} to {high:.1f}'


def run_means(group: Group, part: slice = ALL, values=durations) -> np.ndarray:
    """Per seed: the mean of ``values`` over the run's trials ``part``."""
    return group.per_seed(lambda r: values(r, part).mean())


# --------------------------------------------------------------------------- the main comparison


@dataclass
class MainFindings:
    """qlearning vs randomPersist on the default world, ``plan.main_trials`` trials (the tutorial's questions)."""

    q_duration: Interval
    rp_duration: Interval
    difference: Interval  # paired by seed, qlearning - randomPersist
    q_bumps: Interval
    rp_bumps: Interval
    q_learn: Interval  # last block minus first block, per seed
    r_learn: Interval
    q_change: np.ndarray  # per seed: relative change of the median, last vs first block
    r_change: np.ndarray
    rp_first_medians: list[float]  # per seed: the median of trials 1-10 (the tutorial's randomPersist run)
    q_bump_first: np.ndarray  # per seed: mean bumps of the first / last block
    q_bump_last: np.ndarray
    bump_change: Interval
    r_bump_change: Interval

    @property
    def faster(self) -> bool:
        return self.difference[2] < 0

    @property
    def slower(self) -> bool:
        return self.difference[1] > 0

    @property
    def learns(self) -> bool:
        return self.q_learn[2] < 0

    @property
    def learns_beyond_chance(self) -> bool:
        return self.learns and not self.r_learn[2] < 0

    @property
    def rp_median_agrees(self) -> bool:
        return within(TUTORIAL['randomPersist_10']['median'], self.rp_first_medians)

    @property
    def bumps_fall(self) -> bool:
        return self.bump_change[2] < 0


def main_findings(q: Group, rp: Group) -> MainFindings:
    q_blocks = np.array([block_means(r, durations) for r in q.runs])
    r_blocks = np.array([block_means(r, durations) for r in rp.runs])
    q_bump_first, q_bump_last = run_means(q, FIRST, bumps), run_means(q, LAST, bumps)
    return MainFindings(
        q_duration=q.mean_duration(), rp_duration=rp.mean_duration(),
        difference=mean_ci(run_means(q) - run_means(rp)),
        q_bumps=q.mean_bumps(), rp_bumps=rp.mean_bumps(),
        q_learn=mean_ci(q_blocks[:, -1] - q_blocks[:, 0]), r_learn=mean_ci(r_blocks[:, -1] - r_blocks[:, 0]),
        q_change=q.first_last_change(), r_change=rp.first_last_change(),
        rp_first_medians=[float(np.median(durations(r, FIRST))) for r in rp.runs],
        q_bump_first=q_bump_first, q_bump_last=q_bump_last,
        bump_change=mean_ci(q_bump_last - q_bump_first),
        r_bump_change=mean_ci(run_means(rp, LAST, bumps) - run_means(rp, FIRST, bumps)),
    )


# --------------------------------------------------------------------------- beside the original system's runs


@dataclass
class Comparison:
    """One figure of the original system's runs beside ours, and the verdict the intervals give."""

    what: str
    ours: str
    original: str
    agrees: bool | None  # None: the study cannot tell (e.g. a figure beyond its trial cap)
    how: str  # why the verdict, in words

    @property
    def verdict(self) -> str:
        return 'cannot be compared' if self.agrees is None else 'agrees' if self.agrees else 'differs'

    def line(self, where: str) -> str:
        return f'{self.what} ({where}): ours {self.ours}, original {self.original}: {self.verdict} ({self.how}).'


def _inside(interval: Interval, value: float, digits: int = 1, unit: str = '') -> tuple[bool, str]:
    inside = contains(interval, value)
    return inside, (f'the original\'s {fmt(value, digits)}{unit} is inside our interval' if inside else
                    f'the original\'s {fmt(value, digits)}{unit} is {"below" if value < interval[1] else "above"} '
                    'our interval')


@dataclass
class BumpDynamics:
    """The bump dynamics of one group (one world, one gating, one run length)."""

    group: Group
    falling: int  # runs whose last-block mean bumps are below their first-block mean
    falling_share: Interval  # falling / runs, exact interval
    last_means: np.ndarray  # per seed: mean bumps of the last block
    low_last: int  # runs whose last-block mean is within the original's low range
    low_last_share: Interval
    bumps: Interval  # bumps per trial: mean over seeds, t CI
    no_bump: Interval  # share of trials without a bump, bootstrap over seeds
    episodes: Interval | None  # immobile contact episodes per trial, t CI over seeds (None: not recorded)
    episodes_by_strategy: dict[int, int]
    places: Counter  # (Place, strategy) -> episodes
    episode_ticks: list[int]


def bump_dynamics(group: Group, locator: Locator | None) -> BumpDynamics:
    first, last = run_means(group, FIRST, bumps), run_means(group, LAST, bumps)
    falling = int((last < first).sum())
    low, high = ORIGINAL_QLEARNING.last10_low
    low_last = int(((last >= low) & (last <= high)).sum())
    recorded = all(r.contact_episodes is not None for r in group.runs)
    episodes = [e for r in group.runs for e in (r.contact_episodes or ())]
    return BumpDynamics(
        group=group, falling=falling, falling_share=proportion_ci(falling, group.n), last_means=last,
        low_last=low_last, low_last_share=proportion_ci(low_last, group.n),
        bumps=group.mean_bumps(),
        no_bump=bootstrap_over_runs([bumps(r) == 0 for r in group.runs], np.mean, seed=11),
        episodes=mean_ci(group.per_seed(lambda r: len(r.contact_episodes) / len(r.trials))) if recorded else None,
        episodes_by_strategy={s: sum(e.strategy == s for e in episodes) for s in (WALL_FOLLOWER, GUIDANCE)},
        places=locator.count(episodes) if (locator is not None and recorded) else Counter(),
        episode_ticks=[e.ticks for e in episodes],
    )


@dataclass
class WorldFindings:
    """One world of the main comparison: the groups of each gating and run length, their dynamics, comparisons."""

    label: str
    world: object  # navstrat_sim.world.World
    dynamics: dict[tuple[str, int], BumpDynamics]  # (gating, trials) -> dynamics
    medians: dict[tuple[str, int], Interval]  # pooled duration median, bootstrap over seeds
    comparisons: list[Comparison] = field(default_factory=list)


def _duration_quantile(q: float):
    return lambda values, axis=-1: np.percentile(values, q, axis=axis)


def world_findings(label: str, world, g: dict[str, Group], plan: Plan) -> WorldFindings:
    locator = Locator(world)
    dynamics, medians = {}, {}
    for gating in MAIN_GATINGS:
        for trials in plan.world_trials:
            grp = g[world_group(gating, label, trials)]
            dynamics[gating, trials] = bump_dynamics(grp, locator)
            part = FIRST if gating == 'randomPersist' else ALL
            medians[gating, trials] = bootstrap_over_runs([durations(r, part) for r in grp.runs], np.median,
                                                          seed=3 + trials)
    found = WorldFindings(label, world, dynamics, medians)
    found.comparisons = original_comparisons(found, g, plan)
    return found


def original_comparisons(w: WorldFindings, g: dict[str, Group], plan: Plan) -> list[Comparison]:
    """Our long qlearning runs and our randomPersist runs on world ``w`` beside the original system's runs."""
    o, orp = ORIGINAL_QLEARNING, ORIGINAL_RANDOM_PERSIST
    trials = plan.long_trials
    q = g[world_group('qlearning', w.label, trials)]
    rp = g[world_group('randomPersist', w.label, trials)]
    dq, drp = w.dynamics['qlearning', trials], w.dynamics['randomPersist', trials]
    runs = [durations(r) for r in q.runs]
    out = []
    median = w.medians['qlearning', trials]
    agrees = overlap(median[1:], o.median[1:])
    out.append(Comparison('qlearning pooled trial duration median, s', f'{fmt_ci(median)} (bootstrap over seeds)',
                          fmt_ci(o.median), agrees, 'the intervals overlap' if agrees else
                          f'the intervals do not overlap: ours is {"lower" if median[2] < o.median[1] else "higher"}'))
    for name, q_value, value in (('1st quartile', 25, o.q1), ('3rd quartile', 75, o.q3), ('90th percentile', 90, o.p90)):
        ours = bootstrap_over_runs(runs, _duration_quantile(q_value), seed=q_value)
        inside, how = _inside(ours, value)
        out.append(Comparison(f'qlearning duration {name}, s', fmt_ci(ours), fmt(value), inside, how))
    longest = float(max(np.concatenate(runs)))
    capped = o.max > plan.max_duration
    out.append(Comparison('qlearning longest trial, s', fmt(longest), fmt(o.max), None if capped else longest >= o.max,
                          f'the study ends trials at {plan.max_duration:g} s' if capped else
                          'ours reaches the original\'s longest' if longest >= o.max else 'ours stays below it'))
    inside, how = _inside(dq.bumps, o.bumps_mean)
    out.append(Comparison('qlearning bumps per trial', f'{fmt_ci(dq.bumps, 2)} (t CI over seeds)',
                          fmt(o.bumps_mean), inside, how))
    inside, how = _inside(dq.no_bump, o.no_bump_share, 2)
    out.append(Comparison('qlearning share of trials without a bump', fmt_pct_ci(dq.no_bump),
                          f'{100 * o.no_bump_share:.0f} %', inside, how.replace(f'{o.no_bump_share:.2f}',
                                                                               f'{100 * o.no_bump_share:.0f} %')))
    theirs = proportion_ci(o.runs_bumps_falling, o.runs)
    agrees = overlap(dq.falling_share[1:], theirs[1:])
    out.append(Comparison(f'qlearning runs whose last-{BLOCK} bumps are below their first-{BLOCK}',
                          f'{dq.falling}/{q.n} ({fmt_pct_ci(dq.falling_share)})',
                          f'{o.runs_bumps_falling}/{o.runs} ({fmt_pct_ci(theirs)})', agrees,
                          'the exact intervals overlap' if agrees else 'the exact intervals do not overlap'))
    theirs = proportion_ci(o.last10_low_runs, o.runs)
    agrees = overlap(dq.low_last_share[1:], theirs[1:])
    low, high = o.last10_low
    out.append(Comparison(f'qlearning runs whose last-{BLOCK} mean bumps are {low:g}-{high:g}',
                          f'{dq.low_last}/{q.n} ({fmt_pct_ci(dq.low_last_share)}; the others up to '
                          f'{fmt(float(dq.last_means.max()))})',
                          f'{o.last10_low_runs}/{o.runs} ({fmt_pct_ci(theirs)}; the other {fmt(o.last10_high)})',
                          agrees, 'the exact intervals overlap' if agrees else 'the exact intervals do not overlap'))
    rmed = w.medians['randomPersist', trials]
    agrees = contains(rmed, orp.median)
    out.append(Comparison(f'randomPersist pooled median of {orp.trials_per_run}-trial runs, s',
                          f'{fmt_ci(rmed)} (trials 1-{BLOCK} of each seed, bootstrap)', fmt(orp.median), agrees,
                          _inside(rmed, orp.median)[1]))
    singles = [float(np.median(durations(r, FIRST))) for r in rp.runs]
    inside_runs = sum(within(m, singles) for m in orp.run_medians)
    out.append(Comparison(f'randomPersist single-run medians ({orp.trials_per_run} trials), s',
                          f'95 % of our runs within {percentile_range(singles)}',
                          ', '.join(fmt(m) for m in orp.run_medians), inside_runs == len(orp.run_medians),
                          f'{inside_runs} of the original\'s {len(orp.run_medians)} inside our range'))
    inside, how = _inside(drp.bumps, orp.bumps_mean)
    out.append(Comparison('randomPersist bumps per trial', f'{fmt_ci(drp.bumps, 2)} (t CI over seeds)',
                          fmt(orp.bumps_mean), inside, how))
    return out


# --------------------------------------------------------------------------- the ledger of mechanisms


def _share_without_bump(values: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(values == 0, axis=axis)


#: The figures of the original's recorded runs the ledger measures each mechanism's effect on: (name, the runs'
#: per-trial values, the statistic of the pooled values, the original's figure).
LEDGER_FIGURES = (
    ('median duration (s)', durations, np.median, ORIGINAL_QLEARNING.median[0]),
    ('1st quartile (s)', durations, _duration_quantile(25), ORIGINAL_QLEARNING.q1),
    ('3rd quartile (s)', durations, _duration_quantile(75), ORIGINAL_QLEARNING.q3),
    ('90th percentile (s)', durations, _duration_quantile(90), ORIGINAL_QLEARNING.p90),
    ('bumps per trial', bumps, np.mean, ORIGINAL_QLEARNING.bumps_mean),
    ('trials without a bump', bumps, _share_without_bump, ORIGINAL_QLEARNING.no_bump_share),
)


@dataclass
class LedgerRow:
    """One mechanism (or the whole profile): the original's value minus the other on each figure, on the same seeds."""

    label: str  # variant=the original's value, or profile=original
    against: str  # variant=the other value, or 'defaults' (the profile)
    where: str  # the practical's lines ('' for the profile)
    default: str  # variant=the value the default takes ('' for the profile)
    default_why: str  # why the default takes it
    effects: list[Interval]  # per LEDGER_FIGURES: the original's value minus the other, paired bootstrap over seeds


@dataclass
class Ledger:
    defaults: list[float]  # per LEDGER_FIGURES: the defaults' pooled figure
    rows: list[LedgerRow]


def mechanism_ledger(g: dict[str, Group]) -> Ledger | None:
    """Each mechanism of the original system alone, and the profile, on the defaults' seeds (None: runs missing)."""
    if LEDGER_DEFAULTS not in g or any(ledger_group(entry.label) not in g for entry in LEDGER):
        return None
    base = g[LEDGER_DEFAULTS]
    rows = []
    for entry in LEDGER:
        by_seed = {r.info.seed: r for r in g[ledger_group(entry.label)].runs}
        pairs = [(by_seed[r.info.seed], r) for r in base.runs if r.info.seed in by_seed]  # (extra, defaults)
        if not entry.extra_runs_are_the_originals:
            pairs = [(default, extra) for extra, default in pairs]
        effects = [paired_difference_over_runs([per_trial(o) for o, _ in pairs], [per_trial(x) for _, x in pairs],
                                               statistic, seed=index)
                   for index, (_, per_trial, statistic, _) in enumerate(LEDGER_FIGURES)]
        m = entry.mechanism
        rows.append(LedgerRow(entry.label, entry.against, m.where if m else '',
                              f'{m.variant}={m.default_value}' if m else '', m.default_why if m else '', effects))
    defaults = [float(statistic(np.concatenate([per_trial(r) for r in base.runs])))
                for _, per_trial, statistic, _ in LEDGER_FIGURES]
    return Ledger(defaults, rows)


# --------------------------------------------------------------------------- all of it


@dataclass
class Findings:
    main: MainFindings | None  # None: the main runs are not all there (a report from a partial cache)
    worlds: list[WorldFindings]  # the worlds whose main runs are all there


def compute_findings(g: dict[str, Group], plan: Plan, worlds: list[tuple[str, object]] | None = None) -> Findings:
    """Every number the headline, the sections and the agreement list share. ``worlds``: (label, World) pairs of
    :data:`~navigation_strategies.experiments.study.plan.WORLDS` (loaded if None)."""
    if worlds is None:
        from navstrat_sim.world import DEFAULT_WORLD, load_world  # noqa: PLC0415

        worlds = [(label, load_world(name or DEFAULT_WORLD)) for label, name in WORLDS]
    main = main_findings(g['qlearning'], g['randomPersist']) if 'qlearning' in g and 'randomPersist' in g else None
    return Findings(main, [world_findings(label, world, g, plan) for label, world in worlds
                           if all(world_group(gating, label, trials) in g
                                  for gating in MAIN_GATINGS for trials in plan.world_trials)])
