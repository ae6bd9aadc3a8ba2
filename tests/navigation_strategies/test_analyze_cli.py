"""analyze_bag / compare: outputs, summary, and one clear line (no traceback, non-zero exit) per bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from navigation_strategies.cli import analyze_bag as analyze_cli
from navigation_strategies.cli import compare_runs as compare_cli
from navigation_strategies.io import results_csv as results
from navigation_strategies.core.records import RunInfo
from navigation_strategies.io.bag_writer import RunBagWriter

from .run_bags import qlearning_info, trial_records, write_run, write_run_bag

REPO = Path(__file__).resolve().parents[2]
SCRIPTS = REPO / 'catkin_ws' / 'src' / 'navigation_strategies' / 'scripts'
DURATIONS = [6.25, 5.5, 4.75, 7.125, 3.5, 4.0, 20.0, 2.5, 3.25, 2.75, 2.2, 1.9]
BUMPS = [4, 6, 2, 7, 1, 0, 12, 0, 1, 0, 0, 1]
STEM = 'qlearning_a_0.4_b_8.0_g_0.9'


@pytest.fixture
def run_bag(tmp_path):
    path = tmp_path / 'bags' / '20261212-093000_qlearning.bag'
    path.parent.mkdir()
    expected = write_run_bag(path, qlearning_info(), trial_records(DURATIONS, BUMPS, timed_out={7}))
    return path, expected


def run_cli(capsys, *argv):
    """``analyze_bag ARGV``; ``compare_runs ARGV`` when the first argument is ``compare``."""
    cli, argv = (compare_cli, argv[1:]) if argv and argv[0] == 'compare' else (analyze_cli, argv)
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert 'Traceback' not in out + err
    return status, out, err


def test_outputs_summary_and_byte_identical_csvs(run_bag, tmp_path, capsys):
    path, expected = run_bag
    out_dir = tmp_path / 'out'
    status, out, err = run_cli(capsys, path, '--out', out_dir, '--trajectories', '1,7,12')
    assert (status, err) == (0, '')
    node_dir = tmp_path / 'node'
    for written in results.write_run_outputs(node_dir, expected.info, expected.trials, expected.q_values):
        assert (out_dir / written.name).read_bytes() == written.read_bytes()
    names = {p.name for p in out_dir.iterdir()}
    assert {
        f'20261212-093000_LearningCurve_{STEM}.png',
        f'20261212-093000_Boxplots_{STEM}.png',
        f'20261212-093000_Trajectory_1_{STEM}.png',
        f'20261212-093000_Trajectory_7_{STEM}.png',
        f'20261212-093000_Trajectory_12_{STEM}.png',
    } <= names
    assert not any(name.endswith('.gif') for name in names)
    # the summary: trials, the statistics rows, the tutorial's Q-values
    assert '12 trial(s) of 12 planned (1 timed out, 1 stall(s))' in out
    stats = results.duration_stats_rows(DURATIONS)
    bumps = results.bump_stats_rows(BUMPS)
    for duration_row, bump_row in zip(stats, bumps):
        line = next(line for line in out.splitlines() if line.strip().startswith(duration_row.trials + ' '))
        assert f'{duration_row.median} [{duration_row.first_quartile}, {duration_row.third_quartile}]' in line
        assert f'{bump_row.median} [{bump_row.first_quartile}, {bump_row.third_quartile}]' in line
        assert bump_row.average in line
    assert [line.split()[0] for line in out.splitlines() if line.strip()[:4].isdigit() and ':' in line] == [
        '1110:', '1117:', '0000:', '0007:',
    ]
    assert '(never visited)' in next(line for line in out.splitlines() if '1117:' in line)


def test_default_trajectories_first_and_last_and_gif(run_bag, tmp_path, capsys):
    path, _ = run_bag
    status, _, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--gif')
    assert (status, err) == (0, '')
    drawn = sorted(p.name for p in (tmp_path / 'out').glob('*_Trajectory_*'))
    assert drawn == [
        f'20261212-093000_Trajectory_12_{STEM}.gif', f'20261212-093000_Trajectory_12_{STEM}.png',
        f'20261212-093000_Trajectory_1_{STEM}.gif', f'20261212-093000_Trajectory_1_{STEM}.png',
    ]


def test_no_plots_and_no_trajectories(run_bag, tmp_path, capsys):
    path, _ = run_bag
    assert run_cli(capsys, path, '--out', tmp_path / 'a', '--no-plots')[0] == 0
    assert sorted(p.suffix for p in (tmp_path / 'a').iterdir()) == ['.csv'] * 4
    assert run_cli(capsys, path, '--out', tmp_path / 'b', '--trajectories', 'none')[0] == 0
    assert not list((tmp_path / 'b').glob('*Trajectory*'))


def test_several_runs_each_analysed(tmp_path, capsys):
    path = tmp_path / 'two.bag'
    with RunBagWriter(path) as bag:
        first = write_run(bag, RunInfo('a', 'randomPersist', nb_trials=2), trial_records([3.5, 2.5], [1, 2]))
        write_run(bag, RunInfo('b', 'qlearning', gamma=0.5, nb_trials=1), trial_records([2.5], [0]),
                  t0=first.end_time + 1)
    status, out, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--trajectories', 'none')
    assert (status, err) == (0, '')
    assert 'run a: randomPersist' in out and 'run b: qlearning a_0.4_b_8.0_g_0.5' in out
    names = {p.name for p in (tmp_path / 'out').iterdir()}
    assert 'a_Trials_randomPersist_a_0.4_b_8.0_g_0.9.csv' in names
    assert 'b_Q-values_nbTrials_1_a_0.4_b_8.0_g_0.5.csv' in names


def test_runs_from_the_venv_without_ros(run_bag, tmp_path):
    path, _ = run_bag
    env = {'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path)}  # no ROS environment at all
    done = subprocess.run(
        [sys.executable, '-m', 'navigation_strategies.cli.analyze_bag', str(path), '--out', str(tmp_path / 'o'),
         '--no-plots'],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert 'run 20261212-093000' in done.stdout
    assert len(list((tmp_path / 'o').glob('*.csv'))) == 4


def test_shim_scripts():
    assert (SCRIPTS / 'analyze_bag').read_text() == (
        '#!/usr/bin/env python3\nfrom navigation_strategies.cli.analyze_bag import main; main()\n'
    )
    assert (SCRIPTS / 'compare_runs').read_text() == (
        '#!/usr/bin/env python3\nfrom navigation_strategies.cli.compare_runs import main; main()\n'
    )


# --------------------------------------------------------------------------- bad input


def one_error_line(err: str, *fragments: str) -> str:
    lines = [line for line in err.splitlines() if ': error: ' in line]
    matching = [line for line in lines if all(f in line for f in fragments)]
    assert len(matching) == 1, err
    return matching[0]


def test_missing_file(tmp_path, capsys):
    status, out, err = run_cli(capsys, tmp_path / 'nope.bag', '--out', tmp_path / 'out')
    assert status == 1
    one_error_line(err, 'nope.bag', 'no such file')
    assert not (tmp_path / 'out').exists()


def test_missing_file_beside_a_good_bag(run_bag, tmp_path, capsys):
    path, _ = run_bag
    status, out, err = run_cli(capsys, tmp_path / 'nope.bag', path, '--out', tmp_path / 'out', '--no-plots')
    assert status == 1
    one_error_line(err, 'nope.bag', 'no such file')
    assert len(list((tmp_path / 'out').glob('*.csv'))) == 4  # the good one is analysed


def test_active_bag_is_analysed_and_reported(tmp_path, capsys):
    path = tmp_path / 'run.bag.active'
    bag = RunBagWriter(path, chunk_threshold=4096)
    bag.__enter__()
    write_run(bag, RunInfo('act', 'random', nb_trials=3), trial_records([2.5, 3.5, 2.25], [1, 2, 3]))
    bag.abort()
    status, out, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--trajectories', 'none')
    assert status == 0  # every record was read: the analysis is complete, the damaged index a warning
    assert ': error: ' not in err
    (warning,) = [line for line in err.splitlines() if ': warning: ' in line]
    assert 'run.bag.active' in warning and 'not indexed' in warning and 'rosbag reindex' in warning
    trials_csv = tmp_path / 'out' / 'act_Trials_random_a_0.4_b_8.0_g_0.9.csv'
    assert trials_csv.read_text().splitlines() == [
        'Trial,Duration,Number of bumps into walls', '1,2.5,1', '2,3.5,2', '3,2.25,3',
    ]


def test_truncated_bag(tmp_path, capsys):
    path = tmp_path / 'cut.bag'
    with RunBagWriter(path, chunk_threshold=8192) as bag:
        write_run(bag, qlearning_info(), trial_records(DURATIONS, BUMPS))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    status, out, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--no-plots')
    assert status == 1
    one_error_line(err, 'cut.bag', 'cut short')
    assert 'trial(s) of 12 planned' in out


def test_corrupt_bag(tmp_path, capsys):
    path = tmp_path / 'garbage.bag'
    path.write_bytes(b'#ROSBAG V2.0\n' + b'\x07' * 5000)
    status, out, err = run_cli(capsys, path, '--out', tmp_path / 'out')
    assert status == 1
    assert 'garbage.bag' in err
    text = tmp_path / 'text.bag'
    text.write_text('hello')
    status, _, err = run_cli(capsys, text, '--out', tmp_path / 'out')
    assert status == 1
    one_error_line(err, 'text.bag', 'not a ROS1 bag')


def test_bag_without_project_topics(tmp_path, capsys):
    path = tmp_path / 'chatter.bag'
    with RunBagWriter(path) as bag:
        bag.other(0.0, '/chatter', 'hello')
    status, _, err = run_cli(capsys, path, '--out', tmp_path / 'out')
    assert status == 1
    one_error_line(err, 'chatter.bag', "none of the project's topics")


def test_unknown_trial_in_trajectories(run_bag, tmp_path, capsys):
    path, _ = run_bag
    status, _, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--trajectories', '2,40')
    assert status == 1
    one_error_line(err, 'no trial 40', '1 to 12')
    assert list((tmp_path / 'out').glob('*_Trajectory_2_*.png'))  # the known one is drawn


def test_bad_trajectories_value_is_a_usage_error(run_bag, tmp_path, capsys):
    status, _, err = run_cli(capsys, run_bag[0], '--trajectories', 'first', '--out', tmp_path / 'out')
    assert status == 2
    assert "'first' is not a trial number" in err


def test_bad_world_file(run_bag, tmp_path, capsys):
    pytest.importorskip('navstrat_sim.world')
    status, _, err = run_cli(capsys, run_bag[0], '--out', tmp_path / 'out', '--world', tmp_path / 'no_world.yaml')
    assert status == 1
    one_error_line(err, 'no_world.yaml')
    assert len(list((tmp_path / 'out').glob('*.csv'))) == 4


def test_a_recorded_world_that_cannot_be_read_here_draws_the_default_field_with_a_warning(tmp_path, capsys):
    path = tmp_path / 'moved.bag'
    write_run_bag(path, qlearning_info(world=str(tmp_path / 'gone.yaml')), trial_records(DURATIONS, BUMPS))
    status, _, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--trajectories', '1')
    assert status == 0
    (warning,) = err.splitlines()
    assert warning.startswith('analyze_bag: warning: ') and 'gone.yaml' in warning, err
    assert warning.endswith('drawing the default field'), err
    assert list((tmp_path / 'out').glob('*_Trajectory_1_*.png'))


def test_a_bug_while_reading_the_recorded_world_is_an_internal_error_not_the_default_field(tmp_path, capsys,
                                                                                         monkeypatch):
    import navstrat_sim.world

    def broken(world=None):
        raise TypeError('a bug')

    monkeypatch.setattr(navstrat_sim.world, 'load_world', broken)
    path = tmp_path / 'run.bag'
    write_run_bag(path, qlearning_info(world='entonnoir'), trial_records(DURATIONS, BUMPS))
    status, _, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--trajectories', '1')
    assert status == 1
    one_error_line(err, 'TypeError: a bug', 'internal error')
    assert 'default field' not in err


def test_parse_trial_list():
    assert analyze_cli.parse_trial_list('1,96,101') == [1, 96, 101]
    assert analyze_cli.parse_trial_list('3-5,1,3') == [3, 4, 5, 1]
    assert analyze_cli.parse_trial_list(' all ') == 'all'
    assert analyze_cli.parse_trial_list(None) == 'default'
    with pytest.raises(analyze_cli.CliError):
        analyze_cli.parse_trial_list('1,x')


# --------------------------------------------------------------------------- compare


def test_compare_bags_and_trials_csvs(tmp_path, capsys):
    bags = []
    for alpha, durations, bumps in ((0.4, [3.5, 2.5, 4.25], [4, 2, 4]), (0.8, [2.5, 2.25], [1, 2])):
        path = tmp_path / f'alpha_{alpha}.bag'
        write_run_bag(path, RunInfo(f'a{alpha}', 'qlearning', alpha=alpha, nb_trials=3), trial_records(durations, bumps))
        bags.append(path)
    csv_path = results.write_run_outputs(
        tmp_path / 'csv', RunInfo('x', 'qlearning', alpha=0.6), trial_records([3.0, 5.0], [3, 1])
    )[0]
    status, out, err = run_cli(
        capsys, 'compare', bags[0], csv_path, f'fast={bags[1]}', '--out', tmp_path / 'cmp', '--name', 'alpha'
    )
    assert (status, err) == (0, '')
    table = (tmp_path / 'cmp' / 'alpha_Compare.csv').read_text().splitlines()
    assert table == [
        'Run,Trials,Average duration,Average number of bumps',
        'alpha=0.4,3,3.42,3.33',
        'alpha=0.6,2,4,2',
        'fast,2,2.38,1.5',  # mean(2.5, 2.25) = 2.375 -> '%.2f' gives 2.38
    ]
    assert 'alpha=0.4' in out and '3.42' in out
    assert (tmp_path / 'cmp' / 'alpha_Compare.png').exists()


def test_compare_with_labels_option_and_bad_inputs(tmp_path, capsys):
    path = tmp_path / 'r.bag'
    write_run_bag(path, RunInfo('r', 'randomPersist', nb_trials=1), trial_records([3.5], [2]))
    status, out, err = run_cli(
        capsys, 'compare', path, tmp_path / 'missing.csv', tmp_path / 'missing.bag', '--labels', 'rp,m1,m2',
        '--out', tmp_path / 'cmp', '--no-plots',
    )
    assert status == 1
    one_error_line(err, 'missing.csv')
    one_error_line(err, 'missing.bag', 'no such file')
    assert (tmp_path / 'cmp' / 'comparison_Compare.csv').read_text().splitlines()[1] == 'rp,1,3.5,2'


def test_compare_runs_entry_point(tmp_path, capsys):
    path = tmp_path / 'r.bag'
    write_run_bag(path, RunInfo('r', 'guidance', nb_trials=1), trial_records([3.5], [2]))
    assert compare_cli.main([str(path), '--out', str(tmp_path / 'c'), '--no-plots']) == 0
    assert '\nr         1               3.5' in capsys.readouterr().out  # one run: labelled by its id
    assert compare_cli.main([str(tmp_path / 'nothing.bag'), '--out', str(tmp_path / 'c')]) == 1
    assert 'nothing to compare' in capsys.readouterr().err


def test_compare_default_labels_name_what_differs_or_the_run_id(tmp_path, capsys):
    seeds = []
    for seed in (1, 2):
        path = tmp_path / f'seed{seed}.bag'
        write_run_bag(path, RunInfo(f's{seed}', 'qlearning', seed=seed, nb_trials=1), trial_records([3.0], [1]))
        seeds.append(path)
    status, out, err = run_cli(capsys, 'compare', *seeds, '--out', tmp_path / 'a', '--no-plots')
    assert (status, err) == (0, '')
    assert [r.split(',')[0] for r in (tmp_path / 'a' / 'comparison_Compare.csv').read_text().splitlines()[1:]] == \
        ['seed=1', 'seed=2']
    same = []
    for run_id in ('20261212-090000', '20261212-100000'):
        path = tmp_path / f'{run_id}.bag'
        write_run_bag(path, RunInfo(run_id, 'qlearning', nb_trials=1), trial_records([3.0], [1]))
        same.append(path)
    status, out, err = run_cli(capsys, 'compare', *same, same[0], '--out', tmp_path / 'b', '--no-plots')
    labels = [r.split(',')[0] for r in (tmp_path / 'b' / 'comparison_Compare.csv').read_text().splitlines()[1:]]
    assert labels == ['20261212-090000', '20261212-100000', '20261212-090000 #2']


def test_compare_warns_when_labels_do_not_match_the_runs(tmp_path, capsys):
    paths = []
    for alpha in (0.4, 0.8):
        path = tmp_path / f'a{alpha}.bag'
        write_run_bag(path, RunInfo(f'a{alpha}', 'qlearning', alpha=alpha, nb_trials=1), trial_records([3.0], [1]))
        paths.append(path)
    status, out, err = run_cli(capsys, 'compare', *paths, '--labels', 'slow', '--out', tmp_path / 'c', '--no-plots')
    assert status == 0
    (warning,) = err.splitlines()
    assert warning == 'compare_runs: warning: --labels gives 1 label(s) for 2 run(s): ' \
                      'the last run(s) get default labels'
    rows = (tmp_path / 'c' / 'comparison_Compare.csv').read_text().splitlines()[1:]
    assert [r.split(',')[0] for r in rows] == ['slow', 'alpha=0.8']
    status, out, err = run_cli(capsys, 'compare', *paths, '--labels', 'x,y,z', '--out', tmp_path / 'd', '--no-plots')
    assert 'the last 1 label(s) are not used' in err


def test_trajectory_pictures_say_bumps_and_timed_out(run_bag, tmp_path, capsys, monkeypatch):
    from navigation_strategies.analysis import plots

    titles = []
    original = plots.plot_trajectory
    monkeypatch.setattr(plots, 'plot_trajectory', lambda f, t, title='': titles.append(title) or original(f, t, title))
    path, expected = run_bag
    status, out, err = run_cli(capsys, path, '--out', tmp_path / 'out', '--trajectories', '1,7')
    assert status == 0, err
    assert titles == [f'20261212-093000 trial 1: {DURATIONS[0]:.1f} s, {BUMPS[0]} bumps',
                      f'20261212-093000 trial 7: {DURATIONS[6]:.1f} s, {BUMPS[6]} bumps, timed out']
