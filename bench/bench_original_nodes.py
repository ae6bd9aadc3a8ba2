"""The original practical's three nodes on our simulator, at real time, beside the recorded runs and our gating.

A benchmark, not a test (real time: 200 trials of ~50 s take 200 x 50 / N s of wall time with N graphs). It takes
the folder of the practical's own files as its argument (``strategy_gating.py``, ``wallFollower.py``,
``radarGuidance.py``, ``entonnoir.xml`` + ``entonnoir2.pbm``) and never copies them into the project:

1. ports the three nodes to Python 3 in a temporary folder (``lib2to3``, then three edits a Python 3 run needs:
   the results folder instead of ``/home/viki/...``, ``nbTrials``, and ``randrange(360)//2*math.pi``, which keeps
   what Python 2's integer division drew, 0 or pi: the port changes the language, not the behaviour);
2. runs ``--graphs`` independent graphs side by side, each with its own master on a free port: our simulator
   (``roslaunch -p PORT navstrat_sim sim.launch world:=entonnoir.xml real_time_factor:=1``) and the three ported
   nodes, ``strategy_gating.py 2 qlearning``; the trials come from the gating's own log lines
   (``Trial k duration: ... / Nb of bumps into wall: ...``), so an interrupted run keeps the trials it finished;
3. runs ``--ours`` graphs of our own nodes (``qlearning.launch``, real_time_factor 1, recorded) on the same bitmap,
   trials from (300, 40), and measures their timing from the nodes' tick reports in the bags (as
   ``bench_graph_vs_headless.py --record`` does at real_time_factor 20);
4. runs our headless runner (``ros`` timing) on the same bitmap, ``--headless-seeds`` seeds x 50 trials;

and writes ``OUT.md`` / ``OUT.json`` (default ``study/original_nodes``): durations (median with its 95 % bootstrap
interval over runs, quartiles, 90th percentile) and bumps of each source, beside the original system's recorded
runs (:mod:`navigation_strategies.experiments.study.reference`). As in the recorded runs, trials shorter than 1 s
(a goal counted twice by the original gating) are dropped and counted.

The ported gating starts its first trial where the XML puts the robot, (300, 15), and teleports every later one to
(300, 40) with heading 0 or pi, as the practical did. The graphs run on sim time (``/use_sim_time``, which
sim.launch sets): at real_time_factor 1 that is the wall clock the original ran on, and a busy machine slowing
the simulator does not stretch the trials.

Usage: ``bench/bench_original_nodes.py ORIGINAL_DIR [--graphs 5] [--trials 200] [--ours 2] [--our-trials 40]
[--headless-seeds 20] [--out study/original_nodes] [--keep DIR]`` (after ``source catkin_ws/devel/setup.bash``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))  # the repository: the tests' process helpers
sys.path.insert(0, str(BENCH))
from tests.helpers import free_port  # noqa: E402

ORIGINAL_FILES = ('strategy_gating.py', 'wallFollower.py', 'radarGuidance.py')
WORLD_XML, WORLD_PBM = 'entonnoir.xml', 'entonnoir2.pbm'
#: (file, what the original says, what the Python 3 port says): the only edits beyond lib2to3's.
RESULTS_FOLDER = '/home/viki/catkin_ws/src/navigation_strategies/'
TRIAL_LINE = re.compile(r'Trial (\d+) duration: ([0-9.eE+-]+) / Nb of bumps into wall: (\d+)')
ACHIEVED = re.compile(r'achieved real-time factor ([0-9.]+)')
ARTEFACT = 1.0  # s: shorter trials are a goal counted twice (dropped, as from the recorded runs)
START = (300.0, 40.0)  # where the practical's gating teleports every trial after the first
SEED0 = 300


class BenchError(RuntimeError):
    """The original files cannot be ported or a graph cannot be started."""


def port_nodes(original: Path, dest: Path, nb_trials: int, results_dir: Path) -> dict[str, Path]:
    """The three nodes ported to Python 3 into ``dest``; returns file name -> ported path."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in ORIGINAL_FILES:
        shutil.copyfile(original / name, dest / name)
    proc = subprocess.run([sys.executable, '-W', 'ignore', '-m', 'lib2to3', '-w', '-n', '--no-diffs',
                           *[str(dest / n) for n in ORIGINAL_FILES]], capture_output=True, text=True)
    if proc.returncode != 0:
        raise BenchError(f'lib2to3 failed on {original}: {proc.stderr.strip().splitlines()[-1:]}')
    edits = {'strategy_gating.py': [(RESULTS_FOLDER, f'{results_dir}/'),
                                     ('nbTrials = 30', f'nbTrials = {nb_trials}'),
                                     ('random.randrange(360)/2*math.pi', 'random.randrange(360)//2*math.pi')]}
    for name, changes in edits.items():
        path = dest / name
        text = path.read_text()
        for old, new in changes:
            if old not in text:
                raise BenchError(f'{original / name}: expected {old!r} (is this the practical\'s file?)')
            text = text.replace(old, new)
        path.write_text(text)
    for name in ORIGINAL_FILES:
        compiled = subprocess.run([sys.executable, '-m', 'py_compile', str(dest / name)], capture_output=True,
                                  text=True)
        if compiled.returncode != 0:
            raise BenchError(f'the Python 3 port of {name} does not compile: {compiled.stderr.strip()}')
    return {name: dest / name for name in ORIGINAL_FILES}


