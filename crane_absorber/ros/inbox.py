"""
Command subscriptions that the timer reads, instead of callbacks the executor runs.

A flood of commands (10 000 ``hoist_length`` messages as fast as a publisher can send them)
made the executor run one Python callback per message between two ticks, and the ticks came
late (p99 period error 4-25 ms). An :class:`Inbox` subscription is an rcl subscription of the
node (the ROS graph shows it under the node, with its QoS) that no executor waits on: the
middleware keeps the last ``depth`` messages of each topic in its history, older ones are
replaced there without costing the node anything, and the tick takes what is waiting, at most
:data:`TAKE_LIMIT` messages per topic, before it steps the crane. A command therefore takes
effect at the next tick, the latest one winning (as it did with the callbacks, through the
:class:`~crane_absorber.ros.commands.Mailbox`), and the loop's work per tick is bounded
whatever arrives.

Arrival flags: asking each topic's history for a message every tick costs an rcl take per
topic, nearly always for nothing. Where it can, the inbox has the middleware mark a byte per
subscription when a message arrives (rcl's on-new-message callback, a compiled C function of
:mod:`crane_absorber.ros.arrival`: no Python and no GIL per message, so a flood costs no more
than before), and the tick takes only from the topics marked. The mark is cleared before the
take, so a message that arrives during the take marks it again; a topic that still had
messages at :data:`TAKE_LIMIT` stays marked. A message waiting when the callback is set
(published before, even by a publisher gone since) marks it at once. Without numba, or with
an rmw that has no such callback, every topic is polled every tick as before; that fallback is
no secret (:attr:`Inbox.fallback`: the node logs it once and its diagnostics warn).

Oversized messages: a subscription made with ``max_bytes`` takes its messages as CDR bytes
and hands one longer than that to ``oversized(data)`` without deserialising it (a flood of
1 MB strings then costs a copy of the bytes per message, not a Python string each); the
others are deserialised and handed to the callback as usual. Only types whose size has no
bound of their own (a string field) need it.
"""

import ctypes

from crane_absorber.errors import MissingDependencyError
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.serialization import deserialize_message
from rclpy.type_support import check_is_valid_msg_type

TAKE_LIMIT = 64
"""Most messages taken from one topic in one tick (more than any history depth used)."""

FLAG_SLOTS = 64
"""Subscriptions of one inbox with an arrival flag (any more are polled every tick)."""

_FLAG_BUFFERS = []
"""Every flag buffer handed to the middleware: never freed (a late mark writes into it)."""


def _set_callback(subscription, callback, flag):
    """Set (or clear, with None) the on-new-message callback; return True on success."""
    try:
        rcl = ctypes.CDLL('librcl.so')        # already loaded by rclpy: found by its name
        set_callback = rcl.rcl_subscription_set_on_new_message_callback
    except (OSError, AttributeError):
        return False
    set_callback.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
    set_callback.restype = ctypes.c_int
    with subscription:
        return set_callback(subscription.pointer, callback, flag) == 0


class PolledSubscription:
    """
    One subscription of ``node`` that :meth:`take` reads; ``callback(msg)`` per message.

    It has what the recorder reads of an rclpy subscription: ``topic_name``, ``msg_type``
    and ``qos_profile``. With ``max_bytes``, messages are taken as CDR bytes and one longer
    than ``max_bytes`` goes to ``oversized(data)`` instead, not deserialised (counted in
    :attr:`oversized_count`).
    """

    def __init__(self, node, msg_type, topic, qos_profile, callback, max_bytes=None,
                 oversized=None):
        """Create the subscription on ``node``'s rcl handle (not in ``node.subscriptions``)."""
        check_is_valid_msg_type(msg_type)
        with node.handle:
            self.handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                              qos_profile.get_c_qos_profile())
        self.msg_type = msg_type
        self.qos_profile = qos_profile
        self.callback = callback
        with self.handle:
            self.topic_name = self.handle.get_topic_name()
        self.taken = 0
        self.flagged = False
        self.max_bytes = max_bytes
        self.oversized = oversized
        self.oversized_count = 0

    def take(self, limit=TAKE_LIMIT):
        """Hand every waiting message (at most ``limit``) to the callback; return how many."""
        if self.max_bytes is not None:
            return self._take_bytes(limit)
        count = 0
        handle, msg_type, callback = self.handle, self.msg_type, self.callback
        while count < limit:
            with handle:
                taken = handle.take_message(msg_type, False)
            if taken is None:
                break
            count += 1
            callback(taken[0])
        self.taken += count
        return count

    def _take_bytes(self, limit):
        """Take as CDR bytes: the oversized ones to ``oversized``, the others deserialised."""
        count = 0
        handle, msg_type, callback = self.handle, self.msg_type, self.callback
        max_bytes = self.max_bytes
        while count < limit:
            with handle:
                taken = handle.take_message(msg_type, True)
            if taken is None:
                break
            count += 1
            data = taken[0]
            if len(data) > max_bytes:
                self.oversized_count += 1
                if self.oversized is not None:
                    self.oversized(data)
            else:
                callback(deserialize_message(data, msg_type))
        self.taken += count
        return count

    def destroy(self):
        """Destroy the rcl subscription (before the node is destroyed)."""
        if self.flagged:
            _set_callback(self.handle, None, None)
            self.flagged = False
        self.handle.destroy_when_not_in_use()


