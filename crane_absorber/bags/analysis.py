"""
Offline analysis of recorded crane runs: bag -> numpy arrays -> swing metrics.

Works on the bags of the ``crane_absorber`` node and on any rosbag2 MCAP that holds a
``sensor_msgs/msg/JointState`` topic, without a running ROS graph:

1. :func:`load` reads the JointState topic into one array per joint name (position and
   velocity), the node's ``*/swing_amplitude`` Float64 topics, the commands it received
   (``hoist_length``, ``tuning/*``, ``external_force``, ``suspension/acceleration``) and its
   ``diagnostics`` (rejected commands), all on one time axis: seconds since the first message
   of the bag (log time; ``time_base='header'`` uses the JointState header stamps instead).
2. :func:`analyze` reduces that :class:`Telemetry` to an :class:`Analysis`: per body (every
   joint except the hoist, plus the baseline channel) the peak and RMS swing, the envelope
   (sliding-window peak of ``|angle|``, :func:`crane_absorber.amplitude.peak_envelope`), the
   dominant frequencies of the spectrum, the reduction of the payload swing against the
   baseline (the same crane without absorber, under the same inputs), the hoist profile, the
   swing amplitude against the cable length, and the commands received and rejected.

Results are dataclasses holding numpy arrays (for plots and CSV) with ``to_dict()`` giving the
JSON-ready summary. Plotting lives in :mod:`crane_absorber.plotting.telemetry`; this module needs numpy,
mcap and the bag layer only (rclpy's serializer is imported lazily, and only to decode the
few command and diagnostics messages; without it those are skipped with a note).

Reading speed: JointState and Float64 messages are decoded straight from the CDR bytes with
numpy, and only the chunks' message indexes of the wanted channels are used to find them, so
an hour of telemetry at the node's default rates is read in a few seconds (see
``bench/bench_analysis.py``). A file without chunk or message indexes is read through
:meth:`crane_absorber.bags.rosbag2.BagReader.messages` instead (same results, slower).
"""

from dataclasses import dataclass, field
import math
import mmap
from pathlib import Path
import struct
from typing import Dict, List, Optional
import zlib

from crane_absorber import amplitude
from crane_absorber.bags import rosbag2 as bag
import numpy as np
from crane_absorber.errors import AnalysisError, NoJointStateError  # noqa: F401 (re-exported)

__all__ = [
    'AmplitudeBin', 'Analysis', 'AnalysisError', 'BodyMetrics', 'Command', 'FrequencyPeak',
    'HoistProfile', 'JointSeries', 'NoJointStateError', 'Reduction', 'Rejection',
    'ScalarSeries', 'Spectrum', 'Telemetry', 'analyze', 'analyze_bag',
    'dominant_frequencies', 'load', 'parse_joint_state', 'spectrum', 'write_csv',
]

JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
FLOAT64_TYPE = 'std_msgs/msg/Float64'
DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'

#: Joint names of the node and the role of each.
PAYLOAD_JOINT = 'payload_swing'
ABSORBER_JOINT = 'absorber_swing'
BASELINE_JOINT = 'baseline_swing'
HOIST_JOINT = 'hoist'
JOINT_ROLES = {PAYLOAD_JOINT: 'payload', ABSORBER_JOINT: 'absorber',
               BASELINE_JOINT: 'baseline'}

#: The node's amplitude topics (relative to its namespace) and the body each belongs to.
AMPLITUDE_TOPICS = {'payload': 'payload/swing_amplitude',
                    'absorber': 'absorber/swing_amplitude',
                    'baseline': 'baseline/swing_amplitude'}

#: Command topics of the node, relative to its namespace; a trailing '/' is a prefix.
COMMAND_TOPICS = ('hoist_length', 'tuning/', 'external_force', 'suspension/acceleration')

#: Speed above which the hoist counts as moving, m/s.
HOIST_MOVING_SPEED = 1e-3
#: Cable-length span below which the amplitude is given in one bin, m.
LENGTH_SPAN_MIN = 1e-3
#: Share of the record (at least one envelope window) that the 'final' values average.
FINAL_SHARE = 0.1

_MESSAGE_OPCODE = 0x05
_CHUNK_OPCODE = 0x06
_MESSAGE_INDEX_OPCODE = 0x07
# Bytes of a message record before its data: opcode 1, length 8, channel 2, sequence 4,
# log time 8, publish time 8.
_MESSAGE_HEADER = 1 + 8 + 2 + 4 + 8 + 8


# --------------------------------------------------------------------------------------------
# Raw channels: log times and CDR bytes per topic


class _RawSeries:
    """
    The messages of one topic: ``log_time`` (int64 ns) and their CDR bytes.

    ``rows`` is a 2-D uint8 array when every message has the same length, else None and
    ``items`` holds one ``bytes`` per message.
    """

    def __init__(self, log_time, rows=None, items=None):
        self.log_time = log_time
        self.rows = rows
        self._items = items

    def __len__(self):
        return int(self.log_time.size)

    @property
    def items(self):
        if self._items is None:
            self._items = [row.tobytes() for row in self.rows]
        return self._items


def _join_raw(parts):
    """Concatenate per-chunk pieces ``(log_time, rows or None, items or None)``, sorted."""
    if not parts:
        return _RawSeries(np.zeros(0, dtype=np.int64), rows=np.zeros((0, 0), np.uint8))
    log_time = np.concatenate([p[0] for p in parts])
    widths = {p[1].shape[1] for p in parts if p[1] is not None}
    if all(p[1] is not None for p in parts) and len(widths) == 1:
        rows = np.concatenate([p[1] for p in parts]) if len(parts) > 1 else parts[0][1]
        items = None
    else:
        rows = None
        items = []
        for _, part_rows, part_items in parts:
            items.extend(part_items if part_items is not None
                         else [row.tobytes() for row in part_rows])
    if log_time.size > 1 and np.any(np.diff(log_time) < 0):
        order = np.argsort(log_time, kind='stable')
        log_time = log_time[order]
        if rows is not None:
            rows = rows[order]
        else:
            items = [items[i] for i in order]
    return _RawSeries(log_time, rows=rows, items=items)


def _u64(buffer, offset):
    return struct.unpack_from('<Q', buffer, offset)[0]


def _decompress(compression, data, size, path):
    if compression == '':
        return bytes(data)
    try:
        if compression == 'zstd':
            import zstandard
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        if compression == 'lz4':
            import lz4.frame
            return lz4.frame.decompress(data)
    except ImportError:
        raise bag.UnsupportedBagError(
            f'{path} uses {compression} chunk compression, whose Python module is not '
            f'installed') from None
    except Exception as exc:  # zstandard and lz4 raise their own error types
        raise bag.CorruptBagError(f'{path}: a {compression} chunk does not decompress: '
                                  f'{exc}') from None
    raise bag.UnsupportedBagError(f'{path}: unknown chunk compression {compression!r}')


class _IndexUnusable(Exception):
    """The file lacks the indexes the fast path needs; read it message by message."""


