"""Reading ROS1 bags of navstrat runs back into runs: trials, Q-table, trajectories, active strategy.

Pure core (rosbags, numpy; no rospy, no matplotlib). Messages are decoded
with the definitions embedded in each bag (``rosbags.typesys``), so the
project's own messages decode without ROS installed; a connection without
an embedded definition falls back on ROS Noetic's standard types and this
package's ``msg/*.msg``.

Reading (:class:`BagFile`, :func:`iter_bag_messages`):

* an indexed bag is read with ``rosbags.rosbag1.Reader`` in time order;
* a bag without a usable index (a ``.bag.active`` left by an interrupted
  recording, a truncated copy) is read by scanning its records in file
  order (:class:`_RecordScanner`); unreadable records (corruption) are
  skipped up to the next readable chunk; an indexed bag that turns out
  corrupt in a chunk is read on past it the same way; what could be read
  is analysed, and the problem reported as one error line;
* a message that does not decode (or an odometry pose that is not finite)
  is skipped, and counted in one error line per topic;
* only the topics the analysis needs are decoded (see ``DECODED_TOPICS``).

Runs (:func:`assemble_runs`, :func:`analyse_bags`), from the messages of
all bags, bag after bag in the order given:

* a ``run_info`` message starts a run; another with the same ``run_id``
  (a latched re-publication, the next file of a split recording) continues
  it;
* messages before any ``run_info`` (the recorder often starts first) go to
  the run announced next; if they include trials and the next run_info
  announces another run, or none comes, they form a run of their own,
  with default parameters and a warning;
* a bag whose first message is older than the last one seen starts a new
  recording (runs recorded with sim time all start near 0), so its
  messages before its own ``run_info`` are not added to the previous run;
* trials come from the Trial messages (deduplicated by number); trial k
  spans the bag time from the end of trial k-1 (the first one: from
  ``end - duration``, not before the run's first message) to its Trial
  message; the Q-table is the replay of QUpdate messages (value = Q after
  the update), with states in first-visit order (as state or next_state of
  an update, or state of a choice: :class:`results.QTable`); the active
  strategy at a time is the one of the latest Choice message.

Problems are collected as :class:`Problem` values (warning or error), not
printed; a bag that cannot be read at all raises :class:`BagAnalysisError`
from :class:`BagFile`, and :func:`analyse_bags` turns that into an error
problem and goes on with the other bags.
"""

from __future__ import annotations

import bz2
import math
import struct
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navigation_strategies import results
from navigation_strategies.results import QTable, RunInfo, TrialRecord

NS = 'navigation_strategies'
RUN_INFO_TOPIC = f'/{NS}/run_info'
TRIAL_TOPIC = f'/{NS}/trial'
Q_UPDATE_TOPIC = f'/{NS}/q_update'
CHOICE_TOPIC = f'/{NS}/choice'
CHANNEL_TOPICS = (f'/{NS}/channel0', f'/{NS}/channel1')
ODOM_TOPIC = '/simu_fastsim/odom'
SIM_TOPICS = tuple(
    f'/simu_fastsim/{name}'
    for name in ('odom', 'left_bumper', 'right_bumper', 'laser_scan', 'radars', 'speed_left', 'speed_right')
)
#: Every topic of DESIGN.md section 5; a bag with none of them is not a navstrat recording.
PROJECT_TOPICS = (RUN_INFO_TOPIC, TRIAL_TOPIC, Q_UPDATE_TOPIC, CHOICE_TOPIC, *CHANNEL_TOPICS, *SIM_TOPICS)
#: The topics the analysis decodes (the others are only counted).
DECODED_TOPICS = (RUN_INFO_TOPIC, TRIAL_TOPIC, Q_UPDATE_TOPIC, CHOICE_TOPIC, ODOM_TOPIC)

ODOMETRY_TYPE = 'nav_msgs/msg/Odometry'
#: md5sum of the standard nav_msgs/Odometry: its pose is read straight from the bytes.
ODOMETRY_MD5 = 'cd5e73d190d741a2f92e81eda573aca7'
#: A pose jump longer than this between two odometry samples is a teleport, not a move.
TELEPORT_JUMP = 30.0
#: Unknown strategy (before any Choice message).
NO_STRATEGY = -1

PACKAGE_MSG_DIR = Path(__file__).resolve().parents[2] / 'msg'


class BagAnalysisError(Exception):
    """A bag that cannot be analysed, or a request the recording cannot answer; the message says which."""


class Problem(NamedTuple):
    """Something wrong with the input: ``error`` (bad input, the run fails) or ``warning`` (analysed anyway)."""

    severity: str  # 'error' | 'warning'
    message: str


