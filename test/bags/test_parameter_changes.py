"""
Tests of the parameter changes of a bag (``/parameter_events``) in load, analyze and the table.

The bags are written here with :class:`~crane_absorber.bags.BagWriter`: a JointState topic, a
command topic and ParameterEvent messages of two nodes, as rclpy publishes them, with or
without the snapshot of the initial values the node records when a recording starts.
"""

import contextlib
import csv
import io
import json

from crane_absorber import bags
from crane_absorber.bags import analysis
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from rcl_interfaces.msg import ParameterEvent  # noqa: E402,I100
from rclpy.parameter import Parameter  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100

T0 = 1_700_000_000_000_000_000
NODE = '/crane_absorber'


def event(node, new=(), changed=(), deleted=()):
    """Return a ParameterEvent listing ``(name, value)`` pairs as rclpy builds it."""
    message = ParameterEvent(node=node)
    for target, pairs in ((message.new_parameters, new),
                          (message.changed_parameters, changed)):
        target.extend(Parameter(n, value=v).to_parameter_msg() for n, v in pairs)
    message.deleted_parameters.extend(Parameter(n).to_parameter_msg() for n in deleted)
    return message


#: (s after the start, ParameterEvent) written to /parameter_events.
EVENTS = (
    (1.0, event(NODE, changed=[('tuning.mode', 'den_hartog')])),
    (2.0, event('/other', new=[('gain', 3)])),
    (3.0, event(NODE, changed=[('tuning.mode', 'optimal'), ('absorber.damping', 250.0)])),
    (4.0, event('/other', changed=[('gain', 4)], deleted=['limits'])),
    (4.5, event(NODE, changed=[('tuning.active.arm_length', 2.5)])),
    (5.0, event(NODE, changed=[('publish.frame_id', 'x' * 300)])),
)


def write_bag(path, events=EVENTS):
    """Write 6 s of JointState at 10 Hz, one hoist_length command at 2.5 s and ``events``."""
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        writer.add_topic('/hoist_length', Float64)
        writer.add_topic('/parameter_events', ParameterEvent)
        for i in range(61):
            msg = JointState(name=['payload_swing', 'hoist'], position=[0.01 * i, 10.0],
                             velocity=[0.0, 0.0])
            writer.write('/joint_states', msg, T0 + i * 100_000_000)
        writer.write('/hoist_length', Float64(data=12.0), T0 + 2_500_000_000)
        for t, message in events:
            writer.write('/parameter_events', message, T0 + int(t * 1e9))
    return path


