"""Benchmark: the headless runner (targets: docs/timing.md), measured as ratios in one run.

* Simulated seconds per wall second of a qlearning run (target >= 500 on a
  2-core machine).
* The cost of 0.1 s of simulated time (3 simulation steps and one decision
  of the three nodes) against one bare 200-ray ``rayTestBatch`` (bound 1.5x).
  The bare batch is timed *at the same poses, in the same run*: right after
  each laser scan of the run, the same 200 rays are cast once more with
  ``Simulator.bare_ray_batch()``; that time is subtracted from the run's wall
  time and gives the yardstick (ray costs depend on where the robot is).
* Sweep throughput: the same small sweep with ``--jobs 1`` and ``--jobs 2``.

Usage: ``bench/bench_headless.py [--trials N] [--seed S] [--sweep-runs K] [--no-sweep]``
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from navigation_strategies.experiments.headless import HeadlessRun

from navigation_strategies.experiments.specs import RunSpec


def measure_run(trials: int, seed: int, timing: str) -> dict:
    spec = RunSpec(gating='qlearning', trials=trials, seed=seed, timing=timing)
    run = HeadlessRun(spec.run_info(), timing)
    sim = run.sim
    laser = sim.laser
    bare = {'time': 0.0, 'count': 0}
    clock = time.perf_counter

    def laser_and_yardstick():
        ranges = laser()
        start = clock()
        sim.bare_ray_batch()  # the same 200 rays, from the same pose
        bare['time'] += clock() - start
        bare['count'] += 1
        return ranges

    # Calibrate the cost of the two clock reads around the yardstick.
    start = clock()
    for _ in range(10000):
        clock()
    clock_cost = (clock() - start) / 10000
    sim.laser = laser_and_yardstick
    try:
        result = run.run()
    finally:
        run.close()
    yardstick = bare['time'] / bare['count']
    run_wall = result.wall_time - bare['time'] - bare['count'] * clock_cost
    per_tick = run_wall / (result.sim_time * 10)  # wall time per 0.1 s simulated
    return {
        'trials': len(result.trials),
        'sim_time': result.sim_time,
        'run_wall': run_wall,
        'speed': result.sim_time / run_wall,
        'per_tick': per_tick,
        'bare': yardstick,
        'ratio': per_tick / yardstick,
        'scans_per_tick': result.scans / result.ticks,
    }


def measure_sweep(jobs: int, runs: int, trials: int) -> dict:
    from navigation_strategies.experiments.sweep import SweepPlan, run_sweep  # noqa: PLC0415

    specs = [RunSpec(gating=g, trials=trials, seed=s, max_trial_duration=200.0)
             for s in range(runs // 2) for g in ('qlearning', 'randomPersist')]
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        done = run_sweep(SweepPlan(specs), out, jobs=jobs, progress=False)
        wall = time.perf_counter() - start
    sim = sum(r.sim_time for r in done)
    return {'jobs': jobs, 'runs': len(done), 'wall': wall, 'sim': sim, 'speed': sim / wall}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=10)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--timing', default='ros', choices=('ros', 'lockstep'))
    parser.add_argument('--sweep-runs', type=int, default=4)
    parser.add_argument('--sweep-trials', type=int, default=5)
    parser.add_argument('--no-sweep', action='store_true')
    args = parser.parse_args()

    load = os.getloadavg()[0]
    m = measure_run(args.trials, args.seed, args.timing)
    print(f'headless qlearning run ({args.timing} timing), {m["trials"]} trials, {m["sim_time"]:.0f} s simulated '
          f'in {m["run_wall"]:.1f} s wall (load average {load:.1f} on {os.cpu_count()} cores)')
    print(f'  simulated s per wall s:        {m["speed"]:8.0f}   (target >= 500: {"met" if m["speed"] >= 500 else "NOT met"})')
    print(f'  0.1 s simulated (3 steps + 1 decision): {m["per_tick"] * 1e6:7.1f} us')
    print(f'  bare 200-ray rayTestBatch (same poses): {m["bare"] * 1e6:7.1f} us')
    print(f'  ratio:                         {m["ratio"]:8.2f}   (bound <= 1.5: {"met" if m["ratio"] <= 1.5 else "NOT met"})')
    print(f'  laser scans per decision:      {m["scans_per_tick"]:8.3f}')
    if m['speed'] < 500:
        print(f'  (the bare ray batch alone allows at most {0.1 / m["bare"]:.0f} simulated s per wall s '
              'with one scan per 0.1 s)')
    if not args.no_sweep:
        rows = [measure_sweep(jobs, args.sweep_runs, args.sweep_trials) for jobs in (1, 2)]
        for r in rows:
            print(f'sweep --jobs {r["jobs"]}: {r["runs"]} runs, {r["sim"]:.0f} s simulated in {r["wall"]:.1f} s wall '
                  f'= {r["speed"]:.0f} simulated s per wall s')
        print(f'  speed-up jobs 2 / jobs 1:      {rows[1]["speed"] / rows[0]["speed"]:8.2f}')
    sys.stdout.flush()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
