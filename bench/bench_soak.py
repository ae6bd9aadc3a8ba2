"""Benchmark: soak runs, memory and speed over a long run (no leak, no drift).

* Headless: one qlearning run of ``--headless-trials`` (500) trials in this
  process: its memory (RSS) at the 10 % and 100 % points (bound: no growth
  beyond 10 %), and the simulated seconds per wall second and per second of
  this process's CPU time (what other processes on a shared machine do not
  change) in each tenth of the run.
* Graph: ``roslaunch navigation_strategies qlearning.launch`` with
  ``--graph-trials`` (100) trials at real_time_factor ``--factor`` (20) with
  a bag recorder, on a free port: every process's RSS (simulator, strategies,
  gating, recorder, rosbag, master, rosout) at the 10 % and 100 % points, and
  the real-time factor the simulator reports (every 10 s of wall time) over
  the run, by tenths.

The achieved factor of a tenth also depends on what the robot does then (near
walls the steps cost more), so "drift" is judged on the trend over the tenths,
not on one pair. Each figure is a ratio measured in this run.

Usage: ``bench/bench_soak.py [--headless-trials N] [--graph-trials M] [--factor F] [--seed S] [--no-graph]
[--no-headless]``
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: the tests' process helpers
from tests.helpers import children_map, free_port  # noqa: E402

MEMORY_BOUND = 0.10  # growth of RSS from the 10 % to the 100 % point
POLL = 1.0  # s of wall time between two looks at the graph


def rss_kb(pid: int) -> int | None:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def tenths(points: list[tuple[float, float]]) -> list[float]:
    """Speeds (d sim / d wall) over each tenth of ``points`` [(wall, sim), ...] (by wall time)."""
    if len(points) < 2:
        return []
    start, end = points[0][0], points[-1][0]
    edges = [start + (end - start) * k / 10 for k in range(11)]
    speeds = []
    for lo, hi in zip(edges, edges[1:]):
        inside = [p for p in points if lo <= p[0] <= hi]
        if len(inside) >= 2 and inside[-1][0] > inside[0][0]:
            speeds.append((inside[-1][1] - inside[0][1]) / (inside[-1][0] - inside[0][0]))
    return speeds


def trend(speeds: list[float]) -> str:
    """Least-squares slope over the tenths, as a fraction of the mean per tenth."""
    if len(speeds) < 3:
        return 'n/a'
    n = len(speeds)
    mean_x, mean_y = (n - 1) / 2, sum(speeds) / n
    slope = sum((i - mean_x) * (s - mean_y) for i, s in enumerate(speeds)) / sum((i - mean_x) ** 2 for i in range(n))
    return f'{slope / mean_y * 100:+.1f} % of the mean per tenth'


def growth_line(name: str, at_10: int | None, at_100: int | None) -> str:
    if not at_10 or not at_100:
        return f'  {name:<28} {"?":>9}  {"?":>9}'
    growth = at_100 / at_10 - 1
    verdict = 'ok' if growth <= MEMORY_BOUND else 'GROWS'
    return f'  {name:<28} {at_10 / 1024:7.1f} MB {at_100 / 1024:7.1f} MB  {growth * 100:+6.1f} %  {verdict}'


def headless_soak(trials: int, seed: int) -> None:
    from navigation_strategies.engine.run import HeadlessRun  # noqa: PLC0415
    from navigation_strategies.experiments.specs import RunSpec  # noqa: PLC0415

    points: list[tuple[float, float]] = []
    cpu_points: list[tuple[float, float]] = []
    memory: dict[str, int | None] = {}
    run = HeadlessRun(RunSpec(gating='qlearning', trials=trials, seed=seed).run_info(), 'ros')
    ten_percent = max(1, trials // 10)

    def on_trial(record) -> None:
        points.append((time.perf_counter(), run.sim.time))
        cpu_points.append((time.process_time(), run.sim.time))
        if record.trial == ten_percent:
            memory['10'] = rss_kb(os.getpid())
        if record.trial == trials:
            memory['100'] = rss_kb(os.getpid())

    run.on_trial = on_trial
    points.append((time.perf_counter(), 0.0))
    cpu_points.append((time.process_time(), 0.0))
    load = os.getloadavg()[0]
    try:
        result = run.run()
    finally:
        run.close()
    speeds = tenths(points)
    print(f'headless soak: qlearning, {len(result.trials)} trials, {result.sim_time:.0f} s simulated in '
          f'{result.wall_time:.0f} s wall = {result.speed:.0f} simulated s per wall s (load average {load:.1f} at '
          f'start, {os.getloadavg()[0]:.1f} at the end, {os.cpu_count()} cores)')
    print(f'  memory (RSS) at trial {ten_percent} (10 %) and {trials} (100 %):')
    print(growth_line('headless process', memory.get('10'), memory.get('100')))
    cpu_speeds = tenths(cpu_points)
    print('  simulated s per wall s by tenth of the run: ' + ' '.join(f'{s:.0f}' for s in speeds))
    print(f'  trend: {trend(speeds)}')
    print('  simulated s per CPU s by tenth of the run:  ' + ' '.join(f'{s:.0f}' for s in cpu_speeds))
    print(f'  trend: {trend(cpu_speeds)}')


def _process_table(root: int) -> dict[str, int]:
    """name -> pid of every process under ``root`` (nodes by their __name, others by their program)."""
    children = children_map()
    table, todo = {}, [root]
    while todo:
        pid = todo.pop()
        todo.extend(children.get(pid, []))
        try:
            args = [a.decode(errors='replace') for a in Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0') if a]
        except OSError:
            continue
        names = [a.split(':=', 1)[1] for a in args if a.startswith('__name:=')]
        if names:
            name = names[0]
        elif pid == root:
            name = 'roslaunch'
        else:
            program = [Path(a).name for a in args if not a.startswith('-') and 'python' not in Path(a).name]
            name = program[0] if program else str(pid)
        table[name if name not in table else f'{name}-{pid}'] = pid
    return table


def graph_soak(trials: int, factor: float, seed: int) -> None:
    port = free_port()
    with tempfile.TemporaryDirectory(prefix='navstrat-soak-') as tmp:
        out = Path(tmp)
        env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_HOSTNAME='127.0.0.1',
                   ROS_HOME=str(out / 'ros_home'))
        log_path = out / 'roslaunch.log'
        command = ['roslaunch', '-p', str(port), 'navigation_strategies', 'qlearning.launch', f'nb_trials:={trials}',
                   f'seed:={seed}', f'real_time_factor:={factor:g}', f'output_dir:={out / "results"}']
        load = os.getloadavg()[0]
        start = time.monotonic()
        with log_path.open('wb') as log:
            proc = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        ten_percent = max(1, trials // 10)
        at_10: dict[str, int | None] | None = None
        latest: tuple[int, dict[str, int | None]] = (0, {})
        trial_pattern = re.compile(rf'trial (\d+)/{trials} ')
        try:
            while proc.poll() is None:
                time.sleep(POLL)
                text = log_path.read_text(errors='replace')
                done = max((int(n) for n in trial_pattern.findall(text)), default=0)
                if done >= trials:
                    break  # the nodes are shutting down: keep the sample taken before
                sample = {name: rss_kb(pid) for name, pid in _process_table(proc.pid).items()}
                if at_10 is None and done >= ten_percent:
                    at_10 = sample
                latest = (done, sample)
            proc.wait(timeout=120)
        except (KeyboardInterrupt, subprocess.TimeoutExpired):
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=60)
            raise
        wall = time.monotonic() - start
        text = log_path.read_text(errors='replace')
    reports = [(float(sim), float(achieved)) for achieved, sim in
               re.findall(r'achieved real-time factor ([\d.]+) \(requested [\d.]+\), sim time ([\d.]+) s', text)]
    done = max((int(n) for n in trial_pattern.findall(text)), default=0)
    sim_end = reports[-1][0] if reports else 0.0
    print(f'graph soak: qlearning.launch, {done}/{trials} trials at real_time_factor {factor:g} with a bag, '
          f'about {sim_end:.0f} s simulated in {wall:.0f} s wall (load average {load:.1f} at start, '
          f'{os.getloadavg()[0]:.1f} at the end)')
    print(f'  memory (RSS) at trial {ten_percent} (10 %) and at trial {latest[0]} (the last look before the end):')
    for name in sorted(set(at_10 or {}) | set(latest[1])):
        print(growth_line(name, (at_10 or {}).get(name), latest[1].get(name)))
    factors = [a for _, a in reports]
    if factors:
        n = len(factors)
        if n >= 10:
            by_tenth = [factors[n * k // 10:n * (k + 1) // 10] for k in range(10)]
        else:
            by_tenth = [[f] for f in factors]
        means = [sum(chunk) / len(chunk) for chunk in by_tenth if chunk]
        print(f'  achieved real-time factor ({n} reports of the simulator, every 10 s of wall time), by tenth: '
              + ' '.join(f'{m:.1f}' for m in means))
        print(f'  trend: {trend(means)}')
    else:
        print('  no achieved-factor report from the simulator (run shorter than its report period?)')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--headless-trials', type=int, default=500)
    parser.add_argument('--graph-trials', type=int, default=100)
    parser.add_argument('--factor', type=float, default=20.0)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--no-headless', action='store_true')
    parser.add_argument('--no-graph', action='store_true')
    args = parser.parse_args()
    if not args.no_headless:
        headless_soak(args.headless_trials, args.seed)
        sys.stdout.flush()
    if not args.no_graph:
        graph_soak(args.graph_trials, args.factor, args.seed)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