def pbm_world(original: Path, folder: Path) -> Path:
    """The practical's bitmap with our sidecar (goal (300, 480), every trial from (300, 40)): our runs' world."""
    folder.mkdir(parents=True, exist_ok=True)
    pbm = folder / WORLD_PBM
    if not pbm.exists():
        pbm.symlink_to(original / WORLD_PBM)
    pbm.with_suffix('.yaml').write_text(
        'name: entonnoir2\nmap: {size: 600}\ngoal: {x: 300, y: 480, radius: 30}\n'
        f'start: {{x: {START[0]:g}, y: {START[1]:g}}}\n')
    return pbm


@dataclass
class GraphRun:
    """One graph's trials (duration s, bumps), as it reported them, and how it went."""

    label: str
    trials: list[tuple[float, int]] = field(default_factory=list)
    achieved: list[float] = field(default_factory=list)
    wall: float = 0.0
    attempts: int = 0
    error: str = ''
    bag: str = ''


def ros_env(port: int, home: Path) -> dict[str, str]:
    return dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_HOSTNAME='127.0.0.1', ROS_HOME=str(home))


def stop(proc: subprocess.Popen, grace: float = 20.0) -> None:
    """SIGINT to the process group (roslaunch ends its nodes), SIGKILL after ``grace`` s."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=grace)
    except ProcessLookupError:
        return
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def wait_for_topic(env: dict, topic: str, timeout: float, proc: subprocess.Popen) -> bool:
    """True once ``topic`` has a message (``rostopic`` fails at once while the master is not up yet: retried)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if subprocess.run(['rostopic', 'echo', '-n', '1', topic], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, timeout=max(1.0, deadline - time.monotonic())).returncode == 0:
                return True
        except subprocess.TimeoutExpired:
            return False
        time.sleep(1.0)
    return False


def achieved_factors(log: Path) -> list[float]:
    return [float(m) for m in ACHIEVED.findall(log.read_text(errors='replace'))] if log.exists() else []


