"""The study: its report on a tiny plan (every section, headline numbers = section numbers, labels from the plan,
the machine's real jobs and cores), its reading of the graph benchmark, where contact episodes are placed."""

import json
import os
import re

import pytest

from navigation_strategies.engine.run import ContactEpisode
from navigation_strategies.experiments.study import __main__ as study_cli
from navigation_strategies.experiments.study.contacts import Locator, Place, places_by_episodes, wall_names
from navigation_strategies.experiments.study.findings import compute_findings, fmt_ci
from navigation_strategies.experiments.study.plan import Plan, last_block_label, run_groups, truncated
from navigation_strategies.experiments.study.reference import ORIGINAL_QLEARNING, ORIGINAL_SOURCE
from navigation_strategies.experiments.study.report import SECTIONS, graph_lines

TINY = dict(seeds=2, grid_seeds=2, max_trial_duration=3.0, main_trials=3, long_trials=4, grid_trials=2)


def row(gating, low, high):
    return {'gating': gating, 'trials': [60, 60], 'median': [47.0, 49.0], 'mean': [54.0, 61.0],
            'mean_difference': [(low + high) / 2, low, high], 'bumps': [3.5, 5.1], 'timeouts': [0, 0]}


def test_an_interval_including_zero_reads_as_agreement_and_one_excluding_it_as_a_difference():
    lines = graph_lines({'rtf': 20, 'rows': [row('qlearning', -17.7, 4.4), row('randomPersist', 12.0, 30.0)]})
    assert lines[0].startswith('qlearning: graph - headless mean duration -6.6 [-17.7, +4.4] s over 60 / 60 trials')
    assert 'agree within the noise' in lines[0]
    assert 'differ (the interval excludes 0)' in lines[1]


def test_the_bump_difference_is_read_too_when_the_benchmark_stored_it():
    stored = row('randomPersist', -14.1, 25.4) | {'bumps_difference': [14.9, -7.1, 36.8]}
    (line,) = graph_lines({'rtf': 20, 'rows': [stored]})
    assert line.endswith('bumps per trial 3.5 vs 5.1 (+14.9 [-7.1, +36.8], within the noise).')


def test_no_benchmark_numbers_no_reading():
    assert graph_lines(None) == []


def test_block_labels_come_from_the_number_of_trials():
    assert last_block_label(50) == '41 to 50'
    assert last_block_label(30) == '21 to 30'
    assert last_block_label(4) == '1 to 4'


@pytest.mark.parametrize('name', ['entonnoir_smooth', 'entonnoir'])
def test_contact_episodes_are_placed_at_the_nearest_wall_and_its_lower_end(name):
    """On smooth walls and on pixels (the default world: its convex pieces, not its hundreds of boxes)."""
    from navstrat_sim.world import load_world

    world = load_world(name)
    names = wall_names(world)
    if name == 'entonnoir_smooth':
        assert names == ['left border', 'right border', 'bottom border', 'top border', 'left arm', 'right arm', 'bar']
    assert set(names) == {'left border', 'right border', 'bottom border', 'top border', 'left arm', 'right arm', 'bar'}
    assert names.count('left arm') == names.count('right arm') == 1
    locator = Locator(world)
    tip = locator.place(ContactEpisode(1, 0.0, 5, 136.0, 152.0, 0))  # 10 below the left arm's lowest point
    assert (tip.wall, tip.lower_end) == ('left arm', True)
    middle = locator.place(ContactEpisode(1, 0.0, 5, 300.0, 280.0, 1))  # under the bar
    assert (middle.wall, middle.lower_end) == ('bar', False)
    border = locator.place(ContactEpisode(1, 0.0, 5, 14.0, 300.0, 1))
    assert (border.wall, border.lower_end) == ('left border', False)


def test_places_are_listed_by_episodes_and_ties_by_name_whatever_the_order_they_were_counted_in():
    """The report's list of places: the same cache gives the same line (a set's order changes between processes)."""
    from collections import Counter

    counts = {(Place('right arm', False), 1): 1, (Place('left arm', True), 0): 85, (Place('left arm', True), 1): 1,
              (Place('left arm', False), 1): 1, (Place('bar', False), 0): 1, (Place('right arm', True), 0): 125}
    expected = ['right arm, lower end', 'left arm, lower end', 'bar', 'left arm', 'right arm']
    for order in (list(counts), list(reversed(counts))):
        assert [str(p) for p in places_by_episodes(Counter({key: counts[key] for key in order}))] == expected