def _read_indexed(mcap_path, channel_topics):
    """
    Read the wanted channels through the chunk and message indexes.

    ``channel_topics`` maps channel id to topic. Returns ``{topic: _RawSeries}``.
    """
    from mcap.reader import make_reader
    with open(mcap_path, 'rb') as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception:  # the bag layer has already validated the file once
            raise _IndexUnusable() from None
        if summary is None or not summary.chunk_indexes:
            raise _IndexUnusable()
        parts = {topic: [] for topic in channel_topics.values()}
        with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as view:
            for index in sorted(summary.chunk_indexes,
                                key=lambda c: (c.message_start_time, c.chunk_start_offset)):
                wanted = [c for c in index.message_index_offsets if c in channel_topics]
                if not wanted:
                    if index.message_index_length == 0 and index.uncompressed_size > 0:
                        raise _IndexUnusable()  # no message indexes written at all
                    continue
                chunk = _chunk_records(view, index, mcap_path)
                data = np.frombuffer(chunk, dtype=np.uint8)
                for channel_id in wanted:
                    entries = _message_index(view, index.message_index_offsets[channel_id],
                                             channel_id, mcap_path)
                    if entries.shape[0]:
                        parts[channel_topics[channel_id]].append(
                            _gather(chunk, data, entries, channel_id, mcap_path))
    return {topic: _join_raw(pieces) for topic, pieces in parts.items()}


def _chunk_records(view, index, path):
    """The uncompressed records of the chunk a ChunkIndex points to, CRC checked."""
    offset = index.chunk_start_offset
    if offset + 9 > len(view) or view[offset] != _CHUNK_OPCODE:
        raise bag.CorruptBagError(f'{path}: no chunk record at byte {offset}')
    body = offset + 9
    try:
        size = _u64(view, body + 16)
        crc = struct.unpack_from('<I', view, body + 24)[0]
        name_length = struct.unpack_from('<I', view, body + 28)[0]
        compression = bytes(view[body + 32:body + 32 + name_length]).decode('ascii')
        start = body + 32 + name_length
        length = _u64(view, start)
    except (struct.error, UnicodeDecodeError):
        raise bag.CorruptBagError(f'{path}: the chunk at byte {offset} is truncated') from None
    if start + 8 + length > len(view):
        raise bag.CorruptBagError(f'{path}: the chunk at byte {offset} is truncated')
    records = _decompress(compression, view[start + 8:start + 8 + length], size, path)
    if len(records) != size:
        raise bag.CorruptBagError(f'{path}: the chunk at byte {offset} holds {len(records)} '
                                  f'bytes, its header says {size}')
    if crc and zlib.crc32(records) != crc:
        raise bag.CorruptBagError(f'{path}: the chunk at byte {offset} fails its CRC check')
    return records


def _message_index(view, offset, channel_id, path):
    """``(n, 2)`` uint64 array of (log time, offset in chunk) of one MessageIndex record."""
    try:
        if view[offset] != _MESSAGE_INDEX_OPCODE:
            raise struct.error('bad opcode')
        found, length = struct.unpack_from('<HI', view, offset + 9)
    except (IndexError, struct.error):
        raise bag.CorruptBagError(f'{path}: no message index at byte {offset}') from None
    if found != channel_id or length % 16 or offset + 15 + length > len(view):
        raise bag.CorruptBagError(f'{path}: the message index at byte {offset} is damaged')
    return np.frombuffer(view, dtype='<u8', count=length // 8, offset=offset + 15).reshape(
        -1, 2).copy()


def _gather(chunk, data, entries, channel_id, path):
    """Pull the data of the messages at ``entries[:, 1]`` out of one chunk."""
    log_time = entries[:, 0].astype(np.int64)
    starts = entries[:, 1].astype(np.int64)
    if starts.max() + _MESSAGE_HEADER > data.size or np.any(data[starts] != _MESSAGE_OPCODE):
        raise bag.CorruptBagError(f'{path}: a message index points outside its messages')
    lengths = data[starts[:, None] + np.arange(1, 9)].copy().view('<u8').ravel()
    channels = data[starts[:, None] + np.arange(9, 11)].copy().view('<u2').ravel()
    if np.any(channels != channel_id) or np.any(lengths < _MESSAGE_HEADER - 9):
        raise bag.CorruptBagError(f'{path}: a message index points at another channel')
    sizes = lengths.astype(np.int64) - (_MESSAGE_HEADER - 9)
    begin = starts + _MESSAGE_HEADER
    if np.any(begin + sizes > data.size):
        raise bag.CorruptBagError(f'{path}: a message runs past the end of its chunk')
    if np.all(sizes == sizes[0]):
        rows = data[begin[:, None] + np.arange(int(sizes[0]))]
        return log_time, rows, None
    items = [chunk[b:b + s] for b, s in zip(begin.tolist(), sizes.tolist())]
    return log_time, None, items


def _read_sequential(reader, topics):
    """Fallback: read the topics message by message through the bag layer."""
    log_times = {topic: [] for topic in topics}
    items = {topic: [] for topic in topics}
    for message in reader.messages(topics=list(topics), raw=True):
        log_times[message.topic].append(message.log_time_ns)
        items[message.topic].append(message.message)
    return {topic: _RawSeries(np.asarray(log_times[topic], dtype=np.int64), items=items[topic])
            for topic in topics}


def _read_topics(reader, topics):
    """``{topic: _RawSeries}`` for the given topics of an open bag."""
    topics = list(dict.fromkeys(topics))
    if not topics:
        return {}
    from mcap.reader import make_reader
    with open(reader.mcap_path, 'rb') as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception:
            summary = None
    channels = {}
    if summary is not None:
        channels = {cid: c.topic for cid, c in summary.channels.items() if c.topic in topics}
    try:
        if len(set(channels.values())) != len(channels):
            raise _IndexUnusable()  # one topic on several channels: let the reader merge
        return _read_indexed(reader.mcap_path, channels)
    except _IndexUnusable:
        return _read_sequential(reader, topics)


# --------------------------------------------------------------------------------------------
# CDR decoding of JointState and Float64


class _Cdr:
    """A cursor over one CDR message (XCDR1 plain, either byte order)."""

    __slots__ = ('data', 'pos', 'end')

    def __init__(self, data):
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise ValueError('not a plain CDR message (bad encapsulation header)')
        self.data = data
        self.pos = 4
        self.end = '<' if data[1] == 1 else '>'

    def align(self, size):
        self.pos += (-(self.pos - 4)) % size

    def uint32(self):
        self.align(4)
        value = struct.unpack_from(self.end + 'I', self.data, self.pos)[0]
        self.pos += 4
        return value

    def int32(self):
        self.align(4)
        value = struct.unpack_from(self.end + 'i', self.data, self.pos)[0]
        self.pos += 4
        return value

    def string(self):
        length = self.uint32()
        if length == 0:
            return ''
        text = bytes(self.data[self.pos:self.pos + length - 1]).decode('utf-8', 'replace')
        self.pos += length
        return text

    def float64s(self):
        count = self.uint32()
        if count == 0:
            return ()
        self.align(8)
        values = struct.unpack_from(f'{self.end}{count}d', self.data, self.pos)
        self.pos += 8 * count
        return values


