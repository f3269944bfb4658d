"""
A test-side harness for the node in-process: a fresh rclpy Context on one domain, a probe node.

Shared by the in-process node tests of ``test/ros`` (their ``ros`` fixture is in
``test/ros/conftest.py``). Waiting is always
``spin_until_future_complete`` with a timeout, never ``time.sleep``.
"""

from crane_absorber.ros.node import CraneAbsorberNode
import domains
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future

TIMEOUT = 60.0            # guards against hangs only (every wait ends on its condition)
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


class Ros:
    """A fresh context on one domain with a probe node and an executor."""

    def __init__(self, domain):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domains.shifted(domain))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.probe = rclpy.create_node('probe', context=self.context)
        self.executor.add_node(self.probe)
        self.nodes = []

    def start(self, namespace=None, **parameters):
        """Start a crane_absorber node with parameter overrides (dots in names allowed)."""
        overrides = [Parameter(name, value=value) for name, value in parameters.items()]
        kwargs = {'context': self.context, 'parameter_overrides': overrides}
        if namespace:
            kwargs['namespace'] = namespace
        node = CraneAbsorberNode(**kwargs)
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, predicate, timeout=TIMEOUT):
        """Spin until predicate() is true; return whether it became true in time."""
        future = Future()

        def check():
            if not future.done() and predicate():
                future.set_result(True)

        timer = self.probe.create_timer(0.01, check)
        try:
            self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        finally:
            self.probe.destroy_timer(timer)
        return future.done()

    def spin_for(self, duration):
        """Spin for ``duration`` s of wall time (messages flow meanwhile)."""
        future = Future()
        timer = self.probe.create_timer(duration, lambda: future.set_result(True))
        try:
            self.executor.spin_until_future_complete(future, timeout_sec=duration + TIMEOUT)
        finally:
            self.probe.destroy_timer(timer)

    def collect(self, msg_type, topic, qos=RELIABLE):
        """Subscribe and return the list that fills with received messages."""
        received = []
        self.probe.create_subscription(msg_type, topic, received.append, qos)
        return received

    def publisher(self, msg_type, topic, qos=RELIABLE):
        """Return a publisher of the probe node."""
        return self.probe.create_publisher(msg_type, topic, qos)

    def call(self, srv_type, name, request, timeout=TIMEOUT):
        """Call service ``name`` and return its response (asserting that it answered)."""
        client = self.probe.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), name
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), name
        self.probe.destroy_client(client)
        return future.result()

    def set_parameters(self, node_name, **values):
        """Call <node>/set_parameters exactly as ``ros2 param set`` does."""
        request = SetParameters.Request(parameters=[
            Parameter(name, value=value).to_parameter_msg() for name, value in values.items()])
        return self.call(SetParameters, f'{node_name}/set_parameters', request).results

    def get_parameter(self, node_name, name):
        """Call <node>/get_parameters exactly as ``ros2 param get`` does; return the value."""
        response = self.call(GetParameters, f'{node_name}/get_parameters',
                             GetParameters.Request(names=[name]))
        return parameter_value_to_python(response.values[0])

    def close(self):
        """Destroy every node and shut the context down."""
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        self.probe.destroy_node()
        rclpy.shutdown(context=self.context)


def domain(number):
    """
    Run the test on its own ROS_DOMAIN_ID (the ``ros`` fixture of test/ros/conftest.py).

    ``number`` must be one of the decorated test's file in ``domains.NUMBERS``: any other is
    refused here, while the file is collected (:class:`domains.NotOwned`).
    """
    domains.check_owner(number, domains.calling_test_file())
    on_domain = pytest.mark.parametrize('ros', [number], indirect=True, ids=[f'domain{number}'])
    return lambda test: pytest.mark.dds(on_domain(test))