def test_a_truncated_run_keeps_only_the_episodes_of_its_trials():
    from navigation_strategies.core.records import RunInfo, TrialRecord
    from navigation_strategies.engine.run import RunResult

    trials = [TrialRecord(n, 10.0, 0, False, 0) for n in (1, 2, 3)]
    episodes = [ContactEpisode(1, 1.0, 6, 0, 0, 0), ContactEpisode(3, 25.0, 9, 0, 0, 1)]
    run = RunResult(RunInfo('r', 'qlearning', nb_trials=3), 'ros', trials, None, 30.0, 1.0, 300, 300,
                    contact_episodes=episodes)
    assert truncated(run, 2).contact_episodes == episodes[:1]
    assert truncated(run, 2).trials == trials[:2]


@pytest.fixture(scope='module')
def tiny_study(tmp_path_factory):
    out = tmp_path_factory.mktemp('study')
    cache = out / 'cache'
    argv = ['--out', str(out), '--cache', str(cache), '--jobs', '2', '--batch', '3', '--seeds', str(TINY['seeds']),
            '--grid-seeds', str(TINY['grid_seeds']), '--max-trial-duration', str(TINY['max_trial_duration']),
            '--main-trials', str(TINY['main_trials']), '--long-trials', str(TINY['long_trials']),
            '--grid-trials', str(TINY['grid_trials'])]
    assert study_cli.main(argv) == 0
    plan = Plan(TINY['seeds'], TINY['grid_seeds'], TINY['max_trial_duration'], TINY['main_trials'],
                TINY['grid_trials'], TINY['long_trials'])
    groups = run_groups(plan.groups, cache, 1)  # every run is in the cache now: read, not run
    return (out / 'REPORT.md').read_text(), compute_findings(groups, plan), out


def section_text(report: str, title: str) -> str:
    number = SECTIONS.index(title)
    heading = f'## {number}. {title}' if number else f'## {title}'
    start = report.index(heading)
    following = re.search(r'^## ', report[start + len(heading):], re.MULTILINE)
    return report[start:start + len(heading) + following.start()] if following else report[start:]


def test_the_report_has_every_section_in_order_and_its_figures(tiny_study):
    report, _, out = tiny_study
    headings = re.findall(r'^## (?:\d+\. )?(.*)$', report, re.MULTILINE)
    assert [next(t for t in SECTIONS if h.startswith(t)) for h in headings] == list(SECTIONS)
    for image in re.findall(r'!\[[^]]*\]\(([^)]+)\)', report):
        assert (out / image).is_file(), image


def test_the_headline_numbers_are_the_sections_numbers(tiny_study):
    report, f, _ = tiny_study
    headline = section_text(report, SECTIONS[0])
    agreement = section_text(report, SECTIONS[-1])
    learning = section_text(report, SECTIONS[3])
    for text in (fmt_ci(f.main.q_duration), fmt_ci(f.main.rp_duration), fmt_ci(f.main.difference)):
        assert text in headline
    assert fmt_ci(f.main.difference) in agreement
    for text in (fmt_ci(f.main.q_learn), fmt_ci(f.main.r_learn)):
        assert text in headline and text in learning and text in agreement
    original = section_text(report, SECTIONS[10])
    for w in f.worlds:
        assert w.comparisons, w.label
        for c in w.comparisons:
            assert f'{c.what}: ours {c.ours}, original {c.original}: **{c.verdict}**' in original
            assert c.line(f'original system, {w.label}') in agreement
        agreeing = sum(c.agrees is True for c in w.comparisons)
        comparable = sum(c.agrees is not None for c in w.comparisons)
        assert f'{agreeing} of {comparable} comparable figures agree' in headline


def test_the_report_labels_blocks_from_the_plan_and_states_the_real_jobs_cores_and_batch(tiny_study):
    report, _, _ = tiny_study
    ours = section_text(report, SECTIONS[2]).split('**Ours, qlearning')[1]
    assert '41 to 50' not in ours  # (the tutorial's own 50-trial tables above keep their label)
    assert f'| {last_block_label(TINY["main_trials"])} |' in ours
    assert f'| average {last_block_label(TINY["main_trials"])} |' in section_text(report, SECTIONS[4])
    assert f'with 2 worker processes on this {os.cpu_count()}-core machine' in report
    assert re.search(r'This invocation computed [1-9]\d* runs in \d+\.\d min, in batches of up to 3 runs', report)


