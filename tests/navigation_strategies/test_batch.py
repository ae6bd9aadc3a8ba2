"""The batched engine: K runs advancing tick by tick together give each run's results exactly as alone.

The full 20 seeds x 10 trials sweep (both timing models, every gating type) is bench/bench_batch_identity.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from navigation_strategies.core.contract import GATING_TYPES, RUN_DEFAULTS, VARIANTS
from navigation_strategies.engine.run import BatchSetupError, HeadlessBatch, HeadlessError, HeadlessRun, import_simulator
from navigation_strategies.experiments.specs import RunSpec, run_spec, write_outputs
from navstrat_sim.world import load_world

QUICK = 10.0  # s: the trials' shortest max duration (short runs, most of them timing out)


def csv_files(directory):
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.suffix == '.csv'}


def mixed_specs() -> list[RunSpec]:
    """Every gating type and every variant's other value, both timing models, runs of 1 to 3 trials, a later start."""
    specs = [RunSpec(gating=gating, seed=seed, timing=('ros', 'lockstep')[seed % 2], trials=1 + seed % 3,
                     max_trial_duration=QUICK + seed) for seed, gating in enumerate(GATING_TYPES)]
    for seed, (variant, values) in enumerate(VARIANTS.items()):
        other = next(v for v in values if v != getattr(RUN_DEFAULTS, variant))
        specs.append(RunSpec(seed=10 + seed, timing=('lockstep', 'ros')[seed % 2], trials=1 + seed % 3,
                             max_trial_duration=QUICK + seed % 4, **{variant: other}))
    specs.append(RunSpec(gating='guidance', seed=30, timing='lockstep', trials=2, max_trial_duration=QUICK,
                         start='300,400'))
    return specs


def test_a_batch_gives_each_run_the_csvs_it_gives_alone(tmp_path):
    specs = mixed_specs()
    world = load_world(None)
    with HeadlessBatch.of([s.run_info() for s in specs], [s.timing for s in specs]) as batch:
        results = batch.run()
    ticks = {r.ticks for r in results}
    assert len(ticks) > len(specs) // 2  # the runs ended at different ticks, and left the batch then
    assert sorted({len(r.trials) for r in results}) == [1, 2, 3]
    for spec, result in zip(specs, results):
        write_outputs(tmp_path / 'batch' / spec.run_id, result)
        alone = run_spec(spec, out_dir=tmp_path / 'alone' / spec.run_id, world=world)
        assert csv_files(tmp_path / 'batch' / spec.run_id) == csv_files(tmp_path / 'alone' / spec.run_id), spec.run_id
        assert (result.ticks, result.scans, result.skipped_scans) == (alone.ticks, alone.scans, alone.skipped_scans)
        assert result.contact_episodes == alone.contact_episodes
        assert result.sim_time == alone.sim_time


def test_each_run_of_a_batch_sees_its_trials_and_its_own_stop():
    specs = [RunSpec(seed=seed, trials=3, max_trial_duration=QUICK) for seed in range(3)]
    seen: list[tuple[int, int]] = []
    with HeadlessBatch.of([s.run_info() for s in specs], on_trial=lambda i, t: seen.append((i, t.trial))) as batch:
        batch.runs[1].should_stop = lambda: batch.runs[1].ticks >= 100
        results = batch.run()
    assert [r.interrupted for r in results] == [False, True, False]
    assert results[1].ticks == 100 and len(results[1].trials) < 3
    for index, result in enumerate(results):
        assert [trial for i, trial in seen if i == index] == [t.trial for t in result.trials]


def test_one_ray_batch_per_tick_casts_every_runs_scan():
    """The runs' scans go to pybullet together: each robot's ranges are those its own laser() gives."""
    simulator = import_simulator()
    world = load_world(None)
    rng = np.random.default_rng(4)
    with simulator.Simulator(world) as first:
        sims = [first] + [simulator.Simulator(world, shares=first) for _ in range(5)]
        for sim in sims:
            while not sim.teleport(*rng.uniform(20, 580, 2), rng.uniform(-3, 3)):
                pass
        reach, other_reach = np.full(200, 60.0), np.linspace(20.0, 80.0, 200)
        for reaches in ([reach if i % 2 else None for i in range(len(sims))], [reach] * len(sims),
                        [(reach, other_reach)[i % 2] for i in range(len(sims))]):
            alone = [sim.laser(r) for sim, r in zip(sims, reaches)]
            cast_before = [sim.rays_cast for sim in sims]
            aimed = simulator.aim_scans(sims, reaches)
            together = simulator.cast_scans(aimed)
            assert together.shape == (len(sims), 200)
            assert all(np.array_equal(a, b) for a, b in zip(alone, together))
            assert np.array_equal(aimed.starts[:, 2], np.zeros(len(aimed.starts)))
            assert any(0 < count < 200 for count in aimed.counts)  # some beams culled (none cast for a far robot)
            assert [sim.rays_cast - before for sim, before in zip(sims, cast_before)] == aimed.counts
        for sim in sims[1:]:
            sim.close()


def test_a_batch_of_worlds_with_other_walls_is_refused():
    infos = [RunSpec(seed=0, trials=1).run_info(), RunSpec(seed=1, trials=1, world='entonnoir_smooth').run_info()]
    with pytest.raises(HeadlessError, match='share one world geometry'):
        HeadlessBatch.of(infos)
    moved_goal = dataclasses.replace(load_world(None), goal=(300.0, 300.0))
    with HeadlessBatch.of(infos[:1] * 2, worlds=[load_world(None), moved_goal]) as batch:  # the same walls: fine
        assert batch.runs[1].sim.world.goal == (300.0, 300.0)


def test_a_run_alone_is_a_batch_of_one(tmp_path):
    spec = RunSpec(seed=2, trials=2, max_trial_duration=QUICK)
    run = HeadlessRun(spec.run_info(), spec.timing)
    try:
        alone = run.run()
    finally:
        run.close()
    with HeadlessBatch.of([spec.run_info()]) as batch:
        (batched,) = batch.run()
    assert batched.trials == alone.trials and batched.q_values == alone.q_values


def test_a_batch_loads_each_world_once():
    infos = [RunSpec(seed=seed, trials=1).run_info() for seed in range(3)]
    with HeadlessBatch.of(infos) as batch:
        assert batch.runs[1].world is batch.runs[0].world and batch.runs[2].world is batch.runs[0].world


@pytest.mark.parametrize('error', [ValueError('no such world'), KeyboardInterrupt()])
def test_a_run_that_cannot_be_set_up_closes_the_runs_built_before_it(monkeypatch, error):
    import navstrat_sim.world  # noqa: PLC0415

    load = navstrat_sim.world.load_world

    def load_or_fail(world):
        if world == 'broken':
            raise error
        return load(world)

    closed = []
    close = HeadlessRun.close
    monkeypatch.setattr(navstrat_sim.world, 'load_world', load_or_fail)
    monkeypatch.setattr(HeadlessRun, 'close', lambda run: (closed.append(run.info.run_id), close(run)))
    infos = [RunSpec(seed=seed, trials=1).run_info() for seed in range(2)]
    infos.append(dataclasses.replace(infos[0], run_id='broken-run', world='broken'))
    with pytest.raises(type(error) if isinstance(error, KeyboardInterrupt) else BatchSetupError) as caught:
        HeadlessBatch.of(infos)
    assert closed == [infos[1].run_id, infos[0].run_id]
    if isinstance(error, ValueError):
        assert (caught.value.index, caught.value.run_id, caught.value.error) == (2, 'broken-run', error)
        assert str(caught.value) == 'run broken-run: no such world'
