"""Benchmark: many runs per tick (the batched engine), measured as ratios in one run.

* The cost of 0.1 s of simulated time per run, in bare 200-ray batches, for K = 1, 8 and 32 runs of the
  default spec (qlearning, ``ros`` timing, seeds 0 .. K-1) advancing together in one batch
  (:class:`~navigation_strategies.engine.run.HeadlessBatch`); target <= 0.3 at K = 32. The yardstick is one bare
  200-ray ``rayTestBatch`` at the max range from free poses of the default world drawn once (seeded), timed in the
  same process between the measurements. ``--sequential`` runs the K runs one after the other instead (what the
  engine did before the batch; the "before" figures).
* Vector env steps per second: ``gymnasium.make_vec("navstrat/Gating-v0", num_envs=K,
  vectorization_mode="vector_entry_point")`` under a random policy against K single ``Gating-v0`` envs stepped
  one after the other on the same actions; target >= 3x at K = 32 (skipped when the vector env is missing).
* The floor under both: the CPU of the ``rayTestBatch`` calls alone, timed inside the same measurements. The rays a
  run casts are fixed by its scans (the beam cull already leaves out the beams that cannot meet a wall), so no cut
  of the rest of the engine brings the first figure below its rays' share, nor the vector env past the single envs'
  CPU over their rays' CPU.

Each figure is the best of ``--rounds`` rounds (the machine is shared: other processes only add time), of wall and
of CPU time.

Usage: ``bench/bench_batch.py [--trials N] [--ks 1,8,32] [--rounds R] [--sequential] [--env-steps S] [--no-env]``
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from contextlib import contextmanager

import numpy as np

from bench_envs import Clock  # (bench/ is the script's folder)
from navigation_strategies.engine import run as engine
from navigation_strategies.experiments.pool import DEFAULT_BATCH
from navigation_strategies.experiments.specs import RunSpec
from navstrat_sim.contract import ROBOT_RADIUS
from navstrat_sim.world import load_world

TARGET_RATIO = 0.3  # 0.1 s simulated per run, in bare 200-ray batches, at K = 32
TARGET_ENV_SPEEDUP = 3.0  # vector env steps per second against K single envs, at K = 32
YARDSTICK_POSES = 400


class RayClock:
    """The CPU seconds spent inside ``pybullet.rayTestBatch`` while :meth:`timing` is entered."""

    def __init__(self) -> None:
        self.cpu = 0.0

    @contextmanager
    def timing(self):
        import pybullet  # noqa: PLC0415 - the simulator's own module object, patched for the measurement only

        cast = pybullet.rayTestBatch

        def timed(*args, **kwargs):
            start = time.process_time()
            try:
                return cast(*args, **kwargs)
            finally:
                self.cpu += time.process_time() - start

        pybullet.rayTestBatch = timed
        try:
            yield self
        finally:
            pybullet.rayTestBatch = cast


def yardstick() -> tuple[float, float]:
    """Wall and CPU seconds of one bare 200-ray batch, over free poses of the default world (seeded)."""
    simulator = engine.import_simulator()
    world = load_world(None)
    rng = np.random.default_rng(0)
    with simulator.Simulator(world) as sim:
        rays = []
        while len(rays) < YARDSTICK_POSES:
            x, y = rng.uniform(ROBOT_RADIUS, (world.width - ROBOT_RADIUS, world.height - ROBOT_RADIUS))
            if sim.teleport(x, y, rng.uniform(-math.pi, math.pi)):
                rays.append(sim.full_rays())
        clock = Clock()
        for pair in rays:
            sim.bare_ray_batch(pair)
        wall, cpu = clock.read()
    return wall / len(rays), cpu / len(rays)


def runs_cost(k: int, trials: int, sequential: bool) -> tuple[float, float, float]:
    """Wall, CPU and ray-casting CPU seconds per 0.1 s simulated per run of K runs (seeds 0 .. K-1)."""
    infos = [RunSpec(trials=trials, seed=seed).run_info() for seed in range(k)]
    rays = RayClock()
    with rays.timing():
        clock = Clock()
        results = _run_all(infos, sequential)
        wall, cpu = clock.read()
    tenths = sum(r.sim_time for r in results) * 10
    return wall / tenths, cpu / tenths, rays.cpu / tenths


def _run_all(infos, sequential: bool) -> list:
    if sequential or not hasattr(engine, 'HeadlessBatch'):
        results = []
        for info in infos:
            run = engine.HeadlessRun(info, 'ros')
            try:
                results.append(run.run())
            finally:
                run.close()
    else:
        with engine.HeadlessBatch.of(infos, 'ros') as batch:
            results = batch.run()
    return results


def env_speedup(k: int, steps: int) -> tuple[float, float, float] | None:
    """Steps per wall second of the vector env over K single envs (same seeds, same random actions), of CPU, and
    the single envs' CPU over their rays' CPU (what the vector env would reach if it did nothing but cast them)."""
    import gymnasium  # noqa: PLC0415

    import navigation_strategies.envs  # noqa: F401, PLC0415 - registers
    from navigation_strategies.envs import GATING_ENV_ID  # noqa: PLC0415

    try:
        vector = gymnasium.make_vec(GATING_ENV_ID, num_envs=k, vectorization_mode='vector_entry_point')
    except Exception as err:  # noqa: BLE001 - no vector entry point registered (the engine before the batch)
        print(f'  vector env: not available ({type(err).__name__}: {err})')
        return None
    actions = np.random.default_rng(1).integers(0, 2, size=(steps, k))
    clock = Clock()
    vector.reset(seed=0)
    for step in range(steps):
        vector.step(actions[step])
    vector_wall, vector_cpu = clock.read()
    vector.close()
    singles = [gymnasium.make(GATING_ENV_ID) for _ in range(k)]
    rays = RayClock()
    with rays.timing():
        clock = Clock()
        for index, env in enumerate(singles):
            env.reset(seed=index)
        for step in range(steps):
            for index, env in enumerate(singles):
                _, _, terminated, truncated, _ = env.step(int(actions[step, index]))
                if terminated or truncated:
                    env.reset()
        single_wall, single_cpu = clock.read()
    for env in singles:
        env.close()
    return single_wall / vector_wall, single_cpu / vector_cpu, single_cpu / rays.cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=3, help='trials per run (default 3)')
    parser.add_argument('--ks', default='1,8,32', help='batch sizes (default 1,8,32)')
    parser.add_argument('--rounds', type=int, default=2, help='rounds, best kept (default 2)')
    parser.add_argument('--sequential', action='store_true', help='the K runs one after the other (before the batch)')
    parser.add_argument('--env-steps', type=int, default=300, help='vector env steps per measurement (default 300)')
    parser.add_argument('--no-env', action='store_true', help='skip the vector env figure')
    args = parser.parse_args(argv)
    ks = [int(k) for k in args.ks.split(',')]
    mode = 'one after the other' if args.sequential or not hasattr(engine, 'HeadlessBatch') else 'in one batch'
    print(f'0.1 s simulated per run, in bare 200-ray batches (K runs {mode}, {args.trials} trials each, ros timing):')
    batched = not args.sequential and hasattr(engine, 'HeadlessBatch')
    best: dict[tuple[int, bool], list[float]] = {(k, s): [math.inf] * 3 for k in ks for s in (False, True)}
    bare = [math.inf, math.inf]
    for _ in range(args.rounds):
        bare = [min(b, v) for b, v in zip(bare, yardstick())]
        for k in ks:
            for sequential in (True, False) if batched else (True,):
                wall, cpu, rays = runs_cost(k, args.trials, sequential)
                old = best[k, sequential]  # (the least wall; the round of least CPU, with its rays)
                best[k, sequential] = [min(old[0], wall), *min(old[1:], [cpu, rays])]
    print(f'  bare 200-ray batch: {bare[0] * 1e6:.0f} us wall, {bare[1] * 1e6:.0f} us CPU')
    for k in ks:
        wall, cpu, rays = best[k, not batched]
        line = (f'  K = {k:3d}: {wall / bare[0]:.2f} of a bare batch (wall), {cpu / bare[1]:.2f} (CPU), of which '
                f'the rays cast {rays / bare[1]:.2f} ({rays / cpu:.0%}); '
                f'{0.1 / wall:.0f} simulated s per wall s, {0.1 / cpu:.0f} per CPU s')
        if batched:
            alone = best[k, True]
            line += f'; the same K runs one after the other: {alone[1] / bare[1]:.2f} (CPU), the batch {alone[1] / cpu:.2f}x'
        print(line)
    if DEFAULT_BATCH in ks:
        _, cpu, rays = best[DEFAULT_BATCH, not batched]
        print(f'  a study in batches of {DEFAULT_BATCH} (`make study`, the --batch default) spends about {rays / cpu:.0%} of its CPU '
              f'casting rays: no cut of the rest brings it under {rays / cpu:.2f} of its time')
    if 32 in ks:
        _, cpu, rays = best[32, not batched]
        print(f'  target at K = 32: <= {TARGET_RATIO} (CPU): {"met" if cpu / bare[1] <= TARGET_RATIO else "NOT met"}; '
              f'the rays alone are {rays / bare[1]:.2f}, leaving {TARGET_RATIO - rays / bare[1]:.2f} for everything '
              f'else (now {(cpu - rays) / bare[1]:.2f})')
    if not args.no_env:
        print(f'vector env steps per second against K single envs ({args.env_steps} steps):')
        for k in ks:
            speedups = [env_speedup(k, args.env_steps) for _ in range(args.rounds)]
            if speedups[0] is None:
                break
            wall, cpu = max(s[0] for s in speedups), max(s[1] for s in speedups)
            bound = max(s[2] for s in speedups)
            print(f'  K = {k:3d}: {wall:.2f}x (wall), {cpu:.2f}x (CPU); the rays are {1 / bound:.0%} of the single '
                  f"envs' CPU: a vector env doing nothing else would reach {bound:.2f}x")
            if k == 32:
                print(f'  target at K = 32: >= {TARGET_ENV_SPEEDUP}x (CPU): '
                      f'{"met" if cpu >= TARGET_ENV_SPEEDUP else "NOT met"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
