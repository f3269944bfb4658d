"""
CDR bytes of the node's fixed-size messages, packed from a template.

Building an rclpy message and publishing it converts every field to C and serialises it again
each time; the joint states (every tick), the positions, the amplitudes and the markers have
the same layout from one message to the next (the same names, frame id and number of values),
only their numbers change. A :class:`Template` is the CDR bytes of one such message
(little-endian plain CDR, what rmw_fastrtps writes for these types), cut into constant pieces
and numbers: :meth:`Template.pack` packs new numbers in one ``struct`` call. The node publishes
the bytes as they are (``publish_raw``: ``rcl_publish_serialized_message``) and hands them to
the recorder, which stores CDR bytes as given. Subscribers and bags get the bytes rclpy's
serialiser writes for the message, except the alignment padding: zeros here, whatever the
serialiser's buffer held there (it does not clear it). The tests compare the two byte for
byte outside the padding.

:class:`Writer` writes a message from its type description (the templates are made from
messages whose numbers to fill are set to their :func:`sentinel`). What cannot be written
or cut into a template raises :class:`~crane_absorber.errors.CdrError` (a ``ValueError``).
"""

import struct

from crane_absorber.errors import CdrError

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
    raise CdrError(f'no sentinel of struct code {code!r}')


_BASIC = {'boolean': ('?', 1), 'octet': ('B', 1), 'byte': ('B', 1), 'uint8': ('B', 1),
          'int8': ('b', 1), 'int16': ('h', 2), 'uint16': ('H', 2), 'int32': ('i', 4),
          'uint32': ('I', 4), 'int64': ('q', 8), 'uint64': ('Q', 8), 'float': ('f', 4),
          'double': ('d', 8)}
"""struct code and alignment of the basic IDL types (``char`` and ``wstring``: not here)."""


class Writer:
    """
    Little-endian plain CDR of rclpy messages, the padding zeros.

    :meth:`message` writes a message field by field from its type description
    (``get_fields_and_field_types``); :attr:`padding` marks the padding bytes.
    """

    def __init__(self):
        """Start after the encapsulation header (alignment counts from there)."""
        self.body = bytearray()
        self.padding = []

    def _put(self, code, size, value):
        pad = -len(self.body) % size
        self.padding.extend(range(len(self.body), len(self.body) + pad))
        self.body += bytes(pad) + struct.pack('<' + code, value)

    def string(self, text):
        """Write a string: its length with the NUL, its UTF-8 bytes, the NUL."""
        data = text.encode()
        self._put('I', 4, len(data) + 1)
        self.body += data + b'\x00'

    def value(self, kind, value):
        """Write ``value`` of the IDL type ``kind`` (as rclpy names it)."""
        if kind in _BASIC:
            self._put(*_BASIC[kind], value)
        elif kind == 'string' or kind.startswith('string<'):
            self.string(value)
        elif kind.startswith('sequence<'):
            inner = kind[len('sequence<'):-1].split(',')[0].strip()
            self._put('I', 4, len(value))
            for item in value:
                self.value(inner, item)
        elif kind.endswith(']'):
            inner = kind[:kind.index('[')]
            for item in value:
                self.value(inner, item)
        elif '/' in kind:
            self.message(value)
        else:
            raise CdrError(f'no CDR writer for the IDL type {kind!r}')

    def message(self, msg):
        """Write an rclpy message, field by field; return self."""
        for name, kind in msg.get_fields_and_field_types().items():
            self.value(kind, getattr(msg, name))
        return self

    def data(self):
        """Return the message's CDR bytes (with the encapsulation header)."""
        return ENCAPSULATION + bytes(self.body)

    def padding_mask(self):
        """Return the offsets of the padding bytes in :meth:`data`."""
        return [len(ENCAPSULATION) + i for i in self.padding]


def encode(msg):
    """Return the :class:`Writer` that wrote ``msg``."""
    return Writer().message(msg)


class Template:
    """
    The CDR bytes of one message type with fixed lengths, its numbers left to fill.

    Parameters
    ----------
    blob : bytes, Writer or rclpy message
        The message (or its CDR bytes), each number to fill set to its sentinel
        (:func:`sentinel`), the others as they will stay.
    codes : str
        The struct codes of the numbers to fill, in the order of the bytes.

    Notes
    -----
    :meth:`pack` takes the numbers in that order and returns the bytes. Raises CdrError
    when a sentinel is not found exactly once, in order.

    """

    def __init__(self, blob, codes):
        """Cut ``blob`` at the sentinels."""
        if not isinstance(blob, (bytes, Writer)):
            blob = encode(blob)
        if isinstance(blob, Writer):
            blob = blob.data()
        fmt, args, constants = ['<'], [], {}
        at = 0
        for index, code in enumerate(codes):
            packed = struct.pack('<' + code, sentinel(code, index))
            where = blob.find(packed, at)
            if where < 0 or blob.find(packed) != where or blob.find(packed, where + 1) >= 0:
                raise CdrError(f'number {index} ({code}) not found once in the bytes')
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
