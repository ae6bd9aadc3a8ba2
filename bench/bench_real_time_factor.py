"""Benchmark: the ROS graph at real_time_factor 1, 10 and 20 — achieved factor and median trial duration.

Runs ``roslaunch navigation_strategies <gating>.launch`` on a free port for
a fixed number of trials and seed at each factor, for randomPersist and
qlearning, and prints the factor the simulator achieved (its
``~achieved_real_time_factor`` reports, from its log) with the median trial
duration, so one can see that speeding time up does not change the results.
A run at factor 1 takes real time: keep ``--trials`` small.
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import socket
import statistics
import subprocess
import tempfile
import time
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def run(gating: str, factor: float, trials: int, seed: int, workdir: Path) -> tuple[list[float], list[float], float]:
    port = free_port()
    out = workdir / f'{gating}_{factor:g}'
    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_HOME=str(workdir / 'ros'), PWD=str(workdir))
    start = time.monotonic()
    proc = subprocess.run(
        ['roslaunch', '-p', str(port), 'navigation_strategies', f'{gating}.launch', f'nb_trials:={trials}',
         f'seed:={seed}', f'real_time_factor:={factor:g}', 'record:=false', f'output_dir:={out}'],
        env=env, cwd=workdir, capture_output=True, text=True, timeout=3600,
    )
    wall = time.monotonic() - start
    factors = [float(x) for x in re.findall(r'achieved real-time factor ([0-9.]+)', proc.stdout + proc.stderr)]
    trials_csv = next(out.glob('*_Trials_*.csv'))
    with trials_csv.open() as f:
        durations = [float(row['Duration']) for row in csv.DictReader(f)]
    return durations, factors, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--trials', type=int, default=5)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--factors', default='1,10,20')
    parser.add_argument('--gatings', default='randomPersist,qlearning')
    args = parser.parse_args()
    print(f'{"gating":14} {"requested":>9} {"achieved":>9} {"median dur":>10} {"mean dur":>9} {"wall s":>7}')
    with tempfile.TemporaryDirectory() as tmp:
        for gating in args.gatings.split(','):
            for factor in (float(f) for f in args.factors.split(',')):
                durations, factors, wall = run(gating, factor, args.trials, args.seed, Path(tmp))
                # the first report includes start-up; the steady state is the rest
                steady = factors[1:] or factors
                achieved = statistics.mean(steady) if steady else float('nan')
                print(f'{gating:14} {factor:9g} {achieved:9.2f} {statistics.median(durations):10.2f} '
                      f'{statistics.mean(durations):9.2f} {wall:7.0f}', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
