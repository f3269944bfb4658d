"""Tests of the rosbag2-compatible MCAP writer, reader and salvage."""

import domains  # noqa: I100 (test helper module)
import errno
import json
from pathlib import Path
import re
import shutil

from crane_absorber.bags import rosbag2 as bag
from crane_absorber.tools import salvage as salvage_tool
import pytest
import yaml

rclpy_serialization = pytest.importorskip('rclpy.serialization')
from builtin_interfaces.msg import Time  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from geometry_msgs.msg import Point, Vector3Stamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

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
    """The messages :func:`write_sample` writes, in order: (topic, log time, message)."""
    out = []
    for i in range(ticks):
        for topic, (_, make) in TOPICS.items():
            if topic == '/crane/diagnostics' and i % 10:
                continue
            out.append((topic, T0 + i * DT, make(i)))
    return out


def write_sample(path, ticks=60, **options):
    with bag.BagWriter(path, **options) as writer:
        for topic, (type_name, _) in TOPICS.items():
            writer.add_topic(topic, type_name)
        for topic, log_time, msg in expected_messages(ticks):
            writer.write(topic, msg, log_time)
    return path


def metadata_of(path):
    return yaml.safe_load((Path(path) / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']


# -- round trip ----------------------------------------------------------------------------


def test_round_trip_with_own_reader(tmp_path):
    path = write_sample(tmp_path / 'run')
    expected = expected_messages(60)
    with bag.open_bag(path) as reader:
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
    assert bag.type_description_hash('visualization_msgs/msg/MarkerArray') == reported
    with bag.BagWriter(tmp_path / 'hash') as writer:
        writer.add_topic('/markers', MarkerArray, qos_profiles=[offered])
    topic = metadata_of(tmp_path / 'hash')['topics_with_message_count'][0]['topic_metadata']
    assert topic['type_description_hash'] == reported
    assert topic['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert topic['offered_qos_profiles'][0]['durability'] == 'volatile'


# -- schema text ---------------------------------------------------------------------------


def test_schema_text_has_each_dependency_once_after_the_root():
    text = bag.message_definition('visualization_msgs/msg/MarkerArray')
    root = (Path(bag._interface_file('visualization_msgs', 'MarkerArray', '.msg'))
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
        assert body == Path(bag._interface_file(package, short, '.msg')).read_text()
    # Every separator line is exactly 80 '='.
    for line in text.splitlines():
        if line.startswith('='):
            assert line == '=' * 80


def test_type_hash_is_the_installed_type_description():
    path = bag._interface_file('sensor_msgs', 'JointState', '.json')
    recorded = json.loads(Path(path).read_text())['type_hashes'][0]
    assert recorded['type_name'] == 'sensor_msgs/msg/JointState'
    assert bag.type_description_hash('sensor_msgs/JointState') == recorded['hash_string']


def test_qos_profile_from_rclpy_and_dict():
    from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy)
    from rclpy.duration import Duration
    profile = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(seconds=1, nanoseconds=5))
    converted = bag.qos_profile_dict(profile)
    assert converted['history'] == 'keep_last' and converted['depth'] == 5
    assert converted['reliability'] == 'best_effort'
    assert converted['durability'] == 'transient_local'
    assert converted['deadline'] == {'sec': 1, 'nsec': 5}
    assert converted['lifespan'] == {'sec': 9223372036, 'nsec': 854775807}
    assert bag.qos_profile_dict({'depth': 1})['depth'] == 1
    with pytest.raises(ValueError, match='reliability'):
        bag.qos_profile_dict({'reliability': 'sometimes'})
    with pytest.raises(ValueError, match='unknown QoS keys'):
        bag.qos_profile_dict({'speed': 1})


# -- writer misuse ---------------------------------------------------------------------------


def test_writer_rejects_misuse(tmp_path):
    with bag.BagWriter(tmp_path / 'b') as writer:
        writer.add_topic('/a', 'std_msgs/msg/Float64')
        writer.add_topic('/a', 'std_msgs/Float64')  # same type again: fine
        with pytest.raises(bag.TopicError, match='registered as std_msgs/msg/Float64'):
            writer.add_topic('/a', 'sensor_msgs/msg/JointState')
        with pytest.raises(bag.TopicError, match='not registered'):
            writer.write('/b', Float64(), 1)
        with pytest.raises(bag.TopicError, match='carries std_msgs/msg/Float64'):
            writer.write('/a', JointState(), 1)
        with pytest.raises(bag.MessageTypeError, match='pkg/msg/Type'):
            writer.add_topic('/c', 'Float64')
        with pytest.raises(bag.MessageTypeError, match='no definition'):
            writer.add_topic('/c', 'std_msgs/msg/NoSuchType')
        with pytest.raises(ValueError, match='log_time_ns'):
            writer.write('/a', Float64(), -1)
    writer.close()  # idempotent
    with pytest.raises(bag.BagWriteError, match='closed'):
        writer.write('/a', Float64(), 1)
    with pytest.raises(bag.BagExistsError):
        bag.BagWriter(tmp_path / 'b')
    with pytest.raises(ValueError, match='chunk_size'):
        bag.BagWriter(tmp_path / 'c', chunk_size=10)


def test_unwritable_location_is_a_bag_write_error(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    with pytest.raises(bag.BagWriteError) as caught:
        bag.BagWriter(blocker / 'bag')
    assert caught.value.errno in (errno.ENOTDIR, errno.EEXIST)


# -- damaged input gives typed errors --------------------------------------------------------


def test_missing_and_foreign_paths(tmp_path):
    with pytest.raises(bag.BagNotFoundError):
        bag.open_bag(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(bag.BagNotFoundError, match='neither'):
        bag.open_bag(tmp_path / 'empty')
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'this is not an mcap file at all' * 10)
    with pytest.raises(bag.CorruptBagError, match='bad magic'):
        bag.open_bag(junk)
    (tmp_path / 'tiny.mcap').write_bytes(b'\x89MC')
    with pytest.raises(bag.CorruptBagError):
        bag.open_bag(tmp_path / 'tiny.mcap')


def test_truncated_file_is_unfinished_with_a_remedy(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=200, chunk_size=4096)
    data = (path / 'run_0.mcap').read_bytes()
    (path / 'run_0.mcap').write_bytes(data[:len(data) // 2])
    (path / 'metadata.yaml').unlink()
    with pytest.raises(bag.UnfinishedBagError, match='salvage'):
        bag.open_bag(path)
    with pytest.raises(bag.UnfinishedBagError, match='no metadata.yaml'):
        bag.open_bag(path / 'run_0.mcap')


def test_missing_metadata_is_typed_when_required(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=5)
    (path / 'metadata.yaml').unlink()
    with pytest.raises(bag.MissingMetadataError, match='metadata.yaml'):
        bag.open_bag(path, require_metadata=True)
    with bag.open_bag(path) as reader:  # the finished MCAP alone is readable
        assert reader.message_count == len(expected_messages(5))
        assert reader.metadata is None


def test_corrupt_metadata(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=5)
    (path / 'metadata.yaml').write_text('rosbag2_bagfile_information: [unclosed')
    with pytest.raises(bag.CorruptMetadataError, match='cannot parse'):
        bag.open_bag(path)
    (path / 'metadata.yaml').write_text('something_else: 1\n')
    with pytest.raises(bag.CorruptMetadataError, match='rosbag2_bagfile_information'):
        bag.open_bag(path)
    (path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'version': 9, 'storage_identifier': 'sqlite3', 'relative_file_paths': ['x.db3']}}))
    with pytest.raises(bag.UnsupportedBagError, match='sqlite3'):
        bag.open_bag(path)
    (path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'version': 9, 'storage_identifier': 'mcap', 'relative_file_paths': ['gone.mcap']}}))
    with pytest.raises(bag.CorruptMetadataError, match='gone.mcap'):
        bag.open_bag(path)


