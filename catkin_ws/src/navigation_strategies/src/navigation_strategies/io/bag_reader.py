"""Reading ROS1 bags of navstrat runs: their connections and messages, decoded (runs: :mod:`.run_assembly`).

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
  is analysed, and the problem reported as one line: a warning when only
  the index was damaged (every record was read), an error when records
  were lost (cut short, unreadable records);
* a message that does not decode (or an odometry pose that is not finite)
  is skipped, and counted in one error line per topic;
* only the topics the analysis needs are decoded (see ``DECODED_TOPICS``).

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
from pathlib import Path
from typing import NamedTuple


from navstrat_sim import contract as sim_contract
from navstrat_sim.contract import Pose, quaternion_yaw
from navigation_strategies.core.contract import (
    CHANNEL_TOPICS,
    CHOICE_TOPIC,
    NAMESPACE,
    PACKAGE,
    Q_UPDATE_TOPIC,
    RUN_INFO_TOPIC,
    TRIAL_TOPIC,
)

ODOM_TOPIC = sim_contract.ODOM_TOPIC
SIM_TOPICS = (*sim_contract.SENSOR_TOPICS, sim_contract.SPEED_LEFT_TOPIC, sim_contract.SPEED_RIGHT_TOPIC)
#: Every topic of the project; a bag with none of them is not a navstrat recording.
PROJECT_TOPICS = (RUN_INFO_TOPIC, TRIAL_TOPIC, Q_UPDATE_TOPIC, CHOICE_TOPIC, *CHANNEL_TOPICS, *SIM_TOPICS)
#: The topics the analysis decodes (the others are only counted).
DECODED_TOPICS = (RUN_INFO_TOPIC, TRIAL_TOPIC, Q_UPDATE_TOPIC, CHOICE_TOPIC, ODOM_TOPIC)

ODOMETRY_TYPE = 'nav_msgs/msg/Odometry'
#: md5sum of the standard nav_msgs/Odometry: its pose is read straight from the bytes.
ODOMETRY_MD5 = 'cd5e73d190d741a2f92e81eda573aca7'
#: The package's own message definitions, for connections recorded without one.
PACKAGE_MSG_DIR = sim_contract.package_share(PACKAGE, __file__) / 'msg'


class BagAnalysisError(Exception):
    """A bag that cannot be analysed, or a request the recording cannot answer; the message says which."""


class Problem(NamedTuple):
    """Something wrong with the input: ``error`` (bad input, the run fails) or ``warning`` (analysed anyway)."""

    severity: str  # 'error' | 'warning'
    message: str


def error_problem(message: str) -> Problem:
    return Problem('error', message)


def warning_problem(message: str) -> Problem:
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


_odom_strlen = struct.Struct('<I').unpack_from
_odom_pose = struct.Struct('<7d').unpack_from


def decode_odometry_pose(data: bytes | memoryview) -> Pose:
    """The pose of a serialized standard nav_msgs/Odometry, read without building the message."""
    (frame_len,) = _odom_strlen(data, 12)  # after seq, stamp.sec, stamp.nsec
    offset = 16 + frame_len
    (child_len,) = _odom_strlen(data, offset)
    x, y, _z, qx, qy, qz, qw = _odom_pose(data, offset + 4 + child_len)
    theta = quaternion_yaw(qx, qy, qz, qw)
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
        msg = 'a non-finite pose'
        raise ValueError(msg)
    return Pose(x, y, theta)


def _pose_from_odometry(message) -> Pose:
    """The pose of a decoded Odometry; ValueError when its definition (one the bag embeds) has none."""
    try:
        pose = message.pose.pose
        x, y, q = float(pose.position.x), float(pose.position.y), pose.orientation
        theta = quaternion_yaw(float(q.x), float(q.y), float(q.z), float(q.w))
    except (AttributeError, TypeError) as err:  # of the message's own fields, which a bag's definition sets
        msg = f'an Odometry message without a numeric pose.pose ({err})'
        raise ValueError(msg) from err
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
        msg = 'a non-finite pose'
        raise ValueError(msg)
    return Pose(x, y, theta)


_typestores: dict[tuple[str, str], object] = {}


def _package_msgdef(msgtype: str) -> str:
    name = msgtype.rsplit('/', 1)[-1]
    path = PACKAGE_MSG_DIR / f'{name}.msg'
    return path.read_text() if msgtype.startswith(f'{PACKAGE}/') and path.exists() else ''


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

    return (SerdeError, TypesysError, struct.error, ValueError, UnicodeDecodeError, IndexError)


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
        lost = bool(scanner.corrupt_at) or scanner.truncated_at is not None or bool(failure)
        if self._reader is None and not lost:
            problem += f'; `rosbag reindex {self.path}` repairs the file'
        # Only a damaged index, every record read: the analysis is complete, so it is a warning.
        self.problems.insert(0, error_problem(problem) if lost else warning_problem(problem))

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
                error_problem(f'{self.path}: {count} message(s) on {topic} could not be decoded ({first_failure[topic]})')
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
                    problems.append(error_problem(_no_project_topics(path, bag.topics)))
                    continue
                for message in bag.messages(topics):
                    yield path, message
                if not bag.indexed and not bag.topics & set(PROJECT_TOPICS):
                    problems.append(error_problem(_no_project_topics(path, bag.topics)))
                problems.extend(bag.problems)
        except BagAnalysisError as err:
            problems.append(error_problem(str(err)))


def _no_project_topics(path: Path, topics: set[str]) -> str:
    found = ', '.join(sorted(topics)[:5]) + (', ...' if len(topics) > 5 else '') if topics else 'no topic at all'
    return f'{path} has none of the project\'s topics ({NAMESPACE}/..., {sim_contract.NAMESPACE}/...): it has {found}'