def parse_joint_state(data):
    """
    Decode a CDR ``sensor_msgs/msg/JointState`` without ROS.

    Returns
    -------
    tuple
        ``(stamp_ns, frame_id, names, position, velocity, effort)``; the arrays as tuples of
        float (possibly empty).

    Raises
    ------
    ValueError
        The bytes are not a JointState in plain CDR.

    """
    try:
        cursor = _Cdr(data)
        sec = cursor.int32()
        nanosec = cursor.uint32()
        frame_id = cursor.string()
        names = [cursor.string() for _ in range(cursor.uint32())]
        position = cursor.float64s()
        velocity = cursor.float64s()
        effort = cursor.float64s()
    except (struct.error, IndexError) as exc:
        raise ValueError(f'truncated JointState message: {exc}') from None
    return sec * 1_000_000_000 + nanosec, frame_id, names, position, velocity, effort


def _joint_layout(row):
    """
    Byte layout of one JointState.

    Returns ``(names, arrays, end, byte order, fixed)``: ``arrays`` holds ``(field, data
    offset, count)`` of position, velocity and effort, ``fixed`` the byte ranges that
    carry the frame id, the names and the array sizes (alignment padding excluded: rmw leaves
    it uninitialised).
    """
    cursor = _Cdr(row)
    cursor.int32()
    cursor.uint32()
    fixed = []

    def string():
        start = cursor.pos + (-(cursor.pos - 4)) % 4
        text = cursor.string()
        fixed.append((start, cursor.pos))
        return text

    def count():
        value = cursor.uint32()
        fixed.append((cursor.pos - 4, cursor.pos))
        return value

    string()
    names = [string() for _ in range(count())]
    arrays = []
    for name in ('position', 'velocity', 'effort'):
        size = count()
        if size:
            cursor.align(8)
        arrays.append((name, cursor.pos, size))
        cursor.pos += 8 * size
    return names, arrays, cursor.pos, cursor.end, fixed


def _decode_joint_rows(raw):
    """
    Decode a JointState topic: (stamp ns, names, {field: (n, joints) array}) or None.

    Vectorised when every message has the byte layout of the first one (same frame id, same
    names, same array sizes), which is the case for any fixed set of joints; otherwise None.
    """
    rows = raw.rows
    if rows is None or rows.shape[0] == 0:
        return None
    first = rows[0].tobytes()
    try:
        names, arrays, end, order, fixed = _joint_layout(first)
    except (ValueError, struct.error, IndexError):
        return None
    if end > rows.shape[1] or len(set(names)) != len(names):
        return None
    columns = np.concatenate([np.arange(a, b) for a, b in fixed] + [np.arange(0, 4)])
    if not np.array_equal(rows[:, columns], np.broadcast_to(rows[0, columns],
                                                            (rows.shape[0], columns.size))):
        return None
    sec = rows[:, 4:8].copy().view(order + 'i4').ravel().astype(np.int64)
    nanosec = rows[:, 8:12].copy().view(order + 'u4').ravel().astype(np.int64)
    stamp_ns = sec * 1_000_000_000 + nanosec
    fields = {}
    for name, offset, count in arrays:
        if count == len(names):
            block = rows[:, offset:offset + 8 * count].copy()
            fields[name] = block.view(order + 'f8').astype(float)
        else:
            fields[name] = None
    return stamp_ns, names, fields


def _decode_joint_items(raw):
    """Decode JointState messages one by one: joints present in any message, NaN if absent."""
    stamp_ns = np.empty(len(raw), dtype=np.int64)
    columns = {}
    n = len(raw)
    for i, data in enumerate(raw.items):
        stamp, _, names, position, velocity, effort = parse_joint_state(data)
        stamp_ns[i] = stamp
        for field_name, values in (('position', position), ('velocity', velocity),
                                   ('effort', effort)):
            if len(values) != len(names):
                continue
            for name, value in zip(names, values):
                column = columns.get((field_name, name))
                if column is None:
                    column = columns[(field_name, name)] = np.full(n, np.nan)
                column[i] = value
        for name in names:
            if ('position', name) not in columns:
                columns[('position', name)] = np.full(n, np.nan)
    names = list(dict.fromkeys(name for (_, name) in columns))
    fields = {}
    for field_name in ('position', 'velocity', 'effort'):
        if any((field_name, name) in columns for name in names):
            fields[field_name] = np.column_stack(
                [columns.get((field_name, name), np.full(n, np.nan)) for name in names]) \
                if names else np.zeros((n, 0))
        else:
            fields[field_name] = None
    return stamp_ns, names, fields


def _decode_float64(raw):
    """Values of a std_msgs/msg/Float64 topic."""
    rows = raw.rows
    if rows is not None and rows.shape[0] and rows.shape[1] == 12 and np.all(rows[:, 0] == 0):
        little = rows[:, 1] == 1
        if np.all(little):
            return rows[:, 4:12].copy().view('<f8').ravel().astype(float)
        if not np.any(little):
            return rows[:, 4:12].copy().view('>f8').ravel().astype(float)
    values = np.empty(len(raw))
    for i, data in enumerate(raw.items):
        if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
            raise ValueError('not a plain CDR Float64 message')
        values[i] = struct.unpack_from('<d' if data[1] == 1 else '>d', data, 4)[0]
    return values


# --------------------------------------------------------------------------------------------
# Telemetry


@dataclass
class JointSeries:
    """
    One JointState topic as arrays: one entry per joint name, NaN where a sample lacks it.

    Attributes
    ----------
    topic : str
    t : numpy.ndarray
        Sample times, s since the first message of the bag.
    names : list of str
    position, velocity, effort : dict of str to numpy.ndarray
        Per joint, rad or m (position), rad/s or m/s (velocity); a field the messages leave
        empty is absent from its dict.

    """

    topic: str
    t: np.ndarray
    names: List[str]
    position: Dict[str, np.ndarray]
    velocity: Dict[str, np.ndarray]
    effort: Dict[str, np.ndarray]


@dataclass
class ScalarSeries:
    """A Float64 topic: ``t`` (s since the bag start) and ``value``."""

    topic: str
    t: np.ndarray
    value: np.ndarray


@dataclass
class Command:
    """A command message the node received (and recorded)."""

    t: float
    topic: str
    type: str
    value: object


@dataclass
class Rejection:
    """Rejections reported by the node's diagnostics between two reports."""

    t: float
    count: int
    total: int
    sources: Dict[str, int]
    last: str


@dataclass
class Telemetry:
    """What :func:`load` reads from a bag."""

    path: str
    start_time_ns: int
    duration: float
    topics: Dict[str, str]
    joints: JointSeries
    amplitudes: Dict[str, ScalarSeries]
    commands: List[Command]
    rejections: List[Rejection]
    diagnostics: Dict[str, Dict[str, str]]
    namespace: str
    time_base: str
    notes: List[str] = field(default_factory=list)


