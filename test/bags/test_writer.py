"""Tests of the rosbag2 MCAP writer (bags.writer): round trip, metadata, misuse, failures."""

import errno
import re

from bag_messages import (
    DT, expected_messages, joint_state, metadata_of, T0, TOPICS, write_sample,
)
from crane_absorber import bags
from disk_faults import full_disk
import domains
import pytest
import yaml

pytest.importorskip('rclpy.serialization')
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100
from visualization_msgs.msg import MarkerArray  # noqa: E402,I100


# -- round trip ----------------------------------------------------------------------------


def test_round_trip_with_own_reader(tmp_path):
    path = write_sample(tmp_path / 'run')
    expected = expected_messages(60)
    with bags.open_bag(path) as reader:
        got = list(reader.messages())
        topics = reader.topics
    assert [(m.topic, m.log_time_ns) for m in got] == [(t, s) for t, s, _ in expected]
    for message, (_, _, original) in zip(got, expected):
        assert message.message == original
    counts = {item['topic_metadata']['name']: item['message_count']
              for item in metadata_of(path)['topics_with_message_count']}
    assert counts == {name: info.message_count for name, info in topics.items()}
    assert sum(counts.values()) == len(expected) == metadata_of(path)['message_count']
    assert {name: info.type for name, info in topics.items()} == {
        name: type_name for name, (type_name, _) in TOPICS.items()}


def test_rosbags_reads_from_embedded_definitions_alone(tmp_path):
    highlevel = pytest.importorskip('rosbags.highlevel')
    path = write_sample(tmp_path / 'run')
    expected = expected_messages(60)
    counts = {item['topic_metadata']['name']: item['message_count']
              for item in metadata_of(path)['topics_with_message_count']}
    # No default typestore: every type comes from the schemas in the file.
    with highlevel.AnyReader([path]) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == counts
        decoded = [(c.topic, t, reader.deserialize(raw, c.msgtype))
                   for c, t, raw in reader.messages()]
    assert len(decoded) == len(expected)
    for (topic, log_time, got), (topic_0, log_time_0, original) in zip(decoded, expected):
        assert (topic, log_time) == (topic_0, log_time_0)
        if topic == '/crane/joint_states':
            assert list(got.name) == list(original.name)
            assert list(got.position) == list(original.position)
            assert got.header.stamp.nanosec == original.header.stamp.nanosec
        elif topic == '/crane/payload/swing_amplitude':
            assert got.data == original.data
        elif topic == '/crane/diagnostics':
            assert got.status[0].message == original.status[0].message
            assert got.status[0].level == ord(DiagnosticStatus.WARN)
            assert got.status[0].values[0].value == original.status[0].values[0].value
        elif topic == '/crane/markers':
            assert [m.ns for m in got.markers] == ['cable', 'payload']
            assert got.markers[0].points[1].x == original.markers[0].points[1].x
            assert got.markers[1].pose.position.x == original.markers[1].pose.position.x
        else:
            assert (got.vector.x, got.vector.y, got.vector.z) == (
                original.vector.x, original.vector.y, original.vector.z)


def test_rosbags_reads_bare_mcap_and_mcap_ros2_decodes(tmp_path):
    highlevel = pytest.importorskip('rosbags.highlevel')
    mcap_ros2_reader = pytest.importorskip('mcap_ros2.reader')
    path = write_sample(tmp_path / 'run', ticks=20)
    mcap_file = path / 'run_0.mcap'
    with highlevel.AnyReader([mcap_file]) as reader:
        assert sum(c.msgcount for c in reader.connections) == len(expected_messages(20))
    # mcap_ros2 parses the ros2msg schema text with its own parser (as Foxglove does).
    values = [m.ros_msg.data for m in mcap_ros2_reader.read_ros2_messages(
        str(mcap_file), topics=['/crane/payload/swing_amplitude'])]
    assert values == [i / 7 for i in range(20)]


