"""Lockstep byte identity: the ROS graph under ``timing:=lockstep`` against the headless lockstep runner, many seeds.

A script, not a test (20 graph runs of 10 trials take tens of minutes). For each seed it runs

    roslaunch -p PORT navigation_strategies qlearning.launch timing:=lockstep seed:=S nb_trials:=N
              max_trial_duration:=T real_time_factor:=F record:=false output_dir:=DIR

on a free port, then ``experiment --timing lockstep`` on the same settings in this process, and compares the
tutorial's four CSVs (Trials, Stats, Bumps, Q-values) byte for byte. Every trial ends with a teleport whose pose
crosses the graph as the Teleport service's float32 fields: the runs stay identical only if the headless runner
teleports to the same float32 pose. It prints the seeds whose CSVs differ, the count of identical runs, and the
graph's wall time per run against the headless runner's (a ratio measured in this run).

Usage: ``bench/bench_lockstep_identity.py [--seeds 20] [--trials 10] [--max-trial-duration 120] [--rtf 50]
[--keep DIR]`` (from a shell where ``source catkin_ws/devel/setup.bash`` was done).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: the tests' process helpers
from tests.helpers import RosLaunch  # noqa: E402

from navigation_strategies.experiments.specs import RunSpec, run_spec  # noqa: E402

KINDS = ('Trials', 'Stats', 'Bumps', 'Q-values')


def csvs(directory: Path) -> dict[str, bytes]:
    """The run's four tutorial CSVs in ``directory``, by kind."""
    found = {}
    for path in directory.glob('*.csv'):
        for kind in KINDS:
            if f'_{kind}_' in path.name:
                found[kind] = path.read_bytes()
    return found


def graph_run(work: Path, seed: int, trials: int, max_duration: float, rtf: float) -> tuple[dict[str, bytes], float]:
    out = work / f'graph-s{seed}'
    start = time.perf_counter()
    launch = RosLaunch(work, 'navigation_strategies', 'qlearning.launch', 'timing:=lockstep', f'seed:={seed}',
                       f'nb_trials:={trials}', f'max_trial_duration:={max_duration:g}', f'real_time_factor:={rtf:g}',
                       'record:=false', f'output_dir:={out}', cwd=work)
    try:
        code = launch.wait(trials * max_duration / max(rtf, 1) * 4 + 300)
    finally:
        launch.stop()
    elapsed = time.perf_counter() - start
    if code != 0:
        print(f'  seed {seed}: roslaunch ended with {code}; its log: {launch.log_path}', flush=True)
    return csvs(out), elapsed


def headless_run(work: Path, seed: int, trials: int, max_duration: float) -> tuple[dict[str, bytes], float]:
    out = work / f'headless-s{seed}'
    start = time.perf_counter()
    run_spec(RunSpec(gating='qlearning', seed=seed, trials=trials, max_trial_duration=max_duration,
                     timing='lockstep'), out_dir=out)
    return csvs(out), time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=20, help='seeds 0 .. N-1 (default 20)')
    parser.add_argument('--trials', type=int, default=10)
    parser.add_argument('--max-trial-duration', type=float, default=120.0)
    parser.add_argument('--rtf', type=float, default=50.0, help="the graph's real_time_factor")
    parser.add_argument('--keep', type=Path, help='keep the runs here (default: a temporary directory)')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        differing, graph_wall, headless_wall = [], 0.0, 0.0
        for seed in range(args.seeds):
            headless, h_wall = headless_run(work, seed, args.trials, args.max_trial_duration)
            graph, g_wall = graph_run(work, seed, args.trials, args.max_trial_duration, args.rtf)
            graph_wall, headless_wall = graph_wall + g_wall, headless_wall + h_wall
            kinds = [kind for kind in KINDS if graph.get(kind) is None or graph.get(kind) != headless.get(kind)]
            if kinds:
                differing.append(seed)
            print(f'seed {seed}: {"identical" if not kinds else "differs in " + ", ".join(kinds)} '
                  f'(graph {g_wall:.0f} s, headless {h_wall:.1f} s of wall time)', flush=True)
    same = args.seeds - len(differing)
    print(f'lockstep identity: {same}/{args.seeds} seeds x {args.trials} trials byte-identical '
          f'(max_trial_duration {args.max_trial_duration:g} s, graph at real_time_factor {args.rtf:g})'
          + (f'; differing seeds: {" ".join(map(str, differing))}' if differing else ''))
    print(f'wall time: graph / headless = {graph_wall / headless_wall:.1f} '
          f'({graph_wall:.0f} s / {headless_wall:.0f} s)')
    return 0 if not differing else 1


if __name__ == '__main__':
    sys.exit(main())