def _error(message: str) -> Problem:
    return Problem('error', message)


def _warning(message: str) -> Problem:
    return Problem('warning', message)


# --------------------------------------------------------------------------- reading


class BagConnection(NamedTuple):
    """A connection (topic, type, embedded definition) of a bag."""

    id: int
    topic: str
    msgtype: str  # normalized, e.g. navigation_strategies/msg/Trial
    msgdef: str  # the embedded definition text ('' when the bag has none)
    md5sum: str


class BagMessage(NamedTuple):
    """A decoded message: its topic, bag time (ns) and message object (rosbags' generated class)."""

    topic: str
    time_ns: int
    message: object


class Pose2D(NamedTuple):
    """What the analysis keeps of an Odometry message (world units, radians)."""

    x: float
    y: float
    theta: float


_odom_strlen = struct.Struct('<I').unpack_from
_odom_pose = struct.Struct('<7d').unpack_from


def decode_odometry_pose(data: bytes | memoryview) -> Pose2D:
    """The pose of a serialized standard nav_msgs/Odometry, read without building the message."""
    (frame_len,) = _odom_strlen(data, 12)  # after seq, stamp.sec, stamp.nsec
    offset = 16 + frame_len
    (child_len,) = _odom_strlen(data, offset)
    x, y, _z, qx, qy, qz, qw = _odom_pose(data, offset + 4 + child_len)
    theta = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
        msg = 'a non-finite pose'
        raise ValueError(msg)
    return Pose2D(x, y, theta)


def _pose_from_odometry(message) -> Pose2D:
    pose = message.pose.pose
    q = pose.orientation
    theta = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    if not (math.isfinite(pose.position.x) and math.isfinite(pose.position.y) and math.isfinite(theta)):
        msg = 'a non-finite pose'
        raise ValueError(msg)
    return Pose2D(pose.position.x, pose.position.y, theta)


_typestores: dict[tuple[str, str], object] = {}


def _package_msgdef(msgtype: str) -> str:
    name = msgtype.rsplit('/', 1)[-1]
    path = PACKAGE_MSG_DIR / f'{name}.msg'
    return path.read_text() if msgtype.startswith(f'{NS}/') and path.exists() else ''