def test_metadata_yaml_is_version_9_with_qos_lists(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=5)
    information = metadata_of(path)
    assert information['version'] == 9
    assert information['storage_identifier'] == 'mcap'
    assert information['relative_file_paths'] == ['run_0.mcap']
    assert information['files'][0]['path'] == 'run_0.mcap'
    assert information['files'][0]['message_count'] == information['message_count']
    assert information['compression_format'] == '' and information['compression_mode'] == ''
    assert information['ros_distro'] == 'jazzy'
    assert information['starting_time']['nanoseconds_since_epoch'] == T0
    assert information['duration']['nanoseconds'] == 4 * DT
    for item in information['topics_with_message_count']:
        topic = item['topic_metadata']
        assert topic['serialization_format'] == 'cdr'
        assert isinstance(topic['offered_qos_profiles'], list)
        profile = topic['offered_qos_profiles'][0]
        for key in ('history', 'reliability', 'durability', 'liveliness'):
            assert isinstance(profile[key], str)
        assert profile['reliability'] == 'reliable'
        assert profile['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        assert re.fullmatch(r'RIHS01_[0-9a-f]{64}', topic['type_description_hash'])


def test_channel_metadata_and_rosbag2_record(tmp_path):
    from mcap.reader import make_reader
    path = write_sample(tmp_path / 'run', ticks=3)
    with open(path / 'run_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            profiles = yaml.safe_load(channel.metadata['offered_qos_profiles'])
            assert isinstance(profiles, list) and profiles[0]['history'] == 'keep_last'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == 'ros2msg'
            assert schema.name == TOPICS[channel.topic][0]
        records = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
    # Jazzy reads the metadata version from here when given the bare .mcap file.
    assert len(records) == 1
    embedded = yaml.safe_load(records[0].metadata['serialized_metadata'])
    assert embedded['version'] == 9
    assert embedded['message_count'] == metadata_of(path)['message_count']


def embedded_record(mcap_path):
    """Return the ``rosbag2`` metadata record embedded in an MCAP file, parsed."""
    from mcap.reader import make_reader
    with open(mcap_path, 'rb') as stream:
        records = [m for m in make_reader(stream).iter_metadata() if m.name == 'rosbag2']
    assert len(records) == 1
    return yaml.safe_load(records[0].metadata['serialized_metadata'])


def test_moved_bag_names_its_file_in_the_embedded_record_too(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=20)
    before = expected_messages(20)
    new = bags.move_bag(path, tmp_path / 'sample')
    assert new == tmp_path / 'sample' / 'sample_0.mcap'
    embedded = embedded_record(new)
    assert embedded['relative_file_paths'] == ['sample_0.mcap']
    assert [f['path'] for f in embedded['files']] == ['sample_0.mcap']
    assert metadata_of(tmp_path / 'sample')['relative_file_paths'] == ['sample_0.mcap']
    with bags.open_bag(tmp_path / 'sample', require_metadata=True) as reader:
        got = [(m.topic, m.log_time_ns, m.message) for m in reader.messages()]
    assert got == before
    assert sorted(p.name for p in (tmp_path / 'sample').iterdir()) == [
        'metadata.yaml', 'sample_0.mcap']


@pytest.mark.dds
def test_type_hash_matches_a_publishers_reported_hash(tmp_path):
    rclpy = pytest.importorskip('rclpy')
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context, domain_id=domains.shifted(41))
    try:
        node = rclpy.create_node('bag_hash_probe', context=context)
        node.create_publisher(MarkerArray, 'markers', 10)
        infos = node.get_publishers_info_by_topic('/markers')
        assert infos
        reported = str(infos[0].topic_type_hash)
        offered = infos[0].qos_profile
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert bags.type_description_hash('visualization_msgs/msg/MarkerArray') == reported
    with bags.BagWriter(tmp_path / 'hash') as writer:
        writer.add_topic('/markers', MarkerArray, qos_profiles=[offered])
    topic = metadata_of(tmp_path / 'hash')['topics_with_message_count'][0]['topic_metadata']
    assert topic['type_description_hash'] == reported
    assert topic['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert topic['offered_qos_profiles'][0]['durability'] == 'volatile'


# -- writer misuse ---------------------------------------------------------------------------


def test_writer_rejects_misuse(tmp_path):
    with bags.BagWriter(tmp_path / 'b') as writer:
        writer.add_topic('/a', 'std_msgs/msg/Float64')
        writer.add_topic('/a', 'std_msgs/Float64')  # same type again: fine
        with pytest.raises(bags.TopicError, match='registered as std_msgs/msg/Float64'):
            writer.add_topic('/a', 'sensor_msgs/msg/JointState')
        with pytest.raises(bags.TopicError, match='not registered'):
            writer.write('/b', Float64(), 1)
        with pytest.raises(bags.TopicError, match='carries std_msgs/msg/Float64'):
            writer.write('/a', JointState(), 1)
        with pytest.raises(bags.MessageTypeError, match='pkg/msg/Type'):
            writer.add_topic('/c', 'Float64')
        with pytest.raises(bags.MessageTypeError, match='no definition'):
            writer.add_topic('/c', 'std_msgs/msg/NoSuchType')
        with pytest.raises(ValueError, match='log_time_ns'):
            writer.write('/a', Float64(), -1)
    writer.close()  # idempotent
    with pytest.raises(bags.BagWriteError, match='closed'):
        writer.write('/a', Float64(), 1)
    with pytest.raises(bags.BagExistsError):
        bags.BagWriter(tmp_path / 'b')
    with pytest.raises(ValueError, match='chunk_size'):
        bags.BagWriter(tmp_path / 'c', chunk_size=10)


def test_unwritable_location_is_a_bag_write_error(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    with pytest.raises(bags.BagWriteError) as caught:
        bags.BagWriter(blocker / 'bag')
    assert caught.value.errno in (errno.ENOTDIR, errno.EEXIST)


# -- write failures --------------------------------------------------------------------------


def test_persistent_enospc_leaves_a_salvageable_prefix(tmp_path, monkeypatch):
    writer = bags.BagWriter(tmp_path / 'full', chunk_size=2048, flush_period=3600.0)
    writer.add_topic('/js', JointState)
    full_disk(monkeypatch, after=10, partial=True)
    written = 0
    with pytest.raises(bags.BagWriteError) as caught:
        for i in range(10_000):
            writer.write('/js', joint_state(i), T0 + i * DT)
            written += 1
    assert caught.value.errno == errno.ENOSPC
    assert 'No space left' in str(caught.value)
    with pytest.raises(bags.BagWriteError, match='run salvage'):
        writer.close()
    assert not (tmp_path / 'full' / 'metadata.yaml').exists()
    monkeypatch.undo()  # space is freed
    report = bags.salvage(tmp_path / 'full')
    assert 0 < report.messages <= written
    with bags.open_bag(tmp_path / 'full') as reader:
        got = [m.message for m in reader.messages()]
    assert got == [joint_state(i) for i in range(report.messages)]


def test_transient_write_failure_still_closes_properly(tmp_path, monkeypatch):
    writer = bags.BagWriter(tmp_path / 'blip', chunk_size=2048, flush_period=3600.0)
    writer.add_topic('/js', JointState)
    full_disk(monkeypatch, after=6, times=1, partial=True)
    sent = 0
    with pytest.raises(bags.BagWriteError):
        for i in range(10_000):
            sent += 1
            writer.write('/js', joint_state(i), T0 + i * DT)
    writer.close()  # retried from the last consistent state: succeeds
    with bags.open_bag(tmp_path / 'blip', require_metadata=True) as reader:
        got = [m.message for m in reader.messages()]
        assert reader.message_count == metadata_of(tmp_path / 'blip')['message_count']
    # Every message handed over, including the one whose chunk write failed, is there.
    assert got == [joint_state(i) for i in range(sent)]
