"""
The node's ``robot_description`` over real DDS (localhost only, domain 74).

Published once at start, reliable and transient local (as robot_state_publisher's): a
subscriber that joins later gets it, and it is the ``description`` command's URDF of the same
config.
"""

import io
import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber.ros.node import DESCRIPTION_QOS  # noqa: E402, I100
from crane_absorber.tools import description, sim  # noqa: E402
from node_harness import domain  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import String  # noqa: E402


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
