"""
CDR decoding of ``sensor_msgs/msg/JointState`` and ``std_msgs/msg/Float64`` without ROS.

The vector of ``geometry_msgs/msg/Vector3Stamped`` is read by :func:`decode_vector3_stamped`.

Plain CDR (XCDR1, either byte order) as rmw writes it.  :func:`decode_joint_rows` decodes a
whole topic read by :mod:`crane_absorber.bags.fast_reader` in one vectorised numpy step when
every message has the same byte layout (a fixed set of joints); :func:`decode_joint_items`
decodes message by message otherwise.  Part of the fast telemetry reading; the results are
those of ``rclpy.serialization.deserialize_message`` (checked in the tests).
"""

import struct

from crane_absorber.errors import CdrError
import numpy as np


class _Cdr:
    """A cursor over one CDR message (XCDR1 plain, either byte order)."""

    __slots__ = ('data', 'pos', 'end')

    def __init__(self, data):
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise CdrError('not a plain CDR message (bad encapsulation header)')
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
    crane_absorber.errors.CdrError
        The bytes are not a JointState in plain CDR (a ``ValueError`` too).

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
        raise CdrError(f'truncated JointState message: {exc}') from None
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


def decode_joint_rows(raw):
    """
    Decode a JointState topic at once: (stamp ns, names, {field: (n, joints) array}) or None.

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


def decode_joint_items(raw):
    """
    Decode JointState messages one by one: (stamp ns, names, {field: (n, joints) array}).

    Every joint named in any message gets a column, NaN in the messages that lack it.
    """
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


def decode_float64(raw):
    """Return the values of a std_msgs/msg/Float64 topic (a ``RawSeries``) as an array."""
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
            raise CdrError('not a plain CDR Float64 message')
        values[i] = struct.unpack_from('<d' if data[1] == 1 else '>d', data, 4)[0]
    return values


def decode_vector3_stamped(raw):
    """
    Return the vectors of a geometry_msgs/msg/Vector3Stamped topic as an ``(n, 3)`` array.

    The header (stamp and frame id) is skipped; the vector follows it, 8-byte aligned.
    """
    values = np.empty((len(raw), 3))
    for i, data in enumerate(raw.items):
        cursor = _Cdr(data)
        try:
            cursor.int32()
            cursor.uint32()
            cursor.string()
            cursor.align(8)
            values[i] = struct.unpack_from(cursor.end + '3d', data, cursor.pos)
        except struct.error:
            raise CdrError('not a plain CDR Vector3Stamped message (too short)') from None
    return values
