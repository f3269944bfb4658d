"""
Parameter changes in the node's bag, from a real recording (domain 84).

A ``tuning.mode`` change by the SetParameters service (what ``ros2 param set`` calls) while
the node records is in its bag as the ``rcl_interfaces/msg/ParameterEvent`` that rclpy
publishes on ``/parameter_events``; rosbags and mcap_ros2 decode it from the bag's schema and
``analyze`` lists it (table and ``--json``) on the time axis of the topic commands.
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


@domain(84)
def test_a_parameter_set_while_recording_is_in_the_bag_and_in_analyze(ros, tmp_path):
    events = ros.collect(ParameterEvent, '/parameter_events')
    node = ros.start(real_time_factor=5.0, **{'record.enabled': True,
                                              'record.directory': str(tmp_path),
                                              'tuning.mode': 'manual'})
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: hoist.get_subscription_count() and node.sim.t > 1.0)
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
    assert "tuning.mode: ? -> 'den_hartog'" in out
    assert "tuning.mode: 'den_hartog' -> 'optimal'" in out
    assert 'hoist.target_length: ? -> 21.0' in out
    assert 'hoist.target_length: 21.0 -> 22.0' in out
    document = json.loads((tmp_path / 'result.json').read_text())
    changes = [c for c in document['parameter_changes']['list']
               if c['node'] == '/crane_absorber']
    modes = [c for c in changes if c['name'] == 'tuning.mode']
    assert [(c['kind'], c['old'], c['value']) for c in modes] == [
        ('changed', None, 'den_hartog'), ('changed', 'den_hartog', 'optimal')]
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