def test_the_report_sets_the_original_systems_runs_beside_ours_for_both_worlds(tiny_study):
    report, f, _ = tiny_study
    original = section_text(report, SECTIONS[10])
    assert ORIGINAL_SOURCE in original
    assert fmt_ci(ORIGINAL_QLEARNING.median) in original
    assert [w.label for w in f.worlds] == ['entonnoir', 'entonnoir_flat']
    dynamics = section_text(report, SECTIONS[11])
    for w in f.worlds:
        assert f'ours, {w.label}' in dynamics
        assert f'{w.label}, qlearning' in dynamics
    assert 'DESIGN' not in report


def test_a_report_from_a_partial_cache_says_which_sections_lack_their_runs(tiny_study):
    _, _, out = tiny_study
    cache = out / 'cache'
    partial = out / 'partial'
    records = sorted((cache / 'runs').glob('randomPersist-lockstep-*.json'))
    assert records
    flat = [p for p in (cache / 'runs').glob('randomPersist-s1-*.json') if '"entonnoir_flat"' in p.read_text()]
    assert len(flat) == 1  # seed 1 of randomPersist on the flat world: that world keeps 1 seed, too few
    for record in records + flat:
        record.rename(partial.with_suffix(f'.{record.name}'))  # out of the cache: those runs are "missing"
    argv = ['--from-cache', '--out', str(partial), '--cache', str(cache), '--seeds', str(TINY['seeds']),
            '--grid-seeds', str(TINY['grid_seeds']), '--max-trial-duration', str(TINY['max_trial_duration']),
            '--main-trials', str(TINY['main_trials']), '--long-trials', str(TINY['long_trials']),
            '--grid-trials', str(TINY['grid_trials'])]
    assert study_cli.main(argv) == 0
    assert sorted((cache / 'runs').glob('randomPersist-lockstep-*.json')) == []  # nothing was run
    report = (partial / 'REPORT.md').read_text()
    assert 'written from a partial cache' in report
    assert re.search(r'This invocation \(\d+\.\d min\) computed no run: all came from the cache', report)
    assert 'Not in this report: the runs of randomPersist lockstep' in section_text(report, SECTIONS[8])
    assert '| qlearning |' in section_text(report, SECTIONS[2])  # what is there is still reported
    assert 'the main runs on entonnoir_flat are not all in the cache' in section_text(report, SECTIONS[10])
    assert 'ours, entonnoir |' in section_text(report, SECTIONS[11])
    assert 'ours, entonnoir_flat' not in section_text(report, SECTIONS[11])


def test_the_report_says_which_world_the_graph_numbers_were_recorded_on():
    from navigation_strategies.experiments.specs import world_digest
    from navigation_strategies.experiments.study.report import graph_world

    assert 'do not name their world' in graph_world({'rows': []})
    assert 'earlier version' in graph_world({'world': 'entonnoir.yaml', 'world_digest': world_digest('entonnoir_flat')})
    assert graph_world({'world': 'entonnoir.yaml', 'world_digest': world_digest('')}) == \
        ', on the default world (entonnoir.yaml, as it is now)'


def test_section_10_is_a_ledger_of_the_original_systems_mechanisms(tiny_study):
    from navigation_strategies.core.contract import MECHANISMS, RUN_DEFAULTS
    from navigation_strategies.experiments.study.findings import LEDGER_FIGURES

    report, _, _ = tiny_study
    original = section_text(report, SECTIONS[10])
    ledger = original.split("**The original system's mechanisms, one at a time**")[1]
    header = ledger.split('\n| ')[1]
    assert all(name in header for name, *_ in LEDGER_FIGURES)
    for m in MECHANISMS:
        effects = next(line for line in ledger.splitlines() if line.startswith(f'| `{m.variant}={m.value}` |'))
        assert effects.count('[') == len(LEDGER_FIGURES)  # every figure with its interval
        why = [line for line in ledger.splitlines() if line.startswith(f'| `{m.variant}={m.value}` | {m.where} |')]
        assert why and f'`{m.variant}={getattr(RUN_DEFAULTS, m.variant)}`' in why[0] and m.default_why in why[0]
    assert '| `profile=original` |' in ledger