def _typestore_for(connection: BagConnection):
    """A typestore that knows the connection's type, from its embedded definition (cached)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: PLC0415

    key = (connection.msgtype, connection.msgdef)
    store = _typestores.get(key)
    if store is None:
        if connection.msgdef.strip():
            store = get_typestore(Stores.EMPTY)
            store.register(get_types_from_msg(connection.msgdef, connection.msgtype))
        else:  # no embedded definition: standard types, or this package's msg files
            store = get_typestore(Stores.ROS1_NOETIC)
            if text := _package_msgdef(connection.msgtype):
                store.register(get_types_from_msg(text, connection.msgtype))
        _typestores[key] = store
    return store


class _Decoder:
    """Decodes the messages of one connection; Odometry through the fast path."""

    def __init__(self, connection: BagConnection) -> None:
        self.connection = connection
        self.fast_odometry = connection.msgtype == ODOMETRY_TYPE and connection.md5sum == ODOMETRY_MD5
        self.store = None if self.fast_odometry else _typestore_for(connection)

    def __call__(self, data: bytes | memoryview) -> object:
        if self.fast_odometry:
            return decode_odometry_pose(data)
        message = self.store.deserialize_ros1(data, self.connection.msgtype)
        if self.connection.msgtype == ODOMETRY_TYPE:
            return _pose_from_odometry(message)
        return message


# Errors that reading a damaged bag can raise from rosbags or from the scanner.
def _read_errors() -> tuple[type[BaseException], ...]:
    from rosbags.rosbag1 import ReaderError  # noqa: PLC0415
    from rosbags.serde import SerdeError  # noqa: PLC0415

    return (ReaderError, SerdeError, OSError, ValueError, struct.error, EOFError, KeyError, IndexError, AssertionError)


def _decode_errors() -> tuple[type[BaseException], ...]:
    from rosbags.serde import SerdeError  # noqa: PLC0415
    from rosbags.typesys import TypesysError  # noqa: PLC0415

    return (SerdeError, TypesysError, struct.error, ValueError, UnicodeDecodeError, IndexError, TypeError, AttributeError)


class _Scanned(NamedTuple):
    connection_id: int
    time_ns: int
    data: bytes


class _BadRecord(Exception):
    """A record that cannot be read where one should start."""


class _RecordScanner:
    """Reads a bag's records in file order, without its index (ROS bag format 2.0).

    Yields the message records of every chunk it can read, and those that
    follow the last chunk header of a killed ``rosbag record`` (which leaves
    that header with size 0 and writes the records after it). A record that
    runs past the end of the file ends the scan (``truncated_at``); a record
    that cannot be read elsewhere is corruption: the scan resumes at the next
    chunk record found after it (``corrupt_at`` lists where).
    """

    OP_MSG_DATA, OP_CHUNK, OP_CONNECTION = 2, 5, 7
    _CHUNK_OP_FIELD = struct.pack('<I', 4) + b'op=\x05'
    _MAX_HEADER = 1 << 20  # a record header longer than this is garbage (connection headers are a few kB)

    def __init__(self, path: Path) -> None:
        self.path = path
        self.connections: dict[int, BagConnection] = {}
        self.truncated_at: int | None = None
        self.corrupt_at: list[int] = []
        self.last_time_ns: int | None = None

    @staticmethod
    def _fields(header: bytes) -> dict[str, bytes]:
        fields, pos = {}, 0
        while pos < len(header):
            if pos + 4 > len(header):
                raise _BadRecord
            (size,) = struct.unpack_from('<I', header, pos)
            entry = header[pos + 4 : pos + 4 + size]
            if len(entry) != size or b'=' not in entry:
                raise _BadRecord
            name, value = entry.split(b'=', 1)
            try:
                fields[name.decode()] = value
            except UnicodeDecodeError as err:
                raise _BadRecord from err
            pos += 4 + size
        return fields

    @classmethod
    def _record_at(cls, buffer: bytes, pos: int) -> tuple[dict[str, bytes], int, int, int]:
        """(fields, data start, data length, next position) of the record at ``pos`` of ``buffer``.

        EOFError when the record runs past the end, _BadRecord when it cannot be one.
        """
        if pos + 4 > len(buffer):
            raise EOFError
        (header_len,) = struct.unpack_from('<I', buffer, pos)
        if header_len > cls._MAX_HEADER:
            raise _BadRecord
        data_len_at = pos + 4 + header_len
        if data_len_at + 4 > len(buffer):
            raise EOFError
        fields = cls._fields(buffer[pos + 4 : data_len_at])
        if 'op' not in fields or len(fields['op']) != 1:
            raise _BadRecord
        (data_len,) = struct.unpack_from('<I', buffer, data_len_at)
        data_at = data_len_at + 4
        return fields, data_at, data_len, data_at + data_len

    def _resync(self, buffer: bytes, after: int) -> int | None:
        """The position of the next readable chunk record after ``after``."""
        search = after
        while (found := buffer.find(self._CHUNK_OP_FIELD, search)) != -1:
            for start in range(max(after, found - 256), found):
                try:
                    fields, _, data_len, end = self._record_at(buffer, start)
                except (EOFError, _BadRecord, struct.error):
                    continue
                if fields['op'][0] == self.OP_CHUNK and start + 4 <= found < end - data_len:
                    return start
            search = found + 1
        return None

    def _connection(self, fields: dict[str, bytes], data: bytes) -> None:
        from rosbags.typesys.msg import normalize_msgtype  # noqa: PLC0415

        conn_id = struct.unpack('<I', fields['conn'])[0]
        info = self._fields(data)
        self.connections.setdefault(
            conn_id,
            BagConnection(
                conn_id,
                fields['topic'].decode(),
                normalize_msgtype(info['type'].decode()),
                info.get('message_definition', b'').decode(),
                info.get('md5sum', b'').decode(),
            ),
        )

    def _chunk_messages(self, chunk: bytes) -> Iterator[_Scanned]:
        """The messages of a (decompressed) chunk; EOFError at a record cut short, _BadRecord at garbage."""
        pos = 0
        while pos < len(chunk):
            fields, data_at, data_len, pos = self._record_at(chunk, pos)
            if pos > len(chunk):
                raise EOFError
            op = fields['op'][0]
            if op == self.OP_CONNECTION:
                self._connection(fields, chunk[data_at:pos])
            elif op == self.OP_MSG_DATA:
                conn_id = struct.unpack('<I', fields['conn'])[0]
                sec, nsec = struct.unpack('<II', fields['time'])
                yield _Scanned(conn_id, sec * 10**9 + nsec, chunk[data_at:pos])

    @staticmethod
    def _decompress(compression: str, data: bytes) -> bytes:
        if compression == 'bz2':
            return bz2.BZ2Decompressor().decompress(data)
        if compression == 'lz4':
            from lz4.frame import LZ4FrameDecompressor  # noqa: PLC0415

            return LZ4FrameDecompressor().decompress(data)
        if compression == 'none':
            return data
        raise _BadRecord

    def messages(self) -> Iterator[_Scanned]:
        import mmap  # noqa: PLC0415

        with self.path.open('rb') as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buffer:
            if buffer[:13] != b'#ROSBAG V2.0\n':
                msg = 'not a ROS1 bag (format 2.0)'
                raise ValueError(msg)
            yield from self._scan(buffer)

    def _scan(self, buffer) -> Iterator[_Scanned]:
        pos = len(b'#ROSBAG V2.0\n')
        while pos < len(buffer):
            try:
                fields, data_at, data_len, end = self._record_at(buffer, pos)
                op = fields['op'][0]
                if op == self.OP_CONNECTION:
                    self._connection(fields, buffer[data_at:end])
                elif op == self.OP_MSG_DATA:
                    # the open chunk of a killed recorder: its header still says size 0, its records follow
                    if end > len(buffer):
                        raise EOFError
                    conn_id = struct.unpack('<I', fields['conn'])[0]
                    sec, nsec = struct.unpack('<II', fields['time'])
                    self.last_time_ns = sec * 10**9 + nsec
                    yield _Scanned(conn_id, self.last_time_ns, bytes(buffer[data_at:end]))
                elif op == self.OP_CHUNK:
                    size = struct.unpack('<I', fields['size'])[0]
                    chunk = self._decompress(fields.get('compression', b'none').decode(), buffer[data_at:end])
                    try:
                        for scanned in self._chunk_messages(chunk):
                            self.last_time_ns = scanned.time_ns
                            yield scanned
                    except EOFError:
                        if end <= len(buffer) and len(chunk) >= size:
                            raise _BadRecord from None  # a record cut inside a complete chunk
                    if end > len(buffer):
                        raise EOFError
                if end > len(buffer):
                    raise EOFError
                pos = end
            except EOFError:
                if (resume := self._resync(buffer, pos + 1)) is None:
                    self.truncated_at = pos
                    return
                self.corrupt_at.append(pos)
                pos = resume
            except (_BadRecord, struct.error, KeyError, ValueError, OSError, RuntimeError):
                self.corrupt_at.append(pos)
                if (resume := self._resync(buffer, pos + 1)) is None:
                    return
                pos = resume


def _describe_time(time_ns: int | None) -> str:
    return 'no message' if time_ns is None else f'bag time {time_ns / 1e9:.1f} s'


class BagFile:
    """One ROS1 bag, opened for reading (a context manager).

    ``with BagFile(path) as bag: for m in bag.messages(): ...`` yields
    :class:`BagMessage` of the decoded topics, in time order for an
    indexed bag, file order for a scanned one. Problems met while reading
    (index missing, truncation, messages that do not decode) are appended
    to ``bag.problems``. Opening raises :class:`BagAnalysisError` when the
    file is missing or is not a ROS1 bag at all.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.problems: list[Problem] = []
        self.indexed = True
        self.connections: list[BagConnection] = []
        self.message_counts: Counter[str] = Counter()  # per topic, of the messages read
        self._reader = None
        self._index_problem = ''

    # -- opening
    def __enter__(self) -> BagFile:
        from rosbags.rosbag1 import Reader, ReaderError  # noqa: PLC0415

        path = self.path
        if not path.exists():
            msg = f'{path}: no such file'
            raise BagAnalysisError(msg)
        if path.is_dir():
            msg = f'{path} is a directory, not a ROS1 bag file'
            raise BagAnalysisError(msg)
        if path.stat().st_size == 0:
            msg = f'{path} is empty, not a ROS1 bag'
            raise BagAnalysisError(msg)
        try:
            with path.open('rb') as f:
                magic = f.read(13)
        except OSError as err:
            msg = f'cannot read {path}: {err.strerror or err}'
            raise BagAnalysisError(msg) from err
        if magic != b'#ROSBAG V2.0\n':
            what = 'a ROS1 bag of an unsupported version' if magic.startswith(b'#ROSBAG') else 'not a ROS1 bag'
            msg = f'{path} is {what} (it does not start with "#ROSBAG V2.0")'
            raise BagAnalysisError(msg)
        reader = Reader(path)
        try:
            reader.open()
        except PermissionError as err:
            msg = f'cannot read {path}: permission denied'
            raise BagAnalysisError(msg) from err
        except _read_errors() as err:
            self.indexed = False
            if isinstance(err, ReaderError) and 'not indexed' in str(err):
                self._index_problem = 'is not indexed (an interrupted recording?)'
            else:
                self._index_problem = 'has a damaged index (a truncated or corrupt file?)'
            return self
        self._reader = reader
        self.connections = [
            BagConnection(c.id, c.topic, c.msgtype, c.msgdef.data, c.digest) for c in reader.connections
        ]
        return self

    def __exit__(self, *exc_info) -> None:
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    @property
    def topics(self) -> set[str]:
        return {c.topic for c in self.connections}

    # -- reading
    def raw_messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[BagConnection, int, bytes]]:
        """(connection, bag time ns, serialized data) of the messages on ``topics`` (all when None).

        Reading problems end the iteration and are appended to ``problems``.
        """
        wanted = None if topics is None else set(topics)
        if self._reader is not None:
            yield from self._indexed_raw(wanted)
        else:
            yield from self._scanned_raw(wanted)

    def _indexed_raw(self, wanted: set[str] | None) -> Iterator[tuple[BagConnection, int, bytes]]:
        by_id = {c.id: c for c in self.connections}
        chosen = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        if not chosen:
            return
        last_time: int | None = None
        at_last_time: Counter[str] = Counter()  # messages yielded at last_time, per topic
        try:
            for connection, time_ns, data in self._reader.messages(connections=chosen):
                if time_ns != last_time:
                    last_time, at_last_time = time_ns, Counter()
                at_last_time[connection.topic] += 1
                yield by_id[connection.id], time_ns, data
            return
        except _read_errors() as err:
            reason = str(err) or type(err).__name__
        # Corrupt in a chunk: the rest of the file is read by scanning its records, after what was yielded
        # (same-time messages of a topic are in file order in both).
        self._index_problem = f'is corrupt after {_describe_time(last_time)} ({reason})'
        for connection, time_ns, data in self._scanned_raw(wanted):
            if last_time is not None:
                if time_ns < last_time:
                    continue
                if time_ns == last_time and at_last_time[connection.topic] > 0:
                    at_last_time[connection.topic] -= 1
                    continue
            yield connection, time_ns, data

    def _scanned_raw(self, wanted: set[str] | None) -> Iterator[tuple[BagConnection, int, bytes]]:
        scanner = _RecordScanner(self.path)
        failure = ''
        try:
            for scanned in scanner.messages():
                connection = scanner.connections.get(scanned.connection_id)
                if connection is None:
                    continue
                if wanted is None or connection.topic in wanted:
                    yield connection, scanned.time_ns, scanned.data
        except _read_errors() as err:
            failure = f', unreadable after {_describe_time(scanner.last_time_ns)} ({err})'
        finally:
            if self._reader is None:
                self.connections = list(scanner.connections.values())
        what = [self._index_problem]
        if scanner.corrupt_at:
            places = ', '.join(str(p) for p in scanner.corrupt_at[:3]) + (', ...' if len(scanner.corrupt_at) > 3 else '')
            what.append(f'has unreadable records at byte {places} (the chunks holding them are skipped)')
        if scanner.truncated_at is not None:
            what.append(f'is cut short at byte {scanner.truncated_at}')
        problem = f'{self.path} {" and ".join(what)}{failure}: read by scanning its records'
        if scanner.truncated_at is not None or failure:
            problem += f', messages up to {_describe_time(scanner.last_time_ns)} are analysed'
        if self._reader is None and not scanner.corrupt_at and scanner.truncated_at is None and not failure:
            problem += f'; `rosbag reindex {self.path}` repairs the file'
        self.problems.insert(0, _error(problem))

    def messages(self, topics: Iterable[str] = DECODED_TOPICS) -> Iterator[BagMessage]:
        """The decoded messages on ``topics``; a message that does not decode is skipped and reported."""
        decoders: dict[int, _Decoder | None] = {}
        failures: Counter[str] = Counter()
        first_failure: dict[str, str] = {}
        for connection, time_ns, data in self.raw_messages(topics):
            self.message_counts[connection.topic] += 1
            decoder = decoders.get(connection.id, False)
            if decoder is False:
                try:
                    decoder = _Decoder(connection)
                except _decode_errors() as err:
                    decoder = None
                    first_failure.setdefault(connection.topic, f'its definition does not parse: {err}')
                decoders[connection.id] = decoder
            if decoder is None:
                failures[connection.topic] += 1
                continue
            try:
                message = decoder(data)
            except _decode_errors() as err:
                failures[connection.topic] += 1
                first_failure.setdefault(connection.topic, str(err))
                continue
            yield BagMessage(connection.topic, time_ns, message)
        for topic, count in failures.items():
            self.problems.append(
                _error(f'{self.path}: {count} message(s) on {topic} could not be decoded ({first_failure[topic]})')
            )


