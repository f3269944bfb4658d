"""
What the node does with commands between two ticks: keep the latest, limit the warnings.

No rclpy in here. :class:`Mailbox` holds the latest command of each topic until the next tick
applies it (the last one wins); :class:`RejectionLog` decides which rejection warnings are
logged (at most one per source per period, the others counted).
"""

import math
import time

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
