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
import re
import statistics
import tempfile
from pathlib import Path

from bench_graph_vs_headless import run_graph  # this directory: the same roslaunch-on-a-free-port runner

MAX_TRIAL_DURATION = 600.0  # the launch files' default


def run(gating: str, factor: float, trials: int, seed: int, workdir: Path) -> tuple[list[float], list[float], float]:
    """Durations, the achieved factors the simulator reported, and the wall time of one graph run."""
    out = workdir / f'{gating}_{factor:g}'
    trials_read, wall, _ = run_graph(gating, seed, trials, MAX_TRIAL_DURATION, factor, out, record=False)
    log = (out / 'roslaunch.log').read_text(errors='replace')
    factors = [float(x) for x in re.findall(r'achieved real-time factor ([0-9.]+)', log)]
    return [t.duration for t in trials_read], factors, wall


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
                if not durations:  # run_graph said why
                    continue
                # the first report includes start-up; the steady state is the rest
                steady = factors[1:] or factors
                achieved = statistics.mean(steady) if steady else float('nan')
                print(f'{gating:14} {factor:9g} {achieved:9.2f} {statistics.median(durations):10.2f} '
                      f'{statistics.mean(durations):9.2f} {wall:7.0f}', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