def run_original_graph(original: Path, out: Path, trials: int, stopping, run: GraphRun) -> None:
    """One graph of the ported nodes until ``trials`` trials (retried on the original's start-up crash)."""
    while len(run.trials) < trials and run.attempts < 3 and not stopping():
        run.attempts += 1
        attempt = out / f'attempt{run.attempts}'
        results_dir = attempt / 'results'
        results_dir.mkdir(parents=True, exist_ok=True)
        nodes = port_nodes(original, attempt / 'nodes', trials - len(run.trials), results_dir)
        port = free_port()
        env = ros_env(port, attempt / 'ros_home')
        start = time.monotonic()
        sim_log = (attempt / 'sim.log').open('wb')
        sim = subprocess.Popen(['roslaunch', '-p', str(port), 'navstrat_sim', 'sim.launch',
                                f'world:={original / WORLD_XML}', 'real_time_factor:=1'],
                               env=env, stdout=sim_log, stderr=subprocess.STDOUT, start_new_session=True)
        procs = []
        done_before = len(run.trials)
        try:
            if not wait_for_topic(env, '/simu_fastsim/odom', 180, sim):
                run.error = f'the simulator did not start (see {attempt / "sim.log"})'
                continue
            for name in ('wallFollower.py', 'radarGuidance.py', 'strategy_gating.py'):
                args = [sys.executable, str(nodes[name])] + (['2', 'qlearning'] if name == 'strategy_gating.py' else [])
                log = (attempt / f'{name}.log').open('wb')
                procs.append(subprocess.Popen(args, env=env, cwd=results_dir, stdout=log, stderr=subprocess.STDOUT,
                                              start_new_session=True))
                time.sleep(2.0)  # the strategies publish before the gating starts (its radar_list race)
            gating = procs[-1]
            gating_log = attempt / 'strategy_gating.py.log'
            while gating.poll() is None and not stopping():
                time.sleep(2.0)
                found = [(float(d), int(b)) for _, d, b in TRIAL_LINE.findall(gating_log.read_text(errors='replace'))]
                run.trials[done_before:] = found
            found = [(float(d), int(b)) for _, d, b in TRIAL_LINE.findall(gating_log.read_text(errors='replace'))]
            run.trials[done_before:] = found
            if gating.poll() not in (None, 0):
                run.error = f'strategy_gating.py exited {gating.returncode} (see {gating_log})'
        finally:
            for proc in reversed(procs):
                stop(proc)
            stop(sim)
            sim_log.close()
            run.wall += time.monotonic() - start
            run.achieved += achieved_factors(attempt / 'sim.log')