def iter_bag_messages(
    paths: Sequence[str | Path], problems: list[Problem], topics: Iterable[str] = DECODED_TOPICS
) -> Iterator[tuple[Path, BagMessage]]:
    """(bag path, message) of the decoded topics of every bag, bag after bag.

    A bag that cannot be opened, or holds none of the project's topics, adds
    an error to ``problems`` and is skipped.
    """
    topics = tuple(topics)
    for path in paths:
        path = Path(path)
        try:
            with BagFile(path) as bag:
                if bag.indexed and not bag.topics & set(PROJECT_TOPICS):
                    problems.append(_error(_no_project_topics(path, bag.topics)))
                    continue
                for message in bag.messages(topics):
                    yield path, message
                if not bag.indexed and not bag.topics & set(PROJECT_TOPICS):
                    problems.append(_error(_no_project_topics(path, bag.topics)))
                problems.extend(bag.problems)
        except BagAnalysisError as err:
            problems.append(_error(str(err)))


def _no_project_topics(path: Path, topics: set[str]) -> str:
    found = ', '.join(sorted(topics)[:5]) + (', ...' if len(topics) > 5 else '') if topics else 'no topic at all'
    return f'{path} has none of the project\'s topics (/{NS}/..., /simu_fastsim/...): it has {found}'


