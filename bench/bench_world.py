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

from navstrat_sim.fastsim_world import bitmap_boxes, export_fastsim, parse_pbm, pbm_bytes, read_pbm
from navstrat_sim.simulator import Simulator
from navstrat_sim.world import load_world


def step_costs(world, steps: int, threads: int) -> tuple[float, float, float]:
    """Seconds per full step, per laser scan and per bare ray batch in ``world``."""
    rng = np.random.default_rng(0)
    commands = rng.uniform(0.3, 1.5, size=(steps, 2))
    with Simulator(world, laser_threads=threads) as sim:
        index = iter(range(10**9))

        def full_step():
            i = next(index) % steps
            if not sim.step(*commands[i]).moved:
                sim.teleport(*world.start, rng.uniform(0, 6.28))
            sim.laser()
            sim.radar()

        sim.laser()
        bare = best_of(sim.bare_ray_batch, steps)
        step = best_of(full_step, steps)
        laser = best_of(sim.laser, steps)
    return step, laser, bare


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=2000)
    parser.add_argument('--threads', type=int, default=1, help='pybullet ray threads (0 = pybullet picks)')
    args = parser.parse_args()
    yaml_world = load_world()
    with tempfile.TemporaryDirectory() as tmp:
        xml, pbm = export_fastsim(yaml_world, Path(tmp) / 'entonnoir.xml')
        load = best_of(lambda: load_world(xml), 20, rounds=3)
        image = read_pbm(pbm)
        merge = best_of(lambda: bitmap_boxes(image, 1.0), 20, rounds=3)
        pbm_world = load_world(xml)
        build = best_of(lambda: Simulator(pbm_world).close(), 5, rounds=3)
        yaml_build = best_of(lambda: Simulator(yaml_world).close(), 5, rounds=3)
    noise = pbm_bytes(np.random.default_rng(1).random((600, 600)) < 0.1)
    noise_boxes = len(bitmap_boxes(parse_pbm(noise, 'noise'), 1.0))
    noise_load = best_of(lambda: bitmap_boxes(parse_pbm(noise, 'noise'), 1.0), 3, rounds=3)

    yaml_step, yaml_laser, yaml_bare = step_costs(yaml_world, args.steps, args.threads)
    pbm_step, pbm_laser, pbm_bare = step_costs(pbm_world, args.steps, args.threads)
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
