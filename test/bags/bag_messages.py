"""
Sample messages and bags shared by the tests of the bag layer (test/bags/test_*.py).

``write_sample`` writes a bag of the node's topic layout with :class:`BagWriter`;
``expected_messages`` lists what it wrote.
"""

from pathlib import Path

from crane_absorber import bags
import pytest
import yaml

pytest.importorskip('rclpy.serialization')
from builtin_interfaces.msg import Time  # noqa: E402,I100
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402,I100
from geometry_msgs.msg import Point, Vector3Stamped  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402,I100

T0 = 1_700_000_000_000_000_000
DT = 10_000_000  # 100 Hz, ns


def stamp(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def joint_state(i):
    msg = JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                     position=[0.01 * i, -0.02 * i, 10.0 + 0.001 * i],
                     velocity=[0.1, -0.2, 0.01 * i], effort=[0.0, 0.0, 0.0])
    msg.header.stamp = stamp(T0 + i * DT)
    msg.header.frame_id = 'suspension'
    return msg


def markers(i):
    cable = Marker(ns='cable', id=0, type=Marker.LINE_STRIP,
                   points=[Point(), Point(x=0.1 * i, z=-10.0)])
    payload = Marker(ns='payload', id=1, type=Marker.SPHERE)
    payload.pose.position.x = 0.1 * i
    for marker in (cable, payload):
        marker.header.frame_id = 'suspension'
        marker.header.stamp = stamp(T0 + i * DT)
    return MarkerArray(markers=[cable, payload])


def diagnostics(i):
    status = DiagnosticStatus(level=DiagnosticStatus.WARN, name='crane_absorber: sim',
                              message=f'tick {i}',
                              values=[KeyValue(key='real_time_factor', value=f'{0.5 + i}')])
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = stamp(T0 + i * DT)
    return msg


def force(i):
    msg = Vector3Stamped()
    msg.header.stamp = stamp(T0 + i * DT)
    msg.vector.x, msg.vector.y, msg.vector.z = 1.0 * i, -2.0, 0.5
    return msg


TOPICS = {
    '/crane/joint_states': ('sensor_msgs/msg/JointState', joint_state),
    '/crane/payload/swing_amplitude': ('std_msgs/msg/Float64', lambda i: Float64(data=i / 7)),
    '/crane/diagnostics': ('diagnostic_msgs/msg/DiagnosticArray', diagnostics),
    '/crane/markers': ('visualization_msgs/msg/MarkerArray', markers),
    '/crane/external_force': ('geometry_msgs/msg/Vector3Stamped', force),
}


def expected_messages(ticks):
    """Return the messages :func:`write_sample` writes, in order: (topic, log time, message)."""
    out = []
    for i in range(ticks):
        for topic, (_, make) in TOPICS.items():
            if topic == '/crane/diagnostics' and i % 10:
                continue
            out.append((topic, T0 + i * DT, make(i)))
    return out


def write_sample(path, ticks=60, **options):
    with bags.BagWriter(path, **options) as writer:
        for topic, (type_name, _) in TOPICS.items():
            writer.add_topic(topic, type_name)
        for topic, log_time, msg in expected_messages(ticks):
            writer.write(topic, msg, log_time)
    return path


def metadata_of(path):
    return yaml.safe_load((Path(path) / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
