"""
A test-side rclpy node on its own Context and DDS domain, shared by the process tests.

Each probe owns a fresh Context (``rclpy.init(context=..., domain_id=...)``) and a
SingleThreadedExecutor on it; waiting is always ``spin_until_future_complete`` with a
timeout, never ``time.sleep``.
"""

import domains  # noqa: I100 (test helper module)
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future

TIMEOUT = 60.0            # guards against hangs only
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Probe:
    """A test-side node on one domain."""

    def __init__(self, domain, timeout=TIMEOUT):
        self.timeout = timeout
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domains.shifted(domain))
        self.node = rclpy.create_node('probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def collect(self, msg_type, topic, qos=RELIABLE):
        """Subscribe to ``topic``; return the list the messages are appended to."""
        received = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def spin_until(self, predicate, timeout=None):
        """Spin until ``predicate()`` is true; return whether it became true in time."""
        future = Future()

        def check():
            if not future.done() and predicate():
                future.set_result(True)

        timer = self.node.create_timer(0.01, check)
        try:
            self.executor.spin_until_future_complete(
                future, timeout_sec=self.timeout if timeout is None else timeout)
        finally:
            self.node.destroy_timer(timer)
        return future.done()

    def spin_for(self, duration):
        """Spin for ``duration`` seconds."""
        future = Future()
        timer = self.node.create_timer(duration, lambda: future.done() or
                                       future.set_result(True))
        try:
            self.executor.spin_until_future_complete(future,
                                                     timeout_sec=duration + self.timeout)
        finally:
            self.node.destroy_timer(timer)

    def call(self, srv_type, name, request):
        """Call a service and return its response."""
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=self.timeout), name
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=self.timeout)
        assert future.done(), name
        self.node.destroy_client(client)
        return future.result()

    def close(self):
        """Destroy the node and shut its Context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