class Inbox:
    """
    The polled command subscriptions of a node, by relative topic name.

    ``flags``: True (default when numba is there) marks arrivals in :attr:`flags` (see the
    module docstring), False polls every topic every tick. With the default, a topic that
    falls back to polling is a :attr:`fallback` (the diagnostics warn, the node logs it).
    """

    def __init__(self, node, flags=None):
        """Start with no subscription on ``node``."""
        self.node = node
        self.subscriptions = {}
        self._flagged = []
        self._polled = []
        self._why = {}                  # topic -> why it is polled although flags were wanted
        self.flags = None
        self._mark = None
        self._wanted = flags is None or bool(flags)
        if self._wanted:
            from crane_absorber.ros import arrival

            self._mark = arrival.mark_address()
            if flags and self._mark is None:
                raise MissingDependencyError('arrival flags need numba (crane_absorber.kernels)')
        if self._mark is not None:
            self.flags = bytearray(FLAG_SLOTS)
            _FLAG_BUFFERS.append(self.flags)
            self._base = ctypes.addressof((ctypes.c_char * FLAG_SLOTS).from_buffer(self.flags))

    def subscribe(self, msg_type, topic, callback, qos_profile, max_bytes=None, oversized=None):
        """Add a polled subscription to ``topic``; return it (``max_bytes``: see above)."""
        subscription = PolledSubscription(self.node, msg_type, topic, qos_profile, callback,
                                          max_bytes, oversized)
        self.subscriptions[topic] = subscription
        slot = len(self._flagged)
        if self.flags is None:
            why = 'no compiled kernels (numba missing or CRANE_ABSORBER_JIT=0)'
        elif slot >= FLAG_SLOTS:
            why = f'more than {FLAG_SLOTS} command topics'
        elif _set_callback(subscription.handle, self._mark, self._base + slot):
            subscription.flagged = True
            self._flagged.append(subscription)
            return subscription
        else:
            why = 'the rmw has no on-new-message callback'
        self._polled.append(subscription)
        if self._wanted:
            self._why[topic] = why
        return subscription

    @property
    def fallback(self):
        """
        Return why topics are polled every tick although arrival flags were wanted ('': none).

        One short text for the diagnostics and the log: how many topics, and the reasons.
        """
        if not self._why:
            return ''
        reasons = '; '.join(sorted(set(self._why.values())))
        return (f'{len(self._why)} of {len(self.subscriptions)} command topic(s) polled every '
                f'tick, no arrival flags: {reasons}')

    def __getitem__(self, topic):
        """Return the subscription of the relative ``topic``."""
        return self.subscriptions[topic]

    def values(self):
        """Return the subscriptions."""
        return self.subscriptions.values()

    @property
    def mode(self):
        """Return how the tick finds its commands, for the diagnostics (a short text)."""
        if not self._polled:
            return 'arrival flags'
        if not self._flagged:
            return 'every topic polled every tick'
        return f'arrival flags, {len(self._polled)} topic(s) polled every tick'

    @property
    def polled(self):
        """Return the subscriptions read every tick (those without an arrival flag)."""
        return tuple(self._polled)

    def take(self, limit=TAKE_LIMIT):
        """
        Take what waits on every topic (at most ``limit`` each); return the total.

        The flagged topics are taken in the order they were subscribed, then the polled ones.
        """
        total = 0
        flags = self.flags
        if flags is not None:
            slot = flags.find(1)
            if slot >= 0:
                flagged = self._flagged
                while slot >= 0:
                    flags[slot] = 0               # before the take: a later arrival marks it
                    count = flagged[slot].take(limit)
                    if count >= limit:
                        flags[slot] = 1           # more may wait: the next tick takes them
                    total += count
                    slot = flags.find(1, slot + 1)
        for subscription in self._polled:
            total += subscription.take(limit)
        return total

    def destroy(self):
        """Destroy every subscription."""
        for subscription in self.subscriptions.values():
            subscription.destroy()
        self.subscriptions = {}
        self._flagged = []
        self._polled = []
        self._why = {}
