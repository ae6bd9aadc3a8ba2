"""The run pool's failure path, and what a stored sweep record is keyed on (the world's content, the run's code)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from navigation_strategies.core.trials import RunConfigError
from navigation_strategies.experiments import specs
from navigation_strategies.experiments.pool import RunFailed, Task, run_many
from navigation_strategies.experiments.specs import RunSpec
from navigation_strategies.experiments.sweep import SweepPlan, load_record, run_key, run_sweep
from navstrat_sim.world import DEFAULT_WORLD

REPO = Path(__file__).resolve().parents[2]
PYTHON = str(REPO / '.venv' / 'bin' / 'python') if (REPO / '.venv' / 'bin' / 'python').exists() else sys.executable
#: Runs far too long to finish within the test: they only end because the pool stops them.
ENDLESS = RunSpec(trials=2000, max_trial_duration=600.0)


@pytest.mark.parametrize(('jobs', 'batch'), [(1, 1), (2, 1), (2, 2)])
def test_a_failing_run_surfaces_its_own_error_and_stops_the_other_workers(tmp_path, jobs, batch):
    broken = RunSpec(alpha=5.0, trials=1, seed=7)  # not validated before the pool: it fails inside the worker
    tasks = [Task(0, ENDLESS, out_dir=tmp_path), Task(1, broken, out_dir=tmp_path),
             Task(2, ENDLESS.with_(seed=2), out_dir=tmp_path), Task(3, ENDLESS.with_(seed=3), out_dir=tmp_path)]
    if jobs == 1:
        tasks = [tasks[1], *tasks[2:]]
    with pytest.raises(RunFailed) as failed:
        run_many(tasks, jobs=jobs, batch=batch)  # (were the endless runs waited for, the suite's timeout would end this test)
    message = str(failed.value)
    assert message.startswith(f'run {broken.run_id} failed: RunConfigError: ') and 'alpha must be in (0, 1]' in message
    assert 'Pool is still running' not in message
    assert isinstance(failed.value.__cause__, RunConfigError) and failed.value.spec == broken
    partial = failed.value.results
    assert all(r.interrupted and len(r.trials) < r.info.nb_trials for r in partial)
    if jobs == 2:  # the runs that were going when the other failed: stopped, and their trials so far written
        going = ENDLESS if batch == 1 else tasks[2].spec  # (batch 2: s0 was in the broken one's batch, s2 and s3 ran)
        assert partial and partial[0].info.run_id == going.run_id
        assert all(list(tmp_path.glob(f'{r.info.run_id}_Trials_*.csv')) for r in partial)
    assert not list(tmp_path.glob(f'{broken.run_id}_*'))


def module_name(package: str, relative: str) -> str:
    parts = [package, *Path(relative).with_suffix('').parts]
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def test_run_sources_cover_every_module_a_run_imports():
    code = ('import sys\n'
            'from navigation_strategies.experiments.specs import RunSpec, run_spec\n'
            'run_spec(RunSpec(trials=1, max_trial_duration=1))\n'
            "print(' '.join(n for n in sys.modules if n.split('.')[0] in ('navigation_strategies', 'navstrat_sim')))\n")
    done = subprocess.run([PYTHON, '-c', code], capture_output=True, text=True, timeout=120, check=True)
    imported = set(done.stdout.split())
    listed = {module_name(package, name) for package, names in specs.RUN_SOURCES.items() for name in names}
    assert 'navigation_strategies.engine.run' in imported, done.stderr
    assert imported <= listed, sorted(imported - listed)
    folders = specs.package_folders()
    assert all((folders[package] / name).is_file() for package, names in specs.RUN_SOURCES.items() for name in names)


def test_the_sources_digest_follows_the_code(tmp_path, monkeypatch):
    copies = {}
    for package, folder in specs.package_folders().items():
        copies[package] = tmp_path / package
        shutil.copytree(folder, copies[package], ignore=shutil.ignore_patterns('__pycache__'))
    before = specs.sources_digest()
    monkeypatch.setattr(specs, 'package_folders', lambda: copies)
    specs.sources_digest.cache_clear()
    try:
        assert specs.sources_digest() == before  # the same code elsewhere: the same digest
        trials = copies['navigation_strategies'] / 'core' / 'trials.py'
        trials.write_text(trials.read_text() + '\n# an edit\n')
        specs.sources_digest.cache_clear()
        assert specs.sources_digest() != before
    finally:
        specs.sources_digest.cache_clear()


def test_a_record_of_other_code_is_run_again(tmp_path):
    plan = SweepPlan([RunSpec(trials=1, max_trial_duration=4.0)])
    first = run_sweep(plan, tmp_path, progress=False)
    path = tmp_path / 'runs' / f'{run_key(plan.specs[0])}.json'
    assert load_record(path).trials == first[0].trials
    record = json.loads(path.read_text())
    record['model'] = 'older-code'
    path.write_text(json.dumps(record))
    assert load_record(path) is None
    again = run_sweep(plan, tmp_path, progress=False)
    assert again[0].trials == first[0].trials
    assert json.loads(path.read_text())['model'] == specs.sources_digest()


def test_the_run_key_follows_the_worlds_content(tmp_path):
    world = tmp_path / 'field.yaml'
    world.write_text(Path(DEFAULT_WORLD).read_text())
    spec = RunSpec(world=str(world))
    key = run_key(spec)
    assert run_key(spec) == key
    world.write_text(Path(DEFAULT_WORLD).read_text().replace('radius: 30', 'radius: 31'))
    assert run_key(spec) != key
    moved = tmp_path / 'other'
    moved.mkdir()
    (moved / 'field.yaml').write_text(world.read_text())
    assert specs.world_digest(str(moved / 'field.yaml')) == specs.world_digest(str(world))  # content, not place
