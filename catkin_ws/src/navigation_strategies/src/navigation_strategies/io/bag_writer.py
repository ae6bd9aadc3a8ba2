"""Writing ROS1 bags of navstrat runs without ROS: for tests and benchmarks of the bag analysis.

:class:`RunBagWriter` writes the topics of docs/topics.md with
rosbags' Writer, embedding each type's definition in its connection as
``rosbag record`` does (our messages: the text of ``msg/*.msg``; standard
ones: ROS Noetic's, as rosbags generates them) with the matching md5sums::

    with RunBagWriter(tmp_path / 'run.bag') as bag:
        bag.run_info(0.0, RunInfo('r1', 'qlearning', nb_trials=2))
        bag.odom(0.1, 300, 40, 1.57)
        bag.choice(0.1, GUIDANCE, '0000')
        bag.trial(52.3, TrialRecord(1, 52.3, 4))

Times are bag (record) times in seconds. ``legacy=True`` writes the
RunInfo and Trial definitions without the fields that came later (the
variants, ``stalls``), as an older recording has them. ``abort()``
instead of closing leaves the bag unindexed (its chunks complete);
``kill()`` leaves it as a killed ``rosbag record`` leaves a ``.bag.active``:
unindexed, and the last chunk's records after a header that says size 0.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from navstrat_sim import contract as sim
from navigation_strategies.core.contract import (
    CHANNEL_TOPICS,
    CHOICE_TOPIC,
    PACKAGE,
    Q_UPDATE_TOPIC,
    RUN_INFO_TOPIC,
    TRIAL_TOPIC,
)
from navigation_strategies.io.bag_reader import ODOM_TOPIC, PACKAGE_MSG_DIR
from navigation_strategies.core.records import RunInfo, TrialRecord

#: Fields of RunInfo and Trial in their first version (docs/topics.md).
LEGACY_FIELDS = {
    'RunInfo': ('run_id', 'gating_type', 'alpha', 'beta', 'gamma', 'nb_trials', 'seed'),
    'Trial': ('trial', 'duration', 'bumps', 'timed_out'),
}


def _legacy_definition(name: str, text: str) -> str:
    keep = LEGACY_FIELDS.get(name)
    if keep is None:
        return text
    lines = []
    for line in text.splitlines():
        words = line.split('#', 1)[0].split()
        if len(words) < 2 or words[1] in keep:
            lines.append(line)
    return '\n'.join(lines) + '\n'


class RunBagWriter:
    """A ROS1 bag being written with the project's topics (a context manager)."""

    def __init__(self, path: str | Path, *, legacy: bool = False, chunk_threshold: int | None = None) -> None:
        from rosbags.rosbag1 import Writer  # noqa: PLC0415
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: PLC0415

        self.path = Path(path)
        self.store = get_typestore(Stores.ROS1_NOETIC)
        self.msgdefs: dict[str, str] = {}
        for name in ('Channel', 'Trial', 'QUpdate', 'Choice', 'RunInfo'):
            text = (PACKAGE_MSG_DIR / f'{name}.msg').read_text()
            if legacy:
                text = _legacy_definition(name, text)
            msgtype = f'{PACKAGE}/msg/{name}'
            self.store.register(get_types_from_msg(text, msgtype))
            self.msgdefs[msgtype] = text
        self.writer = Writer(self.path)
        if chunk_threshold is not None:
            self.writer.chunk_threshold = chunk_threshold
        self.connections: dict[str, object] = {}
        self.templates: dict[str, object] = {}
        self.seq = 0

    def __enter__(self) -> RunBagWriter:
        self.writer.open()
        return self

    def __exit__(self, exc_type, *rest) -> None:
        if exc_type is None:
            self.writer.close()
        else:
            self.writer.abort()

    def abort(self) -> None:
        """Stops writing without the index: the file is left as an interrupted recording leaves it."""
        for chunk in self.writer.chunks:  # flush the open chunk, without index at the end
            if chunk.pos == -1 and chunk.data.tell():
                self.writer.write_chunk(chunk)
        self.writer.abort()

    def kill(self) -> None:
        """Stops writing as a killed ``rosbag record`` does: no index, and the open chunk's header still says
        size 0, with its records written after it."""
        from rosbags.rosbag1.reader import RecordType  # noqa: PLC0415
        from rosbags.rosbag1.writer import Header  # noqa: PLC0415

        writer = self.writer
        chunk = writer.chunks[-1]
        header = Header()
        header.set_string('compression', 'none')
        header.set_uint32('size', 0)
        header.write(writer.bio, RecordType.CHUNK)
        writer.bio.write((0).to_bytes(4, 'little'))
        writer.bio.write(chunk.data.getvalue())
        writer.abort()

    # -- low level
    def connection(self, topic: str, msgtype: str, *, latching: bool = False):
        if topic not in self.connections:
            _, md5sum = self.store.generate_msgdef(msgtype)
            msgdef = self.msgdefs.get(msgtype) or self.store.generate_msgdef(msgtype)[0]
            self.connections[topic] = self.writer.add_connection(
                topic, msgtype, msgdef=msgdef, md5sum=md5sum, callerid='/synthetic', latching=int(latching)
            )
        return self.connections[topic]

    def write(self, topic: str, msgtype: str, time_s: float, message: object, *, latching: bool = False) -> None:
        connection = self.connection(topic, msgtype, latching=latching)
        self.write_raw(connection, time_s, self.store.serialize_ros1(message, msgtype))

    def write_raw(self, connection, time_s: float, data: bytes | memoryview) -> None:
        self.writer.write(connection, round(time_s * 1e9), data)

    def message(self, msgtype: str, **fields) -> object:
        """A message of that type; fields the definition lacks (legacy) are dropped."""
        cls = self.store.types[msgtype]
        known = cls.__dataclass_fields__
        return cls(**{k: v for k, v in fields.items() if k in known})

    def _stamp(self, time_s: float):
        sec = math.floor(time_s)
        return self.store.types['builtin_interfaces/msg/Time'](sec=sec, nanosec=round((time_s - sec) * 1e9) % 10**9)

    def _header(self, time_s: float, frame: str):
        self.seq += 1
        return self.store.types['std_msgs/msg/Header'](seq=self.seq, stamp=self._stamp(time_s), frame_id=frame)

    # -- project topics
    def run_info(self, time_s: float, info: RunInfo) -> None:
        fields = {name: getattr(info, name) for name in info.__dataclass_fields__}
        msgtype = f'{PACKAGE}/msg/RunInfo'
        self.write(RUN_INFO_TOPIC, msgtype, time_s, self.message(msgtype, **fields), latching=True)

    def trial(self, time_s: float, trial: TrialRecord) -> None:
        msgtype = f'{PACKAGE}/msg/Trial'
        fields = {name: getattr(trial, name) for name in trial.__dataclass_fields__}
        self.write(TRIAL_TOPIC, msgtype, time_s, self.message(msgtype, **fields))

    def q_update(
        self, time_s: float, state: str, action: int, value: float, *, next_state: str = '', reward: float = 0.0,
        delta: float = 0.0,
    ) -> None:
        msgtype = f'{PACKAGE}/msg/QUpdate'
        message = self.message(
            msgtype, state=state, action=action, reward=reward, next_state=next_state or state, delta=delta,
            value=value,
        )
        self.write(Q_UPDATE_TOPIC, msgtype, time_s, message)

    def choice(self, time_s: float, strategy: int, state: str) -> None:
        msgtype = f'{PACKAGE}/msg/Choice'
        self.write(CHOICE_TOPIC, msgtype, time_s, self.message(msgtype, strategy=strategy, state=state))

    def channel(self, time_s: float, index: int, activated: bool, speed_left: float, speed_right: float) -> None:
        msgtype = f'{PACKAGE}/msg/Channel'
        message = self.message(msgtype, activated=activated, speed_left=speed_left, speed_right=speed_right)
        self.write(CHANNEL_TOPICS[index], msgtype, time_s, message)

    # -- simulator topics
    def odom(self, time_s: float, x: float, y: float, theta: float) -> None:
        t = self.store.types
        pose = t['geometry_msgs/msg/Pose'](
            position=t['geometry_msgs/msg/Point'](x=float(x), y=float(y), z=0.0),
            orientation=t['geometry_msgs/msg/Quaternion'](*sim.yaw_quaternion(theta)),
        )
        zero = t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
        message = t['nav_msgs/msg/Odometry'](
            header=self._header(time_s, sim.ODOM_FRAME),
            child_frame_id=sim.BASE_FRAME,
            pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](
                twist=t['geometry_msgs/msg/Twist'](linear=zero, angular=zero), covariance=np.zeros(36)
            ),
        )
        self.write(ODOM_TOPIC, 'nav_msgs/msg/Odometry', time_s, message)

    def bumpers(self, time_s: float, left: bool, right: bool) -> None:
        bool_type = self.store.types['std_msgs/msg/Bool']
        self.write(sim.LEFT_BUMPER_TOPIC, 'std_msgs/msg/Bool', time_s, bool_type(data=bool(left)))
        self.write(sim.RIGHT_BUMPER_TOPIC, 'std_msgs/msg/Bool', time_s, bool_type(data=bool(right)))

    def laser(self, time_s: float, ranges: np.ndarray) -> None:
        message = self.store.types['sensor_msgs/msg/LaserScan'](
            header=self._header(time_s, sim.LASER_FRAME),
            angle_min=math.radians(sim.LASER_FIRST_BEAM_DEG),
            angle_max=math.radians(sim.LASER_LAST_BEAM_DEG),
            angle_increment=math.radians(sim.LASER_INCREMENT_DEG),
            time_increment=0.0,
            scan_time=sim.STEP_DT,
            range_min=0.0,
            range_max=sim.LASER_MAX_RANGE,
            ranges=np.asarray(ranges, dtype=np.float32),
            intensities=np.zeros(0, dtype=np.float32),
        )
        self.write(sim.LASER_TOPIC, 'sensor_msgs/msg/LaserScan', time_s, message)

    def radars(self, time_s: float, slices: list[int]) -> None:
        t = self.store.types
        layout = t['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
        message = t['std_msgs/msg/Int16MultiArray'](layout=layout, data=np.asarray(slices, dtype=np.int16))
        self.write('/simu_fastsim/radars', 'std_msgs/msg/Int16MultiArray', time_s, message)

    def speeds(self, time_s: float, left: float, right: float) -> None:
        float_type = self.store.types['std_msgs/msg/Float32']
        self.write('/simu_fastsim/speed_left', 'std_msgs/msg/Float32', time_s, float_type(data=float(left)))
        self.write('/simu_fastsim/speed_right', 'std_msgs/msg/Float32', time_s, float_type(data=float(right)))

    def other(self, time_s: float, topic: str, text: str) -> None:
        """A std_msgs/String on any topic (for bags without the project's topics)."""
        self.write(topic, 'std_msgs/msg/String', time_s, self.store.types['std_msgs/msg/String'](data=text))
