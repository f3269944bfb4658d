"""
The node's joint_states with ``trolley`` and ``bridge`` (m, m/s, last) in a bag.

``load`` reads them as any joint; ``analyze`` takes them for travel, not for swinging bodies:
its bodies and their metrics are those of the same recording without them (the older layout,
as in ``bags/sample``). A bag of another robot (no ``payload_swing``) keeps a joint of that
name as a body.
"""

from crane_absorber import bags
from crane_absorber.bags import analysis
import pytest

pytest.importorskip('rclpy.serialization')
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402
import synthetic_bag as syn  # noqa: E402,I100

SPEED = 0.4      # m/s, the trolley's


def write(path, travel, names=None):
    """Write the synthetic swing (syn.joint_state), with the travel joints appended."""
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        writer.add_topic('/baseline/swing_amplitude', Float64)
        for i in range(int(syn.DURATION * syn.RATE) + 1):
            t = i / syn.RATE
            ns = syn.T0_NS + int(round(t * 1e9))
            msg = syn.joint_state(t, ns)
            if travel:
                msg.name = list(msg.name) + ['trolley', 'bridge']
                msg.position = list(msg.position) + [SPEED * t, 0.0]
                msg.velocity = list(msg.velocity) + [SPEED, 0.0]
                msg.effort = [0.0] * 5
            if names is not None:
                msg.name = names
            writer.write('/joint_states', msg, ns)
            writer.write('/baseline/swing_amplitude', Float64(data=syn.BASELINE_AMPLITUDE), ns)


def summary(result):
    return [(b.name, b.role, b.peak, b.reduction and b.reduction.mean) for b in result.bodies]


def test_the_travel_joints_load_and_are_not_bodies(tmp_path):
    write(tmp_path / 'old', travel=False)
    write(tmp_path / 'new', travel=True)
    telemetry = analysis.load(tmp_path / 'new')
    assert telemetry.joints.names == ['payload_swing', 'absorber_swing', 'hoist', 'trolley',
                                      'bridge']
    assert telemetry.joints.position['trolley'][-1] == pytest.approx(SPEED * syn.DURATION)
    assert set(telemetry.joints.velocity['trolley']) == {SPEED}
    old, new = analysis.analyze_bag(tmp_path / 'old'), analysis.analyze_bag(tmp_path / 'new')
    assert [b.name for b in new.bodies] == ['payload_swing', 'absorber_swing',
                                            '/baseline/swing_amplitude']
    assert summary(new) == summary(old)
    assert new.hoist.length_end == old.hoist.length_end == syn.LENGTH_END


def test_another_robot_s_joint_named_bridge_is_a_body(tmp_path):
    write(tmp_path / 'other', travel=False, names=['arm', 'bridge', 'lift'])
    result = analysis.analyze_bag(tmp_path / 'other')
    assert [b.name for b in result.bodies][:2] == ['arm', 'bridge']