@pytest.mark.parametrize('compression', ['zstd', 'none'])
def test_damaged_chunk_bytes_raise_corrupt_bag_error(tmp_path, compression):
    path = write_sample(tmp_path / 'run', ticks=100, chunk_size=2048, compression=compression)
    mcap_file = path / 'run_0.mcap'
    data = bytearray(mcap_file.read_bytes())
    middle = len(data) // 3
    data[middle:middle + 64] = bytes(64)
    mcap_file.write_bytes(bytes(data))
    with pytest.raises(bag.CorruptBagError):
        with bag.open_bag(path) as reader:
            for _ in reader.messages():
                pass


def test_reader_messages_filters_topics(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=10)
    with bag.open_bag(path) as reader:
        raw = list(reader.messages(topics=['/crane/payload/swing_amplitude'], raw=True))
        with pytest.raises(bag.TopicError, match='/nope'):
            list(reader.messages(topics=['/nope']))
    assert len(raw) == 10
    assert all(isinstance(m.message, bytes) for m in raw)


# -- crash bound and salvage -----------------------------------------------------------------


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def snapshot_unfinished(writer, target_dir):
    """Copy what a writer has on disk now, as a killed recorder would leave it."""
    target_dir.mkdir()
    shutil.copyfile(writer.mcap_path, target_dir / writer.mcap_path.name)
    return target_dir


