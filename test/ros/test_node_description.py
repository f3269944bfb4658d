"""
The node's ``robot_description`` and ``joint_states`` over real DDS (localhost only, domain 74).

Published at start, reliable and transient local (as robot_state_publisher's): a subscriber
that joins later gets it, and it is the ``description`` command's URDF of the same config.
The ``joint_states`` names are the URDF's movable joints (yourdfpy reads them), for the planar
and the spatial model and every absorber kind, and the published values put the ``payload``
link where ``payload/position`` says. A change that moves the geometry (a retune, an absorber
length, ``payload_drop``) publishes the URDF again once the masses are at rest, and only
then: a late subscriber gets the new one, whose FK is the engine's geometry.
"""

import io
import os

from crane_absorber import cases
from crane_absorber.live import description as urdf_description
import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber.ros.node import DESCRIPTION_QOS  # noqa: E402, I100
from crane_absorber.tools import description, sim  # noqa: E402
from geometry_msgs.msg import PointStamped, Twist  # noqa: E402
from node_harness import domain  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

yourdfpy = pytest.importorskip('yourdfpy')

LATE = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
VARIANTS = [({'absorber.kind': kind, 'model.spatial': spatial}, f'{kind}-{mode}')
            for kind in cases.KINDS for spatial, mode in ((False, 'planar'), (True, 'spatial'))]
VARIANTS += [({'absorber.kind': 'tri_pendulum', 'model.spatial': True,
               'absorber.second_unit': True}, 'tri_pendulum-two_units')]


@domain(74)
def test_a_late_subscriber_gets_the_description_command_s_urdf(ros):
    config = 'spatial_two_units'
    ros.start(**sim.load_config(sim.find_config(config)))
    ros.spin_for(0.5)                                # published before anyone listens
    volatile = ros.collect(String, '/robot_description',
                           QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
    late = ros.collect(String, '/robot_description', QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert ros.spin_until(lambda: late)
    ros.spin_for(0.3)
    assert len(late) == 1 and not volatile            # once, kept for late subscribers
    out = io.StringIO()
    assert description.command(config, out=out) == 0
    assert late[0].data == out.getvalue()
    assert '<link name="payload">' in late[0].data
    assert DESCRIPTION_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL


def load(text):
    return yourdfpy.URDF.load(io.StringIO(text), load_meshes=False)


def stamp(msg):
    return (msg.header.stamp.sec, msg.header.stamp.nanosec)


@domain(74)
@pytest.mark.parametrize('settings', [v for v, _ in VARIANTS], ids=[i for _, i in VARIANTS])
def test_joint_states_carry_every_movable_joint_of_the_urdf(ros, settings):
    ros.start(**dict(settings, **{'payload.initial_angle': 0.1, 'travel.command_timeout': 0.0,
                                  'hoist.target_length': 19.0}))
    joints = ros.collect(JointState, '/joint_states')
    points = ros.collect(PointStamped, '/payload/position')
    late = ros.collect(String, '/robot_description', LATE)
    travel = ros.publisher(Twist, '/suspension/cmd_vel')
    command = Twist()
    command.linear.x, command.linear.y = 0.5, -0.4 if settings['model.spatial'] else 0.0
    assert ros.spin_until(lambda: late and joints)
    travel.publish(command)
    assert ros.spin_until(lambda: joints[-1].velocity[-2] > 0.5 - 1e-9    # trolley at speed
                          and joints[-1].position[-2] > 0.2)
    robot = load(late[0].data)
    names = tuple(joints[-1].name)
    assert names == urdf_description.joint_names(settings)
    assert sorted(names) == sorted(robot.actuated_joint_names)
    assert len(joints[-1].velocity) == len(joints[-1].effort) == len(names)
    assert all(tuple(m.name) == names for m in joints)       # one layout for the run
    by_stamp = {stamp(m): m for m in joints}
    pairs = [(by_stamp[stamp(p)], p) for p in points if stamp(p) in by_stamp]
    assert len(pairs) >= 3
    for joint, point in pairs[-3:]:            # travelling and hoisting
        robot.update_cfg(dict(zip(joint.name, joint.position)))
        payload = robot.get_transform('payload', 'suspension')[:3, 3]
        assert tuple(payload) == pytest.approx((point.point.x, point.point.y, point.point.z),
                                               abs=1e-6)
    velocity = dict(zip(names, joints[-1].velocity))
    assert velocity['trolley'] == pytest.approx(0.5, abs=1e-9)
    assert dict(zip(names, joints[-1].position))['hoist'] < 20.0 - 1e-3


@domain(74)
@pytest.mark.parametrize('kind, change', [
    ('tri_pendulum', {'tuning.mode': 'optimal'}),
    ('below', {'absorber.length': 17.5}),
    ('cable', {'absorber.payload_drop': 1.25}),
], ids=['retune', 'length', 'payload_drop'])
def test_a_geometry_change_publishes_the_new_urdf_once_the_masses_are_at_rest(
        ros, kind, change):
    node = ros.start(**{'absorber.kind': kind, 'payload.initial_angle': 0.1,
                        'tuning.mass_speed': 5.0, 'tuning.mass_acceleration': 50.0})
    early = ros.collect(String, '/robot_description', LATE)
    assert ros.spin_until(lambda: early)
    # No geometry moves: nothing is published again.
    (result,) = ros.set_parameters('/crane_absorber', **{'hoist.target_length': 19.5})
    assert result.successful, result.reason
    (result,) = ros.set_parameters('/crane_absorber', **{'absorber.damping': 150.0})
    assert result.successful, result.reason
    # The hoist arrives first (on a loaded machine it takes longer than a second of wall
    # time): a retune while the cable still moves follows it grid point by grid point,
    # each a new geometry at rest, each published.
    assert ros.spin_until(lambda: abs(node.sim.telemetry().cable_length - 19.5) < 1e-6
                          and not node.sim.geometry_moving)
    ros.spin_for(0.5)
    assert len(early) == 1 and node._description.published == 1
    first = early[0].data
    (result,) = ros.set_parameters('/crane_absorber', **change)
    assert result.successful, result.reason
    assert ros.spin_until(lambda: len(early) == 2)
    ros.spin_for(0.5)
    assert len(early) == 2 and node._description.published == 2      # once
    late = ros.collect(String, '/robot_description', LATE)
    assert ros.spin_until(lambda: late)
    ros.spin_for(0.2)
    assert len(late) == 1 and late[0].data == early[-1].data != first
    sim = node.sim
    assert not sim.geometry_moving
    assert late[0].data == urdf_description.urdf(sim.settings, sim.rig.crane)
    # FK of the new URDF at the node's joints: the engine's masses and payload.
    names = urdf_description.joint_names(sim.settings)
    positions, _ = urdf_description.telemetry_getters(names)
    values = dict(zip(names, positions(sim.telemetry()) + sim.travel.position))
    drawn = [tuple(p) if len(p) == 3 else (p[0], 0.0, p[1])
             for p in sim.geometry().absorber_masses]
    tel = sim.telemetry()
    drawn.append((tel.payload_position[0], tel.payload_y, tel.payload_position[1]))
    for text, close in ((late[0].data, True), (first, False)):
        robot = load(text)
        robot.update_cfg(values)
        found = sorted(tuple(robot.get_transform(link, 'suspension')[:3, 3])
                       for link in robot.link_map
                       if link in ('absorber', 'payload') or '_mass' in link)
        error = max(max(abs(a - b) for a, b in zip(f, d))
                    for f, d in zip(found, sorted(drawn)))
        assert (error < 1e-6) == close, (close, error)
