"""
The fast bag reader (bags.fast_reader, bags.cdr) checked message for message against rosbags.

On the sample bag (``bags/sample``) and on a bag recorded here by the node's
:class:`~crane_absorber.bags.recorder.Recorder` (several chunks, a JointState topic whose
joints change, so both the vectorised and the per-message decoding run), every topic read by
:func:`crane_absorber.bags.fast_reader.read_topics` must give the log times and CDR bytes that
``rosbags.highlevel.AnyReader`` gives, and the decoded JointState and Float64 values must be
the ones rosbags deserialises.
"""

from pathlib import Path

from crane_absorber import bags
from crane_absorber.bags import cdr, fast_reader
from crane_absorber.bags.recorder import Recorder
import numpy as np
import pytest

highlevel = pytest.importorskip('rosbags.highlevel')
pytest.importorskip('rclpy.serialization')
from geometry_msgs.msg import Vector3Stamped  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100

SAMPLE = Path(__file__).resolve().parents[2] / 'bags' / 'sample'
T0 = 1_700_000_000_000_000_000
DT = 10_000_000
DECODED_TYPES = ('sensor_msgs/msg/JointState', 'std_msgs/msg/Float64')


@pytest.fixture(scope='module')
def recorded_bag(tmp_path_factory):
    """Record 3 s of telemetry with the Recorder, in small chunks."""
    recorder = Recorder(chunk_size=4096, flush_period=3600.0)
    recorder.add_topic('/crane/joint_states', JointState)
    recorder.add_topic('/crane/payload/swing_amplitude', Float64)
    recorder.add_topic('/crane/external_force', Vector3Stamped)
    path = recorder.start(tmp_path_factory.mktemp('recorded'), name='run')
    for tick in range(300):
        joints = JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                            position=[0.01 * np.sin(tick / 7), -0.02 * tick, 10.0 + tick / 1e3],
                            velocity=[0.1 * tick, 0.2, -0.001], effort=[0.0, 1.5, -2.0])
        joints.header.stamp.sec, joints.header.stamp.nanosec = divmod(T0 + tick * DT, 10**9)
        recorder.record('/crane/joint_states', joints, T0 + tick * DT)
        recorder.record('/crane/payload/swing_amplitude', Float64(data=tick / 3), T0 + tick * DT)
        if tick % 50 == 0:
            force = Vector3Stamped()
            force.vector.x = float(tick)
            recorder.record('/crane/external_force', force, T0 + tick * DT + 1)
    recorder.stop()
    return path


@pytest.fixture(scope='module')
def varying_bag(tmp_path_factory):
    """
    Write a JointState topic whose joint set changes: the per-message decoding path.

    Every array is filled: rosbags refuses the padding rmw leaves after a message that ends
    with an empty array ("CDR message size mismatch").
    """
    path = tmp_path_factory.mktemp('varying') / 'run'
    with bags.BagWriter(path, chunk_size=2048) as writer:
        writer.add_topic('/joint_states', JointState)
        for tick in range(120):
            names = ['payload_swing', 'hoist'] if tick % 3 else ['payload_swing']
            msg = JointState(name=names, position=[0.001 * tick, 12.0][:len(names)],
                             velocity=[0.5, -0.1][:len(names)], effort=[1.0, 2.0][:len(names)])
            writer.write('/joint_states', msg, T0 + tick * DT)
    return path


def rosbags_messages(path):
    """Return ``{topic: [(log time, raw bytes, deserialised)]}`` as rosbags reads the bag."""
    out = {}
    with highlevel.AnyReader([Path(path)]) as reader:
        for connection, timestamp, raw in reader.messages():
            decoded = (reader.deserialize(raw, connection.msgtype)
                       if connection.msgtype in DECODED_TYPES else None)
            out.setdefault(connection.topic, []).append((timestamp, bytes(raw), decoded))
    return out


@pytest.mark.parametrize('which', ['sample', 'recorded', 'varying'])
def test_every_message_matches_rosbags(which, recorded_bag, varying_bag):
    path = {'sample': SAMPLE, 'recorded': recorded_bag, 'varying': varying_bag}[which]
    expected = rosbags_messages(path)
    with bags.open_bag(path) as reader:
        topics = sorted(reader.topics)
        types = {name: info.type for name, info in reader.topics.items()}
        fast = fast_reader.read_topics(reader, topics)
    assert sorted(t for t in topics if len(fast[t])) == sorted(expected)
    checked = 0
    for topic in expected:
        series = fast[topic]
        assert series.log_time.tolist() == [ns for ns, _, _ in expected[topic]], topic
        assert series.items == [data for _, data, _ in expected[topic]], topic
        checked += len(series)
        if types[topic] == 'std_msgs/msg/Float64':
            np.testing.assert_array_equal(cdr.decode_float64(series),
                                          [m.data for _, _, m in expected[topic]])
        elif types[topic] == 'sensor_msgs/msg/JointState':
            check_joint_states(series, [m for _, _, m in expected[topic]])
    assert checked == sum(len(v) for v in expected.values()) > 0


def check_joint_states(series, messages):
    """Compare the decoded JointState arrays with rosbags' messages, joint by joint."""
    decoded = cdr.decode_joint_rows(series)
    if decoded is None:
        decoded = cdr.decode_joint_items(series)
    stamp_ns, names, fields = decoded
    assert stamp_ns.tolist() == [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                                 for m in messages]
    for field_name in ('position', 'velocity', 'effort'):
        block = fields[field_name]
        for i, msg in enumerate(messages):
            values = dict(zip(msg.name, getattr(msg, field_name)))
            if len(values) != len(msg.name):
                continue  # an empty or short array: not given per joint
            for j, name in enumerate(names):
                got = block[i, j] if block is not None else np.nan
                if name in values:
                    assert got == values[name] or np.isnan(got) and np.isnan(values[name]), (
                        field_name, i, name)
                else:
                    assert np.isnan(got), (field_name, i, name)


def test_the_recorded_bag_uses_both_decoders(recorded_bag, varying_bag):
    with bags.open_bag(recorded_bag) as reader:
        fixed = fast_reader.read_topics(reader, ['/crane/joint_states'])
        assert reader.summary is not None and len(reader.summary.chunk_indexes) > 1
    with bags.open_bag(varying_bag) as reader:
        varying = fast_reader.read_topics(reader, ['/joint_states'])
    assert cdr.decode_joint_rows(fixed['/crane/joint_states']) is not None  # vectorised
    assert cdr.decode_joint_rows(varying['/joint_states']) is None  # one by one


def test_indexed_and_sequential_reads_agree(crane_bag):
    with bags.open_bag(crane_bag) as reader:
        topics = ['/crane/joint_states', '/crane/baseline/swing_amplitude',
                  '/crane/diagnostics', '/crane/hoist_length']
        fast = fast_reader.read_topics(reader, topics)
        slow = fast_reader.read_sequential(reader, topics)
        expected = {t: [(m.log_time_ns, m.message) for m in reader.messages([t], raw=True)]
                    for t in topics}
    for topic in topics:
        assert fast[topic].log_time.tolist() == [ns for ns, _ in expected[topic]]
        assert fast[topic].items == [data for _, data in expected[topic]]
        assert slow[topic].items == fast[topic].items
    assert fast['/crane/joint_states'].rows is not None  # fixed layout: vectorised