def test_flush_period_bounds_the_loss(tmp_path):
    clock = FakeClock()
    writer = bag.BagWriter(tmp_path / 'live', clock=clock, flush_period=1.0,
                           chunk_size=1 << 20)
    writer.add_topic('/f', Float64)
    for i in range(50):
        writer.write('/f', Float64(data=float(i)), T0 + i * DT)
    # Nothing flushed yet: a crash now loses everything that is in the open chunk.
    with pytest.raises(bag.CorruptBagError, match='nothing can be recovered'):
        bag.salvage(snapshot_unfinished(writer, tmp_path / 'early'))
    clock.now = 1.0  # one flush period later the next write closes the chunk
    writer.write('/f', Float64(data=50.0), T0 + 50 * DT)
    for i in range(51, 60):
        writer.write('/f', Float64(data=float(i)), T0 + i * DT)
    killed = snapshot_unfinished(writer, tmp_path / 'killed')
    report = bag.salvage(killed)
    assert report.messages == 51
    with bag.open_bag(killed, require_metadata=True) as reader:
        assert [m.message.data for m in reader.messages()] == [float(i) for i in range(51)]
    # flush_if_due flushes when idle, too.
    assert writer.flush_if_due() is False
    clock.now = 2.5
    assert writer.flush_if_due() is True
    writer.close()


def test_chunk_size_bounds_the_loss(tmp_path):
    chunk_size = 4096
    writer = bag.BagWriter(tmp_path / 'live', chunk_size=chunk_size, flush_period=3600.0)
    writer.add_topic('/js', JointState)
    sizes = []
    for i in range(400):
        msg = joint_state(i)
        sizes.append(len(rclpy_serialization.serialize_message(msg)))
        writer.write('/js', msg, T0 + i * DT)
    killed = snapshot_unfinished(writer, tmp_path / 'killed')
    writer.close()
    report = bag.salvage(killed)
    lost = sizes[report.messages:]
    record_overhead = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, times
    assert 0 < report.messages < 400
    assert sum(s + record_overhead for s in lost) <= chunk_size + max(sizes) + record_overhead


