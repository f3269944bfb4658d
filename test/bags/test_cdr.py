"""Tests of the CDR decoding without ROS (crane_absorber.bags.cdr) against rclpy."""


from crane_absorber.bags import cdr
import pytest

pytest.importorskip('rclpy.serialization')
from rclpy.serialization import serialize_message  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100


def test_cdr_decoding_matches_rclpy():
    cases = [
        JointState(name=['a'], position=[1.5], velocity=[], effort=[]),
        JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                   position=[0.1, -0.2, 12.0], velocity=[1.0, 2.0, 3.0], effort=[4.0, 5.0, 6.0]),
        JointState(name=['x' * 7, 'yy'], position=[], velocity=[-1.0, 2.5], effort=[]),
        JointState(),
    ]
    cases[1].header.frame_id = 'crane/suspension_'
    cases[1].header.stamp.sec, cases[1].header.stamp.nanosec = 1234, 999_999_999
    cases[2].header.stamp.sec = -3
    for msg in cases:
        stamp, frame, names, position, velocity, effort = cdr.parse_joint_state(
            serialize_message(msg))
        assert stamp == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert frame == msg.header.frame_id
        assert names == list(msg.name)
        assert list(position) == list(msg.position)
        assert list(velocity) == list(msg.velocity)
        assert list(effort) == list(msg.effort)
    with pytest.raises(ValueError):
        cdr.parse_joint_state(serialize_message(cases[1])[:40])
    with pytest.raises(ValueError):
        cdr.parse_joint_state(b'\x01\x02\x03')
