"""The ROS graph against the headless ``ros`` timing model: the same trials and seeds, their statistics side by side.

A script, not a test (the graph runs at real_time_factor 20: N trials of ~60 s
take ~3 N s of wall time per run). For each gating and seed it runs

    roslaunch -p PORT navigation_strategies <gating>.launch nb_trials:=N seed:=S real_time_factor:=20
              record:=false|true output_dir:=DIR max_trial_duration:=T

on a free port (ROS_MASTER_URI set to it), then the headless runner on the
same settings, and prints the median trial duration, mean duration and
timeouts of both (pooled over the seeds). With ``--record`` the graph's bag
is recorded and the graph's timing is measured from it (record times are
sim time, one simulation step = 1/30 s): the spacing of the gating's ticks
(its speed commands) in steps, the delay from a speed command to the first
step the simulator drives with it (the odometry's twist), the age of the
channel message the gating applied, and the age of the scan behind a change
of the guidance's channel (see :func:`graph_timing`).

Usage: ``bench/bench_graph_vs_headless.py [--trials 5] [--seeds 0,1] [--gatings qlearning,randomPersist]
[--max-trial-duration 300] [--rtf 20] [--record] [--markdown FILE] [--keep DIR [--reuse]]``
(run from a shell where ``source catkin_ws/devel/setup.bash`` was done; ``make bench`` does it).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: the tests' process helpers
from tests.helpers import free_port  # noqa: E402

from navigation_strategies.io import results_csv as results
from navigation_strategies.experiments.specs import RunSpec, run_spec, world_digest
from navstrat_sim.world import DEFAULT_WORLD

STEP = 1 / 30
SIM_MSG_DIR = Path(__file__).resolve().parents[1] / 'catkin_ws' / 'src' / 'navstrat_sim' / 'msg'



def kept_run(out: Path, gating: str):
    """The Trials CSV and bag a previous run left in ``out`` (--keep), or None."""
    files = sorted(out.glob(f'*_Trials_{gating}_*.csv'))
    if not files:
        return None
    bags = sorted(out.glob('*.bag'))
    return results.read_trials_csv(files[-1]), (bags[-1] if bags else None)


def run_graph(gating: str, seed: int, trials: int, max_duration: float, rtf: float, out: Path, record: bool):
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_HOSTNAME='127.0.0.1',
               ROS_HOME=str(out / 'ros_home'))
    out.mkdir(parents=True, exist_ok=True)
    log = (out / 'roslaunch.log').open('wb')
    cmd = ['roslaunch', '-p', str(port), 'navigation_strategies', f'{gating}.launch', f'nb_trials:={trials}',
           f'seed:={seed}', f'real_time_factor:={rtf:g}', f'record:={"true" if record else "false"}',
           f'output_dir:={out}', f'max_trial_duration:={max_duration:g}']
    start = time.monotonic()
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    timeout = trials * max_duration / rtf * 1.5 + 120
    try:
        proc.wait(timeout=timeout)
    except (subprocess.TimeoutExpired, KeyboardInterrupt) as err:
        # The launch runs in its own session (Ctrl-C does not reach it): end it here, also on Ctrl-C.
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        if isinstance(err, KeyboardInterrupt):
            raise
    finally:
        log.close()
    wall = time.monotonic() - start
    files = sorted(out.glob(f'*_Trials_{gating}_*.csv'))
    if not files:
        print(f'graph run {gating} seed {seed}: no Trials CSV (see {out / "roslaunch.log"})', file=sys.stderr)
        return [], wall, None
    trials_read = results.read_trials_csv(files[-1])
    bags = sorted(out.glob('*.bag'))
    return trials_read, wall, (bags[-1] if bags else None)


def graph_timing(bag: Path) -> dict:
    """Timing measured in a graph bag (record times are sim time; 1 step = 1/30 s).

    * ``spacing``: steps between consecutive ticks of the gating (its reports on /simu_fastsim/tick_done; in bags
      without them, the record times of its speed commands);
    * ``delay``: steps from the gating tick that sent a new speed command to the first step the simulator drove
      with it (the odometry twist; 1: the next step);
    * ``channel_age``: steps from the strategy tick whose channel value the gating applied to the gating's tick
      (0: computed at the same /clock);
    * ``data_age``: at the guidance's ticks (from its reports on /simu_fastsim/tick_done) where the scans of the
      tick's step and of the step before give different commands (the guidance is memoryless: its command is
      recomputed from the recorded scans and the radar of the recorded pose), which one the channel message it
      published carried: 0 (the tick's own step), 1 (the step before) or other. Messages are matched to the
      nearest tick of their node, as the recorder's clock can be a step off.
    * ``state_age``: steps from the newest scan whose state (with the radar of that step's pose) is the state of a
      choice, to the gating tick that made the choice (the gating's ticks are in its reports on
      /simu_fastsim/tick_done). 0: the scan of the tick's own /clock; 1: the previous step's.
    """
    from rosbags.rosbag1 import Reader  # noqa: PLC0415
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: PLC0415

    from navstrat_sim.simulator import radar_slice  # noqa: PLC0415
    from navstrat_sim.world import load_world  # noqa: PLC0415
    from navigation_strategies.io.bag_reader import PACKAGE_MSG_DIR  # noqa: PLC0415
    from navigation_strategies.core.gating import state_string  # noqa: PLC0415
    from navigation_strategies.core.strategies import Perception, RadarGuidance  # noqa: PLC0415

    store = get_typestore(Stores.ROS1_NOETIC)
    for package, directory, name in (('navigation_strategies', PACKAGE_MSG_DIR, 'Channel'),
                                     ('navigation_strategies', PACKAGE_MSG_DIR, 'Choice'),
                                     ('navstrat_sim', SIM_MSG_DIR, 'TickDone')):
        store.register(get_types_from_msg((directory / f'{name}.msg').read_text(), f'{package}/msg/{name}'))
    topics = ('/simu_fastsim/speed_left', '/simu_fastsim/odom', '/simu_fastsim/laser_scan',
              '/navigation_strategies/channel0', '/navigation_strategies/channel1',
              '/navigation_strategies/choice', '/simu_fastsim/tick_done')
    speeds, odom, scans, channels, choices, ticks_of = [], [], {}, {0: [], 1: []}, [], {}
    with Reader(bag) as reader:
        wanted = [c for c in reader.connections if c.topic in topics]
        for connection, time_ns, raw in reader.messages(connections=wanted):
            message = store.deserialize_ros1(raw, connection.msgtype)
            step = round(time_ns * 1e-9 / STEP)
            if connection.topic.endswith('speed_left'):
                speeds.append((step, float(message.data)))
            elif connection.topic.endswith('odom'):
                stamp = message.header.stamp
                p, q, twist = message.pose.pose.position, message.pose.pose.orientation, message.twist.twist
                odom.append((round((stamp.sec + stamp.nanosec * 1e-9) / STEP), twist.linear.x, twist.angular.z,
                             p.x, p.y, 2 * np.arctan2(q.z, q.w)))
            elif connection.topic.endswith('laser_scan'):
                stamp = message.header.stamp
                scans[round((stamp.sec + stamp.nanosec * 1e-9) / STEP)] = np.asarray(message.ranges, dtype=float)
            elif connection.topic.endswith('choice'):
                choices.append((step, message.state))
            elif connection.topic.endswith('tick_done'):
                node = message.node.rsplit('/', 1)[-1]
                ticks_of.setdefault(node, set()).add(round((message.tick.sec + message.tick.nanosec * 1e-9) / STEP))
            else:
                channels[int(connection.topic[-1])].append((step, float(message.speed_left), float(message.speed_right)))
    odom.sort()
    def tick_of(node: str, step: int) -> int:
        # The node's tick that published a message recorded at ``step``: the nearest one (ticks are 2-4 steps
        # apart; the recorder's clock can be a step behind or ahead). Bags without tick reports: ``step`` itself.
        steps = tick_steps.get(node)
        if steps is None or not len(steps):
            return step
        index = int(np.searchsorted(steps, step))
        near = [int(steps[i]) for i in (index - 1, index) if 0 <= i < len(steps)]
        return min(near, key=lambda t: abs(t - step))

    tick_steps = {node: np.array(sorted(steps)) for node, steps in ticks_of.items()}
    gating_ticks = tick_steps.get('strategy_gating')
    ticks = list(gating_ticks) if gating_ticks is not None else [t for t, _ in speeds]
    spacing = Counter(int(b - a) for a, b in zip(ticks, ticks[1:]) if 0 < b - a < 10)
    odom_steps = np.array([o[0] for o in odom])
    left_speed = np.array([(v - w * 10) * STEP for _, v, w, *_ in odom])  # d_left per step from the twist
    delays = Counter()
    for (step, value), (_, previous) in zip(speeds[1:], speeds):
        if abs(value - previous) < 1e-3:
            continue
        tick = tick_of('strategy_gating', step)
        index = np.searchsorted(odom_steps, tick)
        for i in range(index, min(index + 12, len(odom_steps))):
            if abs(left_speed[i] - value) < 1e-3:
                delays[int(odom_steps[i] - tick)] += 1
                break
    # The channel the gating applied: the latest channel message (of either strategy) with that speed_left.
    # The channel the gating applied: the latest strategy tick (of either strategy) at or before the gating's tick
    # whose message had that speed_left.
    channel_age = Counter()
    nodes = ('wall_follower', 'radar_guidance')
    all_channels = sorted((tick_of(nodes[index], t), left) for index in (0, 1) for t, left, _ in channels[index])
    channel_times = np.array([t for t, _ in all_channels])
    for (step, value), (_, previous) in zip(speeds[1:], speeds):
        if abs(value - previous) < 1e-3 or abs(value) < 1e-6:
            continue
        tick = tick_of('strategy_gating', step)
        hi = np.searchsorted(channel_times, tick, side='right')
        for i in range(hi - 1, max(-1, hi - 12), -1):
            if abs(all_channels[i][1] - value) < 1e-4:
                channel_age[int(tick - all_channels[i][0])] += 1
                break
    # The guidance's data age, at changes of its command.
    goal = load_world().goal
    poses = {o[0]: o[3:] for o in odom}
    guidance = RadarGuidance()
    commands = {}
    for step, ranges in scans.items():
        if step in poses and len(ranges) == 200:
            x, y, theta = poses[step]
            commands[step] = tuple(np.float32(v) for v in guidance.command(Perception(ranges, radar_slice(x, y, theta, goal))))
    data_age = Counter()
    published = {}  # guidance tick -> the channel message it published
    for step, left, right in channels[1]:
        published.setdefault(tick_of('radar_guidance', step), (np.float32(left), np.float32(right)))
    for tick in tick_steps.get('radar_guidance', ()):
        now, before, value = commands.get(tick), commands.get(tick - 1), published.get(int(tick))
        if now is None or before is None or value is None or now == before:
            continue
        data_age[0 if value == now else 1 if value == before else 'other'] += 1
    # The gating's data age: which scan its chosen states came from.
    state_age = Counter()
    for step, state in choices:
        tick = tick_of('strategy_gating', step)
        for age in range(12):
            j = tick - age
            if j in scans and j in poses and len(scans[j]) == 200:
                x, y, theta = poses[j]
                if state_string(scans[j], radar_slice(x, y, theta, goal)) == state:
                    state_age[age] += 1
                    break
        else:
            state_age['none'] += 1
    return {'spacing': dict(sorted(spacing.items())), 'delay': dict(sorted(delays.items())),
            'channel_age': dict(sorted(channel_age.items())), 'data_age': dict(data_age),
            'state_age': dict(state_age)}


def _counts(counter: Counter) -> str:
    total = sum(counter.values())
    if not total:
        return 'none measured'
    ordered = sorted(counter.items(), key=lambda kv: (isinstance(kv[0], str), str(kv[0]) if isinstance(kv[0], str) else kv[0]))
    return ', '.join(f'{k}: {100 * v / total:.0f} %' for k, v in ordered if v / total >= 0.01) \
        + f' (n = {total})'


def summary(trials, max_duration: float) -> dict:
    d = np.array([t.duration for t in trials])
    return {'n': len(d), 'median': float(np.median(d)) if len(d) else float('nan'),
            'mean': float(d.mean()) if len(d) else float('nan'),
            'timeouts': int((d >= max_duration - 0.05).sum()), 'bumps': float(np.mean([t.bumps for t in trials])) if trials else float('nan'),
            'durations': d, 'bump_counts': np.array([t.bumps for t in trials], dtype=float)}


def mean_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """Difference of the means with Welch's 95 % interval (trials as independent samples)."""
    from navigation_strategies.analysis.statistics import welch_interval  # noqa: PLC0415

    return welch_interval(a, b)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=5)
    parser.add_argument('--seeds', default='0,1')
    parser.add_argument('--gatings', default='qlearning,randomPersist')
    parser.add_argument('--max-trial-duration', type=float, default=300.0)
    parser.add_argument('--rtf', type=float, default=20.0)
    parser.add_argument('--record', action='store_true', help='record the graph runs and measure their timing')
    parser.add_argument('--markdown', default=None, help='also write the table as Markdown to this file')
    parser.add_argument('--keep', default=None, help='keep the graph runs (CSVs, bags, logs) in this directory')
    parser.add_argument('--reuse', action='store_true',
                        help='with --keep: analyse the runs already kept there instead of running the graph again')
    args = parser.parse_args()
    if args.reuse and not args.keep:
        parser.error('--reuse needs --keep DIR')
    seeds = [int(s) for s in args.seeds.split(',')]
    rows = []
    timing_lines = []
    with tempfile.TemporaryDirectory(prefix='graph_vs_headless_') as tmp:
        if args.keep:
            tmp = args.keep
        for gating in args.gatings.split(','):
            graph_trials, head_trials, walls = [], [], 0.0
            spacing, delay, channel_age, data_age, state_age = Counter(), Counter(), Counter(), Counter(), Counter()
            for seed in seeds:
                out = Path(tmp) / f'{gating}-{seed}'
                kept = kept_run(out, gating) if args.reuse else None
                if kept is not None:
                    (trials, bag), wall = kept, 0.0
                else:
                    trials, wall, bag = run_graph(gating, seed, args.trials, args.max_trial_duration, args.rtf, out,
                                                  args.record)
                graph_trials += trials
                walls += wall
                if bag is not None:
                    measured = graph_timing(bag)
                    spacing.update(measured['spacing'])
                    delay.update(measured['delay'])
                    channel_age.update(measured['channel_age'])
                    data_age.update(measured['data_age'])
                    state_age.update(measured['state_age'])
                result = run_spec(RunSpec(gating=gating, trials=args.trials, seed=seed,
                                          max_trial_duration=args.max_trial_duration))
                if result.interrupted:  # the headless runner keeps Ctrl-C for itself
                    raise KeyboardInterrupt
                head_trials += result.trials
                print(f'{gating} seed {seed}: graph {len(trials)} trials in {wall:.0f} s wall; '
                      f'headless {len(result.trials)} trials in {result.wall_time:.1f} s', flush=True)
            g, h = summary(graph_trials, args.max_trial_duration), summary(head_trials, args.max_trial_duration)
            rows.append((gating, g, h))
            if spacing:
                total = sum(spacing.values())
                timing_lines.append(
                    f'{gating}: graph tick spacing (steps): '
                    + ', '.join(f'{k}: {100 * v / total:.0f} %' for k, v in sorted(spacing.items()))
                    + f' (mean {sum(k * v for k, v in spacing.items()) / total:.2f}); '
                    + 'gating tick -> first step driven with its command (steps): ' + _counts(delay)
                    + '; strategy tick whose channel the gating applied, steps before its tick: ' + _counts(channel_age)
                    + '; scan the guidance acted on, steps before its tick: ' + _counts(data_age)
                    + '; scan the gating\'s chosen states came from, steps before its tick: ' + _counts(state_age))
    header = (f'| gating | runs | trials | graph (rtf {args.rtf:g}) median / mean duration (s) | headless ros median / mean (s) | '
              'graph - headless mean (s), 95 % CI | graph / headless timeouts | graph / headless bumps per trial | '
              'graph - headless bumps, 95 % CI |')
    lines = [header, '|---|---|---|---|---|---|---|---|---|']
    numbers = []
    for gating, g, h in rows:
        diff, low, high = mean_difference(g['durations'], h['durations'])
        bumps_diff = mean_difference(g['bump_counts'], h['bump_counts'])
        numbers.append({'gating': gating, 'trials': [g['n'], h['n']], 'median': [g['median'], h['median']],
                        'mean': [g['mean'], h['mean']], 'mean_difference': [diff, low, high],
                        'bumps': [g['bumps'], h['bumps']], 'bumps_difference': list(bumps_diff),
                        'timeouts': [g['timeouts'], h['timeouts']]})
        lines.append(f'| {gating} | {len(seeds)} | {g["n"]} / {h["n"]} | {g["median"]:.1f} / {g["mean"]:.1f} | '
                     f'{h["median"]:.1f} / {h["mean"]:.1f} | {diff:+.1f} [{low:+.1f}, {high:+.1f}] | '
                     f'{g["timeouts"]} / {h["timeouts"]} | {g["bumps"]:.2f} / {h["bumps"]:.2f} | '
                     f'{bumps_diff[0]:+.1f} [{bumps_diff[1]:+.1f}, {bumps_diff[2]:+.1f}] |')
    text = '\n'.join(lines)
    world = DEFAULT_WORLD.name  # both sides run the default world
    note = (f'\nWorld {world}; seeds {args.seeds}, {args.trials} trials each, '
            f'max_trial_duration {args.max_trial_duration:g} s. '
            'The graph is not deterministic (its timing depends on the machine\'s load), so a seed does not give the '
            'same trials in both; only the statistics can agree, and with this few trials only roughly.\n')
    if timing_lines:
        note += '\n' + '\n'.join(f'- {line}' for line in timing_lines) + '\n'
    print(text + note)
    if args.markdown:
        Path(args.markdown).write_text(text + '\n' + note)
        # The numbers for the study's reading of the table (navigation_strategies.experiments.study).
        Path(args.markdown).with_suffix('.json').write_text(json.dumps(
            {'rtf': args.rtf, 'seeds': seeds, 'trials': args.trials, 'world': world, 'world_digest': world_digest(''),
             'rows': numbers}, indent=1) + '\n')
    return 0


if __name__ == '__main__':
    try:
        raise SystemExit(main())
    except KeyboardInterrupt:
        print('bench_graph_vs_headless: interrupted', file=sys.stderr)
        raise SystemExit(130) from None
