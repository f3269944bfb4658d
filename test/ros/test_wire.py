"""
The CDR templates of the node's fixed-layout messages (crane_absorber/ros/wire.py), no DDS.

The bytes a template packs must be the bytes rclpy serialises the message to, whatever the
numbers (signed zeros, infinities, NaN, extremes) and frame ids, except the alignment
padding, which rclpy's serialiser leaves as its buffer held it and the templates zero.
"""

import math
import random
from types import SimpleNamespace

import pytest

rclpy = pytest.importorskip('rclpy')

from builtin_interfaces.msg import Time  # noqa: E402, I100
from crane_absorber.live import description  # noqa: E402
from crane_absorber.ros import wire  # noqa: E402
from crane_absorber.ros.node import CraneAbsorberNode, JOINT_NAMES, ZERO_EFFORT  # noqa: E402
from geometry_msgs.msg import PointStamped, Vector3Stamped  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

SPECIAL = (0.0, -0.0, 1.0, -1.5e-300, 5e-324, 1.7976931348623157e308, math.inf, -math.inf,
           math.nan, wire.sentinel('d', 3))


def numbers(rng, count):
    return [rng.choice(SPECIAL) if rng.random() < 0.3 else rng.uniform(-1e3, 1e3)
            for _ in range(count)]


def stamps(rng):
    return rng.choice((0, 1, 2 ** 31 - 1, rng.randrange(2 ** 31))), \
        rng.choice((0, 999_999_999, rng.randrange(10 ** 9)))


def same_bytes(packed, writer, msg):
    """Assert ``packed`` is ``msg``'s CDR outside the padding of ``writer``, zeros in it."""
    expected = bytearray(serialize_message(msg))
    assert len(packed) == len(expected)
    mask = writer.padding_mask()
    for i in mask:
        assert packed[i] == 0, i
        expected[i] = 0
    assert packed == bytes(expected)
    return True


def stamped(msg, sec, nanosec, frame_id):
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.header.frame_id = frame_id
    return msg


@pytest.mark.parametrize('kind, spatial', [('none', False), ('tri_pendulum', False),
                                           ('tri_pendulum', True), ('cable', True)],
                         ids=['payload_only', 'planar', 'spatial', 'spatial_cable'])
@pytest.mark.parametrize('frames', [('suspension', 'crane'), ('', 'x' * 37),
                                    ('crane1/susp\u00e9nsion', 'a/b/c')])
def test_the_node_templates_pack_the_bytes_rclpy_serialises(kind, spatial, frames):
    """Every template against the message built field by field, as the node built them."""
    rng = random.Random(f'{kind}{spatial}{frames}')
    names = description.joint_names({'absorber.kind': kind, 'model.spatial': spatial})
    fake = SimpleNamespace(_spatial=spatial, _frame_id=frames[0], _crane_frame_id=frames[1],
                           _joint_names=names)
    templates = CraneAbsorberNode._make_templates(fake)
    n = len(names)
    assert 4 <= n <= 7
    effort = (0.0,) * n
    for _ in range(200):
        sec, nanosec = stamps(rng)
        values = numbers(rng, 2 * n)
        msg = stamped(JointState(name=names, position=values[:n], velocity=values[n:],
                                 effort=effort), sec, nanosec, '')
        assert same_bytes(templates['joint_states'].pack(sec, nanosec, *values),
                          wire.encode(msg), msg)
        x, y, z = numbers(rng, 3)
        msg = stamped(PointStamped(), sec, nanosec, frames[0])
        msg.point.x, msg.point.y, msg.point.z = x, y, z
        assert same_bytes(templates['position'].pack(sec, nanosec, x, y, z),
                          wire.encode(msg), msg)
        msg = stamped(PointStamped(), sec, nanosec, frames[1])
        msg.point.x, msg.point.y = x, y
        assert same_bytes(templates['suspension_position'].pack(sec, nanosec, x, y),
                          wire.encode(msg), msg)
        msg = stamped(Vector3Stamped(), sec, nanosec, frames[0])
        msg.vector.x, msg.vector.y = x, y
        packed = templates['axes'].pack(sec, nanosec, x, y)
        assert same_bytes(packed, wire.encode(msg), msg)
        back = deserialize_message(packed, Vector3Stamped)
        assert (back.header.stamp.sec, back.header.stamp.nanosec) == (sec, nanosec)
        assert back.header.frame_id == frames[0]
        assert repr((back.vector.x, back.vector.y, back.vector.z)) == repr((x, y, 0.0))
        assert same_bytes(templates['amplitude'].pack(z), wire.encode(Float64(data=z)),
                          Float64(data=z))


def test_the_padding_is_where_the_serialiser_leaves_its_buffer_as_it_was():
    """The padding mask is not empty where CDR pads (else the comparison above is weak)."""
    writer = wire.encode(JointState(name=JOINT_NAMES, position=[1.0], effort=ZERO_EFFORT))
    assert len(writer.padding_mask()) >= 3 + 2 + 1 + 2      # frame id, names, 8-byte doubles
    assert wire.encode(Float64()).padding_mask() == []


def test_a_template_refuses_a_sentinel_it_does_not_find_once():
    with pytest.raises(ValueError, match='not found once'):
        wire.Template(serialize_message(Float64(data=1.0)), 'd')
    twice = PointStamped()
    twice.point.x = twice.point.y = wire.sentinel('d', 0)
    with pytest.raises(ValueError, match='not found once'):
        wire.Template(serialize_message(twice), 'dd')
    with pytest.raises(ValueError, match='sentinel'):
        wire.sentinel('f', 0)
