"""The experiment / sweep CLIs as a user runs them: outputs, bad input, Ctrl-C; sweeps: parallel = serial, resume."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from navigation_strategies.io import results_csv as results
from tests.helpers import default_sigint

from navigation_strategies.experiments.sweep import SweepError, SweepPlan, load_record, run_key, run_sweep, write_sweep_outputs

REPO = Path(__file__).resolve().parents[2]
PYTHON = str(REPO / '.venv' / 'bin' / 'python') if (REPO / '.venv' / 'bin' / 'python').exists() else sys.executable
TINY = ['--trials', '2', '--max-trial-duration', '8']
#: The local pool whatever the user's shell exports.
ENV = {k: v for k, v in os.environ.items() if k != 'DASK_SCHEDULER_ADDRESS'}


def cli(*args, cwd, timeout=120):
    """``experiment ARGS``; ``sweep ARGS`` when the first argument is ``sweep``."""
    module = 'sweep' if args and args[0] == 'sweep' else 'experiment'
    args = args[1:] if module == 'sweep' else args
    return subprocess.run([PYTHON, '-m', f'navigation_strategies.cli.{module}', *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=ENV)


def test_experiment_writes_the_csvs_of_every_seed(tmp_path):
    done = cli(*TINY, '--seed', '4', '--seeds', '2', '--gating', 'randomPersist', '--out', 'out', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in (tmp_path / 'out').iterdir())
    tag = 'randomPersist_a_0.4_b_8.0_g_0.9'
    for seed in (4, 5):
        for kind in ('Trials', 'Stats', 'Bumps', 'TrialDetails'):
            assert f'randomPersist-s{seed}_{kind}_{tag}.csv' in names
    assert 'randomPersist-s4' in done.stdout and 'timed out' in done.stdout and 'stalls' in done.stdout
    details = list(csv.reader((tmp_path / 'out' / f'randomPersist-s4_TrialDetails_{tag}.csv').open()))
    assert details[0] == ['Trial', 'Duration', 'Number of bumps into walls', 'Timed out', 'Stalls', 'Channel gap']
    assert len(details) == 3 and [row[-1] for row in details[1:]] == ['0', '0']  # headless channels never fall silent


def test_seeds_in_batches_write_the_csvs_each_seed_writes_alone(tmp_path):
    """``--seeds 5 --batch 3``: two batches (3 and 2 runs, in one process), each run's files as ``--seed k`` alone."""
    args = ('--trials', '3', '--max-trial-duration', '12', '--gating', 'qlearning')
    done = cli(*args, '--seed', '3', '--seeds', '5', '--batch', '3', '--out', 'batched', '--quiet', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for seed in range(3, 8):
        alone = cli(*args, '--seed', str(seed), '--batch', '1', '--out', f'alone{seed}', '--quiet', cwd=tmp_path)
        assert alone.returncode == 0, alone.stderr
        files = sorted((tmp_path / f'alone{seed}').iterdir())
        assert len(files) == 5
        assert all(f.read_bytes() == (tmp_path / 'batched' / f.name).read_bytes() for f in files), seed


@pytest.mark.parametrize(('args', 'words'), [
    (['--gating', 'qlearnin'], 'unknown gating type'),
    (['--alpha', '0'], 'alpha must be in (0, 1]'),
    (['--alpha', '1.2'], 'alpha must be in (0, 1]'),
    (['--gamma', '1'], 'gamma must be in [0, 1)'),
    (['--trials', '0'], 'argument --trials: nb_trials must be >= 1'),
    (['--world', 'no_such_world'], 'cannot read world file'),
    (['--timing', 'fast'], 'unknown timing model'),
    (['--bump-reward', 'always'], 'unknown bump_reward'),
    (['--wall-follower', 'better'], 'unknown wall_follower'),
    (['--alpha', 'abc'], '--alpha: not a number'),
    (['--frobnicate'], 'unrecognized arguments'),
    (['sweep', '--alpha', ','], 'the grid yields no runs'),
    (['sweep', '--seeds', '0'], 'the grid yields no runs'),
    (['sweep', '--beta', '1,-2'], 'beta must be >= 0'),
    (['--batch', '0'], '--batch must be >= 1'),
    (['sweep', '--batch', '0'], '--batch must be >= 1'),
])
def test_bad_input_is_one_clear_line_and_a_non_zero_exit(tmp_path, args, words):
    argv = ['sweep', *TINY, *args[1:]] if args[0] == 'sweep' else [*TINY, *args]
    done = cli(*argv, '--out', 'out', cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert words in lines[0] and 'Traceback' not in done.stderr
    assert not (tmp_path / 'out').exists()


def test_bad_world_file_is_named(tmp_path):
    (tmp_path / 'bad.yaml').write_text('name: x\nfield: {width: 100}\n')
    done = cli('--world', 'bad.yaml', *TINY, cwd=tmp_path)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and 'bad.yaml' in done.stderr


def test_ctrl_c_writes_the_completed_trials(tmp_path):
    # Up to 25,000 s of simulated time: tens of seconds even at 1,000 simulated s per wall s.
    proc = subprocess.Popen([PYTHON, '-m', 'navigation_strategies.cli.experiment', '--trials', '5000',
                             '--max-trial-duration', '5', '--out', 'out'], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            preexec_fn=default_sigint)
    trials = tmp_path / 'out'
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not trials.exists():
        time.sleep(0.1)
    time.sleep(1.0)  # some trials, or on a busy machine none: what follows holds for any number
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert 'interrupted' in err and 'Traceback' not in err
    (written,) = trials.glob('qlearning-s0_Trials_*.csv')
    finished = written.read_text().splitlines()
    assert finished[0] == ','.join(results.TRIALS_HEADER) and len(finished) - 1 < 5000
    if len(finished) > 1:  # exactly the first trials of the run, as an uninterrupted run of that many writes them
        done = cli('--trials', str(len(finished) - 1), '--max-trial-duration', '5', '--out', 'whole', cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        (whole,) = (tmp_path / 'whole').glob('qlearning-s0_Trials_*.csv')
        assert whole.read_text().splitlines() == finished


# --------------------------------------------------------------------------- sweeps


def tiny_plan():
    return SweepPlan.grid({'gating': ['qlearning', 'randomPersist'], 'alpha': [0.4, 0.8], 'trials': [2],
                           'max_trial_duration': [6.0]}, seeds=[0, 1])


def test_sweep_parallel_results_equal_serial_ones(tmp_path):
    plan = tiny_plan()
    assert len(plan) == 8
    serial = run_sweep(plan, tmp_path / 'serial', jobs=1, progress=False)
    parallel = run_sweep(plan, tmp_path / 'parallel', jobs=2, progress=False)
    assert [r.trials for r in serial] == [r.trials for r in parallel]
    assert [r.q_values for r in serial] == [r.q_values for r in parallel]
    write_sweep_outputs(tmp_path / 'serial', serial, plots_too=False)
    write_sweep_outputs(tmp_path / 'parallel', parallel, plots_too=True)
    for name in ('sweep.csv', 'summary.csv', 'summary.md'):
        assert (tmp_path / 'serial' / name).read_bytes() == (tmp_path / 'parallel' / name).read_bytes()
    rows = list(csv.DictReader((tmp_path / 'serial' / 'sweep.csv').open()))
    assert len(rows) == 8 * 2 and {r['gating'] for r in rows} == {'qlearning', 'randomPersist'}
    assert (tmp_path / 'parallel' / 'boxplots.png').stat().st_size > 1000


def test_sweep_resumes_and_skips_finished_runs(tmp_path):
    plan = tiny_plan()
    first = run_sweep(SweepPlan(plan.specs[:3]), tmp_path, jobs=1, progress=False)
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / 'runs').glob('*.json')}
    assert len(stamps) == 3
    again = run_sweep(plan, tmp_path, jobs=2, progress=False)
    assert [r.trials for r in again[:3]] == [r.trials for r in first]
    assert all((tmp_path / 'runs' / name).stat().st_mtime_ns == stamp for name, stamp in stamps.items())
    assert len(list((tmp_path / 'runs').glob('*.json'))) == 8
    assert load_record(tmp_path / 'runs' / f'{run_key(plan.specs[5])}.json').trials == again[5].trials


def test_empty_grid_is_refused():
    with pytest.raises(SweepError, match='no runs'):
        SweepPlan.grid({'alpha': []}, seeds=[0])
    with pytest.raises(SweepError, match='no runs'):
        run_sweep(SweepPlan([]), '/nonexistent', progress=False)


def test_sweep_cli_interrupted_keeps_finished_runs_and_resumes(tmp_path):
    # 8 runs on 2 processes, one run at a time each (--batch 1; in batches all 8 would start at once): when the first
    # record appears, 5 runs have not started (the interrupt, sent within 10 ms, lands mid-sweep whatever a run costs).
    args = [PYTHON, '-m', 'navigation_strategies.cli.sweep', '--trials', '6', '--max-trial-duration', '30', '--seeds',
            '8', '--jobs', '2', '--batch', '1', '--out', 'sw', '--no-plots']
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            preexec_fn=default_sigint)
    runs = tmp_path / 'sw' / 'runs'
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(runs.glob('*.json')) and proc.poll() is None:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert 'resume' in err and 'Traceback' not in err
    finished = {p.name: p.stat().st_mtime_ns for p in runs.glob('*.json')}
    assert 1 <= len(finished) < 8
    assert not (tmp_path / 'sw' / 'sweep.csv').exists()
    done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=ENV)
    assert done.returncode == 0, done.stderr
    assert f'{len(finished)} of 8 runs already done' in done.stderr
    assert f'{8 - len(finished)}/{8 - len(finished)} runs done' in done.stderr  # only the missing runs ran
    assert all((runs / name).stat().st_mtime_ns == stamp for name, stamp in finished.items())
    assert len(list(csv.DictReader((tmp_path / 'sw' / 'sweep.csv').open()))) == 8 * 6