def _pick_joint_topic(topics, wanted, path):
    candidates = sorted(name for name, info in topics.items() if info.type == JOINT_STATE_TYPE)
    if wanted is not None:
        if wanted not in topics:
            raise NoJointStateError(
                f'topic {wanted!r} is not in {path}; JointState topics: {candidates}')
        if topics[wanted].type != JOINT_STATE_TYPE:
            raise NoJointStateError(
                f'topic {wanted!r} in {path} is {topics[wanted].type}, not {JOINT_STATE_TYPE}; '
                f'JointState topics: {candidates}')
        return wanted, None
    if not candidates:
        listed = ', '.join(f'{n} ({i.type})' for n, i in sorted(topics.items())) or 'none'
        raise NoJointStateError(f'{path} holds no {JOINT_STATE_TYPE} topic; topics: {listed}')
    if len(candidates) == 1:
        return candidates[0], None
    named = [c for c in candidates if c.rstrip('/').endswith('joint_states')] or candidates
    chosen = max(named, key=lambda c: (topics[c].message_count, c))
    return chosen, (f'{len(candidates)} JointState topics ({", ".join(candidates)}): '
                    f'using {chosen}; choose another with --topic')


def _namespace_of(joint_topic):
    if joint_topic.endswith('joint_states'):
        return joint_topic[:-len('joint_states')]
    return joint_topic.rsplit('/', 1)[0] + '/'


def _deserializer():
    try:
        from rclpy.serialization import deserialize_message
    except ImportError:
        return None
    return deserialize_message


def _command_value(message):
    """A JSON-friendly value of a command message."""
    if hasattr(message, 'vector'):
        vector = message.vector
        return [float(vector.x), float(vector.y), float(vector.z)]
    if hasattr(message, 'data'):
        data = message.data
        if isinstance(data, (bool, int, float, str)):
            return data
        try:
            return [float(v) for v in data]
        except (TypeError, ValueError):
            return str(data)
    return str(message)


def _seconds(log_time, start_ns):
    return (np.asarray(log_time, dtype=np.int64) - start_ns) / 1e9


def load(path, joint_topic=None, time_base='log'):
    """
    Read a bag into :class:`Telemetry`.

    Parameters
    ----------
    path : str or Path
        Bag directory (with or without ``metadata.yaml``) or ``.mcap`` file.
    joint_topic : str, optional
        The JointState topic; by default the only one, or the one named ``*joint_states``
        with the most messages (a note says so).
    time_base : {'log', 'header'}
        Time of the JointState samples: the log (receive) time, as for every other topic, or
        the message header stamps (falls back to the log time when the stamps are zero).

    Raises
    ------
    crane_absorber.bags.rosbag2.BagError
        The bag is missing, damaged, unfinished (run ``salvage``) or not a rosbag2 MCAP.
    NoJointStateError
        No JointState topic, or ``joint_topic`` is not one.
    AnalysisError
        The JointState topic holds no decodable message.

    """
    if time_base not in ('log', 'header'):
        raise AnalysisError(f"time_base must be 'log' or 'header', got {time_base!r}")
    notes = []
    with bag.open_bag(path) as reader:
        topics = reader.topics
        if reader.metadata is None:
            notes.append('the bag has no metadata.yaml (read from the MCAP summary)')
        joint_topic, note = _pick_joint_topic(topics, joint_topic, path)
        if note:
            notes.append(note)
        namespace = _namespace_of(joint_topic)
        amplitude_topics = {}
        for role, relative in AMPLITUDE_TOPICS.items():
            name = namespace + relative
            if name in topics and topics[name].type == FLOAT64_TYPE:
                amplitude_topics[role] = name
        command_topics = [
            name for name in sorted(topics)
            if name.startswith(namespace) and any(
                name[len(namespace):] == c or (c.endswith('/') and
                                               name[len(namespace):].startswith(c))
                for c in COMMAND_TOPICS)]
        diagnostics_topic = namespace + 'diagnostics'
        if diagnostics_topic not in topics or topics[diagnostics_topic].type != \
                DIAGNOSTICS_TYPE:
            diagnostics_topic = None
        wanted = [joint_topic, *amplitude_topics.values(), *command_topics]
        if diagnostics_topic:
            wanted.append(diagnostics_topic)
        raw = _read_topics(reader, wanted)
        start_ns = reader.start_time_ns
        duration = (reader.end_time_ns - start_ns) / 1e9
        type_names = {name: info.type for name, info in topics.items()}

    joints = _joint_series(joint_topic, raw[joint_topic], start_ns, time_base, notes, path)
    amplitudes = {}
    for role, name in amplitude_topics.items():
        series = raw[name]
        try:
            amplitudes[role] = ScalarSeries(name, _seconds(series.log_time, start_ns),
                                            _decode_float64(series))
        except ValueError as exc:
            notes.append(f'{name} skipped: {exc}')
    commands, rejections, diagnostics = [], [], {}
    small = [n for n in command_topics if len(raw[n])]
    if diagnostics_topic and len(raw[diagnostics_topic]):
        small.append(diagnostics_topic)
    deserialize = _deserializer() if small else None
    if small and deserialize is None:
        notes.append(f'commands and diagnostics not decoded ({", ".join(small)}): rclpy is '
                     f'not installed')
        small = []
    for name in small:
        try:
            cls = bag.message_class(type_names[name])
        except bag.MessageTypeError as exc:
            notes.append(f'{name} not decoded: {exc}')
            continue
        series = raw[name]
        times = _seconds(series.log_time, start_ns)
        messages = []
        for data in series.items:
            try:
                messages.append(deserialize(data, cls))
            except Exception as exc:  # rclpy raises bare exceptions on bad CDR
                notes.append(f'{name}: a message does not deserialise ({exc}); topic skipped')
                messages = None
                break
        if messages is None:
            continue
        if name == diagnostics_topic:
            rejections, diagnostics = _diagnostics(times, messages)
        else:
            commands.extend(Command(float(t), name, type_names[name], _command_value(m))
                            for t, m in zip(times.tolist(), messages))
    commands.sort(key=lambda c: (c.t, c.topic))
    return Telemetry(str(path), int(start_ns), float(duration), type_names, joints,
                     amplitudes, commands, rejections, diagnostics, namespace, time_base,
                     notes)


def _joint_series(topic, raw, start_ns, time_base, notes, path):
    if len(raw) == 0:
        raise AnalysisError(f'{topic} in {path} holds no message')
    decoded = _decode_joint_rows(raw)
    if decoded is None:
        try:
            decoded = _decode_joint_items(raw)
        except ValueError as exc:
            raise AnalysisError(f'{topic} in {path}: {exc}') from None
    stamp_ns, names, fields = decoded
    if not names:
        raise AnalysisError(f'{topic} in {path}: the JointState messages name no joint')
    if time_base == 'header' and np.any(stamp_ns != 0):
        t = _seconds(stamp_ns, start_ns)
    else:
        if time_base == 'header':
            notes.append(f'{topic}: header stamps are zero; using log times')
        t = _seconds(raw.log_time, start_ns)
    if t.size > 1 and np.any(np.diff(t) < 0):
        order = np.argsort(t, kind='stable')
        t = t[order]
        fields = {k: (v[order] if v is not None else None) for k, v in fields.items()}
        notes.append(f'{topic}: samples reordered by time')
    per_field = {}
    for name in ('position', 'velocity', 'effort'):
        block = fields.get(name)
        per_field[name] = ({} if block is None else
                           {joint: block[:, i] for i, joint in enumerate(names)
                            if np.any(np.isfinite(block[:, i]))})
    return JointSeries(topic, t, list(names), per_field['position'], per_field['velocity'],
                       per_field['effort'])


