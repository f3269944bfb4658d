"""
The node's packed messages (crane_absorber/ros/wire.py) in a node, localhost DDS, domains 70-71.

The markers against the MarkerArray the node built field by field before (every absorber kind,
planar and spatial), and the templates following a frame id change.
"""

import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

from builtin_interfaces.msg import Time  # noqa: E402, I100
from crane_absorber import cases  # noqa: E402
from crane_absorber.ros import markers, wire  # noqa: E402
from geometry_msgs.msg import PointStamped, Vector3Stamped  # noqa: E402
from node_harness import domain  # noqa: E402 (test helper module)
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402


def markers_as_before(node, stamp, kept):
    """Return the MarkerArray as the node built it before the templates (one object each)."""
    geometry = node.sim.geometry()
    if not kept:
        kept.extend(node._markers.new_markers())
    cable, payload, masses, links = kept
    for m in kept:
        m.header.stamp = stamp
    point = markers.point3 if node._spatial else markers.point2
    cable.points = [point(p) for p in geometry.cable]
    position = payload.pose.position
    if node._spatial:
        position.x, position.y, position.z = geometry.payload
    else:
        position.x, position.z = geometry.payload
    array = MarkerArray(markers=[cable, payload])
    if geometry.absorber_masses:
        masses.points = [point(p) for p in geometry.absorber_masses]
        array.markers.append(masses)
    if geometry.absorber_links:
        links.points = [point(p) for link in geometry.absorber_links for p in link]
        array.markers.append(links)
    return array


@domain(71)
@pytest.mark.parametrize('spatial', [False, True], ids=['planar', 'spatial'])
def test_the_markers_are_the_bytes_of_the_marker_array_built_field_by_field(ros, spatial):
    for kind in cases.KINDS:
        node = ros.start(**{'model.spatial': spatial, 'absorber.kind': kind,
                            'payload.initial_angle': 0.1, 'force.amplitude': 2000.0})
        node._timer.cancel()
        kept = []
        for i in range(6):
            node.sim.run(37)
            sec, nanosec = 1_700_000_000 + i, 123_456_789 * i
            packed = node._markers.pack(node.sim.geometry(), sec, nanosec)
            msg = markers_as_before(node, Time(sec=sec, nanosec=nanosec), kept)
            expected = bytearray(serialize_message(msg))
            for j in wire.encode(msg).padding_mask():
                assert packed[j] == 0
                expected[j] = 0
            assert packed == bytes(expected), (kind, i)
        assert len(msg.markers) == {'none': 2, 'cable': 3}.get(kind, 4)
        ros.executor.remove_node(node)
        ros.nodes.remove(node)
        node.destroy_node()


@domain(70)
def test_the_packed_messages_follow_a_frame_id_change_at_the_next_message(ros):
    """The node's CDR templates (ros/wire.py) are made again when a frame id changes."""
    position = ros.collect(PointStamped, '/payload/position')
    suspension = ros.collect(PointStamped, '/suspension/position')
    axes = ros.collect(Vector3Stamped, '/payload/swing_amplitude_axes')
    node = ros.start(**{'model.spatial': True})
    assert ros.spin_until(lambda: position and suspension and axes)
    assert (position[-1].header.frame_id, suspension[-1].header.frame_id,
            axes[-1].header.frame_id) == ('suspension', 'crane', 'suspension')
    results = node.set_parameters([Parameter('publish.frame_id', value='f2'),
                                   Parameter('publish.crane_frame_id', value='c\u00e92')])
    assert all(r.successful for r in results)
    count = len(position), len(suspension), len(axes)
    assert ros.spin_until(lambda: len(position) > count[0] + 2 and
                          len(suspension) > count[1] + 2 and len(axes) > count[2] + 2)
    assert (position[-1].header.frame_id, suspension[-1].header.frame_id,
            axes[-1].header.frame_id) == ('f2', 'c\u00e92', 'f2')
    stamp = position[-1].header.stamp
    assert stamp.sec > 1_000_000_000 and 0 <= stamp.nanosec < 1_000_000_000
