"""
Parameter changes in the node's bag, from a real recording (domain 73).

A ``tuning.mode`` change by the SetParameters service (what ``ros2 param set`` calls) while
the node records is in its bag as the ``rcl_interfaces/msg/ParameterEvent`` that rclpy
publishes on ``/parameter_events``; rosbags and mcap_ros2 decode it from the bag's schema and
``analyze`` lists it (table and ``--json``) on the time axis of the topic commands. The bag
starts with the node's snapshot of every parameter (one ParameterEvent, all new), recorded
when the recording starts (at start-up by ``record.enabled:=true``, or later by the ``record``
service): analyze takes the old values of the first changes from it and does not list it.
"""

import contextlib
import io
import json

from node_harness import domain
import pytest

pytest.importorskip('rclpy')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from rcl_interfaces.msg import ParameterEvent  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100
from std_srvs.srv import SetBool  # noqa: E402,I100


def analyze(*args):
    """Run the ``analyze`` command; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


@domain(73)
def test_a_parameter_set_while_recording_is_in_the_bag_and_in_analyze(ros, tmp_path):
    events = ros.collect(ParameterEvent, '/parameter_events')
    node = ros.start(real_time_factor=5.0, **{'record.enabled': True,
                                              'record.directory': str(tmp_path),
                                              'tuning.mode': 'manual'})
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: hoist.get_subscription_count() and node.sim.t > 1.0)
    target = node.get_parameter('hoist.target_length').value
    names = sorted(node.list_parameters([], 0).names)
    hoist.publish(Float64(data=21.0))
    assert ros.spin_until(lambda: node.get_parameter('hoist.target_length').value == 21.0)

    (result,) = ros.set_parameters('/crane_absorber', **{'tuning.mode': 'den_hartog'})
    assert result.successful, result.reason
    (result,) = ros.set_parameters('/crane_absorber', **{'tuning.mode': 'bogus'})
    assert not result.successful                  # refused: no event, nothing recorded
    (result,) = ros.set_parameters('/crane_absorber', **{'tuning.mode': 'optimal'})
    assert result.successful, result.reason
    t = node.sim.t
    assert ros.spin_until(lambda: node.sim.t > t + 0.5)
    hoist.publish(Float64(data=22.0))
    assert ros.spin_until(lambda: node.get_parameter('hoist.target_length').value == 22.0)
    assert ros.call(SetBool, '/record', SetBool.Request(data=False)).success
    (bag,) = tmp_path.iterdir()

    # What rclpy published on /parameter_events is what the bag holds for this node.
    assert ros.spin_until(lambda: any(
        p.value.string_value == 'optimal' for e in events for p in e.changed_parameters))
    published = [(p.name, p.value.string_value) for e in events if e.node == '/crane_absorber'
                 for p in e.changed_parameters if p.name == 'tuning.mode']
    assert published == [('tuning.mode', 'den_hartog'), ('tuning.mode', 'optimal')]

    status, out, err = analyze(bag, '--json', tmp_path / 'result.json')
    assert status == 0, err
    # The old values of the first changes come from the snapshot at the recording start.
    assert "tuning.mode: 'manual' -> 'den_hartog'" in out
    assert "tuning.mode: 'den_hartog' -> 'optimal'" in out
    assert f'hoist.target_length: {target!r} -> 21.0' in out
    assert 'hoist.target_length: 21.0 -> 22.0' in out
    assert f'  initial values: {len(names)} parameters at 0.000 s (not changes; see --json)' \
        in out.splitlines()
    assert ' ? -> ' not in out and ' (new)' not in out
    document = json.loads((tmp_path / 'result.json').read_text())
    initial = document['parameter_changes']['initial']
    assert initial['total'] == len(names) > 50
    assert sorted(p['name'] for p in initial['list']) == names
    assert {p['t'] for p in initial['list']} == {0.0}
    values = {p['name']: p['value'] for p in initial['list']}
    assert (values['tuning.mode'], values['record.enabled']) == ('manual', True)
    changes = [c for c in document['parameter_changes']['list']
               if c['node'] == '/crane_absorber']
    assert all(c['old_known'] for c in changes)
    modes = [c for c in changes if c['name'] == 'tuning.mode']
    assert [(c['kind'], c['old'], c['value']) for c in modes] == [
        ('changed', 'manual', 'den_hartog'), ('changed', 'den_hartog', 'optimal')]
    # One time axis: the changes fall between the two hoist_length commands around them,
    # and the target set by each command comes after the command's own message.
    commands = [c['t'] for c in document['commands']['list'] if c['topic'] == '/hoist_length']
    targets = [c['t'] for c in changes if c['name'] == 'hoist.target_length']
    assert len(commands) == 2 and len(targets) == 2
    assert commands[0] <= targets[0] <= modes[0]['t'] <= modes[1]['t'] <= commands[1] <= \
        targets[1] <= document['duration']

    # rosbags and mcap_ros2 decode the events from the schema in the bag.
    highlevel = pytest.importorskip('rosbags.highlevel')
    mcap_ros2_reader = pytest.importorskip('mcap_ros2.reader')
    with highlevel.AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == '/parameter_events']
        decoded = [reader.deserialize(raw, c.msgtype)
                   for c, _, raw in reader.messages(connections=connections)]
    values = [(p.name, p.value.string_value) for e in decoded for p in e.changed_parameters
              if p.name == 'tuning.mode']
    assert values == published
    assert {e.node for e in decoded} == {'/crane_absorber'}
    (mcap_file,) = bag.glob('*.mcap')
    messages = [m.ros_msg for m in mcap_ros2_reader.read_ros2_messages(
        str(mcap_file), topics=['/parameter_events'])]
    assert [(p.name, p.value.string_value) for e in messages for p in e.changed_parameters
            if p.name == 'tuning.mode'] == published
    # The snapshot is the first event: every parameter new, nothing changed or deleted.
    for snapshot in (decoded[0], messages[0]):
        assert sorted(p.name for p in snapshot.new_parameters) == names
        assert not snapshot.changed_parameters and not snapshot.deleted_parameters
        given = {p.name: p.value for p in snapshot.new_parameters}
        assert given['tuning.mode'].string_value == 'manual'
        assert given['record.enabled'].bool_value is True
        assert given['hoist.target_length'].double_value == target

    # Recording started later by the record service: the snapshot holds the values then
    # (record.enabled false), the start itself is the first change.
    second = tmp_path / 'second'
    (result,) = ros.set_parameters('/crane_absorber', **{'record.directory': str(second)})
    assert result.successful, result.reason
    assert ros.call(SetBool, '/record', SetBool.Request(data=True)).success
    (result,) = ros.set_parameters('/crane_absorber', **{'tuning.mode': 'manual'})
    assert result.successful, result.reason
    t = node.sim.t
    assert ros.spin_until(lambda: node.sim.t > t + 0.3)
    assert ros.call(SetBool, '/record', SetBool.Request(data=False)).success
    (bag,) = second.iterdir()
    status, out, err = analyze(bag, '--json', tmp_path / 'second.json')
    assert status == 0, err
    assert 'record.enabled: False -> True' in out
    assert "tuning.mode: 'optimal' -> 'manual'" in out
    document = json.loads((tmp_path / 'second.json').read_text())
    values = {p['name']: p['value'] for p in document['parameter_changes']['initial']['list']}
    assert len(values) == len(names)
    assert (values['tuning.mode'], values['record.enabled'], values['record.directory']) == \
        ('optimal', False, str(second))
    assert [(c['name'], c['old'], c['value']) for c in document['parameter_changes']['list']
            if not c['name'].startswith('tuning.active.')] == [
        ('record.enabled', False, True), ('tuning.mode', 'optimal', 'manual')]