def _diagnostics(times, messages):
    """Rejections (from 'rejected_commands' counters) and the last values per status."""
    rejections = []
    last_values = {}
    previous_total = 0
    previous_sources = {}
    for t, message in zip(times.tolist(), messages):
        for status in message.status:
            values = {kv.key: kv.value for kv in status.values}
            last_values[status.name] = dict(values, level=str(int.from_bytes(
                status.level, 'little') if isinstance(status.level, bytes) else
                int(status.level)), message=status.message)
            if 'rejected_commands' not in values:
                continue
            try:
                total = int(values['rejected_commands'])
            except ValueError:
                continue
            sources = {}
            for key, value in values.items():
                if key.startswith('rejected.'):
                    try:
                        sources[key[len('rejected.'):]] = int(value)
                    except ValueError:
                        pass
            if total > previous_total:
                fresh = {k: v - previous_sources.get(k, 0) for k, v in sources.items()
                         if v > previous_sources.get(k, 0)}
                rejections.append(Rejection(float(t), total - previous_total, total, fresh,
                                            values.get('last_rejection', '')))
            previous_total = total
            previous_sources = sources
    return rejections, last_values


# --------------------------------------------------------------------------------------------
# Spectrum


@dataclass
class Spectrum:
    """
    Single-sided amplitude spectrum of a swing (Hann window, mean removed).

    ``amplitude`` is scaled so that a sine of amplitude ``A`` on a bin shows ``A``.
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    step: float
    resampled: bool


@dataclass
class FrequencyPeak:
    """A dominant spectral line: frequency, Hz, and amplitude, in the unit of the signal."""

    frequency: float
    amplitude: float

    @property
    def period(self):
        """Period, s."""
        return 1.0 / self.frequency if self.frequency > 0 else math.inf


def _uniform(t, x):
    """Samples on a uniform grid: (step, x, resampled)."""
    steps = np.diff(t)
    step = float(np.median(steps))
    if not step > 0:
        raise AnalysisError('the samples have no positive time step')
    if np.all(np.abs(steps - step) <= 1e-3 * step):
        return step, x, False
    n = int(math.floor((t[-1] - t[0]) / step)) + 1
    grid = t[0] + step * np.arange(n)
    return step, np.interp(grid, t, x), True


def spectrum(t, x):
    """
    Amplitude spectrum of a sampled swing.

    Irregular samples are first interpolated linearly onto a grid of the median step.

    Parameters
    ----------
    t : array_like
        Sample times, s, increasing.
    x : array_like
        Signal, e.g. swing angle, rad.

    Returns
    -------
    Spectrum
        Frequencies, Hz, from 0 to the Nyquist frequency, and amplitudes.

    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.shape != x.shape or t.size < 8:
        raise AnalysisError(f'a spectrum needs at least 8 samples, got {t.size}')
    step, xu, resampled = _uniform(t, x)
    xu = xu - np.mean(xu)
    window = np.hanning(xu.size)
    values = np.abs(np.fft.rfft(xu * window)) * (2.0 / np.sum(window))
    values[0] *= 0.5
    if xu.size % 2 == 0:
        values[-1] *= 0.5
    return Spectrum(np.fft.rfftfreq(xu.size, step), values, step, resampled)


def dominant_frequencies(spec, count=3, min_ratio=0.05):
    """
    The strongest local maxima of a spectrum, refined by Gaussian interpolation.

    Parameters
    ----------
    spec : Spectrum
    count : int
        Number of lines, at most.
    min_ratio : float
        Lines weaker than this share of the strongest are dropped (the Hann window's side
        lobes are below 0.03).

    Returns
    -------
    list of FrequencyPeak
        Strongest first.

    """
    a = spec.amplitude
    if a.size < 3:
        return []
    inner = np.arange(1, a.size - 1)
    peaks = inner[(a[inner] > a[inner - 1]) & (a[inner] >= a[inner + 1])]
    if a.size > 1 and a[-1] > a[-2]:
        peaks = np.append(peaks, a.size - 1)
    if peaks.size == 0:
        return []
    peaks = peaks[np.argsort(a[peaks])[::-1]]
    strongest = a[peaks[0]]
    if not strongest > 0:
        return []
    df = spec.frequency[1] - spec.frequency[0]
    out = []
    for i in peaks[:count]:
        if a[i] < min_ratio * strongest:
            break
        frequency, value = spec.frequency[i], a[i]
        if 0 < i < a.size - 1 and a[i - 1] > 0 and a[i + 1] > 0:
            left, centre, right = np.log(a[i - 1]), np.log(a[i]), np.log(a[i + 1])
            curvature = left - 2.0 * centre + right
            if curvature < 0:
                p = 0.5 * (left - right) / curvature
                frequency = spec.frequency[i] + p * df
                value = math.exp(centre - 0.25 * (left - right) * p)
        out.append(FrequencyPeak(float(frequency), float(value)))
    return out


# --------------------------------------------------------------------------------------------
# Metrics


@dataclass
class Reduction:
    """
    Reduction of the payload swing amplitude against the baseline (no absorber).

    ``peak``, ``mean`` and ``final`` are ``1 - payload / baseline`` of the largest, the
    time-averaged and the final (last :data:`FINAL_SHARE` of the record) amplitude; 0.6 means
    the absorber removes 60 % of the swing. ``compared`` and ``reference`` name the two
    amplitude sources.
    """

    peak: float
    mean: float
    final: float
    compared: str
    reference: str

    @property
    def peak_db(self):
        """Peak amplitude ratio, dB (negative: less swing)."""
        return _db(1.0 - self.peak)

    @property
    def mean_db(self):
        """Mean amplitude ratio, dB."""
        return _db(1.0 - self.mean)


def _db(ratio):
    return 20.0 * math.log10(ratio) if ratio > 0 else -math.inf


