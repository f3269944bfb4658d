"""
What the node does with commands between two ticks: keep the latest, limit the warnings.

No rclpy in here. :class:`Mailbox` holds the latest command of each topic until the next tick
applies it (the last one wins); :class:`RejectionLog` decides which rejection warnings are
logged (at most one per source per period, the others counted).

Oversized commands: no valid command is longer than :data:`MAX_BYTES` of its type in CDR
(a string field holds at most :data:`~crane_absorber.live.settings.MAX_STRING_LENGTH`
characters, at most 4 UTF-8 bytes each). A longer one is rejected by its length, before it is
deserialised (:mod:`crane_absorber.ros.inbox` takes those topics as bytes), and recorded as a
valid message of its type with the long string cut to :data:`KEEP_BYTES` bytes after
:func:`truncated`'s marker, which states the string's true size (:data:`TRUNCATED`). The marker
comes first so that every display that cuts the text (``analyze`` echoes 80 characters of a
command, its JSON 1,000) still shows it.
"""

import math
import re
import struct
import time

from crane_absorber.errors import CdrError
from crane_absorber.live.settings import MAX_STRING_LENGTH

REJECTION_LOG_PERIOD = 1.0
"""Least time between two rejection warnings of one source (topic, service, parameter), s."""


class Mailbox:
    """
    The latest command of each topic, in the order the latest ones arrived.

    A flood costs one dictionary store per message; :meth:`take` hands out at most one
    command per topic. :attr:`coalesced` counts the commands that a later one replaced.
    """

    def __init__(self):
        """Start empty."""
        self._commands = {}
        self.coalesced = 0

    def __bool__(self):
        """Return True while a command waits."""
        return bool(self._commands)

    def put(self, topic, name, value):
        """Keep ``(name, value)`` as the command of ``topic``, replacing a waiting one."""
        commands = self._commands
        if commands.pop(topic, None) is not None:
            self.coalesced += 1
        commands[topic] = (name, value)       # re-inserted: the latest ones keep their order

    def take(self):
        """Remove and return the waiting commands as ``[(topic, name, value), ...]``."""
        commands, self._commands = self._commands, {}
        return [(topic, name, value) for topic, (name, value) in commands.items()]


class RejectionLog:
    """
    At most one warning per source per ``period`` seconds, whatever the rejected value.

    Parameters
    ----------
    period : float
        Least time between two warnings of one source, s.
    clock : callable
        Monotonic clock, s.

    """

    def __init__(self, period=REJECTION_LOG_PERIOD, clock=time.monotonic):
        """Start with no source warned."""
        self.period = period
        self.clock = clock
        self._warned = {}

    def admit(self, source):
        """
        Return None if a warning of ``source`` is not due, else the count it left out.

        The count is of the rejections of ``source`` suppressed since its last warning.
        """
        now = self.clock()
        last, suppressed = self._warned.get(source, (-math.inf, 0))
        if now - last < self.period:
            self._warned[source] = (last, suppressed + 1)
            return None
        if len(self._warned) > 1000:
            self._warned.clear()
        self._warned[source] = (now, 0)
        return suppressed


KEEP_BYTES = MAX_STRING_LENGTH
"""Bytes of an oversized string kept in the recording (before the marker)."""

TRUNCATED = re.compile(r'^\[truncated by crane_absorber: (\d+) bytes\] ')
"""The marker that starts a recorded string that was cut; group 1 is its true size, bytes."""

_STRING_FIELD = 4 + 4 * MAX_STRING_LENGTH + 1       # length, at most 4 bytes a character, NUL

MAX_BYTES = {
    'std_msgs/msg/String': 4 + _STRING_FIELD,
    'geometry_msgs/msg/Vector3Stamped': 4 + 8 + _STRING_FIELD + 7 + 3 * 8,
}
"""Most CDR bytes of a valid command, by type (the types with a string field)."""


def truncated(prefix, size):
    """
    Return the recorded text of a string of ``size`` bytes cut to ``prefix``: marker + prefix.

    ``prefix`` is cut to :data:`KEEP_BYTES` bytes (on a character boundary).
    """
    kept = prefix.encode('utf-8')[:KEEP_BYTES].decode('utf-8', 'ignore')
    return f'[truncated by crane_absorber: {size} bytes] {kept}'


def truncated_size(text):
    """Return the true size in bytes that a recorded string's marker states, or None."""
    found = TRUNCATED.match(text) if isinstance(text, str) else None
    return int(found.group(1)) if found else None


def _string_at(data, pos, order):
    """Return (size in bytes, the first :data:`KEEP_BYTES` of it as text, end) at ``pos``."""
    pos += (-(pos - 4)) % 4
    if pos + 4 > len(data):
        raise CdrError('the message ends before a string')
    (length,) = struct.unpack_from(order + 'I', data, pos)
    size = max(length - 1, 0)                        # without the NUL
    start = pos + 4
    if start + size > len(data):
        raise CdrError('a string runs beyond the end of the message')
    text = bytes(data[start:start + min(size, KEEP_BYTES)]).decode('utf-8', 'ignore')
    return size, text, start + length


def _order(data):
    if len(data) < 8 or data[0] != 0 or data[1] not in (0, 1):
        raise CdrError('not a plain CDR message (bad encapsulation header)')
    return '<' if data[1] == 1 else '>'


def string_parts(data):
    """
    Return ``(size, prefix)`` of the CDR bytes of a ``std_msgs/msg/String``, without decoding it.

    ``size``: the string's bytes; ``prefix``: its first :data:`KEEP_BYTES` bytes as text.
    Raises :class:`~crane_absorber.errors.CdrError` (a ValueError) for bytes that are not
    such a message.
    """
    size, prefix, _ = _string_at(data, 4, _order(data))
    return size, prefix


def stamped_vector_parts(data):
    """
    Return ``(sec, nanosec, size, prefix, (x, y, z))`` of a ``Vector3Stamped``'s CDR bytes.

    ``size`` and ``prefix`` are the frame id's (as :func:`string_parts`); the frame id is not
    decoded beyond its prefix. Raises :class:`~crane_absorber.errors.CdrError` for bytes that
    are not such a message.
    """
    order = _order(data)
    if len(data) < 16:
        raise CdrError('the message ends before its header')
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    size, prefix, pos = _string_at(data, 12, order)
    pos += (-(pos - 4)) % 8
    if pos + 24 > len(data):
        raise CdrError('the vector runs beyond the end of the message')
    return sec, nanosec, size, prefix, struct.unpack_from(order + 'ddd', data, pos)
