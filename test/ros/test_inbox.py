"""
The command inbox (crane_absorber/ros/inbox.py) over real DDS: arrival flags and polling.

Localhost only, ROS domains 66-69 and 72. A message must be taken at the next take however it came
(once, by a publisher gone since; before the flag was set), and a flood must leave each take
bounded by ``limit`` per topic with nothing left behind.
"""

import ctypes
import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

from crane_absorber import kernels  # noqa: E402, I100
from crane_absorber.ros import arrival, inbox  # noqa: E402
from node_harness import domain  # noqa: E402 (test helper module)
from rclpy.duration import Duration  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
DEEP = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
FLAGS = pytest.mark.skipif(not kernels.available(), reason='arrival flags need numba')


class Counted:
    """Count the calls of a subscription's take (and take)."""

    def __init__(self, subscription):
        self.calls = 0
        self.take = subscription.take
        subscription.take = self

    def __call__(self, *args, **kwargs):
        self.calls += 1
        return self.take(*args, **kwargs)


def make_inbox(ros, flags, topics=('a', 'b', 'c'), qos=QOS):
    node = rclpy.create_node('inboxed', context=ros.context)
    ros.nodes.append(node)
    box = inbox.Inbox(node, flags=flags)
    destroy = node.destroy_node

    def destroy_node():
        box.destroy()
        return destroy()

    node.destroy_node = destroy_node
    received = {topic: [] for topic in topics}
    for topic in topics:
        box.subscribe(Float64, topic, lambda msg, topic=topic: received[topic].append(msg.data),
                      qos)
    return box, received


def connected(ros, topic, qos=QOS):
    publisher = ros.publisher(Float64, topic, qos)
    assert ros.spin_until(lambda: publisher.get_subscription_count() > 0)
    return publisher


@domain(66)
@pytest.mark.parametrize('flags', [pytest.param(True, marks=FLAGS), False],
                         ids=['flags', 'polled'])
def test_a_message_sent_once_by_a_publisher_that_left_is_taken(ros, flags):
    box, received = make_inbox(ros, flags)
    assert (box.polled == ()) is flags
    assert box.take() == 0
    publisher = connected(ros, 'b')
    publisher.publish(Float64(data=2.5))
    ros.probe.destroy_publisher(publisher)         # like `ros2 topic pub --once`
    if flags:
        assert ros.spin_until(lambda: box.flags[1] == 1)
        assert box.flags[0] == box.flags[2] == 0
    else:
        ros.spin_for(0.5)
    assert box.take() == 1
    assert received == {'a': [], 'b': [2.5], 'c': []}
    assert box.take() == 0
    assert box['b'].taken == 1


@domain(67)
@FLAGS
def test_an_idle_take_takes_from_no_topic_and_a_marked_one_from_that_topic_alone(ros):
    box, received = make_inbox(ros, True)
    calls = {topic: Counted(box[topic]) for topic in ('a', 'b', 'c')}
    for _ in range(5):
        assert box.take() == 0
    assert [c.calls for c in calls.values()] == [0, 0, 0]
    publisher = connected(ros, 'c')
    publisher.publish(Float64(data=1.0))
    publisher.publish(Float64(data=2.0))
    assert ros.spin_until(lambda: box.flags[2] == 1)
    ros.spin_for(0.2)                              # the second one too
    assert box.take() == 2
    assert [c.calls for c in calls.values()] == [0, 0, 1]
    assert received['c'] == [1.0, 2.0]
    assert box.take() == 0
    assert [c.calls for c in calls.values()] == [0, 0, 1]


@domain(72)
@FLAGS
def test_every_later_message_marks_its_topic_again_after_a_take(ros):
    box, received = make_inbox(ros, True)
    publisher = connected(ros, 'a')
    for i in range(5):
        publisher.publish(Float64(data=float(i)))
        assert ros.spin_until(lambda: box.flags[0] == 1)
        assert box.take() == 1
        assert box.flags[0] == 0 and box.take() == 0
    assert received['a'] == [0.0, 1.0, 2.0, 3.0, 4.0]


@domain(68)
@pytest.mark.parametrize('flags', [pytest.param(True, marks=FLAGS), False],
                         ids=['flags', 'polled'])
def test_a_flood_is_taken_in_bounded_takes_and_nothing_is_left_behind(ros, flags):
    box, received = make_inbox(ros, flags, topics=('flood',), qos=DEEP)
    publisher = connected(ros, 'flood', DEEP)
    for i in range(150):
        publisher.publish(Float64(data=float(i)))
    assert publisher.wait_for_all_acked(Duration(seconds=10))
    assert [box.take(limit=64) for _ in range(4)] == [64, 64, 22, 0]
    assert received['flood'] == [float(i) for i in range(150)]


@domain(69)
@FLAGS
def test_a_message_waiting_when_the_flag_is_set_marks_it_at_once(ros):
    box, received = make_inbox(ros, False, topics=('early',))
    publisher = connected(ros, 'early')
    publisher.publish(Float64(data=7.0))
    assert publisher.wait_for_all_acked(Duration(seconds=10))
    flag = bytearray(1)
    inbox._FLAG_BUFFERS.append(flag)
    address = ctypes.addressof((ctypes.c_char * 1).from_buffer(flag))
    subscription = box['early']
    assert inbox._set_callback(subscription.handle, arrival.mark_address(), address)
    try:
        assert flag[0] == 1                         # at once, before any new message
    finally:
        assert inbox._set_callback(subscription.handle, None, None)
    assert subscription.take() == 1
    assert received['early'] == [7.0]


def test_without_the_kernels_every_topic_is_polled(monkeypatch):
    monkeypatch.setenv(kernels.ENV_JIT, '0')
    assert arrival.mark_address() is None
    with pytest.raises(RuntimeError, match='numba'):
        inbox.Inbox(None, flags=True)
    box = inbox.Inbox(None)
    assert box.flags is None