@dataclass
class BodyMetrics:
    """
    Swing metrics of one body.

    Angles in rad (or the joint's unit for joints of other bags). For the baseline channel
    (an amplitude topic without angle) only the amplitude fields are filled and the angle
    fields are NaN.

    Attributes
    ----------
    name : str
        Joint name, or the topic for an amplitude-only channel.
    role : {'payload', 'absorber', 'baseline', 'joint'}
    source : str
        Where the samples come from (``topic[joint]`` or a topic).
    samples : int
    duration : float
        s.
    peak, rms, mean : float
        ``max |angle|``, time-weighted RMS of the angle, mean angle.
    envelope_window : float
        Window of the envelope (sliding peak of ``|angle|``), s.
    envelope_max, envelope_mean, envelope_final : float
        Largest, time-averaged and final value of the envelope (for the baseline channel: of
        its amplitude topic).
    recorded_amplitude : dict or None
        ``{'topic', 'max', 'mean', 'final'}`` of the node's own amplitude topic of this body.
    dominant : list of FrequencyPeak
    reduction : Reduction or None
        Payload only, when a baseline channel exists.
    t, angle, envelope : numpy.ndarray
        The samples and the envelope, for plots and CSV (not in ``to_dict``).
    spectrum : Spectrum or None

    """

    name: str
    role: str
    source: str
    samples: int
    duration: float
    peak: float
    rms: float
    mean: float
    envelope_window: float
    envelope_max: float
    envelope_mean: float
    envelope_final: float
    recorded_amplitude: Optional[dict]
    dominant: List[FrequencyPeak]
    reduction: Optional[Reduction]
    t: np.ndarray = field(repr=False)
    angle: Optional[np.ndarray] = field(repr=False)
    envelope: np.ndarray = field(repr=False)
    spectrum: Optional[Spectrum] = field(repr=False)


@dataclass
class HoistProfile:
    """
    Cable length over the run (the ``hoist`` joint), m and m/s.

    ``moves`` lists the hoisting phases as ``(t_start, t_end, length_start, length_end)``
    (at most ``MAX_MOVES``; ``moves_total`` counts them all).
    """

    joint: str
    length_start: float
    length_end: float
    length_min: float
    length_max: float
    travel: float
    max_speed: float
    moving_time: float
    moves: list
    moves_total: int
    t: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    speed: np.ndarray = field(repr=False)

    MAX_MOVES = 50


@dataclass
class AmplitudeBin:
    """Mean envelope of each body (and the baseline) over a cable-length interval."""

    length_low: float
    length_high: float
    samples: int
    amplitude: Dict[str, float]


@dataclass
class Analysis:
    """Everything :func:`analyze` finds in a bag; ``to_dict()`` is the JSON summary."""

    path: str
    joint_topic: str
    duration: float
    time_base: str
    bodies: List[BodyMetrics]
    hoist: Optional[HoistProfile]
    amplitude_vs_length: List[AmplitudeBin]
    commands: List[Command]
    rejections: List[Rejection]
    diagnostics: Dict[str, Dict[str, str]]
    notes: List[str]

    def body(self, name_or_role):
        """The :class:`BodyMetrics` with this name or role (first match), or None."""
        for body in self.bodies:
            if body.name == name_or_role:
                return body
        for body in self.bodies:
            if body.role == name_or_role:
                return body
        return None

    @property
    def rejected_total(self):
        """Commands the node reported as rejected during the recording."""
        return sum(r.count for r in self.rejections)

    def command_counts(self):
        """``{topic: number of commands received}``."""
        counts = {}
        for command in self.commands:
            counts[command.topic] = counts.get(command.topic, 0) + 1
        return counts

    def to_dict(self):
        """JSON-ready summary (no sample arrays; NaN and infinities as None)."""
        bodies = []
        for b in self.bodies:
            item = {k: getattr(b, k) for k in (
                'name', 'role', 'source', 'samples', 'duration', 'peak', 'rms', 'mean',
                'envelope_window', 'envelope_max', 'envelope_mean', 'envelope_final',
                'recorded_amplitude')}
            item['dominant_frequencies'] = [
                {'frequency': p.frequency, 'period': p.period, 'amplitude': p.amplitude}
                for p in b.dominant]
            item['reduction'] = None if b.reduction is None else {
                'peak': b.reduction.peak, 'mean': b.reduction.mean,
                'final': b.reduction.final, 'peak_db': b.reduction.peak_db,
                'mean_db': b.reduction.mean_db, 'compared': b.reduction.compared,
                'reference': b.reduction.reference}
            bodies.append(item)
        hoist = None
        if self.hoist is not None:
            h = self.hoist
            hoist = {k: getattr(h, k) for k in (
                'joint', 'length_start', 'length_end', 'length_min', 'length_max', 'travel',
                'max_speed', 'moving_time', 'moves_total')}
            hoist['moves'] = [{'t_start': a, 't_end': b, 'length_start': c, 'length_end': d}
                              for a, b, c, d in h.moves]
        document = {
            'bag': self.path,
            'joint_topic': self.joint_topic,
            'duration': self.duration,
            'time_base': self.time_base,
            'units': {'angle': 'rad', 'length': 'm', 'speed': 'm/s', 'time': 's',
                      'frequency': 'Hz'},
            'bodies': bodies,
            'hoist': hoist,
            'amplitude_vs_length': [
                {'length_low': b.length_low, 'length_high': b.length_high,
                 'samples': b.samples, 'amplitude': b.amplitude}
                for b in self.amplitude_vs_length],
            'commands': {'received': self.command_counts(), 'total': len(self.commands),
                         'list': [{'t': c.t, 'topic': c.topic, 'type': c.type,
                                   'value': c.value} for c in self.commands]},
            'rejected': {'total': self.rejected_total,
                         'reports': [{'t': r.t, 'count': r.count, 'total': r.total,
                                      'sources': r.sources, 'last': r.last}
                                     for r in self.rejections]},
            'diagnostics': self.diagnostics,
            'notes': self.notes,
        }
        return _clean(document)


def _clean(value):
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _time_mean(t, x):
    """Time-weighted mean (trapezoid); the plain mean for a single sample."""
    if t.size == 1 or t[-1] <= t[0]:
        return float(np.mean(x))
    return float(np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(t)) / (t[-1] - t[0]))


def _final_mask(t, window):
    span = max(FINAL_SHARE * (t[-1] - t[0]), window)
    return t >= t[-1] - span


def _amplitude_stats(t, values, window):
    """(max, mean, final) of an amplitude series, ignoring NaN."""
    keep = np.isfinite(values)
    t, values = t[keep], values[keep]
    if values.size == 0:
        return math.nan, math.nan, math.nan
    final = _final_mask(t, window)
    return float(np.max(values)), _time_mean(t, values), _time_mean(t[final], values[final])


def _envelope_window(dominant, t, requested):
    if requested is not None:
        return float(requested)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    if dominant and dominant[0].frequency > 0:
        window = dominant[0].period
    else:
        window = duration / 4.0 if duration > 0 else step
    return float(min(max(window, 5.0 * step), max(duration, step)))


def _body(name, role, source, t, x, window, peaks, recorded):
    keep = np.isfinite(x)
    t, x = t[keep], x[keep]
    if t.size < 2:
        return None
    spec = spectrum(t, x) if t.size >= 8 else None
    dominant = dominant_frequencies(spec, peaks) if spec is not None else []
    window = _envelope_window(dominant, t, window)
    envelope = amplitude.peak_envelope(t, x, window)
    env_max, env_mean, env_final = _amplitude_stats(t, envelope, window)
    return BodyMetrics(
        name=name, role=role, source=source, samples=int(t.size),
        duration=float(t[-1] - t[0]), peak=float(np.max(np.abs(x))),
        rms=amplitude.rms(t, x) if t[-1] > t[0] else float(np.sqrt(np.mean(x * x))),
        mean=_time_mean(t, x), envelope_window=window, envelope_max=env_max,
        envelope_mean=env_mean, envelope_final=env_final, recorded_amplitude=recorded,
        dominant=dominant, reduction=None, t=t, angle=x, envelope=envelope, spectrum=spec)