def run_our_graph(pbm: Path, out: Path, trials: int, seed: int, stopping, run: GraphRun) -> None:
    """Our qlearning graph at real_time_factor 1 on the same bitmap, recorded (its tick reports are in the bag)."""
    run.attempts = 1
    port = free_port()
    env = ros_env(port, out / 'ros_home')
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / 'roslaunch.log'
    start = time.monotonic()
    with log_path.open('wb') as log:
        proc = subprocess.Popen(['roslaunch', '-p', str(port), 'navigation_strategies', 'qlearning.launch',
                                 f'world:={pbm}', 'real_time_factor:=1', f'nb_trials:={trials}', f'seed:={seed}',
                                 'record:=true', f'output_dir:={out}'],
                                env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            while proc.poll() is None and not stopping():
                time.sleep(2.0)
        finally:
            stop(proc, grace=60)  # the recorder closes the bag
    run.wall = time.monotonic() - start
    run.achieved = achieved_factors(log_path)
    from navigation_strategies.io import results_csv as results  # noqa: PLC0415

    files = sorted(out.glob('*_Trials_qlearning_*.csv'))
    if files:
        run.trials = [(t.duration, t.bumps) for t in results.read_trials_csv(files[-1])]
    else:
        run.error = f'no Trials CSV (see {log_path})'
    bags = sorted(out.glob('*.bag'))
    run.bag = str(bags[-1]) if bags else ''


def headless_runs(pbm: Path, seeds: int, trials: int) -> list[GraphRun]:
    from navigation_strategies.core.records import RunInfo  # noqa: PLC0415
    from navigation_strategies.engine.run import HeadlessRun  # noqa: PLC0415

    runs = []
    for seed in range(SEED0, SEED0 + seeds):
        start = time.monotonic()
        headless = HeadlessRun(RunInfo(f'headless-s{seed}', 'qlearning', nb_trials=trials, seed=seed,
                                       world=str(pbm)), timing='ros')
        try:
            result = headless.run()
        finally:
            headless.close()
        runs.append(GraphRun(f'headless seed {seed}', [(t.duration, t.bumps) for t in result.trials],
                             wall=time.monotonic() - start, attempts=1))
    return runs


def figures(runs: list[GraphRun]) -> dict:
    """Pooled figures of the runs' trials (artefacts < 1 s dropped), as the recorded runs' are given."""
    from navigation_strategies.analysis.statistics import bootstrap_over_runs, proportion_ci  # noqa: PLC0415

    kept = [[t for t in r.trials if t[0] >= ARTEFACT] for r in runs]
    kept = [k for k in kept if k]
    durations = np.array([d for k in kept for d, _ in k])
    bump_counts = np.array([b for k in kept for _, b in k], dtype=float)
    if not len(durations):
        return {'runs': 0, 'trials': 0}
    median = bootstrap_over_runs([[d for d, _ in k] for k in kept])
    bumps_mean = bootstrap_over_runs([[b for _, b in k] for k in kept], np.mean)
    q1, q3, p90 = np.percentile(durations, [25, 75, 90])
    return {'runs': len(kept), 'trials': int(len(durations)),
            'dropped': int(sum(len(r.trials) for r in runs) - len(durations)),
            'median': list(median), 'q1': float(q1), 'q3': float(q3), 'p90': float(p90), 'max': float(durations.max()),
            'bumps_mean': list(bumps_mean), 'no_bump_share': list(proportion_ci(int((bump_counts == 0).sum()),
                                                                                len(bump_counts))),
            'achieved_rtf': float(np.mean([a for r in runs for a in r.achieved])) if any(r.achieved for r in runs)
            else None}


def _ci(values, digits=1) -> str:
    est, low, high = values
    if not math.isfinite(low):
        return f'{est:.{digits}f}'
    return f'{est:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]'


def markdown(rows: list[tuple[str, dict]], timing: dict | None, notes: list[str]) -> str:
    head = ('| source | runs | trials (dropped < 1 s) | median duration (s) [95 % over runs] | Q1 | Q3 | 90th pct | max '
            '| bumps / trial [95 %] | trials without a bump [95 %] | achieved real-time factor |')
    lines = [head, '|' + '---|' * 11]
    for label, f in rows:
        if not f.get('trials'):
            lines.append(f'| {label} | 0 | 0 | - | - | - | - | - | - | - | - |')
            continue
        share = f['no_bump_share']
        rtf = f'{f["achieved_rtf"]:.2f}' if f.get('achieved_rtf') else '-'
        lines.append(f'| {label} | {f["runs"]} | {f["trials"]} ({f.get("dropped", 0)}) | {_ci(f["median"])} | '
                     f'{f["q1"]:.1f} | {f["q3"]:.1f} | {f["p90"]:.1f} | {f["max"]:.0f} | {_ci(f["bumps_mean"], 2)} | '
                     f'{100 * share[0]:.0f} % [{100 * share[1]:.0f}, {100 * share[2]:.0f}] | {rtf} |')
    text = '\n'.join(lines) + '\n\n' + '\n'.join(f'- {n}' for n in notes) + '\n'
    if timing:
        from bench_graph_vs_headless import _counts  # noqa: PLC0415
        from collections import Counter  # noqa: PLC0415

        text += ('\nOur graph at real_time_factor 1, measured from the nodes\' tick reports in its bags (steps of '
                 '1/30 s; the `ros` model, calibrated at real_time_factor 20, draws tick spacings 2 / 3 / 4 in '
                 '13 / 75 / 13 % and data 1 / 2 steps old in 60 / 40 %):\n\n')
        for key, what in (('spacing', 'gating tick spacing (steps)'),
                          ('delay', 'gating tick -> first step driven with its command (steps)'),
                          ('channel_age', 'strategy tick whose channel the gating applied, steps before its tick'),
                          ('data_age', 'scan the guidance acted on, steps before its tick'),
                          ('state_age', 'scan the gating\'s chosen states came from, steps before its tick')):
            text += f'- {what}: {_counts(Counter({k: v for k, v in timing[key].items()}))}\n'
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('original', type=Path, help="the folder of the practical's own files")
    parser.add_argument('--graphs', type=int, default=5, help='graphs of the original nodes side by side')
    parser.add_argument('--trials', type=int, default=200, help='qlearning trials of the original nodes in total')
    parser.add_argument('--ours', type=int, default=2, help='graphs of our nodes beside them (0: none)')
    parser.add_argument('--our-trials', type=int, default=40, help='trials of each of our graphs')
    parser.add_argument('--headless-seeds', type=int, default=20, help='headless runs (50 trials each) on the same bitmap')
    parser.add_argument('--hours', type=float, default=3.0, help='wall-time limit; the trials so far are kept')
    parser.add_argument('--out', type=Path, default=BENCH.parent / 'study' / 'original_nodes',
                        help='writes OUT.md and OUT.json')
    parser.add_argument('--keep', type=Path, default=None, help='keep the graphs\' logs, CSVs and bags here')
    parser.add_argument('--reuse', action='store_true',
                        help='with --keep: read the graphs a previous run left there instead of running them')
    args = parser.parse_args()
    missing = [n for n in (*ORIGINAL_FILES, WORLD_XML, WORLD_PBM) if not (args.original / n).is_file()]
    if missing:
        parser.exit(2, f'{parser.prog}: {args.original} lacks {", ".join(missing)} (the practical\'s own files)\n')
    if args.graphs < 1 or args.trials < 1 or args.ours < 0 or args.our_trials < 1 or args.headless_seeds < 0:
        parser.exit(2, f'{parser.prog}: --graphs, --trials and --our-trials must be >= 1, --ours and '
                       '--headless-seeds >= 0\n')
    original = args.original.resolve()
    work = Path(args.keep or tempfile.mkdtemp(prefix='original_nodes_')).resolve()
    work.mkdir(parents=True, exist_ok=True)
    try:
        port_nodes(original, work / 'port-check', 1, work / 'port-check')  # a bad folder fails before any graph
    except BenchError as err:
        parser.exit(2, f'{parser.prog}: {err}\n')
    pbm = pbm_world(original, work / 'world')
    deadline = time.monotonic() + args.hours * 3600
    interrupt = threading.Event()

    def stopping() -> bool:
        return interrupt.is_set() or time.monotonic() > deadline

    per_graph = math.ceil(args.trials / args.graphs)
    originals = [GraphRun(f'original nodes, graph {i}') for i in range(args.graphs)]
    ours = [GraphRun(f'our nodes, graph {i}') for i in range(args.ours)]
    threads = [threading.Thread(target=run_original_graph, args=(original, work / f'original{i}', per_graph,
                                                                 stopping, run))
               for i, run in enumerate(originals)]
    threads += [threading.Thread(target=run_our_graph, args=(pbm, work / f'ours{i}', args.our_trials, SEED0 + i,
                                                             stopping, run))
                for i, run in enumerate(ours)]
    started = time.monotonic()
    if args.reuse:
        threads = []
        for i, run in enumerate(originals):
            for log in sorted((work / f'original{i}').glob('attempt*/strategy_gating.py.log')):
                run.attempts += 1
                run.trials += [(float(d), int(b)) for _, d, b in TRIAL_LINE.findall(log.read_text(errors='replace'))]
                run.achieved += achieved_factors(log.parent / 'sim.log')
        for i, run in enumerate(ours):
            out = work / f'ours{i}'
            run.achieved = achieved_factors(out / 'roslaunch.log')
            from navigation_strategies.io import results_csv as results  # noqa: PLC0415

            files = sorted(out.glob('*_Trials_qlearning_*.csv'))
            run.trials = [(t.duration, t.bumps) for t in results.read_trials_csv(files[-1])] if files else []
            bags = sorted(out.glob('*.bag'))
            run.bag = str(bags[-1]) if bags else ''
    print(f'{len(threads)} graphs in {work}: {args.graphs} of the original nodes ({per_graph} trials each), '
          f'{args.ours} of ours ({args.our_trials} trials each), real time', flush=True)
    interrupted = False
    try:
        for thread in threads:
            thread.start()
            time.sleep(3.0)  # the masters and simulators start one after the other
        while any(t.is_alive() for t in threads):
            time.sleep(30.0)
            print(f'{time.monotonic() - started:.0f} s: original nodes {sum(len(r.trials) for r in originals)} '
                  f'trials, ours {sum(len(r.trials) for r in ours)}', flush=True)
    except KeyboardInterrupt:
        interrupted = True
        interrupt.set()  # each thread stops its graph (SIGINT to its process group) and returns
        print('interrupted: stopping the graphs, writing the trials so far', flush=True)
        for thread in threads:
            if thread.ident is not None:  # started
                thread.join()
    headless = [] if interrupted else headless_runs(pbm, args.headless_seeds, 50)

    from navigation_strategies.experiments.study.reference import ORIGINAL_QLEARNING as R  # noqa: PLC0415

    recorded = {'runs': R.runs, 'trials': R.trials, 'dropped': 37, 'median': list(R.median), 'q1': R.q1, 'q3': R.q3,
                'p90': R.p90, 'max': R.max, 'bumps_mean': [R.bumps_mean, math.nan, math.nan],
                'no_bump_share': [R.no_bump_share, math.nan, math.nan], 'achieved_rtf': None}
    rows = [('the original system\'s recorded runs (fastsim, Python 2, VM)', recorded),
            ('the original nodes (Python 3 port) on our simulator, entonnoir.xml', figures(originals))]
    if ours:
        rows.append(('our nodes on our simulator, the same bitmap, real_time_factor 1', figures(ours)))
    if headless:
        rows.append((f'our headless runner (ros timing), the same bitmap, seeds {SEED0}-{SEED0 + len(headless) - 1} '
                     'x 50', figures(headless)))
    timing = None
    bags = [Path(r.bag) for r in ours if r.bag]
    if bags:
        from bench_graph_vs_headless import graph_timing  # noqa: PLC0415

        merged: dict[str, dict] = {}
        for bag in bags:
            for key, counts in graph_timing(bag).items():
                for k, v in counts.items():
                    merged.setdefault(key, {})[k] = merged.setdefault(key, {}).get(k, 0) + v
        timing = merged
    ran = (f'{args.graphs} graphs of the original nodes and {args.ours} of ours ran side by side on this 2-core '
           'machine, each with its own master')
    notes = [f'{ran}; their trials read back from the logs they left in --keep (--reuse), the headless rows '
             'computed now' if args.reuse else
             f'{ran}, for {time.monotonic() - started:.0f} s of wall time' + (' (interrupted)' if interrupted else ''),
             'the original nodes: first trial from the XML pose (300, 15), later ones teleported to (300, 40) with '
             'heading 0 or pi by their gating; ours: every trial from (300, 40), heading uniform (the defaults)',
             'median intervals: 95 % bootstrap over runs (graphs / seeds); the recorded runs\' as published']
    notes += [f'{r.label}: {r.error}' for r in originals + ours if r.error]
    text = markdown(rows, timing, notes)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix('.md').write_text(text)
    args.out.with_suffix('.json').write_text(json.dumps(
        {'rows': [{'source': label, **f} for label, f in rows], 'timing': timing,
         'graphs': [{'label': r.label, 'trials': r.trials, 'attempts': r.attempts, 'wall': r.wall,
                     'achieved_rtf': r.achieved, 'error': r.error} for r in originals + ours]}, indent=1))
    print(text)
    print(f'wrote {args.out.with_suffix(".md")} and {args.out.with_suffix(".json")}')
    return 130 if interrupted else 0


if __name__ == '__main__':
    sys.exit(main())
