"""Benchmark: where the ROS graph's CPU goes — CPU seconds of each process of one launch, per run and per sim second.

Runs ``roslaunch navigation_strategies <gating>.launch`` on a free port (its own master) with the given
arguments, samples ``/proc/PID/stat`` of every process under roslaunch (user + system time, a zombie's too, until it
is reaped) every ``--interval`` s of wall time, and prints, per process (rosmaster, rosout, roslaunch itself, each
node by its ``__name``, the launch check, rosbag's record): CPU seconds in all; up to the run's first trial
(start-up: imports, rospy init, waiting for the others, and the simulator stepping meanwhile); after the last
trial's end (shut-down: writing the CSVs, stopping the nodes, closing the bag); and per simulated second of the trials
in between. Simulated seconds: the trials' durations from the run's Trials CSV. A process that lives shorter than
``--interval`` may be missed (tenths of a CPU second).

Every figure is measured within one run; a busy machine shows in the wall time. ``timing:=lockstep`` runs repeat
the same trials, so they compare best across versions; ``ros`` runs are what the tests and users mostly run.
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

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.helpers import descendants, free_port  # noqa: E402

from navigation_strategies.io import results_csv as results  # noqa: E402

TICKS = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid: int) -> float | None:
    """A process's own CPU seconds (user + system), None if gone."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / TICKS


def process_name(pid: int) -> str:
    try:
        argv = [os.fsdecode(w) for w in Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')[:-1]]
    except OSError:
        return ''
    for word in argv:
        if word.startswith('__name:='):
            return word.split(':=', 1)[1]
    names = [Path(w).name for w in argv[:3]]
    for known in ('rosmaster', 'rosout', 'launch_check', 'roslaunch', 'record', 'rviz'):
        if known in names:
            return known
    return ' '.join(names)[:30]


def measure(args: list[str], workdir: Path, interval: float, first_trial: str, last_trial: str) -> dict:
    port = free_port()
    out = workdir / 'out'
    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_HOSTNAME='127.0.0.1',
               ROS_HOME=str(workdir / 'ros_home'))
    log_path = workdir / 'roslaunch.log'
    cmd = ['roslaunch', '-p', str(port), 'navigation_strategies', *args, f'output_dir:={out}']
    last: dict[int, tuple[str, float]] = {}  # pid -> (name, CPU s)
    at_start: dict[int, float] | None = None
    at_end: dict[int, float] | None = None
    start = time.monotonic()
    with log_path.open('wb') as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            while proc.poll() is None:
                for pid in descendants(proc.pid):
                    cpu = cpu_seconds(pid)
                    if cpu is None:
                        continue
                    # named at each sample (a child seen between its fork and its exec is renamed), but a zombie,
                    # whose command line is empty, keeps its name
                    name = process_name(pid) or (last[pid][0] if pid in last else '?')
                    last[pid] = (name, cpu)
                own = cpu_seconds(proc.pid)
                if own is not None:
                    last[proc.pid] = ('roslaunch', own)
                text = log_path.read_text(errors='replace')
                if at_start is None and re.search(first_trial, text):
                    at_start = {pid: cpu for pid, (_, cpu) in last.items()}
                if at_end is None and re.search(last_trial, text):
                    at_end = {pid: cpu for pid, (_, cpu) in last.items()}
                time.sleep(interval)
        except KeyboardInterrupt:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=30)
            raise
    wall = time.monotonic() - start
    files = sorted(out.glob('*_Trials_*.csv'))
    trials = results.read_trials_csv(files[-1]) if files else []
    sim_seconds = sum(t.duration for t in trials) if trials else float('nan')
    per_name: dict[str, list[float]] = {}
    for pid, (name, cpu) in last.items():
        begun = (at_start or {}).get(pid, 0.0 if at_start is not None else cpu)
        ended = (at_end or {}).get(pid, 0.0 if at_end is not None else cpu)
        entry = per_name.setdefault(name, [0.0, 0.0, 0.0, 0])
        entry[0] += cpu
        entry[1] += begun
        entry[2] += cpu - ended
        entry[3] += 1
    return {'per_name': per_name, 'wall': wall, 'sim_seconds': sim_seconds, 'log': log_path, 'trials': len(trials)}


def report(label: str, figures: dict) -> float:
    sim = figures['sim_seconds']
    total = sum(v[0] for v in figures['per_name'].values())
    print(f'== {label}: {figures["trials"]} trials, {sim:.1f} sim s, {figures["wall"]:.1f} wall s, '
          f'{total:.1f} CPU s in all ({total / sim:.3f} CPU s per sim s); {os.getloadavg()[0]:.2f} load', flush=True)
    print(f'   {"process":22} {"CPU s":>7} {"start-up":>9} {"shut-down":>9} {"per sim s":>10}')
    for name, (cpu, begun, ended, count) in sorted(figures['per_name'].items(), key=lambda kv: -kv[1][0]):
        shown = name if count == 1 else f'{name} x{count}'
        print(f'   {shown:22} {cpu:7.2f} {begun:9.2f} {ended:9.2f} {(cpu - begun - ended) / sim:10.4f}')
    start, end = (sum(v[i] for v in figures['per_name'].values()) for i in (1, 2))
    print(f'   {"all":22} {total:7.2f} {start:9.2f} {end:9.2f} {(total - start - end) / sim:10.4f}')
    return total


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--interval', type=float, default=0.05, help='s of wall time between samples')
    parser.add_argument('--first-trial', default=r': run \d{8}-\d{6}', help='log pattern of the first trial\'s start')
    parser.add_argument('--last-trial', default=r'trial (\d+)/\1 (?:reached the goal|timed out)',
                        help='log pattern of the last trial\'s end')
    parser.add_argument('--show-log', action='store_true', help='print each run\'s roslaunch log')
    parser.add_argument('launches', nargs='*', help="launch file and arguments, one run per argument, e.g. "
                        "'qlearning.launch nb_trials:=3 real_time_factor:=20 record:=false'")
    args = parser.parse_args()
    launches = args.launches or [
        'qlearning.launch nb_trials:=3 seed:=1 max_trial_duration:=120 real_time_factor:=20 record:=false',
        'qlearning.launch nb_trials:=3 seed:=1 max_trial_duration:=120 real_time_factor:=20 record:=true',
        'qlearning.launch nb_trials:=3 seed:=1 max_trial_duration:=120 real_time_factor:=20 record:=true timing:=lockstep',
    ]
    print(f'load {os.getloadavg()[0]:.2f} at start')
    for launch in launches:
        with tempfile.TemporaryDirectory() as tmp:
            report(launch, measure(launch.split(), Path(tmp), args.interval, args.first_trial, args.last_trial))
            if args.show_log:
                print((Path(tmp) / 'roslaunch.log').read_text(errors='replace'))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