def test_salvage_of_every_truncation_recovers_the_complete_chunks(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=120, chunk_size=2048)
    data = (path / 'run_0.mcap').read_bytes()
    from mcap.reader import make_reader
    with open(path / 'run_0.mcap', 'rb') as stream:
        chunk_indexes = make_reader(stream).get_summary().chunk_indexes
    expected = expected_messages(120)
    for cut in range(len(data) // 5, len(data) - 100, len(data) // 7):
        target = tmp_path / f'cut_{cut}'
        target.mkdir()
        (target / 'run_0.mcap').write_bytes(data[:cut])
        report = bag.salvage(target)
        assert report.action == 'rewritten'
        assert (target / 'run_0.mcap.corrupt').read_bytes() == data[:cut]
        complete = [c for c in chunk_indexes
                    if c.chunk_start_offset + c.chunk_length <= cut]
        with bag.open_bag(target, require_metadata=True) as reader:
            got = list(reader.messages())
            assert reader.message_count == len(got) == metadata_of(target)['message_count']
        assert len(got) >= sum(1 for _ in complete) and len(got) > 0
        # What comes back is exactly a prefix of what was written.
        for message, (topic, log_time, original) in zip(got, expected):
            assert (message.topic, message.log_time_ns) == (topic, log_time)
            assert message.message == original
        last_complete = max(c.message_end_time for c in complete) if complete else None
        if last_complete is not None:
            assert got[-1].log_time_ns >= last_complete


def test_salvage_completes_metadata_only_and_leaves_finished_bags(tmp_path):
    path = write_sample(tmp_path / 'run', ticks=10)
    original = metadata_of(path)
    report = bag.salvage(path)
    assert report.action == 'already-complete'
    (path / 'metadata.yaml').unlink()
    report = bag.salvage(path)
    assert report.action == 'metadata-written'
    rebuilt = metadata_of(path)
    for key in ('message_count', 'starting_time', 'duration', 'relative_file_paths'):
        assert rebuilt[key] == original[key]
    assert rebuilt['topics_with_message_count'] == original['topics_with_message_count']


def test_salvage_refuses_unrecoverable_and_keeps_original(tmp_path):
    target = tmp_path / 'bad'
    target.mkdir()
    header_only = bag._MAGIC + b'\x01' + (5).to_bytes(8, 'little') + b'\x00' * 5
    (target / 'bad_0.mcap').write_bytes(header_only)
    with pytest.raises(bag.CorruptBagError, match='nothing can be recovered'):
        bag.salvage(target)
    assert (target / 'bad_0.mcap').read_bytes() == header_only


def test_salvage_tool_reports_and_fails_cleanly(tmp_path, capsys):
    path = write_sample(tmp_path / 'run', ticks=30, chunk_size=2048)
    data = (path / 'run_0.mcap').read_bytes()
    (path / 'run_0.mcap').write_bytes(data[:len(data) * 2 // 3])
    (path / 'metadata.yaml').unlink()
    assert salvage_tool.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert 'recovered' in out and '.corrupt' in out
    assert salvage_tool.main([str(tmp_path / 'missing')]) == 1
    captured = capsys.readouterr()
    assert captured.err.startswith('ERROR: ') and 'Traceback' not in captured.err


# -- write failures --------------------------------------------------------------------------


def failing_writes(monkeypatch, after, times=None):
    """Make the file write raise ENOSPC from the ``after``-th call, ``times`` times."""
    calls = {'n': 0, 'failed': 0}
    real = bag._write_fd

    def write(fd, data):
        calls['n'] += 1
        if calls['n'] > after and (times is None or calls['failed'] < times):
            calls['failed'] += 1
            # a partial write first, as a filling disk does
            real(fd, bytes(data[:len(data) // 2]))
            raise OSError(errno.ENOSPC, 'No space left on device')
        return real(fd, data)

    monkeypatch.setattr(bag, '_write_fd', write)
    return calls


def test_persistent_enospc_leaves_a_salvageable_prefix(tmp_path, monkeypatch):
    writer = bag.BagWriter(tmp_path / 'full', chunk_size=2048, flush_period=3600.0)
    writer.add_topic('/js', JointState)
    failing_writes(monkeypatch, after=10)
    written = 0
    with pytest.raises(bag.BagWriteError) as caught:
        for i in range(10_000):
            writer.write('/js', joint_state(i), T0 + i * DT)
            written += 1
    assert caught.value.errno == errno.ENOSPC
    assert 'No space left' in str(caught.value)
    with pytest.raises(bag.BagWriteError, match='run salvage'):
        writer.close()
    assert not (tmp_path / 'full' / 'metadata.yaml').exists()
    monkeypatch.undo()  # space is freed
    report = bag.salvage(tmp_path / 'full')
    assert 0 < report.messages <= written
    with bag.open_bag(tmp_path / 'full') as reader:
        got = [m.message for m in reader.messages()]
    assert got == [joint_state(i) for i in range(report.messages)]


def test_transient_write_failure_still_closes_properly(tmp_path, monkeypatch):
    writer = bag.BagWriter(tmp_path / 'blip', chunk_size=2048, flush_period=3600.0)
    writer.add_topic('/js', JointState)
    failing_writes(monkeypatch, after=6, times=1)
    sent = 0
    with pytest.raises(bag.BagWriteError):
        for i in range(10_000):
            sent += 1
            writer.write('/js', joint_state(i), T0 + i * DT)
    writer.close()  # retried from the last consistent state: succeeds
    with bag.open_bag(tmp_path / 'blip', require_metadata=True) as reader:
        got = [m.message for m in reader.messages()]
        assert reader.message_count == metadata_of(tmp_path / 'blip')['message_count']
    # Every message handed over, including the one whose chunk write failed, is there.
    assert got == [joint_state(i) for i in range(sent)]


def test_undeserialisable_payload_is_corrupt_bag_error(tmp_path):
    with bag.BagWriter(tmp_path / 'cdr') as writer:
        writer.add_topic('/js', JointState)
        writer.write('/js', b'\x00\x01\x00\x00' + b'\xff' * 12, T0)
    with bag.open_bag(tmp_path / 'cdr') as reader:
        assert len(list(reader.messages(raw=True))) == 1
        with pytest.raises(bag.CorruptBagError, match='does not deserialise'):
            list(reader.messages())


def test_random_damage_gives_only_typed_errors(tmp_path):
    import random
    path = write_sample(tmp_path / 'src', ticks=40, chunk_size=2048)
    data = (path / 'src_0.mcap').read_bytes()
    generator = random.Random(7)
    outcomes = set()
    for trial in range(40):
        damaged = bytearray(data)
        start = generator.randrange(len(damaged))
        for k in range(start, min(len(damaged), start + generator.choice([1, 8, 64]))):
            damaged[k] = generator.randrange(256)
        target = tmp_path / f'd{trial}'
        target.mkdir()
        (target / 'd.mcap').write_bytes(bytes(damaged[:generator.randrange(9, len(data))]
                                              if trial % 2 else damaged))
        for action in ('read', 'salvage'):
            try:
                if action == 'read':
                    with bag.open_bag(target) as reader:
                        for _ in reader.messages():
                            pass
                else:
                    bag.salvage(target)
                outcomes.add('ok')
            except bag.BagError:
                outcomes.add('typed error')
    assert 'typed error' in outcomes  # the damage was noticed at least sometimes