def test_start_sets_where_the_later_trials_start_and_a_start_in_a_wall_refuses_the_run(tmp_path):
    from navigation_strategies.experiments.specs import RunSpec, run_spec

    args = ['--gating', 'guidance', '--timing', 'lockstep', '--trials', '3', '--max-trial-duration', '60', '--quiet']
    durations = {}
    for start in ('', '300,400'):  # above the U, 80 units from the goal, from the second trial on
        done = cli(*args, *(['--start', start] if start else []), '--out', start or 'world', cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        (details,) = (tmp_path / (start or 'world')).glob('*_TrialDetails_*.csv')
        durations[start] = [float(row[1]) for row in list(csv.reader(details.open()))[1:]]
    assert durations['300,400'][0] == durations[''][0]  # the first trial: the world's start, the same run
    assert all(near < far for near, far in zip(durations['300,400'][1:], durations[''][1:]))
    result = run_spec(RunSpec(gating='guidance', timing='lockstep', trials=3, max_trial_duration=60, start='300,400'))
    assert [t.duration for t in result.trials] == pytest.approx(durations['300,400'], abs=0.05)  # the API as the CLI
    refused = 'outside the field or the robot overlaps a wall there'
    for start, words in (('2,300', f'cannot start at (2, 300): {refused}'), ('300,700', f'(300, 700): {refused}'),
                         ('300', 'start must be X,Y')):
        for command in ([], ['sweep']):
            done = cli(*command, *args, '--start', start, '--out', 'refused', cwd=tmp_path)
            assert done.returncode == 2 and words in done.stderr, done.stderr
            assert len(done.stderr.strip().splitlines()) == 1 and not (tmp_path / 'refused').exists()


def test_experiment_takes_the_world_files_goal_radius_unless_given_one(tmp_path):
    from navstrat_sim.world import DEFAULT_WORLD

    (tmp_path / 'wide.yaml').write_text(Path(DEFAULT_WORLD).read_text().replace('radius: 30}', 'radius: 280}'))
    args = ['--gating', 'guidance', '--timing', 'lockstep', '--trials', '2', '--max-trial-duration', '12',
            '--world', 'wide.yaml', '--quiet']
    for extra, out, timed_out in (([], 'wide', ['0', '0']), (['--goal-radius', '30'], 'narrow', ['1', '1'])):
        done = cli(*args, *extra, '--out', out, cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        (details,) = (tmp_path / out).glob('*_TrialDetails_*.csv')
        assert [row[3] for row in list(csv.reader(details.open()))[1:]] == timed_out, out
