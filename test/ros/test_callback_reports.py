"""
rclpy's report of an exception in a callback goes to DEBUG (issue 25 item 6).

rclpy's EventsExecutor logs an exception that escapes a callback (FATAL line, then WARN with
the traceback) and raises it on; the package reports it itself (``spin``, ``tools._exits``).
In-process over real DDS, localhost only, ROS domain 33.
"""

import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

from crane_absorber.ros import callback_reports  # noqa: E402, I100
import domains  # noqa: E402 (test helper module)
from rclpy.experimental import EventsExecutor  # noqa: E402

DOMAIN = 33


class Boom(Exception):
    """The failure of the test's callback."""


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domains.shifted(DOMAIN))
    yield context
    context.try_shutdown()


def failing_timer(context, name, quiet):
    """Return an EventsExecutor with a node whose timer raises :class:`Boom`."""
    node = rclpy.create_node(name, context=context)
    if quiet:
        callback_reports.quiet(node)

    def tick():
        raise Boom('the callback failed')

    node.create_timer(0.01, tick)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    return node, executor


def spin_to_the_failure(executor):
    for _ in range(100):                      # bounded: the timer fires within 10 ms
        try:
            executor.spin_once(timeout_sec=0.1)
        except Boom:
            return True
    return False


@pytest.mark.dds
def test_the_executors_report_goes_to_debug_the_exception_on(context, capfd):
    node, executor = failing_timer(context, 'loud', quiet=False)
    assert spin_to_the_failure(executor)
    err = capfd.readouterr().err
    # Without it: rclpy's FATAL line and the traceback (what the test guards against).
    assert '[FATAL]' in err and "Exception in 'timers' callback" in err, err
    assert 'Error occurred at:' in err
    executor.shutdown()
    node.destroy_node()

    node, executor = failing_timer(context, 'quiet', quiet=True)
    node.get_logger().warning('a warning of the node')          # its own lines stay
    assert spin_to_the_failure(executor)                        # the exception goes on
    err = capfd.readouterr().err
    assert 'a warning of the node' in err
    assert 'FATAL' not in err and 'Exception in' not in err and 'Error occurred' not in err, err
    assert 'Traceback' not in err and 'File "' not in err
    executor.shutdown()
    node.destroy_node()


def test_only_the_executors_reports_are_recognised():
    assert callback_reports.is_report("Exception in 'timers' callback: boom")
    assert callback_reports.is_report('Error occurred at:\n  File "x.py", line 1')
    assert not callback_reports.is_report('Exception in the recorder: disk full')
    assert not callback_reports.is_report('recording failed')
    assert not callback_reports.is_report(None)
