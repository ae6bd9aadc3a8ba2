"""Benchmark: one simulation step (move, collision, laser scan, radar) against one bare 200-ray rayTestBatch.

Target (docs/timing.md): a full step within 2x of the bare ray batch,
both timed in this run, with the same pybullet thread setting.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from navstrat_sim.simulator import Simulator
from navstrat_sim.world import load_world


def best_of(fn, repeats: int, rounds: int = 5) -> float:
    """Seconds per call: the best of several rounds (the least disturbed by other load)."""
    best = float('inf')
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - start) / repeats)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--steps', type=int, default=2000)
    parser.add_argument('--threads', type=int, default=1, help='pybullet ray threads (0 = pybullet picks)')
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    with Simulator(load_world(), laser_threads=args.threads) as sim:
        commands = rng.uniform(0.3, 1.5, size=(args.steps, 2))
        index = iter(range(10**9))

        def full_step():
            i = next(index) % args.steps
            if not sim.step(*commands[i]).moved:
                sim.teleport(300, 40, rng.uniform(0, 6.28))
            sim.laser()
            sim.radar()

        sim.laser()
        bare = best_of(sim.bare_ray_batch, args.steps)
        step = best_of(full_step, args.steps)
    ratio = step / bare
    print(f'bare 200-ray rayTestBatch: {bare * 1e6:8.1f} us')
    print(f'full simulation step:      {step * 1e6:8.1f} us  ({1 / step:,.0f} steps/s, {1 / step / 30:,.1f}x real time)')
    print(f'step / bare ray batch:     {ratio:8.2f}   (target <= 2.0: {"met" if ratio <= 2.0 else "NOT met"})')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