def _recorded(series, window):
    if series is None or series.value.size == 0:
        return None
    peak, mean, final = _amplitude_stats(series.t, series.value, window)
    return {'topic': series.topic, 'max': peak, 'mean': mean, 'final': final}


def _reduction(payload, baseline, telemetry, window):
    """Compare like with like: the node's two amplitude topics if both exist."""
    compared_series = telemetry.amplitudes.get('payload')
    if baseline.angle is None and compared_series is not None:
        t, compared, name = compared_series.t, compared_series.value, compared_series.topic
    else:
        t, compared, name = payload.t, payload.envelope, f'envelope of {payload.source}'
    keep = np.isfinite(compared)
    t, compared = t[keep], compared[keep]
    base = np.interp(t, baseline.t, baseline.envelope, left=np.nan, right=np.nan)
    inside = np.isfinite(base) & (base > 0)
    if np.count_nonzero(inside) < 2:
        return None
    t, compared, base = t[inside], compared[inside], base[inside]
    final = _final_mask(t, window)

    def ratio(a, b):
        return 1.0 - a / b if b > 0 else math.nan

    reference = baseline.source if baseline.angle is None else \
        f'envelope of {baseline.source}'
    return Reduction(
        peak=ratio(float(np.max(compared)), float(np.max(base))),
        mean=ratio(_time_mean(t, compared), _time_mean(t, base)),
        final=ratio(_time_mean(t[final], compared[final]), _time_mean(t[final], base[final])),
        compared=name, reference=reference)


def _hoist_profile(joint, t, length, velocity):
    keep = np.isfinite(length)
    t, length = t[keep], length[keep]
    if t.size == 0:
        return None
    if velocity is not None and np.any(np.isfinite(velocity[keep])) and np.any(
            velocity[keep] != 0):
        speed = np.nan_to_num(velocity[keep])
    elif t.size > 1:
        speed = np.gradient(length, t)
    else:
        speed = np.zeros(1)
    moving = np.abs(speed) > HOIST_MOVING_SPEED
    dt = np.diff(t) if t.size > 1 else np.zeros(0)
    moving_time = float(np.sum(dt[moving[:-1]])) if t.size > 1 else 0.0
    moves = []
    if np.any(moving):
        edges = np.diff(np.concatenate(([0], moving.astype(np.int8), [0])))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        for a, b in zip(starts.tolist(), ends.tolist()):
            moves.append((float(t[a]), float(t[b]), float(length[a]), float(length[b])))
    return HoistProfile(
        joint=joint, length_start=float(length[0]), length_end=float(length[-1]),
        length_min=float(np.min(length)), length_max=float(np.max(length)),
        travel=float(np.sum(np.abs(np.diff(length)))), max_speed=float(np.max(np.abs(speed))),
        moving_time=moving_time, moves=moves[:HoistProfile.MAX_MOVES],
        moves_total=len(moves), t=t, length=length, speed=speed)


def _amplitude_vs_length(hoist, bodies, bins):
    if hoist is None or hoist.t.size == 0:
        return []
    low, high = hoist.length_min, hoist.length_max
    if high - low < LENGTH_SPAN_MIN:
        edges = np.array([low, high])
    else:
        edges = np.linspace(low, high, bins + 1)
    out = []
    sampled = {}
    for body in bodies:
        sampled[body.name] = np.interp(hoist.t, body.t, body.envelope, left=np.nan,
                                       right=np.nan)
    index = np.clip(np.searchsorted(edges, hoist.length, side='right') - 1, 0,
                    edges.size - 2)
    for k in range(edges.size - 1):
        inside = index == k
        count = int(np.count_nonzero(inside))
        if count == 0:
            continue
        values = {}
        for name, envelope in sampled.items():
            chosen = envelope[inside]
            chosen = chosen[np.isfinite(chosen)]
            values[name] = float(np.mean(chosen)) if chosen.size else math.nan
        out.append(AmplitudeBin(float(edges[k]), float(edges[k + 1]), count, values))
    return out


def analyze(telemetry, window=None, peaks=3, length_bins=20, hoist_joint=HOIST_JOINT):
    """
    Swing metrics of every body of a :class:`Telemetry`.

    Parameters
    ----------
    telemetry : Telemetry
    window : float, optional
        Envelope window, s; by default the period of a body's strongest spectral line (at
        least 5 samples, at most the record).
    peaks : int
        Dominant frequencies reported per body.
    length_bins : int
        Cable-length intervals of the amplitude-against-length table.
    hoist_joint : str
        Name of the joint whose position is the cable length, m.

    Returns
    -------
    Analysis

    Raises
    ------
    AnalysisError
        Bad options, or fewer than two samples of every joint.

    """
    if window is not None and not (math.isfinite(window) and window > 0):
        raise AnalysisError(f'window must be a finite number > 0 s, got {window!r}')
    if not (isinstance(peaks, int) and 0 <= peaks <= 50):
        raise AnalysisError(f'peaks must be an integer in [0, 50], got {peaks!r}')
    if not (isinstance(length_bins, int) and 1 <= length_bins <= 10000):
        raise AnalysisError(f'length_bins must be an integer in [1, 10000], got '
                            f'{length_bins!r}')
    joints = telemetry.joints
    bodies = []
    for name in joints.names:
        if name == hoist_joint or name not in joints.position:
            continue
        role = JOINT_ROLES.get(name, 'joint')
        recorded = _recorded(telemetry.amplitudes.get(role), window or 0.0)
        body = _body(name, role, f'{joints.topic}[{name}]', joints.t, joints.position[name],
                     window, peaks, recorded)
        if body is not None:
            bodies.append(body)
    baseline = next((b for b in bodies if b.role == 'baseline'), None)
    series = telemetry.amplitudes.get('baseline')
    if baseline is None and series is not None and series.value.size:
        keep = np.isfinite(series.value)
        t, value = series.t[keep], series.value[keep]
        if t.size:
            stats = _amplitude_stats(t, value, window or 0.0)
            baseline = BodyMetrics(
                name=series.topic, role='baseline', source=series.topic, samples=int(t.size),
                duration=float(t[-1] - t[0]), peak=math.nan, rms=math.nan, mean=math.nan,
                envelope_window=math.nan, envelope_max=stats[0], envelope_mean=stats[1],
                envelope_final=stats[2], recorded_amplitude=_recorded(series, 0.0),
                dominant=[], reduction=None, t=t, angle=None, envelope=value, spectrum=None)
            bodies.append(baseline)
    if not bodies:
        raise AnalysisError(f'{joints.topic}: no joint besides {hoist_joint!r} has two '
                            f'finite samples')
    notes = list(telemetry.notes)
    for name, values in telemetry.diagnostics.items():
        if name.endswith('recording') and values.get('dropped', '0') not in ('', '0'):
            notes.append(f'the recorder reported {values["dropped"]} dropped message(s) '
                         f'({name}): the record has gaps')
    for body in bodies:
        if body.spectrum is not None and body.dominant and \
                body.duration * body.dominant[0].frequency < 2.0:
            resolution = body.spectrum.frequency[1] - body.spectrum.frequency[0]
            notes.append(f'{body.name}: the record holds fewer than two periods of its '
                         f'strongest line; its frequencies are coarse (resolution '
                         f'{resolution:.3g} Hz)')
    payload = next((b for b in bodies if b.role == 'payload'), None)
    if payload is not None and baseline is not None:
        payload.reduction = _reduction(payload, baseline, telemetry, payload.envelope_window)
    hoist = None
    if hoist_joint in joints.position:
        hoist = _hoist_profile(hoist_joint, joints.t, joints.position[hoist_joint],
                               joints.velocity.get(hoist_joint))
    return Analysis(
        path=telemetry.path, joint_topic=joints.topic, duration=telemetry.duration,
        time_base=telemetry.time_base, bodies=bodies, hoist=hoist,
        amplitude_vs_length=_amplitude_vs_length(hoist, bodies, length_bins),
        commands=list(telemetry.commands), rejections=list(telemetry.rejections),
        diagnostics=dict(telemetry.diagnostics), notes=notes)


