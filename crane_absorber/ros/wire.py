"""
CDR bytes of the node's fixed-size messages, packed from a template, and their publication.

Building an rclpy message and publishing it converts every field to C and serialises it again
each time; the joint states (every tick), the positions and the amplitudes have the same layout
from one message to the next (the same names, frame id and number of values), only their
numbers change. A :class:`Template` is the CDR bytes of one such message (little-endian plain
CDR, what rmw_fastrtps writes for these types), cut into constant pieces and numbers:
:meth:`Template.pack` packs new numbers in one ``struct`` call, and the bytes are published as
they are (``rcl_publish_serialized_message``) and handed to the recorder, which stores CDR
bytes as given. Subscribers and bags get the bytes rclpy's serialiser writes for the message,
except the alignment padding: zeros here, whatever the serialiser's buffer held there (it does
not clear it). The tests compare the two byte for byte outside the padding.

The encoders below write the four layouts the node publishes this way (a Header's stamp and
frame id, strings, sequences of strings and of doubles, doubles), each number to fill set to
its :func:`sentinel`.
"""

import struct

ENCAPSULATION = b'\x00\x01\x00\x00'
"""The CDR encapsulation header: plain CDR, little-endian."""

_SENTINEL_TAIL = bytes((0x00, 0x5a, 0xc3, 0x7e, 0x21, 0x3b, 0x40))
"""Bytes 1-7 of a sentinel double: a NUL (no string holds it) and a normal, finite value."""


def sentinel(code, index):
    """Return the ``index``-th sentinel number of struct ``code`` ('d', 'i' or 'I')."""
    if code == 'd':
        return struct.unpack('<d', bytes((0x11 + index,)) + _SENTINEL_TAIL)[0]
    if code in ('i', 'I'):
        return struct.unpack('<' + code, bytes((0x11 + index, 0x00, 0x5a, 0x23)))[0]
    raise ValueError(f'no sentinel of struct code {code!r}')


class Writer:
    """Little-endian CDR, the padding zeros; :attr:`padding` marks the padding bytes."""

    def __init__(self):
        """Start after the encapsulation header (alignment counts from there)."""
        self.body = bytearray()
        self.padding = []

    def _put(self, code, size, value):
        pad = -len(self.body) % size
        self.padding.extend(range(len(self.body), len(self.body) + pad))
        self.body += bytes(pad) + struct.pack('<' + code, value)

    def int32(self, value):
        """Write an int32."""
        self._put('i', 4, value)

    def uint32(self, value):
        """Write a uint32."""
        self._put('I', 4, value)

    def float64(self, value):
        """Write a float64."""
        self._put('d', 8, value)

    def string(self, text):
        """Write a string: its length with the NUL, its UTF-8 bytes, the NUL."""
        data = text.encode()
        self.uint32(len(data) + 1)
        self.body += data + b'\x00'

    def header(self, sec, nanosec, frame_id):
        """Write a std_msgs/Header."""
        self.int32(sec)
        self.uint32(nanosec)
        self.string(frame_id)

    def strings(self, texts):
        """Write a sequence of strings."""
        self.uint32(len(texts))
        for text in texts:
            self.string(text)

    def float64s(self, values):
        """Write a sequence of float64."""
        self.uint32(len(values))
        for value in values:
            self.float64(value)

    def data(self):
        """Return the message's CDR bytes (with the encapsulation header)."""
        return ENCAPSULATION + bytes(self.body)

    def padding_mask(self):
        """Return the offsets of the padding bytes in :meth:`data`."""
        return [len(ENCAPSULATION) + i for i in self.padding]


def _stamp(writer, frame_id):
    writer.header(sentinel('i', 0), sentinel('I', 1), frame_id)


def joint_state(names, effort, frame_id=''):
    """Return the Writer of a JointState, its positions then velocities to fill."""
    writer = Writer()
    _stamp(writer, frame_id)
    writer.strings(names)
    n = len(names)
    writer.float64s([sentinel('d', 2 + i) for i in range(n)])
    writer.float64s([sentinel('d', 2 + n + i) for i in range(n)])
    writer.float64s(effort)
    return writer


def stamped_vector(frame_id, count, z=0.0):
    """Return the Writer of a PointStamped or Vector3Stamped, x, y (and z: ``count`` 3) to fill."""
    writer = Writer()
    _stamp(writer, frame_id)
    for i in range(3):
        writer.float64(sentinel('d', 2 + i) if i < count else z)
    return writer


def float64():
    """Return the Writer of a std_msgs/Float64, its data to fill."""
    writer = Writer()
    writer.float64(sentinel('d', 0))
    return writer


class Template:
    """
    The CDR bytes of one message type with fixed lengths, its numbers left to fill.

    Parameters
    ----------
    blob : bytes
        The message's CDR bytes, each number to fill set to its sentinel (:func:`sentinel`),
        the others as they will stay.
    codes : str
        The struct codes of the numbers to fill, in the order of the bytes.

    Notes
    -----
    :meth:`pack` takes the numbers in that order and returns the bytes. Raises ValueError
    when a sentinel is not found exactly once, in order.

    """

    def __init__(self, blob, codes):
        """Cut ``blob`` at the sentinels."""
        if isinstance(blob, Writer):
            blob = blob.data()
        fmt, args, constants = ['<'], [], {}
        at = 0
        for index, code in enumerate(codes):
            packed = struct.pack('<' + code, sentinel(code, index))
            where = blob.find(packed, at)
            if where < 0 or blob.find(packed) != where or blob.find(packed, where + 1) >= 0:
                raise ValueError(f'number {index} ({code}) not found once in the bytes')
            if where > at:
                name = f'c{len(constants)}'
                constants[name] = blob[at:where]
                fmt.append(f'{where - at}s')
                args.append(name)
            fmt.append(code)
            args.append(f'n{index}')
            at = where + len(packed)
        if at < len(blob):
            name = f'c{len(constants)}'
            constants[name] = blob[at:]
            fmt.append(f'{len(blob) - at}s')
            args.append(name)
        self.size = len(blob)
        self.struct = struct.Struct(''.join(fmt))
        numbers = ', '.join(f'n{i}' for i in range(len(codes)))
        scope = dict(constants, _pack=self.struct.pack)
        # One call per message: the constants bound, the numbers passed through.
        self.pack = eval(f'lambda {numbers}: _pack({", ".join(args)})', scope)


def publish(publisher, data):
    """Publish the CDR bytes ``data`` on an rclpy ``publisher``."""
    handle = publisher.handle
    with handle:
        handle.publish_raw(data)
