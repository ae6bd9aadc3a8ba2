"""Benchmark: reading and analysing a 50-trial recording (docs/timing.md: "analysed in a few seconds").

Builds a synthetic recording at the live graph's rates (sim topics at 30 Hz:
odom, laser scan of 200 ranges, both bumpers, radars; channels, speeds at
10 Hz; a choice and a Q-update about every second), 50 trials of ~50 s,
i.e. ~75000 odometry messages, then measures:

* messages per second read (all topics, raw), and decoded (the analysis topics);
* the wall time of the whole ``analyze_bag`` (CSVs, learning curve, boxplots,
  the first and last trajectories), as a user runs it.

Usage: ``.venv/bin/python bench/bench_bag_analysis.py [--trials 50] [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import struct
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from navigation_strategies.cli import analyze_bag as analyze_cli
from navigation_strategies.io.bag_reader import DECODED_TOPICS, BagFile
from navigation_strategies.core.records import RunInfo, TrialRecord
from navigation_strategies.io.bag_writer import RunBagWriter

SIM_RATE = 30.0
CONTROL_RATE = 10.0
TRIAL_SECONDS = 50.0


class _OdometryBytes:
    """Serialized nav_msgs/Odometry with the pose patched in (serializing 75000 messages one by one is slow)."""

    def __init__(self, bag: RunBagWriter) -> None:
        bag_store = bag.store
        t = bag_store.types
        zero = t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
        message = t['nav_msgs/msg/Odometry'](
            header=t['std_msgs/msg/Header'](seq=0, stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                                            frame_id='odom'),
            child_frame_id='base_link',
            pose=t['geometry_msgs/msg/PoseWithCovariance'](
                pose=t['geometry_msgs/msg/Pose'](
                    position=t['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.0),
                    orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0),
                ),
                covariance=np.zeros(36),
            ),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](
                twist=t['geometry_msgs/msg/Twist'](linear=zero, angular=zero), covariance=np.zeros(36)
            ),
        )
        self.template = bytes(bag_store.serialize_ros1(message, 'nav_msgs/msg/Odometry'))
        self.pose_at = 16 + len('odom') + 4 + len('base_link')

    def __call__(self, seq: int, time_s: float, x: float, y: float, theta: float) -> bytes:
        data = bytearray(self.template)
        sec = int(time_s)
        struct.pack_into('<III', data, 0, seq, sec, int((time_s - sec) * 1e9))
        struct.pack_into('<7d', data, self.pose_at, x, y, 0.0, 0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2))
        return bytes(data)


def build_recording(path: Path, nb_trials: int, seed: int = 1) -> int:
    """Writes the synthetic recording; returns its message count."""
    rng = np.random.default_rng(seed)
    count = 0
    with RunBagWriter(path) as bag:
        store = bag.store
        odometry = _OdometryBytes(bag)
        connections = {
            name: bag.connection(topic, msgtype)
            for name, topic, msgtype in (
                ('odom', '/simu_fastsim/odom', 'nav_msgs/msg/Odometry'),
                ('laser', '/simu_fastsim/laser_scan', 'sensor_msgs/msg/LaserScan'),
                ('left', '/simu_fastsim/left_bumper', 'std_msgs/msg/Bool'),
                ('right', '/simu_fastsim/right_bumper', 'std_msgs/msg/Bool'),
                ('radars', '/simu_fastsim/radars', 'std_msgs/msg/Int16MultiArray'),
                ('channel0', '/navigation_strategies/channel0', 'navigation_strategies/msg/Channel'),
                ('channel1', '/navigation_strategies/channel1', 'navigation_strategies/msg/Channel'),
                ('speed_left', '/simu_fastsim/speed_left', 'std_msgs/msg/Float32'),
                ('speed_right', '/simu_fastsim/speed_right', 'std_msgs/msg/Float32'),
            )
        }
        scans = []
        for k in range(8):  # a few distinct scans, cycled
            ranges = (100 + 50 * np.sin(np.arange(200) / 10 + k)).astype(np.float32)
            with contextlib.redirect_stdout(io.StringIO()):
                scan = store.types['sensor_msgs/msg/LaserScan'](
                    header=store.types['std_msgs/msg/Header'](
                        seq=0, stamp=store.types['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                        frame_id='base_laser_link'),
                    angle_min=math.radians(-100), angle_max=math.radians(99), angle_increment=math.radians(1),
                    time_increment=0.0, scan_time=1 / 30, range_min=0.0, range_max=3000.0, ranges=ranges,
                    intensities=np.zeros(0, dtype=np.float32),
                )
            scans.append(bytes(store.serialize_ros1(scan, 'sensor_msgs/msg/LaserScan')))
        bools = [bytes(store.serialize_ros1(store.types['std_msgs/msg/Bool'](data=v), 'std_msgs/msg/Bool'))
                 for v in (False, True)]
        layout = store.types['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
        radars = [bytes(store.serialize_ros1(
            store.types['std_msgs/msg/Int16MultiArray'](layout=layout, data=np.asarray([s], dtype=np.int16)),
            'std_msgs/msg/Int16MultiArray')) for s in range(8)]
        channel = [bytes(store.serialize_ros1(bag.message('navigation_strategies/msg/Channel', activated=True,
                                                            speed_left=1.0, speed_right=0.9 + 0.1 * i),
                                               'navigation_strategies/msg/Channel')) for i in range(2)]
        speed = bytes(store.serialize_ros1(store.types['std_msgs/msg/Float32'](data=1.0), 'std_msgs/msg/Float32'))

        info = RunInfo('bench', 'qlearning', nb_trials=nb_trials, seed=seed)
        bag.run_info(0.0, info)
        t, seq, state = 0.01, 0, '0000'
        bag.choice(t, 1, state)  # the node chooses in a state before it updates its value
        count += 2
        x, y, theta = 300.0, 40.0, math.pi / 2
        for trial in range(1, nb_trials + 1):
            duration = TRIAL_SECONDS * float(rng.uniform(0.6, 1.4))
            start, bumps = t, 0
            steps = int(duration * SIM_RATE)
            x, y, theta = 300.0, 40.0, float(rng.uniform(0, 2 * math.pi))
            for step in range(steps):
                now = start + step / SIM_RATE
                theta += float(rng.normal(0, 0.05))
                nx, ny = x + math.cos(theta), y + math.sin(theta)
                if 20 < nx < 580 and 20 < ny < 580:
                    x, y = nx, ny
                else:
                    theta += math.pi / 2
                bump = bool(rng.random() < 0.01)
                bumps += bump
                seq += 1
                bag.write_raw(connections['odom'], now, odometry(seq, now, x, y, theta))
                bag.write_raw(connections['laser'], now, scans[step % len(scans)])
                bag.write_raw(connections['left'], now, bools[bump])
                bag.write_raw(connections['right'], now, bools[False])
                bag.write_raw(connections['radars'], now, radars[step % 8])
                count += 5
                if step % 3 == 0:  # 10 Hz
                    for name, data in (('channel0', channel[0]), ('channel1', channel[1]),
                                       ('speed_left', speed), ('speed_right', speed)):
                        bag.write_raw(connections[name], now + 0.001, data)
                    count += 4
                if step % 30 == 0:  # a choice and an update about every second
                    next_state = f'{rng.integers(0, 2)}{rng.integers(0, 2)}{rng.integers(0, 2)}{rng.integers(0, 8)}'
                    bag.q_update(now + 0.002, state, int(rng.integers(0, 2)), float(rng.normal()), next_state=next_state)
                    bag.choice(now + 0.002, int(rng.integers(0, 2)), next_state)
                    state = next_state
                    count += 2
            t = start + duration
            bag.trial(t, TrialRecord(trial, duration, bumps))
            count += 1
    return count


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--trials', type=int, default=50)
    parser.add_argument('--keep', type=Path, default=None, help='keep the bag and the outputs in this directory')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        bag_path = work / 'bench_qlearning.bag'
        bag_path.unlink(missing_ok=True)

        started = time.perf_counter()
        total = build_recording(bag_path, args.trials)
        built = time.perf_counter() - started
        size_mb = bag_path.stat().st_size / 1e6
        print(f'recording: {args.trials} trials, {total} messages, {size_mb:.0f} MB (built in {built:.1f} s)')

        started = time.perf_counter()
        with BagFile(bag_path) as bag:
            raw = sum(1 for _ in bag.raw_messages())
        raw_s = time.perf_counter() - started
        print(f'read, all topics (raw):       {raw:7d} messages in {raw_s:5.2f} s = {raw / raw_s:9.0f} messages/s')

        started = time.perf_counter()
        with BagFile(bag_path) as bag:
            decoded = sum(1 for _ in bag.messages(DECODED_TOPICS))
        decoded_s = time.perf_counter() - started
        print(f'read and decode, analysed topics: {decoded:7d} messages in {decoded_s:5.2f} s'
              f' = {decoded / decoded_s:9.0f} messages/s')

        out_dir = work / 'analysis'
        started = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()) as summary:
            status = analyze_cli.main([str(bag_path), '--out', str(out_dir)])
        analysed = time.perf_counter() - started
        if status != 0:
            print(summary.getvalue(), file=sys.stderr)
            print(f'analyze_bag failed with status {status}', file=sys.stderr)
            return 1
        written = sorted(p.name for p in out_dir.iterdir())
        print(f'analyze_bag (CSVs, learning curve, boxplots, 2 trajectories): {analysed:.2f} s wall, '
              f'{len(written)} files')
        started = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            analyze_cli.main([str(bag_path), '--out', str(work / 'csv_only'), '--no-plots'])
        print(f'analyze_bag --no-plots (CSVs only): {time.perf_counter() - started:.2f} s wall')
    return 0


if __name__ == '__main__':
    sys.exit(main())