def analyze_bag(path, joint_topic=None, time_base='log', **options):
    """:func:`load` then :func:`analyze`; ``options`` go to :func:`analyze`."""
    return analyze(load(path, joint_topic=joint_topic, time_base=time_base), **options)


# --------------------------------------------------------------------------------------------
# CSV export

CSV_FILES = ('summary.csv', 'timeseries.csv', 'spectrum.csv', 'amplitude_vs_length.csv',
             'commands.csv')


def _csv_number(value):
    if value is None:
        return ''
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ''
    return str(value)


def _csv_text(value):
    text = str(value)
    if any(c in text for c in ',"\n'):
        text = '"' + text.replace('"', '""') + '"'
    return text


def _write_table(path, header, columns):
    """Write equally long numeric columns with a header line."""
    matrix = np.column_stack(columns) if columns else np.zeros((0, 0))
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(','.join(header) + '\n')
        if matrix.size:
            np.savetxt(stream, matrix, delimiter=',', fmt='%.10g')
    return path


def write_csv(result, directory):
    """
    Write the analysis as CSV files (see :data:`CSV_FILES`) into ``directory``.

    ``summary.csv``: one row per body; ``timeseries.csv``: time, every angle, envelope and
    amplitude channel and the cable length on the JointState time axis (NaN empty);
    ``spectrum.csv``: frequency and each body's amplitude; ``amplitude_vs_length.csv``;
    ``commands.csv``: received commands and rejection reports. Returns the paths.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    fields = ('name', 'role', 'source', 'samples', 'duration', 'peak', 'rms', 'mean',
              'envelope_window', 'envelope_max', 'envelope_mean', 'envelope_final')
    header = list(fields) + ['recorded_max', 'recorded_mean', 'recorded_final',
                             'frequency_1', 'amplitude_1', 'frequency_2', 'amplitude_2',
                             'frequency_3', 'amplitude_3', 'reduction_peak',
                             'reduction_mean', 'reduction_final']
    with open(directory / 'summary.csv', 'w', encoding='utf-8') as stream:
        stream.write(','.join(header) + '\n')
        for b in result.bodies:
            cells = [_csv_text(getattr(b, f)) if isinstance(getattr(b, f), str)
                     else _csv_number(getattr(b, f)) for f in fields]
            recorded = b.recorded_amplitude or {}
            cells += [_csv_number(recorded.get(k)) for k in ('max', 'mean', 'final')]
            for k in range(3):
                line = b.dominant[k] if k < len(b.dominant) else None
                cells += [_csv_number(line.frequency if line else None),
                          _csv_number(line.amplitude if line else None)]
            r = b.reduction
            cells += [_csv_number(r.peak if r else None), _csv_number(r.mean if r else None),
                      _csv_number(r.final if r else None)]
            stream.write(','.join(cells) + '\n')
    paths.append(directory / 'summary.csv')

    angle_bodies = [b for b in result.bodies if b.angle is not None]
    reference = max(angle_bodies, key=lambda b: b.t.size) if angle_bodies else None
    if reference is not None:
        t = reference.t
        header, columns = ['t'], [t]
        for b in result.bodies:
            if b.angle is not None:
                header.append(f'{b.name}_angle')
                columns.append(np.interp(t, b.t, b.angle, left=np.nan, right=np.nan))
            header.append(f'{b.name}_envelope' if b.angle is not None else f'{b.name}')
            columns.append(np.interp(t, b.t, b.envelope, left=np.nan, right=np.nan))
        if result.hoist is not None:
            header += ['cable_length', 'hoist_speed']
            columns += [np.interp(t, result.hoist.t, result.hoist.length, left=np.nan,
                                  right=np.nan),
                        np.interp(t, result.hoist.t, result.hoist.speed, left=np.nan,
                                  right=np.nan)]
    else:
        header, columns = ['t'], []
    paths.append(_write_table(directory / 'timeseries.csv', header, columns))

    spectra = [b for b in result.bodies if b.spectrum is not None]
    header, columns = ['frequency'], []
    if spectra:
        finest = max(spectra, key=lambda b: b.spectrum.frequency.size)
        frequency = finest.spectrum.frequency
        columns = [frequency]
        for b in spectra:
            header.append(f'{b.name}_amplitude')
            columns.append(np.interp(frequency, b.spectrum.frequency, b.spectrum.amplitude,
                                     left=np.nan, right=np.nan))
    paths.append(_write_table(directory / 'spectrum.csv', header, columns))

    names = [b.name for b in result.bodies]
    with open(directory / 'amplitude_vs_length.csv', 'w', encoding='utf-8') as stream:
        stream.write(','.join(['length_low', 'length_high', 'samples'] +
                              [_csv_text(n) for n in names]) + '\n')
        for item in result.amplitude_vs_length:
            stream.write(','.join([_csv_number(item.length_low), _csv_number(item.length_high),
                                   str(item.samples)] +
                                  [_csv_number(item.amplitude.get(n)) for n in names]) + '\n')
    paths.append(directory / 'amplitude_vs_length.csv')

    with open(directory / 'commands.csv', 'w', encoding='utf-8') as stream:
        stream.write('t,kind,topic,value\n')
        rows = [(c.t, 'received', c.topic, c.value) for c in result.commands]
        rows += [(r.t, 'rejected', ';'.join(f'{k}={v}' for k, v in sorted(r.sources.items())),
                  f'{r.count} rejected; last: {r.last}') for r in result.rejections]
        for t, kind, topic, value in sorted(rows, key=lambda row: row[0]):
            if isinstance(value, list):
                value = ' '.join(repr(float(v)) for v in value)
            stream.write(f'{_csv_number(float(t))},{kind},{_csv_text(topic)},'
                         f'{_csv_text(value)}\n')
    paths.append(directory / 'commands.csv')
    return paths
