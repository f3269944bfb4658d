"""Tests of message definitions and type hashes (bags.schema) and QoS profiles (bags.qos)."""

import json
from pathlib import Path
import re

from crane_absorber import bags
from crane_absorber.bags.schema import interface_file
import pytest

pytest.importorskip('rclpy.serialization')


# -- schema text ---------------------------------------------------------------------------


def test_schema_text_has_each_dependency_once_after_the_root():
    text = bags.message_definition('visualization_msgs/msg/MarkerArray')
    root = (Path(interface_file('visualization_msgs', 'MarkerArray', '.msg'))
            .read_text())
    assert text.startswith(root)
    blocks = re.split(r'\n={80}\n', text)
    names = [block.split('\n', 1)[0] for block in blocks[1:]]
    assert all(name.startswith('MSG: ') for name in names)
    names = [name[5:] for name in names]
    assert len(names) == len(set(names))
    for needed in ('visualization_msgs/Marker', 'std_msgs/Header', 'builtin_interfaces/Time',
                   'geometry_msgs/Pose', 'geometry_msgs/Point', 'std_msgs/ColorRGBA',
                   'builtin_interfaces/Duration', 'sensor_msgs/CompressedImage',
                   'visualization_msgs/UVCoordinate', 'visualization_msgs/MeshFile'):
        assert needed in names
    # Every block is its installed .msg file, verbatim.
    for block in blocks[1:]:
        name, body = block.split('\n', 1)
        package, short = name[5:].split('/')
        assert body == Path(interface_file(package, short, '.msg')).read_text()
    # Every separator line is exactly 80 '='.
    for line in text.splitlines():
        if line.startswith('='):
            assert line == '=' * 80


def test_type_hash_is_the_installed_type_description():
    path = interface_file('sensor_msgs', 'JointState', '.json')
    recorded = json.loads(Path(path).read_text())['type_hashes'][0]
    assert recorded['type_name'] == 'sensor_msgs/msg/JointState'
    assert bags.type_description_hash('sensor_msgs/JointState') == recorded['hash_string']


def test_qos_profile_from_rclpy_and_dict():
    from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy)
    from rclpy.duration import Duration
    profile = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(seconds=1, nanoseconds=5))
    converted = bags.qos_profile_dict(profile)
    assert converted['history'] == 'keep_last' and converted['depth'] == 5
    assert converted['reliability'] == 'best_effort'
    assert converted['durability'] == 'transient_local'
    assert converted['deadline'] == {'sec': 1, 'nsec': 5}
    assert converted['lifespan'] == {'sec': 9223372036, 'nsec': 854775807}
    assert bags.qos_profile_dict({'depth': 1})['depth'] == 1
    with pytest.raises(ValueError, match='reliability'):
        bags.qos_profile_dict({'reliability': 'sometimes'})
    with pytest.raises(ValueError, match=r"QoS profile keys = \['speed'\]") as refused:
        bags.qos_profile_dict({'speed': 1})
    assert isinstance(refused.value, bags.BagError)
