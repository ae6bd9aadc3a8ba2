"""Benchmark: the headless runner (targets: docs/timing.md), measured as ratios in one run.

* Simulated seconds per wall second of a qlearning run (target >= 500 on a
  2-core machine).
* The cost of 0.1 s of simulated time (3 simulation steps and one decision
  of the three nodes) against one bare 200-ray ``rayTestBatch`` (bound 1.5x).
  The bare batch is timed *at the same poses, in the same run*: right after
  each laser scan of the run, the same 200 rays are cast once more with
  ``Simulator.bare_ray_batch()``; that time is subtracted from the run's wall
  time and gives the yardstick (ray costs depend on where the robot is).
  The run is done both ways, the same trials: casting every scan in full
  (200 beams to the max range: the runner before scans were cut to what
  decisions read) and casting only what decisions read (scans far from
  every wall skipped, each beam to its reach, the beams that cannot meet a
  wall within it left out); the share of skipped scans and the beams cast
  per batch and the wall-proximity queries per decision are printed. The two alternate
  ``--repeat`` times and the fastest of each is kept (a shared machine's
  bursts of load hit both alike).
* The whole ``experiment --trials 30`` process, start-up included (simulated
  seconds per wall second of the process; target >= 450), and the start-up
  alone (a process whose one trial lasts 1 s).
* On a shared machine the wall-clock figures say how busy it was; each is
  also given per second of CPU time of the process (``time.process_time``,
  the children's rusage for the whole process), which approximates an idle
  core.
* The default world (pixels) against ``entonnoir_smooth`` (the same field with smooth polygons, the default
  before): wall and CPU time per simulated second of the same seeds' runs, alternated (bound 1.3x); with
  ``--original-world XML`` also a fastsim world (the practical's ``entonnoir.xml``).
* The default strategies' rules (the original's) against the other values of those mechanisms
  (``wall_rules=nearest_side``, ``guidance_rules=slow_spin``): the same figures, on the default world (no bound: the
  defaults follow the original whatever they cost; the original rules compare raw side ranges, so more beams are
  cast).
* Sweep throughput: the same small sweep with ``--jobs 1`` and ``--jobs 2``.

Usage: ``bench/bench_headless.py [--trials N] [--seed S] [--sweep-runs K] [--no-sweep] [--process-trials M]
[--world-seeds K] [--original-world XML]``
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import re
import subprocess
import sys
import tempfile
import time

from navigation_strategies.core.contract import MECHANISMS, DefaultReason
from navigation_strategies.engine import run as engine
from navigation_strategies.engine.run import HeadlessRun
from navstrat_sim.contract import LASER_BEAMS

from navigation_strategies.experiments.specs import RunSpec
from navstrat_sim.world import load_world

SMOOTH_WORLD = 'entonnoir_smooth'  # the default world until its walls became pixels
DEFAULT_WORLD_BOUND = 1.3  # the default (pixel) world's cost per simulated second, at most this times the smooth's


def measure_run(trials: int, seed: int, timing: str, skip: bool = True, **settings) -> dict:
    spec = RunSpec(gating='qlearning', trials=trials, seed=seed, timing=timing, **settings)
    run = HeadlessRun(spec.run_info(), timing, skip_far_scans=skip)
    sim = run.sim
    simulator = engine.import_simulator()
    aim_scans = simulator.aim_scans  # the engine aims every run's scans of a tick together, then casts them in one batch
    bare = {'time': 0.0, 'cpu': 0.0, 'count': 0, 'extra': 0.0, 'extra_cpu': 0.0}
    clock, cpu_clock = time.perf_counter, time.process_time

    def aim_and_yardstick(sims, reaches):
        aimed = aim_scans(sims, reaches)  # (one run: its scan)
        before, cpu_before = clock(), cpu_clock()
        rays = sim.full_rays()  # the 200 beams at the max range, from the same pose
        start, cpu_start = clock(), cpu_clock()
        sim.bare_ray_batch(rays)
        bare['cpu'] += cpu_clock() - cpu_start
        bare['time'] += clock() - start
        bare['extra'] += start - before  # not the run's time, not the yardstick's
        bare['extra_cpu'] += cpu_start - cpu_before
        bare['count'] += 1
        return aimed

    # Calibrate the cost of the two clock reads around the yardstick.
    start = clock()
    for _ in range(10000):
        clock()
        cpu_clock()
    clock_cost = (clock() - start) / 10000  # both clocks read once
    simulator.aim_scans = aim_and_yardstick
    cpu_start = time.process_time()
    try:
        result = run.run()
    finally:
        simulator.aim_scans = aim_scans
        run.close()
    cpu = time.process_time() - cpu_start - bare['cpu'] - bare['extra_cpu'] - 2 * bare['count'] * clock_cost
    yardstick = bare['time'] / max(1, bare['count'])
    run_wall = result.wall_time - bare['time'] - bare['extra'] - 2 * bare['count'] * clock_cost
    per_tick = run_wall / (result.sim_time * 10)  # wall time per 0.1 s simulated
    return {
        'trials': len(result.trials),
        'sim_time': result.sim_time,
        'run_wall': run_wall,
        'cpu': cpu,
        'speed': result.sim_time / run_wall,
        'cpu_speed': result.sim_time / cpu,
        'cpu_ratio': cpu / (result.sim_time * 10) / (bare['cpu'] / max(1, bare['count'])),
        'per_tick': per_tick,
        'bare': yardstick,
        'ratio': per_tick / yardstick,
        'scans_per_tick': result.scans / result.ticks,
        'skipped': result.skipped_scans / max(1, result.scans + result.skipped_scans),
        'rays_per_scan': (sim.rays_cast - bare['count'] * LASER_BEAMS) / max(1, result.scans),
        'queries_per_tick': sim.proximity_queries / result.ticks,
    }


def measure_costs(cases: dict[str, dict], trials: int, seeds: int, timing: str, repeat: int) -> dict[str, dict]:
    """Wall and CPU time per simulated second of each case's runs (case name -> RunSpec settings; seeds 0..
    ``seeds``-1, scans as decisions read them), the cases alternated ``repeat`` times and the fastest round of each
    kept."""
    best = {case: {'wall': math.inf, 'cpu': math.inf} for case in cases}
    for _ in range(repeat):
        for case, settings in cases.items():
            runs = [measure_run(trials, seed, timing, **settings) for seed in range(seeds)]
            sim = sum(r['sim_time'] for r in runs)
            for key, run_key in (('wall', 'run_wall'), ('cpu', 'cpu')):
                best[case][key] = min(best[case][key], sum(r[run_key] for r in runs) / sim)
    return best


def measure_process(trials: int, seed: int) -> dict:
    """The whole ``experiment`` process: wall time from start to exit, simulated time from its summary line."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, '-m', 'navigation_strategies.cli.experiment', '--trials', str(trials),
                   '--seed', str(seed), '--out', out]
        start, children = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = after.ru_utime + after.ru_stime - children.ru_utime - children.ru_stime
        startup_start = time.perf_counter()
        subprocess.run([*command[:4], '1', '--max-trial-duration', '1', '--out', out, '--quiet'], check=True)
        startup = time.perf_counter() - startup_start
    sim = float(re.search(r'(\d+) s simulated in', done.stdout).group(1))
    return {'trials': trials, 'wall': wall, 'sim': sim, 'speed': sim / wall, 'startup': startup, 'cpu': cpu,
            'cpu_speed': sim / cpu}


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
    parser.add_argument('--process-trials', type=int, default=30)
    parser.add_argument('--repeat', type=int, default=3, help='runs of each kind, alternated; the best is kept')
    parser.add_argument('--world-seeds', type=int, default=3, help='seeds of each world in the worlds comparison')
    parser.add_argument('--original-world', metavar='XML',
                        help="also a fastsim world's runs, e.g. the original practical's entonnoir.xml")
    args = parser.parse_args()

    load = os.getloadavg()[0]
    runs = {False: [], True: []}
    for _ in range(args.repeat):
        for skip in (False, True):
            runs[skip].append(measure_run(args.trials, args.seed, args.timing, skip=skip))
    cast, m = (max(runs[skip], key=lambda r: r['speed']) for skip in (False, True))
    for best, skip in ((cast, False), (m, True)):
        best['cpu_speed'] = max(r['cpu_speed'] for r in runs[skip])
        best['cpu_ratio'] = min(r['cpu_ratio'] for r in runs[skip])
    process = measure_process(args.process_trials, args.seed)
    load_after = os.getloadavg()[0]
    print(f'headless qlearning run ({args.timing} timing), {m["trials"]} trials, {m["sim_time"]:.0f} s simulated, '
          f'best of {args.repeat} '
          f'(load average {load:.1f} before, {load_after:.1f} after, on {os.cpu_count()} cores)')
    print('                                          every scan cast   only what decisions read')
    print(f'  simulated s per wall s (in-process):    {cast["speed"]:10.0f}   {m["speed"]:10.0f}   '
          f'(target >= 500: {"met" if m["speed"] >= 500 else "NOT met"})')
    print(f'  simulated s per CPU s (in-process):     {cast["cpu_speed"]:10.0f}   {m["cpu_speed"]:10.0f}')
    print(f'  ratio to the bare batch, CPU time:      {cast["cpu_ratio"]:10.2f}   {m["cpu_ratio"]:10.2f}')
    print(f'  0.1 s simulated (3 steps + 1 decision): {cast["per_tick"] * 1e6:8.1f} us  {m["per_tick"] * 1e6:8.1f} us')
    print(f'  bare 200-ray rayTestBatch (same poses): {cast["bare"] * 1e6:8.1f} us  {m["bare"] * 1e6:8.1f} us')
    print(f'  ratio:                                  {cast["ratio"]:10.2f}   {m["ratio"]:10.2f}   '
          f'(bound <= 1.5: {"met" if m["ratio"] <= 1.5 else "NOT met"})')
    print(f'  share of scans skipped:                 {cast["skipped"]:10.3f}   {m["skipped"]:10.3f}')
    print(f'  laser batches per decision:             {cast["scans_per_tick"]:10.3f}   {m["scans_per_tick"]:10.3f}')
    print(f'  beams cast per batch:                   {cast["rays_per_scan"]:10.1f}   {m["rays_per_scan"]:10.1f}')
    print(f'  wall-proximity queries per decision:    {cast["queries_per_tick"]:10.3f}   {m["queries_per_tick"]:10.3f}')
    print(f'  (one bare ray batch per 0.1 s alone allows at most {0.1 / m["bare"]:.0f} simulated s per wall s)')
    print(f'whole `experiment --trials {process["trials"]}` process, start-up included: {process["sim"]:.0f} s '
          f'simulated in {process["wall"]:.2f} s wall = {process["speed"]:.0f} simulated s per wall s '
          f'(target >= 450: {"met" if process["speed"] >= 450 else "NOT met"}); start-up and exit alone '
          f'(a 1 s trial): {process["startup"]:.2f} s')
    print(f'  per CPU s of the process: {process["sim"]:.0f} s simulated in {process["cpu"]:.2f} s CPU = '
          f'{process["cpu_speed"]:.0f}x')
    worlds = [SMOOTH_WORLD, '', *([args.original_world] if args.original_world else [])]
    costs = measure_costs({world: {'world': world} for world in worlds}, args.trials, args.world_seeds, args.timing,
                          args.repeat)
    smooth = costs[SMOOTH_WORLD]
    print(f'per simulated second, {args.world_seeds} seeds x {args.trials} trials per world, best of {args.repeat} '
          f'alternated (cost / the smooth world\'s):')
    for world in worlds:
        loaded = load_world(world or None)
        label = f'{world or loaded.name + " (default)"}: {len(loaded.walls)} walls, {len(loaded.convex_pieces())} pieces'
        c = costs[world]
        ratio = c['wall'] / smooth['wall']
        bound = f'   (bound <= {DEFAULT_WORLD_BOUND}: {"met" if ratio <= DEFAULT_WORLD_BOUND else "NOT met"})' \
            if not world else ''
        print(f'  {label:58} {c["wall"] * 1e3:6.2f} ms wall {ratio:5.2f}x, {c["cpu"] * 1e3:6.2f} ms CPU '
              f'{c["cpu"] / smooth["cpu"]:5.2f}x{bound}')
    # The mechanisms whose default is the original's value, each at its other value.
    others = {m.variant: m.non_default_value for m in MECHANISMS if m.default is DefaultReason.ORIGINAL}
    other_label = ', '.join(f'{variant}={value}' for variant, value in others.items())
    rules = measure_costs({'default': {}, other_label: others}, args.trials, args.world_seeds, args.timing, args.repeat)
    default = rules['default']
    print('per simulated second, the same seeds on the default world (cost / the default rules\'):')
    for case, c in rules.items():
        label = 'the default (the original\'s rules)' if case == 'default' else case
        print(f'  {label:58} {c["wall"] * 1e3:6.2f} ms wall {c["wall"] / default["wall"]:5.2f}x, {c["cpu"] * 1e3:6.2f} '
              f'ms CPU {c["cpu"] / default["cpu"]:5.2f}x')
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
