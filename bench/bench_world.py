"""Benchmark: a fastsim bitmap world (hundreds of boxes) against the YAML world, and the cost of loading a bitmap.

In one run, with the same pybullet thread setting and the same seeded
commands: the cost of a full simulation step (move, collision, laser,
radar) and of a laser scan alone on the built-in ``entonnoir.yaml`` and on
the same world exported to a fastsim XML + 600 x 600 PBM and read back, as
ratios PBM / YAML; then the load time of a 600 x 600 PBM (the exported
entonnoir, and a dense random bitmap as a worst case for the box merging).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_sim import best_of

from navstrat_sim.world.fastsim_xml import export_fastsim
from navstrat_sim.world.pbm import bitmap_boxes, parse_pbm, pbm_bytes, read_pbm
from navstrat_sim.simulator import Simulator
from navstrat_sim.world import load_world


class Bench:
    """A simulator in a world, with the same seeded commands as bench_sim's full step."""

    def __init__(self, world, steps: int, threads: int):
        self.world = world
        self.rng = np.random.default_rng(0)
        self.commands = self.rng.uniform(0.3, 1.5, size=(steps, 2))
        self.sim = Simulator(world, laser_threads=threads)
        self.sim.laser()
        self.i = 0

    def full_step(self) -> None:
        self.i = (self.i + 1) % len(self.commands)
        if not self.sim.step(*self.commands[self.i]).moved:
            self.sim.teleport(*self.world.start, self.rng.uniform(0, 6.28))
        self.sim.laser()
        self.sim.radar()


def interleaved(benches: list[Bench], what: str, repeats: int, rounds: int) -> list[float]:
    """Seconds per call of ``what`` in each bench: the best round, the benches' rounds alternating.

    Alternating keeps the ratios fair on a shared machine: both worlds see the same load.
    """
    best = [float('inf')] * len(benches)
    for _ in range(rounds):
        for k, bench in enumerate(benches):
            fn = bench.full_step if what == 'step' else getattr(bench.sim, what)
            best[k] = min(best[k], best_of(fn, repeats, rounds=1))
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=1000, help='calls per timed round')
    parser.add_argument('--rounds', type=int, default=5, help='rounds per world, alternating; the best counts')
    parser.add_argument('--threads', type=int, default=1, help='pybullet ray threads (0 = pybullet picks)')
    args = parser.parse_args()
    yaml_world = load_world()
    with tempfile.TemporaryDirectory() as tmp:
        xml, pbm = export_fastsim(yaml_world, Path(tmp) / 'entonnoir.xml')
        load = best_of(lambda: load_world(xml), 20, rounds=3)
        image = read_pbm(pbm)
        merge = best_of(lambda: bitmap_boxes(image, 1.0), 20, rounds=3)
        pbm_world = load_world(xml)
    yaml_build, build = (best_of(lambda w=w: Simulator(w).close(), 5, rounds=3) for w in (yaml_world, pbm_world))
    noise = pbm_bytes(np.random.default_rng(1).random((600, 600)) < 0.1)
    noise_boxes = len(bitmap_boxes(parse_pbm(noise, 'noise'), 1.0))
    noise_load = best_of(lambda: bitmap_boxes(parse_pbm(noise, 'noise'), 1.0), 3, rounds=3)

    benches = [Bench(yaml_world, args.steps, args.threads), Bench(pbm_world, args.steps, args.threads)]
    (yaml_bare, pbm_bare), (yaml_step, pbm_step), (yaml_laser, pbm_laser) = (
        interleaved(benches, what, args.steps, args.rounds) for what in ('bare_ray_batch', 'step', 'laser'))
    for bench in benches:
        bench.sim.close()
    print(f'worlds: entonnoir.yaml ({len(yaml_world.walls)} walls) and its 600 x 600 PBM export '
          f'({len(pbm_world.walls)} boxes)')
    print(f'{"":24}{"YAML":>10}{"PBM":>10}{"PBM / YAML":>12}')
    for label, a, b in (('full step (us)', yaml_step, pbm_step), ('laser scan (us)', yaml_laser, pbm_laser),
                        ('bare ray batch (us)', yaml_bare, pbm_bare), ('Simulator build (ms)', yaml_build, build)):
        scale = 1e3 if 'ms' in label else 1e6
        print(f'{label:24}{a * scale:10.1f}{b * scale:10.1f}{b / a:12.2f}')
    print(f'full step / bare ray batch: YAML {yaml_step / yaml_bare:.2f}, PBM {pbm_step / pbm_bare:.2f} '
          f'(target <= 2.0)')
    print(f'load a 600 x 600 PBM world (XML + PBM, {len(pbm_world.walls)} boxes): {load * 1e3:.1f} ms '
          f'(of which merging the pixels into boxes {merge * 1e3:.1f} ms)')
    print(f'merge a dense random 600 x 600 bitmap (10 % obstacles, {noise_boxes} boxes): {noise_load * 1e3:.1f} ms')
    return 0


if __name__ == '__main__':
    start = time.perf_counter()
    code = main()
    print(f'({time.perf_counter() - start:.0f} s)')
    raise SystemExit(code)
