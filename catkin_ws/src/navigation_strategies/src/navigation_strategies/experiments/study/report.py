"""``study/REPORT.md``: the sections of the study's report, each a function adding Markdown lines.

Every number comes from :mod:`.findings` (computed once) or from the groups directly; the headline and the
agreement list read the same :class:`~.findings.Findings` as the sections.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from navstrat_sim.world import DEFAULT_GOAL_RADIUS, DEFAULT_WORLD, resolve_world_path
from navigation_strategies.analysis.statistics import bootstrap_over_runs, mean_ci, quartiles, within
from navigation_strategies.core.contract import GUIDANCE, PINNED_STATES, RUN_DEFAULTS, STRATEGY_NAMES, WALL_FOLLOWER
from navigation_strategies.engine.run import CONTACT_EPISODE_TICKS
from navigation_strategies.engine.timing import P_LATE, P_OLD
from navigation_strategies.experiments.specs import world_digest
from navigation_strategies.experiments.study import figures
from navigation_strategies.experiments.study.contacts import TIP_REACH, places_by_episodes
from navigation_strategies.experiments.study.findings import (
    LEDGER_FIGURES,
    Findings,
    WorldFindings,
    compute_findings,
    fmt,
    fmt_ci,
    fmt_pct_ci,
    mechanism_ledger,
    pct,
    percentile_range,
    run_means,
)
from navigation_strategies.experiments.study.plan import (
    ALL,
    BLOCK,
    DEFAULT_WORLD_LABEL,
    FIRST,
    LAST,
    MAIN_GATINGS,
    PARAMETER_GRID,
    WORLDS,
    ROBOT_VARIANTS,
    TASK_KEYS,
    VARIANTS,
    Group,
    Plan,
    Search,
    block_label,
    block_means,
    bumps,
    change,
    changes_of,
    durations,
    label_of,
    last_block_label,
    world_group,
)
from navigation_strategies.experiments.study.reference import (
    ORIGINAL_QLEARNING,
    ORIGINAL_RANDOM_PERSIST,
    ORIGINAL_SOURCE,
    TUTORIAL,
)

#: The tutorial's settings alpha, beta, gamma: our defaults, and those of the original system's qlearning runs.
DEFAULT_PARAMETERS = (RUN_DEFAULTS.alpha, RUN_DEFAULTS.beta, RUN_DEFAULTS.gamma)
DEFAULT_PARAMETERS_TEXT = 'alpha {:g}, beta {:g}, gamma {:g}'.format(*DEFAULT_PARAMETERS)
#: The change of the median from the first to the last block of each of the tutorial's runs, in whole percent.
TUTORIAL_CHANGES = tuple(round(change(run['first'][0], run['last'][0]), 2) for run in TUTORIAL['qlearning_runs'])
#: The tutorial's average bumps in its first and its last block: (first, last) of run 1, of run 2.
TUTORIAL_BUMP_BLOCKS = ((TUTORIAL['bumps']['first'][0], TUTORIAL['bumps']['last'][0]),
                        (TUTORIAL['bumps']['first_2'], TUTORIAL['bumps']['last_2']))


ALPHAS = ','.join(f'{v:g}' for v in dict(PARAMETER_GRID)['alpha'])  # the study's alpha grid, as a sweep takes it


def percent(fraction: float) -> str:
    return f'{100 * fraction:.0f} %'


def bump_blocks_text(blocks=TUTORIAL_BUMP_BLOCKS) -> str:
    """'4.2 -> 0.4 and 5.4 -> 0.5'."""
    return ' and '.join(f'{first:g} -> {last:g}' for first, last in blocks)


#: The report's sections, in order (headings without their numbers); the smoke test checks them.
SECTIONS = (
    'Headline findings',
    'randomPersist (tutorial question 1)',
    'Q-learning: first 10 vs last 10 trials (tutorial question 4)',
    'Learning curve by blocks of 10 trials',
    'Bumps into walls',
    'Q-values of the pinned states',
    'alpha, beta, gamma',
    'Variants',
    'Timing models: ros vs lockstep',
    'ROS graph vs headless',
    'Beside the original system\'s recorded runs',
    'Bump dynamics and immobile contacts on the two worlds',
    'Where we agree with the tutorial and the original system, and where not',
)


def section_number(title: str) -> int:
    return SECTIONS.index(title)


@dataclass
class Meta:
    """How the report was made (not results)."""

    date: str
    ran: int  # runs computed by this invocation
    wall: float  # s of wall time of this invocation
    jobs: int  # worker processes
    cache: str
    batch: int  # the most runs per batch of this invocation (--batch)
    cores: int = field(default_factory=lambda: os.cpu_count() or 1)
    graph: str | None = None  # the graph-vs-headless Markdown fragment
    graph_numbers: dict | None = None
    graph_rtf1: str | None = None
    original_nodes: str | None = None  # bench/bench_original_nodes.py's Markdown (the practical's nodes, our simulator)
    complete: bool = True  # False: written from a partial cache


class Report:
    """Collects the report's lines; ``section`` numbers the headings."""

    def __init__(self, out: Path) -> None:
        self.out = out  # where the figures go
        self.lines: list[str] = []

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def para(self, text: str) -> None:
        self.lines.extend((text, ''))

    def section(self, title: str, suffix: str = '') -> None:
        """A heading of SECTIONS, numbered by its place there (the headline has no number)."""
        number = section_number(title)
        self.add(f'## {number}. {title}{suffix}' if number else f'## {title}{suffix}', '')

    def missing(self, g: dict[str, Group], labels: Sequence[str]) -> bool:
        """True (and says so) when a group the section needs is not in ``g`` (a report from a partial cache)."""
        absent = [label for label in labels if label not in g]
        if absent:
            self.para(f'Not in this report: the runs of {", ".join(absent[:4])}{" ..." if len(absent) > 4 else ""} '
                      'are not all in the cache yet (`make study` computes them).')
        return bool(absent)

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]], title: str = '') -> None:
        if title:
            self.add(f'**{title}**', '')
        self.add('| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header))
        self.add(*('| ' + ' | '.join(row) + ' |' for row in rows))
        self.add('')

    def text(self) -> str:
        return '\n'.join(self.lines) + '\n'


# --------------------------------------------------------------------------- what each part needs

MAIN = ('qlearning', 'randomPersist')
LOCKSTEP = ('qlearning lockstep', 'randomPersist lockstep')
VARIANT_GROUPS = ('qlearning defaults', 'randomPersist defaults',
                  *(f'qlearning {label}' for label, _, _ in VARIANTS),
                  *(f'randomPersist {label}' for label, _, with_random in VARIANTS if with_random))


def parameter_labels() -> list[str]:
    return [f'{name}={value:g}' for name, values in PARAMETER_GRID for value in values]


# --------------------------------------------------------------------------- sentences shared by sections


def timing_sentence(g: dict[str, Group]) -> str:
    seeds = [r.info.seed for r in g['qlearning lockstep'].runs]
    parts = []
    for gating in MAIN_GATINGS:
        ros = g[gating].seed_subset(seeds)
        lock = g[f'{gating} lockstep']
        diff = mean_ci(run_means(lock) - run_means(ros))
        parts.append(f'{gating}: lockstep minus ros = {fmt_ci(diff)} s, stall episodes {lock.stalls()[0]} (lockstep) vs '
                     f'{ros.stalls()[0]} (ros), timeouts {lock.timeouts()} vs {ros.timeouts()}')
    return 'Mean trial duration, same seeds: ' + '; '.join(parts) + '.'


def paired(a: Group, b: Group) -> tuple[float, float, float]:
    """Mean over seeds of (a's run mean duration - b's), t CI; the runs are paired by seed."""
    if [r.info.seed for r in a.runs] != [r.info.seed for r in b.runs]:
        msg = f'{a.label} and {b.label} do not have the same seeds'
        raise ValueError(msg)
    return mean_ci(run_means(a) - run_means(b))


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


def q_sentence(q: Group) -> str:
    parts = []
    for state in PINNED_STATES:
        values = np.array([(r.q_values or {}).get(state, (0.0, 0.0)) for r in q.runs])
        diff = mean_ci(values[:, 0] - values[:, 1])
        if diff[1] > 0:
            parts.append(f'{state}: wall follower preferred (Q difference {fmt_ci(diff, 3)})')
        elif diff[2] < 0:
            parts.append(f'{state}: guidance preferred (Q difference {fmt_ci(diff, 3)})')
        else:
            parts.append(f'{state}: no clear preference (Q difference {fmt_ci(diff, 3)})')
    return 'Ours (Q(wall follower) - Q(guidance), t CI over seeds): ' + '; '.join(parts) + '.'


def param_groups(g: dict[str, Group], name: str) -> list[Group]:
    return [g[f'{name}={value:g}'] for pname, values in PARAMETER_GRID if pname == name for value in values]


def param_value(group: Group) -> float:
    return float(group.label.split('=')[1])


def param_sentence(name: str, groups: Sequence[Group]) -> str:
    means = [(param_value(grp), grp.mean_duration()) for grp in groups]
    best = min(means, key=lambda m: m[1][0])
    worst = max(means, key=lambda m: m[1][0])
    separated = best[1][2] < worst[1][1]
    tut = TUTORIAL[name]
    tut_best = min(tut, key=lambda k: tut[k][0])
    return (f'Ours: lowest mean duration at {name} = {best[0]:g}, highest at {worst[0]:g}; '
            + ('their intervals do not overlap.' if separated else 'their intervals overlap: with these seeds the '
               f'{name} values cannot be told apart on duration.')
            + f' Tutorial: lowest at {tut_best:g} (one run each).')


def includes_zero(interval: Sequence[float]) -> bool:
    """Whether a ``(difference, low, high)`` interval includes 0: the difference is within the noise."""
    _, low, high = interval
    return low <= 0 <= high


def graph_lines(numbers: dict | None) -> list[str]:
    """The reading of the graph-vs-headless table, from the numbers the benchmark stored beside it."""
    if not numbers:
        return []
    lines = []
    for r in numbers['rows']:
        diff, low, high = r['mean_difference']
        verdict = ('agree within the noise (the interval includes 0)' if includes_zero(r['mean_difference'])
                   else 'differ (the interval excludes 0)')
        line = (f'{r["gating"]}: graph - headless mean duration {diff:+.1f} [{low:+.1f}, {high:+.1f}] s over '
                f'{r["trials"][0]} / {r["trials"][1]} trials: {verdict}; bumps per trial {r["bumps"][0]:.1f} vs '
                f'{r["bumps"][1]:.1f}')
        if 'bumps_difference' in r:
            b, b_low, b_high = r['bumps_difference']
            noise = 'within' if includes_zero(r['bumps_difference']) else 'beyond'
            line += f' ({b:+.1f} [{b_low:+.1f}, {b_high:+.1f}], {noise} the noise)'
        lines.append(line + '.')
    return lines


def learning_sentence(f: Findings, plan: Plan) -> str:
    m = f.main
    last = last_block_label(plan.main_trials)
    return (f'Block of trials {last} minus block {block_label(1, BLOCK)} (mean duration, per seed): '
            f'qlearning {fmt_ci(m.q_learn)} s, randomPersist (which does not learn: the chance level) '
            f'{fmt_ci(m.r_learn)} s. '
            + ('Q-learning improves beyond chance.' if m.learns_beyond_chance else
               'Both decrease, so the decrease is not specific to learning.' if m.learns else
               'Q-learning shows no improvement that its interval can tell from zero.'))


def episodes_text(d) -> str:
    return 'not recorded' if d.episodes is None else fmt_ci(d.episodes, 2)


def world_dynamics_sentence(w: WorldFindings, plan: Plan) -> str:
    d = w.dynamics['qlearning', plan.long_trials]
    r = w.dynamics['randomPersist', plan.long_trials]
    return (f'{w.label}: in {d.falling}/{d.group.n} qlearning runs of {plan.long_trials} trials the last-{BLOCK} '
            f'bumps are below the first-{BLOCK}; last-{BLOCK} means {fmt(float(np.median(d.last_means)), 1)} '
            f'(median; {d.low_last}/{d.group.n} runs within {ORIGINAL_QLEARNING.last10_low[0]:g}-'
            f'{ORIGINAL_QLEARNING.last10_low[1]:g}); bumps per trial {fmt_ci(d.bumps, 2)} (randomPersist '
            f'{fmt_ci(r.bumps, 2)}); immobile contact episodes per trial {episodes_text(d)} (randomPersist '
            f'{episodes_text(r)})')


# --------------------------------------------------------------------------- the sections


def header(rep: Report, g: dict[str, Group], plan: Plan, meta: Meta) -> None:
    seeds = len(plan.main_seeds)
    unique = {id(r): r for x in g.values() for r in x.runs if math.isfinite(r.sim_time)}
    total_sim = sum(r.sim_time for r in unique.values())
    run_wall = sum(r.wall_time for r in unique.values())
    processes = max(1, min(meta.jobs, meta.cores))
    rep.add('# navstrat study: the tutorial\'s analysis, headless, over many seeds', '')
    rep.para(
        f'Generated by `make study` (`python -m navigation_strategies.experiments.study`) on {meta.date}: '
        f'{len(unique)} runs, {sum(len(r.trials) for r in unique.values())} trials, {total_sim / 3600:.1f} h of '
        f'simulated time, which took {run_wall / 60:.0f} min of compute (the runs\' own wall times: about '
        f'{run_wall / 60 / processes:.0f} min with {meta.jobs} worker process{"es" if meta.jobs != 1 else ""} on this '
        f'{meta.cores}-core machine, {total_sim / run_wall if run_wall > 0 else math.nan:.0f} simulated s per s per '
        f'process). '
        + (f'This invocation computed {meta.ran} run{"s" if meta.ran != 1 else ""} in {meta.wall / 60:.1f} min, in '
           f'batches of up to {meta.batch} run{"s" if meta.batch != 1 else ""} (`--batch`); the others came from the '
           if meta.ran else f'This invocation ({meta.wall / 60:.1f} min) computed no run: all came from the ')
        + f'cache (`{meta.cache}`; delete it to recompute everything).'
        + ('' if meta.complete else ' **This report was written from a partial cache (`--from-cache`): the sections '
           'whose runs are missing say so.**'))
    rep.para(
        'Set-up. Every run is the headless runner (`rosrun navigation_strategies experiment`): the same simulator, '
        'strategies and gating code as the ROS nodes, with the `ros` timing model (docs/timing.md) unless a table '
        f'says `lockstep`. The world is the default one, `{DEFAULT_WORLD.name}` (the original bitmap\'s walls in '
        f'1-unit pixels: staircase arms), except in the sections that compare it with '
        f'`{resolve_world_path(WORLDS[1][1]).name}` (the earlier geometry, arms ending in flat faces). Defaults as the '
        f'tutorial: {DEFAULT_PARAMETERS_TEXT}, goal radius {DEFAULT_GOAL_RADIUS:g}, start heading '
        f'{RUN_DEFAULTS.start_heading} in [0, 2 pi), the strategies\' rules `wall_rules={RUN_DEFAULTS.wall_rules}` '
        f'and `guidance_rules={RUN_DEFAULTS.guidance_rules}` (section 10 says why each default of the original\'s '
        f'mechanisms is what it is). **`max_trial_duration` is lowered to {plan.max_duration:g} s for '
        f'the whole study** (the default is {RUN_DEFAULTS.max_trial_duration:g} s) to bound the simulated time; a '
        'trial that reaches it counts with that duration, and the timeouts are reported. '
        f'Main comparison: {seeds} seeds x {plan.main_trials} trials per gating, and {seeds} seeds x {plan.long_trials} '
        f'trials on each world (a run\'s first {plan.main_trials} trials are the same whatever follows, so the '
        f'{plan.main_trials}-trial runs are the first trials of the {plan.long_trials}-trial ones); parameter and '
        f'variant grids: {len(plan.grid_seeds)} seeds each. Seeds are 0..n-1; the numbers below are for those '
        'seeds, and are not tuned to anything. Intervals are 95 % intervals: "t CI" of a mean over seeds (each '
        'seed is one independent run), "bootstrap CI" resamples seeds, "exact" is the Clopper-Pearson interval of '
        'a proportion of runs.')


def headline(rep: Report, f: Findings, g: dict[str, Group], plan: Plan, timing_text: str | None,
             variant_text: str | None) -> None:
    m = f.main
    rep.section('Headline findings')
    n = len(m.q_change) if m is not None else 0
    threshold = TUTORIAL_CHANGES[0]  # the first run's drop
    items = [] if m is None else [
        f'**Q-learning vs randomPersist.** Mean trial duration over {plan.main_trials} trials: qlearning '
        f'{fmt_ci(m.q_duration)} s, randomPersist {fmt_ci(m.rp_duration)} s (t CI over {n} seeds); paired by '
        f'seed, qlearning minus randomPersist = {fmt_ci(m.difference)} s: qlearning is '
        + ('**faster** (the interval excludes 0).' if m.faster else
           '**slower** (the interval excludes 0).' if m.slower else '**not distinguishable** (the interval contains 0).')
        + f' Bumps per trial: qlearning {fmt_ci(m.q_bumps, 2)}, randomPersist {fmt_ci(m.rp_bumps, 2)}.',
        '**Improvement over trials.** ' + learning_sentence(f, plan),
        f'**The tutorial\'s single-run comparison is mostly noise.** The tutorial found the median of the last '
        f'{BLOCK} trials {percent(-TUTORIAL_CHANGES[0])} (run 1) and {percent(-TUTORIAL_CHANGES[1])} (run 2) below the '
        f'first {BLOCK}. Per seed we get a median change of {pct(np.median(m.q_change))} for qlearning (seeds with a '
        f'decrease: {int((m.q_change < 0).sum())}/{n}; with a decrease of {percent(-threshold)} or more: '
        f'{int((m.q_change <= threshold).sum())}/{n}) and {pct(np.median(m.r_change))} for randomPersist '
        f'({int((m.r_change < 0).sum())}/{n} decrease, {int((m.r_change <= threshold).sum())}/{n} by '
        f'{percent(-threshold)} or more) - a {BLOCK}-trial median moves that much between blocks by chance alone.',
    ]
    if timing_text:
        items.append('**Timing model.** ' + timing_text)
    if variant_text:
        items.append('**Variants.** ' + variant_text)
    for w in f.worlds:
        agree = [c.what for c in w.comparisons if c.agrees]
        differ = [c.what for c in w.comparisons if c.agrees is False]
        items.append(f'**Beside the original system\'s runs ({w.label}, {plan.long_trials}-trial runs).** '
                     f'{len(agree)} of {len(agree) + len(differ)} comparable figures agree within the intervals'
                     + (f'; differ: {"; ".join(differ)}' if differ else '') + f' (section '
                     f'{section_number(SECTIONS[10])}).')
    items.append(f'**Bump dynamics on {"the two worlds" if len(f.worlds) == 2 else "the worlds computed"}.** '
                 + ('; '.join(world_dynamics_sentence(w, plan) for w in f.worlds) or 'no world\'s runs are all there')
                 + f'. The original system: {ORIGINAL_QLEARNING.runs_bumps_falling}/{ORIGINAL_QLEARNING.runs} runs '
                 f'fall, last-{BLOCK} means {ORIGINAL_QLEARNING.last10_low[0]:g}-{ORIGINAL_QLEARNING.last10_low[1]:g} '
                 f'in {ORIGINAL_QLEARNING.last10_low_runs} runs and {ORIGINAL_QLEARNING.last10_high:g} in one, '
                 f'{ORIGINAL_QLEARNING.bumps_mean:g} bumps per trial.')
    for i, item in enumerate(items, start=1):
        rep.add(f'{i}. {item}')
    rep.add('')
    rep.missing(g, MAIN)
    rep.para('Details, with the tutorial\'s and the original system\'s numbers beside ours, follow.')


def section_random_persist(rep: Report, f: Findings, g: dict[str, Group], plan: Plan) -> None:
    rep.section(SECTIONS[1])
    if rep.missing(g, MAIN):
        return
    rp = g['randomPersist']
    tut = TUTORIAL['randomPersist_10']
    firstq1 = [np.percentile(durations(r, FIRST), 25) for r in rp.runs]
    pooled = quartiles(rp.pooled(FIRST))
    rep.para(f'The tutorial ran {BLOCK} trials once: median {tut["median"]} s, 1st quartile {tut["q1"]} s.')
    rep.table(('', 'median (s)', '1st quartile (s)', '3rd quartile (s)'), [
        (f'tutorial, 1 run of {BLOCK} trials', f'{tut["median"]}', f'{tut["q1"]}', '-'),
        (f'ours, trials {block_label(1, BLOCK)} pooled over {rp.n} seeds', *(fmt(v, 2) for v in pooled)),
        (f'ours, single runs of {BLOCK} trials: 95 % range over seeds', percentile_range(f.main.rp_first_medians),
         percentile_range(firstq1), ''),
        (f'ours, all {plan.main_trials} trials pooled', *(fmt(v, 2) for v in quartiles(rp.pooled(ALL)))),
    ])
    rep.para(f'The tutorial\'s {BLOCK}-trial median {"agrees" if f.main.rp_median_agrees else "does not agree"} with '
             f'the range of our single {BLOCK}-trial runs ({percentile_range(f.main.rp_first_medians)} s). '
             f'Timeouts: {rp.timeouts()} of {rp.trials()} trials.')


def section_first_last(rep: Report, f: Findings, g: dict[str, Group], plan: Plan) -> None:
    rep.section(SECTIONS[2])
    if rep.missing(g, MAIN):
        return
    q, rp = g['qlearning'], g['randomPersist']
    head = ('Trials', 'Median', '1st Quartile', '3rd Quartile')
    first_label, last_label = block_label(1, BLOCK), last_block_label(plan.main_trials)
    tutorial_last = last_block_label(TUTORIAL['trials'])
    for i, run in enumerate(TUTORIAL['qlearning_runs'], start=1):
        rep.table(head, [(block_label(1, BLOCK), *map(str, run['first'])), (tutorial_last, *map(str, run['last'])),
                         ('All', *map(str, run['all']))], f'Tutorial, run {i} ({TUTORIAL["trials"]} trials)')
    parts = ((first_label, FIRST), (last_label, LAST), ('All', ALL))
    rep.table(head, [(name, *(fmt(v, 2) for v in quartiles(q.pooled(part)))) for name, part in parts],
              f'Ours, qlearning, {q.n} seeds pooled (computed as the tutorial computes them, on {q.n * BLOCK} trials '
              'per block)')
    rep.table(head, [(name, *(fmt(v, 2) for v in quartiles(rp.pooled(part)))) for name, part in parts],
              f'Ours, randomPersist (no learning), {rp.n} seeds pooled')
    first_med = [np.median(durations(r, FIRST)) for r in q.runs]
    last_med = [np.median(durations(r, LAST)) for r in q.runs]
    (t1, t2) = TUTORIAL['qlearning_runs']
    rep.para(f'Single runs, as the tutorial did them: the 95 % range over our seeds of a run\'s median of trials '
             f'{first_label} is {percentile_range(first_med)} s (tutorial: {t1["first"][0]}, {t2["first"][0]} - '
             f'{"inside" if within(t1["first"][0], first_med) and within(t2["first"][0], first_med) else "not both inside"}'
             f'), of trials {last_label} {percentile_range(last_med)} s (tutorial: {t1["last"][0]}, {t2["last"][0]} - '
             f'{"inside" if within(t1["last"][0], last_med) and within(t2["last"][0], last_med) else "not both inside"}).')
    rows = []
    for seed, (label, grp, change) in enumerate((('qlearning', q, f.main.q_change),
                                                 ('randomPersist (chance level)', rp, f.main.r_change))):
        first = bootstrap_over_runs([durations(r, FIRST) for r in grp.runs], np.median, seed=2 * seed)
        last = bootstrap_over_runs([durations(r, LAST) for r in grp.runs], np.median, seed=2 * seed + 1)
        rows.append((label, fmt_ci(first), fmt_ci(last), pct(np.median(change))))
    rep.para('Pooled medians with bootstrap CIs (resampling seeds):')
    rep.table(('gating', f'median trials {first_label} (s)', f'median trials {last_label} (s)',
               'change of the median, per seed (median over seeds)'), rows)
    rep.para(f'![first vs last {BLOCK}]({figures.plot_first_last([q, rp], rep.out / "first_last.png")})')


def section_learning_curve(rep: Report, f: Findings, g: dict[str, Group], plan: Plan) -> None:
    rep.section(SECTIONS[3])
    if rep.missing(g, MAIN + LOCKSTEP):
        return
    q, rp = g['qlearning'], g['randomPersist']
    dashed = {'ls': '--', 'alpha': 0.7}
    name = figures.plot_learning_curves([q, rp, g['qlearning lockstep'], g['randomPersist lockstep']],
                                        rep.out / 'learning_curve.png',
                                        styles={'qlearning lockstep': dashed, 'randomPersist lockstep': dashed})
    rep.para(f'![learning curves]({name})')
    q_blocks = np.array([block_means(r, durations) for r in q.runs])
    r_blocks = np.array([block_means(r, durations) for r in rp.runs])
    qb = np.array([block_means(r, bumps) for r in q.runs])
    rb = np.array([block_means(r, bumps) for r in rp.runs])
    rep.table(('block', 'qlearning mean duration (s), t CI', 'randomPersist mean duration (s), t CI',
               'qlearning bumps', 'randomPersist bumps'),
              [(f'{BLOCK * b + 1}-{min(BLOCK * b + BLOCK, plan.main_trials)}', fmt_ci(mean_ci(q_blocks[:, b])),
                fmt_ci(mean_ci(r_blocks[:, b])), fmt_ci(mean_ci(qb[:, b]), 2), fmt_ci(mean_ci(rb[:, b]), 2))
               for b in range(q_blocks.shape[1])])
    qlast, rlast = mean_ci(run_means(q, LAST)), mean_ci(run_means(rp, LAST))
    rep.para(f'Last block minus first block, per seed: qlearning {fmt_ci(f.main.q_learn)} s, randomPersist '
             f'{fmt_ci(f.main.r_learn)} s; last block, qlearning {fmt_ci(qlast)} s vs randomPersist {fmt_ci(rlast)} s.')
    rep.para('Within the first block (does the advantage appear at once?):')
    parts = [(name, part) for name, part in (('1', slice(0, 1)), ('2-3', slice(1, 3)), ('4-6', slice(3, 6)),
                                             (f'7-{BLOCK}', slice(6, BLOCK))) if part.start < plan.main_trials]
    rep.table(('trials', 'qlearning mean duration (s), t CI', 'randomPersist mean duration (s), t CI'),
              [(name, fmt_ci(mean_ci(run_means(q, part))), fmt_ci(mean_ci(run_means(rp, part))))
               for name, part in parts])


def section_bumps(rep: Report, f: Findings, g: dict[str, Group], plan: Plan) -> None:
    rep.section(SECTIONS[4])
    if rep.missing(g, MAIN):
        return
    q, rp = g['qlearning'], g['randomPersist']
    m = f.main
    tb = TUTORIAL['bumps']
    first_label, last_label = block_label(1, BLOCK), last_block_label(plan.main_trials)
    tutorial_last = last_block_label(TUTORIAL['trials'])
    tutorial = '' if last_label == tutorial_last else f' (trials {tutorial_last})'
    rows = [(f'tutorial run 1{tutorial}', *(str(v) for v in (tb['first'][0], tb['last'][0], tb['all'][0],
                                                              tb['first'][1], tb['last'][1]))),
            (f'tutorial run 2{tutorial}', str(tb['first_2']), str(tb['last_2']), '-', '-', '-')]
    for grp in (q, rp):
        first_b, last_b, all_b = (grp.pooled(p, bumps) for p in (FIRST, LAST, ALL))
        rows.append((f'ours, {grp.label} ({grp.n} seeds pooled)', fmt(first_b.mean(), 2), fmt(last_b.mean(), 2),
                     fmt(all_b.mean(), 2), fmt(np.median(first_b), 1), fmt(np.median(last_b), 1)))
    rep.table(('', f'average {first_label}', f'average {last_label}', 'average all', f'median {first_label}',
               f'median {last_label}'), rows)
    all_q = np.sort(q.pooled(ALL, bumps))[::-1]
    top = max(1, len(all_q) // 20)
    rep.para(f'Bump counts are very skewed: {100 * np.mean(all_q == 0):.0f} % of qlearning\'s trials have none, and '
             f'the {top} trials with the most bumps (5 %) hold {100 * all_q[:top].sum() / max(1, all_q.sum()):.0f} % '
             'of all its bumps (trials where the robot keeps pushing into a wall); averages follow those few trials, '
             'medians do not.')
    tutorial_inside = all(within(first, m.q_bump_first) and within(last, m.q_bump_last)
                          for first, last in TUTORIAL_BUMP_BLOCKS)
    rep.para(f'Per seed, qlearning\'s average bumps go from {fmt_ci(mean_ci(m.q_bump_first), 2)} (trials '
             f'{first_label}) to {fmt_ci(mean_ci(m.q_bump_last), 2)} ({last_label}): change '
             f'{fmt_ci(m.bump_change, 2)}; randomPersist\'s change {fmt_ci(m.r_bump_change, 2)}. The tutorial saw '
             f'{bump_blocks_text()}; the single-run range of our qlearning first-{BLOCK} averages is '
             f'{percentile_range(m.q_bump_first)} and of the last-{BLOCK} averages {percentile_range(m.q_bump_last)} '
             f'({"both tutorial runs inside" if tutorial_inside else "not all tutorial values inside"}).')


def section_q_values(rep: Report, g: dict[str, Group], plan: Plan) -> None:
    label = world_group('qlearning', DEFAULT_WORLD_LABEL, plan.long_trials)
    rep.section(SECTIONS[5], f' ({", ".join(PINNED_STATES)}) after {plan.long_trials} trials')
    if rep.missing(g, [label]):
        return
    q = g[label]
    rep.para(f'![Q-values]({figures.plot_q_values(q, rep.out / "q_values.png")})')
    rows = []
    for state in PINNED_STATES:
        values = np.array([(r.q_values or {}).get(state, (0.0, 0.0)) for r in q.runs])
        visited = sum(state in (r.q_values or {}) for r in q.runs)
        prefer = int((values[:, 0] > values[:, 1]).sum())
        sd = values.std(axis=0, ddof=1) if len(values) > 1 else (math.nan, math.nan)
        rows.append((state, f'{fmt(values[:, 0].mean(), 3)} ± {fmt(sd[0], 3)}',
                     f'{fmt(values[:, 1].mean(), 3)} ± {fmt(sd[1], 3)}', f'{prefer}/{q.n}', f'{visited}/{q.n}'))
    rep.table(('state', 'Q(wall follower) mean ± SD', 'Q(guidance) mean ± SD', 'seeds preferring the wall follower',
               'seeds that visited it'), rows)
    rep.para('The tutorial (four 100-trial runs) saw the wall follower preferred in 1110 / 1117 (goal ahead, walls '
             'around) and no clear preference, sometimes the wall follower, in 0000 / 0007 (goal ahead, no wall). '
             + q_sentence(q))


def section_parameters(rep: Report, g: dict[str, Group], plan: Plan) -> None:
    rep.section(SECTIONS[6], f' ({plan.grid_trials} trials per run, {len(plan.grid_seeds)} seeds)')
    if rep.missing(g, parameter_labels()):
        return
    for name, _ in PARAMETER_GRID:
        groups = param_groups(g, name)
        rep.add(f'### {name}', '')
        rows = []
        for grp in groups:
            tut = TUTORIAL[name][param_value(grp)]
            per_seed = run_means(grp)
            rows.append((f'{param_value(grp):g}', str(tut[0]), str(tut[1]), fmt_ci(grp.mean_duration()),
                         fmt_ci(grp.mean_bumps(), 2), percentile_range(per_seed),
                         'yes' if within(tut[0], per_seed) else 'no', str(grp.timeouts())))
        rep.table((name, 'tutorial: ave. duration', 'tutorial: ave. bumps', 'ours: ave. duration, t CI',
                   'ours: ave. bumps, t CI', 'ours: single-run range of ave. duration', 'tutorial inside?', 'timeouts'),
                  rows)
        rep.para(param_sentence(name, groups))
        title = f'{name} (others at {" / ".join(f"{v:g}" for v in DEFAULT_PARAMETERS)}): pooled trials'
        rep.para(f'![{name}]({figures.plot_boxes(groups, rep.out / f"{name}.png", title)})')


def section_variants(rep: Report, g: dict[str, Group], plan: Plan, search: Search | None,
                     variant_text: str | None) -> None:
    rep.section(SECTIONS[7], f' (docs/topics.md), qlearning, {plan.grid_trials} trials, {len(plan.grid_seeds)} seeds')
    if rep.missing(g, VARIANT_GROUPS):
        return
    base = g['qlearning defaults']
    rows, rows_plot = [], []
    for label in ['defaults'] + [v[0] for v in VARIANTS]:
        grp = g[f'qlearning {label}']
        rgrp = random_baseline(g, label)
        own_random = label == 'defaults' or rgrp is not g['randomPersist defaults']
        vs = '-' if label == 'defaults' else fmt_ci(paired(grp, base))
        rows.append((label, fmt_ci(grp.mean_duration()), vs, fmt_ci(mean_ci(run_means(grp, LAST))),
                     fmt_ci(grp.mean_bumps(), 2), fmt_ci(rgrp.mean_duration()) if own_random else '(unchanged)',
                     fmt_ci(paired(grp, rgrp)), str(grp.timeouts()), str(grp.stalls()[0])))
        rows_plot.append((label, grp.mean_duration(), rgrp.mean_duration() if own_random else None))
    rep.table(('variant', 'qlearning mean duration (s), t CI', 'minus defaults (paired)',
               f'last {BLOCK} mean (s)', 'bumps', 'randomPersist, same task', 'qlearning minus randomPersist (paired)',
               'timeouts', 'stall episodes'), rows)
    rep.para(f'![variants]({figures.plot_variants(rows_plot, rep.out / "variants.png")})')
    rep.para('`wall_follower`, `start_heading` and `goal_radius` change what randomPersist does too (a bigger goal is '
             'reached sooner by anyone), so randomPersist was run with them; the other variants change only the '
             'learning, and the randomPersist column is the default one.')
    if search is not None:
        rep.para(f'**Combination search.** Among the robot / learning variants ({", ".join(ROBOT_VARIANTS)}; '
                 '`start_heading` and `goal_radius` change the task, so they are not combined): start from the single '
                 'variant with the lowest mean duration, add the one that lowers it most, stop when none does. Scores '
                 f'(mean duration over seeds {plan.grid_seeds[0]}-{plan.grid_seeds[-1]}):')
        rep.table(('combination', 'mean duration (s)', 'kept'),
                  [(label, fmt(sc), 'yes' if kept else '') for label, sc, kept in search.steps])
        rep.para(f'The scores above chose the combination, so they flatter it; the held-out seeds '
                 f'{search.held_out[0]}-{search.held_out[-1]} judge it:')
        keys = [f'held-out qlearning {search.chosen}', 'held-out qlearning defaults', 'held-out randomPersist defaults']
        task_random = random_baseline(g, search.chosen, 'held-out ')
        if task_random.label not in keys:
            keys.append(task_random.label)
        rep.table(('on held-out seeds', 'mean duration (s), t CI', 'bumps', 'timeouts', 'stall episodes'),
                  [(key[len('held-out '):], fmt_ci(g[key].mean_duration()), fmt_ci(g[key].mean_bumps(), 2),
                    str(g[key].timeouts()), str(g[key].stalls()[0])) for key in keys])
    rep.para(variant_text)


def section_timing(rep: Report, g: dict[str, Group], plan: Plan, timing_text: str | None) -> None:
    rep.section(SECTIONS[8])
    if rep.missing(g, MAIN + LOCKSTEP):
        return
    rows = []
    for key in ('qlearning', 'qlearning lockstep', 'randomPersist', 'randomPersist lockstep'):
        grp = g[key] if 'lockstep' in key else g[key].seed_subset(plan.grid_seeds)
        stalls = grp.stalls()
        rows.append((key if 'lockstep' in key else key + ' ros', str(grp.n), fmt_ci(grp.mean_duration()),
                     fmt(np.median(grp.pooled(ALL)), 2), fmt_ci(grp.mean_bumps(), 2), str(grp.timeouts()),
                     f'{stalls[0]} ({stalls[1]})'))
    rep.table(('gating, timing', 'seeds', 'mean duration (s), t CI', 'median (s)', 'bumps', 'timeouts',
               'stall episodes (trials)'), rows)
    rep.para(timing_text)
    name = figures.plot_boxes([g['qlearning'], g['qlearning lockstep'], g['randomPersist'], g['randomPersist lockstep']],
                              rep.out / 'timing.png', 'ros vs lockstep timing')
    rep.para(f'![timing]({name})')
    rep.para(f'The `ros` model: a node wakes on a fixed 0.1 s grid, one simulation step late with probability '
             f'{P_LATE:g} (so ticks are 2 / 3 / 4 steps apart), and reads data 2 steps old with probability {P_OLD:g} '
             '(else 1); the gating applies the channel values the strategies published at their previous tick; both '
             'probabilities were measured on bags of the ROS graph (docs/timing.md). `lockstep`: exactly 3 steps per '
             'tick, fresh data.')


def graph_world(numbers: dict | None) -> str:
    """Which world the graph-vs-headless numbers were recorded on, as the report says it."""
    if not numbers or not numbers.get('world'):
        return ('; these numbers do not name their world: they were recorded before the default world took the '
                'original bitmap\'s outlines, i.e. on the flat-ended geometry')
    if numbers.get('world_digest') != world_digest(''):
        return (f', on an earlier version of the default world {numbers["world"]} (its walls have changed since: '
                'run the benchmark again)')
    return f', on the default world ({numbers["world"]}, as it is now)'


def section_graph(rep: Report, meta: Meta) -> None:
    rep.section(SECTIONS[9])
    if not meta.graph:
        rep.para('No graph-vs-headless numbers were given (`bench/bench_graph_vs_headless.py --record --markdown '
                 'study/graph_vs_headless.md` writes them; `--graph` names another file).')
        return
    rep.para('From `bench/bench_graph_vs_headless.py --record --markdown study/graph_vs_headless.md` (the ROS graph '
             'and the headless `ros` model on the same seeds and trials; the timing lines are measured in the '
             'graph\'s bags, from the nodes\' tick reports on `/simu_fastsim/tick_done`)'
             + graph_world(meta.graph_numbers) + ':')
    rep.para(meta.graph)
    if meta.graph_rtf1:
        rep.para('The same timing measured in a graph run at real time (`--rtf 1 --trials 3 --seeds 0 --markdown '
                 'study/graph_timing_rtf1.md`; too few trials for its durations to mean much):')
        rep.para('\n'.join(line for line in meta.graph_rtf1.splitlines() if line.startswith('- ')))
    lines = graph_lines(meta.graph_numbers)
    if lines:
        rep.add(*(f'- {line}' for line in lines))
        rep.add('')
    rep.para('How the graph keeps the timing of real time at any factor: the simulator does not step past a /clock at '
             'which a node\'s tick is due until the node has reported it done and its speed commands have arrived '
             '(the tick barrier, `navstrat_sim/tick_barrier.py`); each tick acts on a scan of the previous step or '
             'newer; and every node publishes without Nagle\'s algorithm, which had held messages back ~40 ms of wall '
             'time (24 steps at factor 20; before these changes the graph\'s trials at factor 20 were about twice '
             'as long as at real time). What the `ros` model simplifies, as the timing lines show: it draws one data '
             f'age for all three nodes (the previous step with p {P_OLD:g}), where the graph\'s gating mostly reads the '
             'scan of its own /clock and the strategies the previous one; and it always applies the strategies\' '
             'previous tick, where in the graph it depends on the nodes\' start-up phases and on which node the scheduler runs '
             'first at a shared /clock.')


def section_original(rep: Report, f: Findings, g: dict[str, Group], plan: Plan) -> None:
    o, orp = ORIGINAL_QLEARNING, ORIGINAL_RANDOM_PERSIST
    rep.section(SECTIONS[10])
    missing_worlds = [label for label, _ in WORLDS if label not in {w.label for w in f.worlds}]
    if missing_worlds:
        rep.para(f'Not in this report: the main runs on {", ".join(missing_worlds)} are not all in the cache yet '
                 '(`make study` computes them).')
    rep.para(f'The reference: {ORIGINAL_SOURCE}. qlearning ({DEFAULT_PARAMETERS_TEXT}): {o.runs} runs '
             f'({o.run_lengths}), {o.trials} trials; randomPersist: {orp.runs} runs of {orp.trials_per_run} '
             'trials. Ours: every trial of the seeds\' runs pooled (durations as the tutorial\'s tables truncate '
             'them), intervals resampling seeds; an original figure without an interval is compared with our '
             'interval.')
    rows = [('original system', str(o.runs), str(o.trials), fmt_ci(o.median), fmt(o.q1), fmt(o.q3), fmt(o.p90),
             fmt(o.max), fmt(o.bumps_mean, 2), f'{100 * o.no_bump_share:.0f} %')]
    for w in f.worlds:
        for trials in plan.world_trials:
            grp = g[world_group('qlearning', w.label, trials)]
            pooled = grp.pooled(ALL)
            d = w.dynamics['qlearning', trials]
            q1, q3, p90 = np.percentile(pooled, [25, 75, 90])
            rows.append((f'ours, {w.label}, {trials} trials', str(grp.n), str(len(pooled)),
                         fmt_ci(w.medians['qlearning', trials]), fmt(q1), fmt(q3), fmt(p90), fmt(float(pooled.max())),
                         fmt_ci(d.bumps, 2), fmt_pct_ci(d.no_bump)))
    rep.table(('qlearning', 'runs', 'trials', 'median duration (s), 95 % CI', '1st quartile', '3rd quartile',
               '90th percentile', 'max', 'bumps per trial', 'trials without a bump'), rows)
    rows = [('original system', str(orp.runs), fmt(orp.median), ', '.join(fmt(v) for v in orp.run_medians),
             fmt(orp.bumps_mean, 1))]
    for w in f.worlds:
        grp = g[world_group('randomPersist', w.label, plan.long_trials)]
        singles = [float(np.median(durations(r, FIRST))) for r in grp.runs]
        rows.append((f'ours, {w.label}', str(grp.n), fmt_ci(w.medians['randomPersist', plan.long_trials]),
                     f'95 % of runs within {percentile_range(singles)}',
                     fmt_ci(w.dynamics['randomPersist', plan.long_trials].bumps, 1)))
    rep.table(('randomPersist', 'runs', f'median duration of {BLOCK}-trial runs, pooled (s)',
               f'single runs\' medians ({BLOCK} trials)', f'bumps per trial (ours: all {plan.long_trials} trials)'),
              rows)
    for w in f.worlds:
        rep.add(f'**{w.label}** ({plan.long_trials}-trial runs):', '')
        rep.add(*(f'- {c.what}: ours {c.ours}, original {c.original}: **{c.verdict}** ({c.how}).'
                  for c in w.comparisons))
        rep.add('')


def _effect(name: str, effect) -> str:
    if name == 'trials without a bump':
        return f'{100 * effect[0]:+.0f} [{100 * effect[1]:+.0f}, {100 * effect[2]:+.0f}] pts'
    return f'{effect[0]:+.{2 if name.startswith("bumps") else 1}f} [{effect[1]:+.2g}, {effect[2]:+.2g}]'


def _figure(name: str, value: float) -> str:
    return fmt(value, 2) if name.startswith('bumps') else f'{100 * value:.0f} %' if name == 'trials without a bump' \
        else fmt(value)


def section_original_nodes(rep: Report, meta: Meta) -> None:
    """Section 10's last part: the practical's own control code on our simulator, as its benchmark wrote it."""
    rep.add('**The original control code on our simulator** (`bench/bench_original_nodes.py ORIGINAL_DIR`: the '
            'practical\'s three nodes ported to Python 3, at real time on the practical\'s world, several graphs side '
            'by side with their own masters, beside our nodes and our headless runner on the same bitmap; the '
            'benchmark writes `study/original_nodes.md`):', '')
    if not meta.original_nodes:
        rep.para('Not in this report: `study/original_nodes.md` is absent (the benchmark needs the practical\'s own '
                 'files and hours of real time).')
        return
    rep.para(meta.original_nodes.strip())


def section_ledger(rep: Report, g: dict[str, Group], plan: Plan) -> None:
    """Section 10's ledger: each mechanism of the original system alone, its effect on each of the original's figures."""
    ledger = mechanism_ledger(g)
    rep.add(f'**The original system\'s mechanisms, one at a time** (docs/fidelity.md; qlearning, default world, '
            f'{plan.main_trials} trials, {len(plan.grid_seeds)} seeds: each the original\'s value minus the other '
            'value on the same seeds, whichever the default takes; the profile minus the defaults; 95 % paired '
            'bootstrap over seeds):', '')
    if ledger is None:
        rep.para('Not in this report: the ledger\'s runs are not all in the cache yet (`make study` computes them).')
        return
    names = [name for name, *_ in LEDGER_FIGURES]
    rep.table(('mechanism', 'minus', *names), [
        ('defaults', '', *(_figure(n, v) for n, v in zip(names, ledger.defaults))),
        *((f'`{r.label}`', f'`{r.against}`', *(_effect(n, e) for n, e in zip(names, r.effects)))
          for r in ledger.rows),
        ('the original system\'s runs', '', *(_figure(n, v) for n, (*_, v) in zip(names, LEDGER_FIGURES))),
    ])
    rep.table(('mechanism', 'the practical\'s lines', 'the default', 'why'), [
        (f'`{r.label}`', r.where, f'`{r.default}`', r.default_why) for r in ledger.rows if r.where])
    rep.para('A default follows a mechanism where the original has it and nothing pins ours, whatever the figures do; '
             'the effects above say what each mechanism does to the figures, they choose no default.')


def section_dynamics(rep: Report, f: Findings, plan: Plan) -> None:
    o = ORIGINAL_QLEARNING
    rep.section(SECTIONS[11])
    if not f.worlds:
        rep.para('Not in this report: no world\'s main runs are all in the cache yet (`make study` computes them).')
        return
    rep.para(f'An *immobile contact episode*: {CONTACT_EPISODE_TICKS} or more consecutive 10 Hz ticks in which the '
             'simulator rejected every step (the robot pressed against a wall and did not move), recorded by the '
             'headless runner with the robot\'s position and the strategy whose command was rejected. The original '
             'system\'s runs record no such episodes.')
    low, high = o.last10_low
    lengths = '{}-{}'.format(*o.trials_range)
    rows = [('original system', 'qlearning', f'{o.runs} ({lengths})', f'{o.runs_bumps_falling}/{o.runs}',
             f'{o.last10_low_runs} runs {low:g}-{high:g}, one {o.last10_high:g}', fmt(o.bumps_mean, 2), '-', '-')]
    for w in f.worlds:
        for gating in MAIN_GATINGS:
            for trials in plan.world_trials:
                d = w.dynamics[gating, trials]
                wf, gd = d.episodes_by_strategy[WALL_FOLLOWER], d.episodes_by_strategy[GUIDANCE]
                total = wf + gd
                rows.append((f'ours, {w.label}', gating, f'{d.group.n} x {trials}', f'{d.falling}/{d.group.n}',
                             f'median {fmt(float(np.median(d.last_means)))}, range {fmt(float(d.last_means.min()))}-'
                             f'{fmt(float(d.last_means.max()))}; {d.low_last} runs {low:g}-{high:g}',
                             fmt_ci(d.bumps, 2), episodes_text(d),
                             f'{100 * wf / total:.0f} % wall follower ({wf} of {total})' if total else 'none'))
    rep.table(('', 'gating', 'runs x trials', f'runs whose last-{BLOCK} bumps < first-{BLOCK}',
               f'last-{BLOCK} mean bumps per run', 'bumps per trial, t CI', 'contact episodes per trial, t CI',
               'episodes under'), rows)
    panels = []
    for w in f.worlds:
        for gating in MAIN_GATINGS:
            panels.append((f'{w.label}, {gating}, {plan.long_trials} trials', w.world,
                           w.dynamics[gating, plan.long_trials].group))
    rep.para(f'![contact episodes]({figures.plot_contact_map(panels, rep.out / "contacts.png")})')
    groups = [Group(f'qlearning, {w.label}', w.dynamics['qlearning', plan.long_trials].group.runs) for w in f.worlds]
    name = figures.plot_bump_blocks(groups, rep.out / 'bump_blocks.png', (low, high, o.last10_high))
    rep.para(f'![first and last {BLOCK} bumps per run]({name})')
    rep.para(f'Where the episodes happen: the wall nearest the robot\'s centre; "lower end": within {TIP_REACH:g} '
             'units of that wall\'s lowest point (the tips of the U\'s arms, toward the start). Per world and gating '
             f'({plan.long_trials}-trial runs), episodes by place and strategy:')
    for w in f.worlds:
        for gating in MAIN_GATINGS:
            d = w.dynamics[gating, plan.long_trials]
            places = places_by_episodes(d.places)
            total = sum(d.places.values())
            if not total:
                rep.add(f'- {w.label}, {gating}: no episode.')
                continue
            parts = [f'{p}: {d.places[p, WALL_FOLLOWER]} {STRATEGY_NAMES[WALL_FOLLOWER]} / {d.places[p, GUIDANCE]} '
                     f'{STRATEGY_NAMES[GUIDANCE]}' for p in places]
            ticks = np.percentile(d.episode_ticks, [50, 90]) if d.episode_ticks else (math.nan, math.nan)
            rep.add(f'- {w.label}, {gating} ({total} episodes, {fmt(ticks[0], 0)} ticks median, {fmt(ticks[1], 0)} '
                    f'90th percentile): ' + '; '.join(parts) + '.')
    rep.add('')


def section_agreement(rep: Report, f: Findings, g: dict[str, Group], plan: Plan, meta: Meta) -> None:
    m = f.main
    rep.section(SECTIONS[12])
    tut = TUTORIAL['randomPersist_10']['median']
    run_1, run_2 = TUTORIAL['qlearning_runs']
    lines = [] if m is None else [
        f'randomPersist {BLOCK}-trial median (tutorial {tut} s): '
        f'{"agrees" if m.rp_median_agrees else "disagrees"} - our single runs range '
        f'{percentile_range(m.rp_first_medians)} s.',
        f'qlearning shorter than randomPersist overall (tutorial: yes, {run_1["all"][0]} / {run_2["all"][0]} vs {tut} '
        'medians): '
        + ('agrees' if m.faster else 'does not agree') + f' (mean durations {fmt(m.q_duration[0])} vs '
        f'{fmt(m.rp_duration[0])} s, paired difference {fmt_ci(m.difference)} s).',
        f'improvement from the first to the last {BLOCK} trials (tutorial: '
        f'{" and ".join(percent(c) for c in TUTORIAL_CHANGES)} in the median): '
        + ('we see a learning effect beyond chance' if m.learns_beyond_chance else
           'we do not see an improvement beyond chance')
        + f' (blocks {last_block_label(plan.main_trials)} minus {block_label(1, BLOCK)}: qlearning '
        f'{fmt_ci(m.q_learn)} s, randomPersist {fmt_ci(m.r_learn)} s).',
        f'bumps fall over the trials (tutorial: {bump_blocks_text(TUTORIAL_BUMP_BLOCKS[:1])}): '
        + ('agrees in direction' if m.bumps_fall else 'does not agree') + f' (ours {fmt(m.q_bump_first.mean(), 2)} -> '
        f'{fmt(m.q_bump_last.mean(), 2)}, change {fmt_ci(m.bump_change, 2)}).',
    ]
    for name, _ in PARAMETER_GRID if all(label in g for label in parameter_labels()) else ():
        groups = param_groups(g, name)
        inside = [param_value(grp) for grp in groups if within(TUTORIAL[name][param_value(grp)][0], run_means(grp))]
        lines.append(f'{name} study: the tutorial\'s average durations lie within the range of our single runs for '
                     f'{name} = {", ".join(f"{v:g}" for v in inside) if inside else "none of the values"} '
                     f'(of {", ".join(f"{param_value(grp):g}" for grp in groups)}); ' + param_sentence(name, groups))
    for w in f.worlds:
        lines += [c.line(f'original system, {w.label}') for c in w.comparisons]
    if meta.graph_numbers:
        rows = meta.graph_numbers['rows']
        agree = [r['gating'] for r in rows if includes_zero(r['mean_difference'])]
        differ = [r['gating'] for r in rows if r['gating'] not in agree]
        verdicts = ([f'agree within the noise for {", ".join(agree)}'] if agree else []) + \
                   ([f'differ for {", ".join(differ)}'] if differ else [])
        lines.append(f'headless runner vs the ROS graph at real_time_factor {meta.graph_numbers["rtf"]:g}: mean trial '
                     f'durations {"; ".join(verdicts)}, see section {section_number(SECTIONS[9])}.')
    rep.add(*(f'- {line}' for line in lines))
    rep.add('')
    rep.para('Reproduce: `make study` (the cache makes a second run instant; delete the cache to recompute). '
             'Single runs: `rosrun navigation_strategies experiment --gating qlearning --trials 50 --seed 0`; '
             f'grids: `rosrun navigation_strategies sweep --alpha {ALPHAS} --trials 30 --seeds 8`.')


def write_report(out: Path, g: dict[str, Group], plan: Plan, search: Search | None, meta: Meta,
                 findings: Findings | None = None) -> Path:
    """Writes ``out/REPORT.md`` and its figures; returns the report's path."""
    f = findings or compute_findings(g, plan)
    rep = Report(out)
    timing_text = timing_sentence(g) if all(label in g for label in MAIN + LOCKSTEP) else None
    variant_text = variant_sentence(g, search) if all(label in g for label in VARIANT_GROUPS) else None
    header(rep, g, plan, meta)
    headline(rep, f, g, plan, timing_text, variant_text)
    section_random_persist(rep, f, g, plan)
    section_first_last(rep, f, g, plan)
    section_learning_curve(rep, f, g, plan)
    section_bumps(rep, f, g, plan)
    section_q_values(rep, g, plan)
    section_parameters(rep, g, plan)
    section_variants(rep, g, plan, search, variant_text)
    section_timing(rep, g, plan, timing_text)
    section_graph(rep, meta)
    section_original(rep, f, g, plan)
    section_ledger(rep, g, plan)
    section_original_nodes(rep, meta)
    section_dynamics(rep, f, plan)
    section_agreement(rep, f, g, plan, meta)
    out.mkdir(parents=True, exist_ok=True)
    path = out / 'REPORT.md'
    path.write_text(rep.text())
    return path