# --------------------------------------------------------------------------- runs


@dataclass(frozen=True)
class StrategyTrack:
    """The active strategy over bag time: ``strategy[i]`` from ``times_ns[i]`` on (Choice messages)."""

    times_ns: np.ndarray  # int64, sorted
    strategy: np.ndarray  # int8, 0 wall follower, 1 guidance

    def at(self, times_ns: np.ndarray) -> np.ndarray:
        """The active strategy at each time; NO_STRATEGY before the first choice."""
        index = np.searchsorted(self.times_ns, times_ns, side='right') - 1
        active = np.full(len(times_ns), NO_STRATEGY, dtype=np.int8)
        known = index >= 0
        active[known] = self.strategy[index[known]]
        return active


@dataclass(frozen=True)
class Trajectory:
    """The robot's path during one trial, with the strategy active at each pose."""

    trial: int
    t: np.ndarray  # s since the trial's start
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    strategy: np.ndarray  # int8 per pose: 0 wall follower, 1 guidance, NO_STRATEGY unknown

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class TrialSpan:
    """A trial's bag-time interval (ns), bounds included."""

    trial: int
    start_ns: int
    end_ns: int


@dataclass
class RunRecording:
    """One run reconstructed from a recording."""

    info: RunInfo
    info_recorded: bool  # False: no run_info in the bags, parameters are defaults
    bags: tuple[Path, ...]
    trials: list[TrialRecord]
    q_values: dict[str, tuple[float, float]]  # visited-state order
    q_update_count: int
    first_messages_missing: bool  # a Q-update of a state never chosen before: the recording started late
    spans: dict[int, TrialSpan]
    odom_times_ns: np.ndarray
    odom_poses: np.ndarray  # (n, 3): x, y, theta
    strategies: StrategyTrack

    @property
    def trial_numbers(self) -> list[int]:
        return [t.trial for t in self.trials]

    def trajectory(self, trial: int) -> Trajectory:
        """The path of one trial; :class:`BagAnalysisError` for a trial the run does not have."""
        span = self.spans.get(trial)
        if span is None:
            numbers = self.trial_numbers
            have = f'{numbers[0]} to {numbers[-1]}' if numbers else 'none'
            msg = f'run {self.info.run_id} has no trial {trial} (its trials: {have})'
            raise BagAnalysisError(msg)
        lo = np.searchsorted(self.odom_times_ns, span.start_ns, side='left')
        hi = np.searchsorted(self.odom_times_ns, span.end_ns, side='right')
        times, poses = self.odom_times_ns[lo:hi], self.odom_poses[lo:hi]
        # The first samples of a trial may still show the pose before the teleport to the start.
        jumps = np.flatnonzero(np.hypot(*np.diff(poses[:, :2], axis=0).T) > TELEPORT_JUMP) if len(poses) > 1 else []
        if len(jumps) and times[jumps[0] + 1] - span.start_ns < 2 * 10**9:
            times, poses = times[jumps[0] + 1 :], poses[jumps[0] + 1 :]
        return Trajectory(
            trial=trial,
            t=(times - span.start_ns) / 1e9,
            x=poses[:, 0].copy(),
            y=poses[:, 1].copy(),
            theta=poses[:, 2].copy(),
            strategy=self.strategies.at(times),
        )

    def write_outputs(self, out_dir: str | Path) -> list[Path]:
        """The section 6 CSVs, through the same writer as the gating node."""
        return results.write_run_outputs(out_dir, self.info, self.trials, self.q_values)


