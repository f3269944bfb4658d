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
"""

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.type_support import check_is_valid_msg_type

TAKE_LIMIT = 64
"""Most messages taken from one topic in one tick (more than any history depth used)."""


class PolledSubscription:
    """
    One subscription of ``node`` that :meth:`take` reads; ``callback(msg)`` per message.

    It has what the recorder reads of an rclpy subscription: ``topic_name``, ``msg_type``
    and ``qos_profile``.
    """

    def __init__(self, node, msg_type, topic, qos_profile, callback):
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

    def take(self, limit=TAKE_LIMIT):
        """Hand every waiting message (at most ``limit``) to the callback; return how many."""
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

    def destroy(self):
        """Destroy the rcl subscription (before the node is destroyed)."""
        self.handle.destroy_when_not_in_use()


class Inbox:
    """The polled command subscriptions of a node, by relative topic name."""

    def __init__(self, node):
        """Start with no subscription on ``node``."""
        self.node = node
        self.subscriptions = {}

    def subscribe(self, msg_type, topic, callback, qos_profile):
        """Add a polled subscription to ``topic``; return it."""
        subscription = PolledSubscription(self.node, msg_type, topic, qos_profile, callback)
        self.subscriptions[topic] = subscription
        return subscription

    def __getitem__(self, topic):
        """Return the subscription of the relative ``topic``."""
        return self.subscriptions[topic]

    def values(self):
        """Return the subscriptions."""
        return self.subscriptions.values()

    def take(self, limit=TAKE_LIMIT):
        """Take what waits on every topic (at most ``limit`` each); return the total."""
        return sum(s.take(limit) for s in self.subscriptions.values())

    def destroy(self):
        """Destroy every subscription."""
        for subscription in self.subscriptions.values():
            subscription.destroy()
        self.subscriptions = {}