def run(*args):
    """Run ``analyze ARGS``; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


def test_load_lists_every_parameter_with_its_kind_and_the_old_value_it_knows(tmp_path):
    tel = analysis.load(write_bag(tmp_path / 'bag'))
    got = [(c.t, c.node, c.name, c.kind, c.old_known, c.old, c.value)
           for c in tel.parameter_changes]
    assert got[:6] == [
        (1.0, NODE, 'tuning.mode', 'changed', False, None, 'den_hartog'),
        (2.0, '/other', 'gain', 'new', False, None, 3),
        (3.0, NODE, 'tuning.mode', 'changed', True, 'den_hartog', 'optimal'),
        (3.0, NODE, 'absorber.damping', 'changed', False, None, 250.0),
        (4.0, '/other', 'gain', 'changed', True, 3, 4),
        (4.0, '/other', 'limits', 'deleted', False, None, None),
    ]
    assert len(got) == 8
    # The same time axis as the commands: seconds since the first message of the bag.
    assert [c.t for c in tel.commands] == [2.5]


def test_analyze_prints_and_writes_the_changes(tmp_path):
    path = write_bag(tmp_path / 'bag')
    status, out, err = run(path, '--json', tmp_path / 'result.json')
    assert status == 0, err
    lines = out.splitlines()
    start = lines.index(next(x for x in lines if x.startswith('Parameter changes:')))
    assert lines[start] == ('Parameter changes: 8 (absorber.damping 1, gain 2, limits 1, '
                            'publish.frame_id 1, tuning.active.arm_length 1, tuning.mode 2)')
    # Two nodes: each line names its node; an unknown old value is '?'.
    assert lines[start + 1] == "      1.000 s  /crane_absorber tuning.mode: ? -> 'den_hartog'"
    assert lines[start + 2] == '      2.000 s  /other gain: 3 (new)'
    assert lines[start + 3] == \
        "      3.000 s  /crane_absorber tuning.mode: 'den_hartog' -> 'optimal'"
    assert '      4.000 s  /other limits: ? -> (deleted)' in lines
    # A long value is echoed bounded (errors.shown: 80 characters, the true length given).
    frame = next(x for x in lines if 'publish.frame_id' in x and ' s  ' in x)
    assert frame.endswith("...' (300 characters)") and len(frame) < 140
    # The read-only mirrors the simulation sets itself are counted, not listed.
    assert not any('tuning.active.arm_length:' in x for x in lines)
    assert lines[start + 8] == '  ... 1 of the read-only tuning.active.* mirrors (see --json)'
    document = json.loads((tmp_path / 'result.json').read_text())
    changes = document['parameter_changes']
    assert changes['total'] == 8 and changes['changed']['tuning.mode'] == 2
    assert changes['list'][2] == {'t': 3.0, 'node': NODE, 'name': 'tuning.mode',
                                  'kind': 'changed', 'old': 'den_hartog', 'old_known': True,
                                  'value': 'optimal'}
    assert changes['list'][6]['name'] == 'tuning.active.arm_length'


def test_a_bag_without_parameter_events_says_none_recorded(tmp_path):
    path = write_bag(tmp_path / 'bag', events=())
    assert analysis.load(path).parameter_changes == []
    status, out, _ = run(path, '--json', '-')
    assert status == 0
    assert json.loads(out)['parameter_changes'] == {
        'changed': {}, 'total': 0, 'list': [], 'initial': {'total': 0, 'list': []}}
    status, out, _ = run(path)
    assert 'Parameter changes: none recorded' in out.splitlines()


def test_rosbags_and_mcap_ros2_decode_the_events_from_the_embedded_schema(tmp_path):
    highlevel = pytest.importorskip('rosbags.highlevel')
    mcap_ros2_reader = pytest.importorskip('mcap_ros2.reader')
    path = write_bag(tmp_path / 'bag')
    with highlevel.AnyReader([path]) as reader:    # types from the bag's schemas alone
        connections = [c for c in reader.connections if c.topic == '/parameter_events']
        assert [c.msgtype for c in connections] == ['rcl_interfaces/msg/ParameterEvent']
        decoded = [reader.deserialize(raw, c.msgtype)
                   for c, _, raw in reader.messages(connections=connections)]
    assert [m.node for m in decoded] == [m.node for _, m in EVENTS]
    assert decoded[0].changed_parameters[0].name == 'tuning.mode'
    assert decoded[0].changed_parameters[0].value.string_value == 'den_hartog'
    assert decoded[2].changed_parameters[1].value.double_value == 250.0
    assert decoded[3].deleted_parameters[0].name == 'limits'
    (mcap_file,) = path.glob('*.mcap')
    messages = [m.ros_msg for m in mcap_ros2_reader.read_ros2_messages(
        str(mcap_file), topics=['/parameter_events'])]
    assert [m.node for m in messages] == [m.node for _, m in EVENTS]
    assert messages[1].new_parameters[0].value.integer_value == 3
    assert messages[2].changed_parameters[0].value.string_value == 'optimal'


def test_serialize_cuts_rclpy_s_estimate_to_the_bytes_the_fields_take():
    from crane_absorber.bags import schema
    from rclpy.serialization import deserialize_message, serialize_message
    _, message = EVENTS[2]
    data = schema.serialize(message)
    # rclpy's buffer is longer than the data (the size estimate counts alignment for the
    # empty int64[] and float64[] of each ParameterValue); the cut bytes decode the same.
    assert len(serialize_message(message)) > len(data) == schema.cdr_length(message)
    assert deserialize_message(data, ParameterEvent) == message
    joints = JointState(name=['hoist'], position=[1.0], velocity=[], effort=[])
    data = schema.serialize(joints)
    assert len(data) == schema.cdr_length(joints) <= len(serialize_message(joints))
    assert deserialize_message(data, JointState) == joints
    # Types without sequences of 8-byte numbers keep rclpy's bytes unchanged.
    assert schema.serialize(Float64(data=2.0)) == serialize_message(Float64(data=2.0))


#: The node's snapshot at the recording start: every parameter as new (at the first message).
SNAPSHOT = (0.0, event(NODE, new=[('tuning.mode', 'manual'), ('absorber.damping', 200.0),
                                  ('record.enabled', True), ('publish.frame_id', ''),
                                  ('tuning.active.arm_length', 2.0)]))


def test_the_snapshot_gives_the_old_values_and_is_not_listed_as_changes(tmp_path):
    tel = analysis.load(write_bag(tmp_path / 'bag', events=(SNAPSHOT,) + EVENTS))
    assert [(p.t, p.node, p.name, p.kind, p.value) for p in tel.initial_parameters] == [
        (0.0, NODE, 'tuning.mode', 'initial', 'manual'),
        (0.0, NODE, 'absorber.damping', 'initial', 200.0),
        (0.0, NODE, 'record.enabled', 'initial', True),
        (0.0, NODE, 'publish.frame_id', 'initial', ''),
        (0.0, NODE, 'tuning.active.arm_length', 'initial', 2.0)]
    got = [(c.t, c.node, c.name, c.kind, c.old_known, c.old, c.value)
           for c in tel.parameter_changes]
    assert len(got) == 8                                # the changes only, as without it
    assert got[0] == (1.0, NODE, 'tuning.mode', 'changed', True, 'manual', 'den_hartog')
    assert got[3] == (3.0, NODE, 'absorber.damping', 'changed', True, 200.0, 250.0)
    # A node's new-only event after the telemetry started is a change (declared mid-run).
    assert got[1] == (2.0, '/other', 'gain', 'new', False, None, 3)

    status, out, err = run(tmp_path / 'bag', '--json', tmp_path / 'result.json')
    assert status == 0, err
    lines = out.splitlines()
    start = lines.index(next(x for x in lines if x.startswith('Parameter changes:')))
    assert lines[start] == ('Parameter changes: 8 (absorber.damping 1, gain 2, limits 1, '
                            'publish.frame_id 1, tuning.active.arm_length 1, tuning.mode 2)')
    assert lines[start + 1] == \
        '  initial values: 5 parameters at 0.000 s (not changes; see --json)'
    assert lines[start + 2] == \
        "      1.000 s  /crane_absorber tuning.mode: 'manual' -> 'den_hartog'"
    assert not any('(initial' in x or "tuning.mode: 'manual' (new)" in x for x in lines)
    document = json.loads((tmp_path / 'result.json').read_text())
    changes = document['parameter_changes']
    assert changes['total'] == 8 and changes['changed']['tuning.mode'] == 2
    assert changes['initial']['total'] == 5
    assert changes['initial']['list'][0] == {'t': 0.0, 'node': NODE, 'name': 'tuning.mode',
                                             'value': 'manual'}
    assert changes['list'][0]['old'] == 'manual' and changes['list'][0]['old_known']


def test_only_a_node_s_new_only_events_before_the_telemetry_and_its_changes_are_initial(
        tmp_path):
    """The declaration events of a node started after the recording are initial values."""
    late = '/late'
    events = ((-0.3, event(late, new=[('a', 1)])),       # declared one by one
              (-0.2, event(late, new=[('b', 2)])),
              (-0.1, event(late, changed=[('a', 5)])),   # a change before the telemetry
              (-0.05, event(late, new=[('c', 3)])),      # new after a change: listed
              (0.0, event(NODE, new=[('tuning.mode', 'manual')])),
              (1.0, event(NODE, changed=[('tuning.mode', 'optimal')])))
    tel = analysis.load(write_bag(tmp_path / 'bag', events=events))
    # The bag starts at the first event: -0.3 s is 0.0 on its time axis.
    assert [(p.node, p.name, p.value, round(p.t, 9)) for p in tel.initial_parameters] == [
        (late, 'a', 1, 0.0), (late, 'b', 2, 0.1), (NODE, 'tuning.mode', 'manual', 0.3)]
    assert [(c.node, c.name, c.kind, c.old_known, c.old, c.value)
            for c in tel.parameter_changes] == [
        (late, 'a', 'changed', True, 1, 5), (late, 'c', 'new', False, None, 3),
        (NODE, 'tuning.mode', 'changed', True, 'manual', 'optimal')]
    status, out, _ = run(tmp_path / 'bag')
    assert status == 0
    assert '  initial values: 3 parameters of 2 nodes at 0.000 s (not changes; see --json)' \
        in out.splitlines()


def test_a_bag_with_only_the_snapshot_counts_it_and_lists_no_change(tmp_path):
    status, out, _ = run(write_bag(tmp_path / 'bag', events=(SNAPSHOT,)), '--json', '-')
    assert status == 0
    document = json.loads(out)['parameter_changes']
    assert (document['total'], document['list'], document['initial']['total']) == (0, [], 5)
    status, out, _ = run(tmp_path / 'bag')
    lines = out.splitlines()
    start = lines.index('Parameter changes: none recorded')
    assert lines[start + 1] == \
        '  initial values: 5 parameters at 0.000 s (not changes; see --json)'


def read_csv(path):
    """Return the rows of a CSV file as dictionaries."""
    with open(path, newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


def test_csv_lists_the_initial_values_then_the_changes_by_time(tmp_path):
    events = (SNAPSHOT,) + EVENTS + (
        (5.5, event(NODE, changed=[('publish.frame_id', 'a,"b"')])),
        (5.6, event('/other', changed=[('weights', [0.5, 1.25])])))
    path = write_bag(tmp_path / 'bag', events=events)
    status, out, err = run(path, '--csv', tmp_path / 'csv')
    assert status == 0, err
    assert 'parameter_changes.csv' in analysis.CSV_FILES
    rows = read_csv(tmp_path / 'csv' / 'parameter_changes.csv')
    assert list(rows[0]) == ['t', 'node', 'name', 'kind', 'old_known', 'old', 'value']
    assert [(r['kind'], r['name'], r['value']) for r in rows[:5]] == [
        ('initial', 'tuning.mode', 'manual'), ('initial', 'absorber.damping', '200.0'),
        ('initial', 'record.enabled', 'true'), ('initial', 'publish.frame_id', ''),
        ('initial', 'tuning.active.arm_length', '2.0')]
    assert all(r['t'] == '0.0' and r['old_known'] == 'false' and r['old'] == ''
               for r in rows[:5])
    changes = rows[5:]
    assert len(changes) == 10
    assert [float(r['t']) for r in changes] == sorted(float(r['t']) for r in changes)
    assert changes[0] == {'t': '1.0', 'node': NODE, 'name': 'tuning.mode', 'kind': 'changed',
                          'old_known': 'true', 'old': 'manual', 'value': 'den_hartog'}
    assert changes[1] == {'t': '2.0', 'node': '/other', 'name': 'gain', 'kind': 'new',
                          'old_known': 'false', 'old': '', 'value': '3'}
    assert (changes[5]['name'], changes[5]['kind'], changes[5]['old'], changes[5]['value']) \
        == ('limits', 'deleted', '', '')
    assert changes[7]['value'] == 'x' * 300                 # the CSV holds the whole value
    assert (changes[8]['old'], changes[8]['value']) == ('x' * 300, 'a,"b"')
    assert changes[9]['value'] == '0.5 1.25'
    # A bag without /parameter_events: the header alone.
    status, _, err = run(write_bag(tmp_path / 'none', events=()), '--csv', tmp_path / 'c2')
    assert status == 0, err
    assert (tmp_path / 'c2' / 'parameter_changes.csv').read_text() == \
        't,node,name,kind,old_known,old,value\n'