def _run_info_from_message(message) -> RunInfo:
    defaults = RunInfo(run_id='', gating_type='')
    values = {}
    for name in RunInfo.__dataclass_fields__:
        value = getattr(message, name, getattr(defaults, name))
        kind = type(getattr(defaults, name))
        values[name] = kind(value)
    return RunInfo(**values)


def _trial_from_message(message) -> TrialRecord:
    return TrialRecord(
        trial=int(message.trial),
        duration=float(message.duration),
        bumps=int(message.bumps),
        timed_out=bool(message.timed_out),
        stalls=int(getattr(message, 'stalls', 0)),
    )


class _QEvent(NamedTuple):
    time_ns: int
    state: str
    action: int | None  # None: a choice
    next_state: str
    value: float


@dataclass
class _RunBuilder:
    """Collects the messages of one run; ``info`` None until its run_info is seen."""

    info: RunInfo | None
    bags: list[Path] = field(default_factory=list)
    first_time_ns: int | None = None
    trials: dict[int, tuple[TrialRecord, int]] = field(default_factory=dict)
    q_events: list[_QEvent] = field(default_factory=list)
    q_update_count: int = 0
    choice_times: list[int] = field(default_factory=list)
    choice_strategies: list[int] = field(default_factory=list)
    odom_times: list[int] = field(default_factory=list)
    odom_poses: list[Pose2D] = field(default_factory=list)
    duplicate_trials: int = 0

    def touch(self, bag: Path, time_ns: int) -> None:
        if bag not in self.bags:
            self.bags.append(bag)
        if self.first_time_ns is None or time_ns < self.first_time_ns:
            self.first_time_ns = time_ns

    def add(self, bag: Path, message: BagMessage) -> None:
        self.touch(bag, message.time_ns)
        topic, time_ns, body = message
        if topic == ODOM_TOPIC:
            self.odom_times.append(time_ns)
            self.odom_poses.append(body)
        elif topic == TRIAL_TOPIC:
            self._add_trial(_trial_from_message(body), time_ns)
        elif topic == Q_UPDATE_TOPIC:
            self.q_update_count += 1
            self.q_events.append(
                _QEvent(time_ns, str(body.state), int(body.action), str(body.next_state), float(body.value))
            )
        elif topic == CHOICE_TOPIC:
            self.q_events.append(_QEvent(time_ns, str(body.state), None, '', 0.0))
            self.choice_times.append(time_ns)
            self.choice_strategies.append(int(body.strategy))

    def _add_trial(self, trial: TrialRecord, end_ns: int) -> None:
        if trial.trial in self.trials:
            self.duplicate_trials += 1
        else:
            self.trials[trial.trial] = (trial, end_ns)

    def absorb(self, other: _RunBuilder) -> None:
        """Takes the messages of ``other`` (recorded without a run_info before this run's) as its own."""
        for bag in other.bags:
            self.touch(bag, other.first_time_ns)
        for trial, end_ns in other.trials.values():
            self._add_trial(trial, end_ns)
        self.duplicate_trials += other.duplicate_trials
        self.q_events += other.q_events
        self.q_update_count += other.q_update_count
        self.choice_times += other.choice_times
        self.choice_strategies += other.choice_strategies
        self.odom_times += other.odom_times
        self.odom_poses += other.odom_poses

    def has_trials_or_learning(self) -> bool:
        return bool(self.trials or self.q_update_count)

    def build(self, fallback_id: str) -> RunRecording:
        info = self.info
        if info is None:
            gating = 'qlearning' if self.q_update_count else 'unknown'
            info = RunInfo(run_id=fallback_id, gating_type=gating, nb_trials=len(self.trials))
        trials_by_number = dict(sorted(self.trials.items()))
        spans: dict[int, TrialSpan] = {}
        previous: tuple[int, int] | None = None  # (number, end)
        run_start = self.first_time_ns or 0
        for number, (trial, end_ns) in trials_by_number.items():
            if previous is not None and previous[0] == number - 1:
                start_ns = previous[1]
            else:
                start_ns = max(run_start, end_ns - round(trial.duration * 1e9))
            spans[number] = TrialSpan(number, start_ns, end_ns)
            previous = (number, end_ns)
        q_table = QTable()
        update_before_its_choice = False  # the node chooses in a state before it updates it
        for event in sorted(self.q_events, key=lambda e: e.time_ns):  # stable: ties keep bag order
            if event.action is None:
                q_table.record_choice(event.state)
            else:
                update_before_its_choice = update_before_its_choice or event.state not in q_table.values
                q_table.record_update(event.state, event.action, event.next_state, event.value)
        odom_times = np.asarray(self.odom_times, dtype=np.int64)
        odom_order = np.argsort(odom_times, kind='stable')
        choice_times = np.asarray(self.choice_times, dtype=np.int64)
        choice_order = np.argsort(choice_times, kind='stable')
        return RunRecording(
            info=info,
            info_recorded=self.info is not None,
            bags=tuple(self.bags),
            trials=[trial for trial, _ in trials_by_number.values()],
            q_values=q_table.q_values(),
            q_update_count=self.q_update_count,
            first_messages_missing=update_before_its_choice,
            spans=spans,
            odom_times_ns=odom_times[odom_order],
            odom_poses=np.asarray(self.odom_poses, dtype=float).reshape(-1, 3)[odom_order],
            strategies=StrategyTrack(
                choice_times[choice_order], np.asarray(self.choice_strategies, dtype=np.int8)[choice_order]
            ),
        )