def test_the_ledger_measures_the_originals_value_minus_the_other_whichever_the_default_takes():
    from navigation_strategies.core.contract import MECHANISMS, PROFILES, RUN_DEFAULTS
    from navigation_strategies.core.records import RunInfo, TrialRecord
    from navigation_strategies.engine.run import RunResult
    from navigation_strategies.experiments.study.findings import mechanism_ledger
    from navigation_strategies.experiments.study.plan import LEDGER, LEDGER_DEFAULTS, Group, ledger_group

    plan = Plan(**{k: TINY[k] for k in ('seeds', 'grid_seeds', 'main_trials', 'grid_trials', 'long_trials')},
                max_duration=TINY['max_trial_duration'])
    for m in MECHANISMS:  # the extra runs take the value the defaults do not take
        (extra,) = {getattr(spec, m.variant) for spec in plan.groups[ledger_group(f'{m.variant}={m.value}')]}
        assert extra in {m.value, m.other} and extra != getattr(RUN_DEFAULTS, m.variant)
    assert all(spec.side_beams == PROFILES['original']['side_beams']
               for spec in plan.groups[ledger_group('profile=original')])

    def group(label, seconds):  # one seed (no bootstrap to wait for) of three trials lasting `seconds`
        return Group(label, [RunResult(RunInfo('r', 'qlearning', nb_trials=3, seed=0), 'ros',
                                       [TrialRecord(n, seconds, 0, False, 0) for n in (1, 2, 3)], None,
                                       3 * seconds, 1.0, 0, 0)])

    extra_seconds = {entry.label: 20.0 + index for index, entry in enumerate(LEDGER)}
    groups = {LEDGER_DEFAULTS: group(LEDGER_DEFAULTS, 10.0)}
    groups.update({ledger_group(label): group(ledger_group(label), s) for label, s in extra_seconds.items()})
    ledger = mechanism_ledger(groups)
    assert ledger.defaults[0] == 10.0
    rows = {row.label: row for row in ledger.rows}
    for m in MECHANISMS:
        row = rows[f'{m.variant}={m.value}']
        gap = extra_seconds[row.label] - 10.0
        median = row.effects[0][0]
        # the original's value minus the other: + when the extra runs are the original's, - when the defaults are
        assert median == pytest.approx(-gap if getattr(RUN_DEFAULTS, m.variant) == m.value else gap)
        assert row.against == f'{m.variant}={m.other}' and row.default == f'{m.variant}={m.default_value}'
    assert rows['wall_rules=original'].effects[0][0] < 0 < rows['bumper_reading=latest'].effects[0][0]
    assert rows['profile=original'].effects[0][0] == pytest.approx(extra_seconds['profile=original'] - 10.0)
    del groups[ledger_group('wall_rules=original')]
    assert mechanism_ledger(groups) is None  # a row's runs missing: no ledger


def test_section_10_includes_the_original_nodes_benchmark_when_its_table_is_there(tiny_study):
    report, _, out = tiny_study
    assert "`study/original_nodes.md` is absent" in section_text(report, SECTIONS[10])
    given = out / 'with_original_nodes'
    given.mkdir()
    table = '| source | runs |\n|---|---|\n| the original nodes (Python 3 port) on our simulator | 5 |\n'
    (given / 'original_nodes.md').write_text(table)
    (given / 'graph_vs_headless.md').write_text('| gating |\n|---|\n')  # and a graph whose gatings' verdicts differ
    rows = [{'gating': 'qlearning', 'mean_difference': [7.9, 0.4, 15.4], 'trials': [120, 120], 'bumps': [7.5, 4.8]},
            {'gating': 'randomPersist', 'mean_difference': [-2.3, -12.0, 7.4], 'trials': [120, 120], 'bumps': [31, 32]}]
    (given / 'graph_vs_headless.json').write_text(json.dumps({'rows': rows, 'rtf': 20}))
    argv = ['--from-cache', '--out', str(given), '--cache', str(out / 'cache'), '--seeds', str(TINY['seeds']),
            '--grid-seeds', str(TINY['grid_seeds']), '--max-trial-duration', str(TINY['max_trial_duration']),
            '--main-trials', str(TINY['main_trials']), '--long-trials', str(TINY['long_trials']),
            '--grid-trials', str(TINY['grid_trials'])]
    assert study_cli.main(argv) == 0
    section = section_text((given / 'REPORT.md').read_text(), SECTIONS[10])
    assert '**The original control code on our simulator**' in section and table in section
    assert 'is absent' not in section
    agreement = section_text((given / 'REPORT.md').read_text(), SECTIONS[12])
    assert ('mean trial durations agree within the noise for randomPersist; differ for qlearning, see section 9'
            in agreement)
