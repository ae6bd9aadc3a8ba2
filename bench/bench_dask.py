"""Benchmark: a sweep on the local pool (--jobs 2) and on a two-worker local Dask cluster, in one run.

Throughput = simulated seconds per wall second of the whole plan (from the
first submission to the last result; the cluster is started and connected
beforehand, as a standing cluster is). Target: for runs of 10 s or more, the
Dask overhead (1 - Dask throughput / local throughput) stays under 10 %.
The cluster is real: a ``dask scheduler`` and two ``dask worker --nthreads 1``
processes on free loopback ports, ended by PID at the end. Both modes must
give the same runs (checked).

Usage: ``bench/bench_dask.py [--runs 4] [--trials 20] [--max-trial-duration 300] [--repeats 1]``
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: the tests' process helpers
from tests.helpers import end_process, free_port  # noqa: E402

from navigation_strategies.experiments.cluster import connect
from navigation_strategies.experiments.pool import Task, run_many
from navigation_strategies.experiments.specs import RunSpec

BIN = Path(sys.executable).parent



def start_cluster(folder: Path, workers: int) -> tuple[str, list[subprocess.Popen]]:
    port = free_port()
    address = f'tcp://127.0.0.1:{port}'
    env = {k: v for k, v in os.environ.items() if k != 'DASK_SCHEDULER_ADDRESS'}

    def start(name: str, command: list[str]) -> subprocess.Popen:
        return subprocess.Popen(command, cwd=folder, stdout=(folder / f'{name}.log').open('w'),
                                stderr=subprocess.STDOUT, env=env, start_new_session=True)

    procs = [start('scheduler', [str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1', '--port', str(port),
                                 '--dashboard-address', f'127.0.0.1:{free_port()}'])]
    for i in range(workers):
        procs.append(start(f'worker{i}', [str(BIN / 'dask'), 'worker', address, '--nthreads', '1', '--no-nanny',
                                          '--host', '127.0.0.1', '--no-dashboard',
                                          '--local-directory', str(folder / 'work')]))
    return address, procs


def stop_cluster(procs: list[subprocess.Popen]) -> None:
    for proc in reversed(procs):
        end_process(proc)


def measure(tasks: list[Task], **where) -> dict:
    start = time.perf_counter()
    done = run_many(tasks, **where)
    wall = time.perf_counter() - start
    sim = sum(r.sim_time for r in done)
    return {'wall': wall, 'sim': sim, 'speed': sim / wall, 'run_wall': sum(r.wall_time for r in done) / len(done),
            'trials': [r.trials for r in done]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=4)
    parser.add_argument('--trials', type=int, default=20)
    parser.add_argument('--max-trial-duration', type=float, default=300.0)
    parser.add_argument('--repeats', type=int, default=1, help='local / Dask measurements, alternated')
    args = parser.parse_args()
    specs = [RunSpec(gating='qlearning', trials=args.trials, max_trial_duration=args.max_trial_duration, seed=s)
             for s in range(args.runs)]
    tasks = [Task(i, spec) for i, spec in enumerate(specs)]
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as folder:
        address, procs = start_cluster(Path(folder), 2)
        try:
            start = time.perf_counter()
            deadline = time.monotonic() + 120
            while True:
                try:
                    cluster = connect(address)
                except Exception:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.5)
                    continue
                if len(cluster.workers) == 2:
                    break
                cluster.close()
                time.sleep(0.5)
            ready = time.perf_counter() - start
            local, dask = [], []
            try:
                for _ in range(args.repeats):
                    local.append(measure(tasks, jobs=2))
                    dask.append(measure(tasks, cluster=cluster))
            finally:
                cluster.close()
        finally:
            stop_cluster(procs)
    same = all(m['trials'] == local[0]['trials'] for m in local + dask)
    best_local = max(local, key=lambda m: m['speed'])
    best_dask = max(dask, key=lambda m: m['speed'])
    ratio = best_dask['speed'] / best_local['speed']
    print(f'{len(specs)} qlearning runs x {args.trials} trials (max {args.max_trial_duration:g} s), '
          f'{best_local["sim"]:.0f} s simulated; load average {load:.1f} on {os.cpu_count()} cores; '
          f'cluster up and connected in {ready:.1f} s')
    for name, rows in (('local pool --jobs 2', local), ('Dask, 2 workers    ', dask)):
        for m in rows:
            print(f'  {name}: {m["wall"]:6.1f} s wall = {m["speed"]:6.0f} simulated s per wall s '
                  f'(a run: {m["run_wall"]:.1f} s wall)')
    print(f'  Dask / local throughput: {ratio:.3f}; overhead {100 * (1 - ratio):.1f} % '
          f'(target < 10 % for runs of 10 s or more: '
          f'{"met" if ratio > 0.9 else "NOT met"}{"" if best_dask["run_wall"] >= 10 else ", runs shorter than 10 s"})')
    print(f'  same runs on both: {"yes" if same else "NO"}')
    sys.stdout.flush()
    return 0 if same else 1


if __name__ == '__main__':
    raise SystemExit(main())