def assemble_runs(messages: Iterable[tuple[Path, BagMessage]], problems: list[Problem]) -> list[RunRecording]:
    """Splits the messages of one or more bags into runs (see the module doc for the rules)."""
    announced: dict[str, _RunBuilder] = {}  # by run_id
    order: list[_RunBuilder] = []  # every run, in order of appearance
    current: _RunBuilder | None = None
    current_bag: Path | None = None
    latest_time: int | None = None

    def close_unannounced(builder: _RunBuilder | None) -> None:
        if builder is not None and builder.info is None and builder.has_trials_or_learning():
            order.append(builder)

    for bag, message in messages:
        if bag != current_bag:
            current_bag = bag
            if latest_time is not None and message.time_ns < latest_time:
                # time went back: a new recording, whose messages before its run_info are not the previous run's
                close_unannounced(current)
                current = None
        latest_time = message.time_ns if latest_time is None else max(latest_time, message.time_ns)
        if message.topic != RUN_INFO_TOPIC:
            if current is None:
                current = _RunBuilder(None)
            current.add(bag, message)
            continue
        info = _run_info_from_message(message.message)
        target = announced.get(info.run_id)
        if target is None:
            target = announced[info.run_id] = _RunBuilder(info)
            if current is not None and current.info is None and current.trials:
                close_unannounced(current)  # trials before a new run's run_info: another, unannounced run
                current = None
            order.append(target)
        elif target.info != info:
            problems.append(_warning(f'run {info.run_id}: run_info messages disagree; the first one is used'))
        if current is not None and current.info is None:
            target.absorb(current)  # recorded before its run_info
        target.touch(bag, message.time_ns)
        current = target
    close_unannounced(current)

    runs = []
    for builder in order:
        fallback_id = builder.bags[0].name.split('.')[0] if builder.bags else 'run'
        run = builder.build(fallback_id)
        if not run.info_recorded:
            problems.append(
                _warning(
                    f'{", ".join(str(b) for b in builder.bags)}: trial messages but no run_info; analysed as one run '
                    f'with run id {run.info.run_id!r}, gating type {run.info.gating_type!r} and default parameters '
                    f'({run.info.params_tag})'
                )
            )
        if run.first_messages_missing and run.info.gating_type == 'qlearning':
            problems.append(
                _warning(
                    f'run {run.info.run_id}: the recording misses the first learning messages (a Q-update of a state '
                    'never chosen before; a re-recording made without `rosbag play -d 3`?): the Q-values may differ '
                    "from the node's"
                )
            )
        if builder.duplicate_trials:
            problems.append(
                _warning(f'run {run.info.run_id}: {builder.duplicate_trials} repeated trial message(s) ignored')
            )
        numbers = run.trial_numbers
        if not numbers:
            problems.append(_warning(f'run {run.info.run_id}: no finished trial in the recording'))
        elif numbers != list(range(1, len(numbers) + 1)):
            problems.append(
                _warning(
                    f'run {run.info.run_id}: the recording has {len(numbers)} trials, numbered {numbers[0]} to '
                    f'{numbers[-1]}, not 1 to {len(numbers)} (some are missing); the statistics use those recorded'
                )
            )
        runs.append(run)
    return runs


class BagAnalysis(NamedTuple):
    """The runs found in a set of bags, and the problems met."""

    runs: list[RunRecording]
    problems: list[Problem]


def analyse_bags(paths: Sequence[str | Path]) -> BagAnalysis:
    """Reads the bags (in the order given) and reconstructs their runs; never raises for bad input.

    Identical paths given twice are read once. No run at all adds an error.
    """
    problems: list[Problem] = []
    unique_paths = list(dict.fromkeys(Path(p) for p in paths))
    runs = assemble_runs(iter_bag_messages(unique_paths, problems), problems)
    if not runs and not any(p.severity == 'error' for p in problems):
        problems.append(
            _error(
                f'no run found in {", ".join(str(p) for p in unique_paths)}: '
                f'no {RUN_INFO_TOPIC} and no {TRIAL_TOPIC} message'
            )
        )
    return BagAnalysis(runs, problems)
