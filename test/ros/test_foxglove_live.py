"""
Live Foxglove (crane_absorber/ros/foxglove_live.py): a Foxglove WebSocket client against the node.

The client (bench/foxglove_client.py, shared with the soak) speaks the Foxglove WebSocket
protocol itself (subprotocol ``foxglove.sdk.v1``, over the ``websockets`` package): serverInfo
and advertise in, subscribe, binary messageData frames, getParameters / setParameters, a client
advertise and binary clientMessageData out.
The scene and the transforms are protobuf: a few lines below read the fields used.
Domain 3 (test/domains.py), one test after the other.
"""

import collections
import json
import math
from pathlib import Path
import struct
import sys

from crane_absorber.ros import foxglove_live
from geometry_msgs.msg import Twist
from node_harness import domain
import pytest
from std_msgs.msg import Float64

try:
    import foxglove  # noqa: F401 - only whether it imports
    HAVE_SDK = True
except ImportError:
    HAVE_SDK = False
try:
    import websockets.sync.client  # noqa: F401 - only whether it imports
    HAVE_WEBSOCKETS = True
except ImportError:
    HAVE_WEBSOCKETS = False

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'bench'))
from foxglove_client import Client, free_port, WAIT  # noqa: E402, I100 (bench helper module)

needs_server = pytest.mark.skipif(
    not (HAVE_SDK and HAVE_WEBSOCKETS),
    reason=f'needs the optional {foxglove_live.SDK_PIN} and websockets (.ci/requirements.txt)')

LAYOUT = Path(__file__).resolve().parents[2] / 'docs' / 'layouts' / 'foxglove_live.json'


# --- protobuf, as far as the scene and the transforms need it ----------------------------------

def _varint(buf, i):
    shift = result = 0
    while True:
        byte = buf[i]
        i += 1
        result |= (byte & 0x7f) << shift
        if not byte & 0x80:
            return result, i
        shift += 7


def pb_fields(buf):
    """Return {field number: [values]} of a protobuf message (doubles, varints, bytes)."""
    out, i = {}, 0
    while i < len(buf):
        key, i = _varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(buf, i)
        elif wire == 1:
            value = struct.unpack_from('<d', buf, i)[0]
            i += 8
        elif wire == 2:
            size, i = _varint(buf, i)
            value = bytes(buf[i:i + size])
            i += size
        elif wire == 5:
            value = struct.unpack_from('<f', buf, i)[0]
            i += 4
        else:
            raise AssertionError(f'wire type {wire}')
        out.setdefault(number, []).append(value)
    return out


def pb_vector(buf):
    """Return (x, y, z) of a foxglove.Vector3 or Point3 (zeros are not on the wire)."""
    f = pb_fields(buf)
    return tuple(f.get(n, [0.0])[0] for n in (1, 2, 3))


def transforms(payload):
    """Return {child frame: (parent, translation)} of a foxglove.FrameTransforms."""
    out = {}
    for item in pb_fields(payload).get(1, []):
        f = pb_fields(item)
        out[f[3][0].decode()] = (f[2][0].decode(), pb_vector(f.get(4, [b''])[0]))
    return out


def entities(payload):
    """Return {id: fields} of the entities of a foxglove.SceneUpdate."""
    return {pb_fields(e)[3][0].decode(): pb_fields(e) for e in pb_fields(payload).get(2, [])}


# --- without a server ----------------------------------------------------------------------------

class _Logger:
    def __init__(self):
        self.lines = []

    def error(self, text):
        self.lines.append(('ERROR', text))

    def info(self, text):
        self.lines.append(('INFO', text))


class _Sim:
    def __init__(self, port):
        self.settings = {'foxglove.port': port, 'foxglove.host': '127.0.0.1'}


class _Node:
    def __init__(self, port):
        self.sim = _Sim(port)
        self.logger = _Logger()

    def get_logger(self):
        return self.logger


def test_port_zero_serves_nothing():
    node = _Node(0)
    assert foxglove_live.start(node) is None
    assert node.logger.lines == []


def test_without_the_sdk_one_error_line_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, 'foxglove', None)     # import foxglove: ImportError
    node = _Node(8765)
    assert foxglove_live.start(node) is None
    (level, text), = node.logger.lines
    assert level == 'ERROR'
    assert 'foxglove.port = 8765' in text and 'pip install foxglove-sdk==0.30.3' in text


@pytest.mark.parametrize('direction', [(0.0, 0.0, -1.0), (0.3, 0.0, -0.95), (-0.2, 0.4, -0.89),
                                       (0.5, -0.5, -0.7)])
def test_the_payload_frame_points_down_the_cable(direction):
    top = (1.0, 2.0, 3.0)
    x, y, z, w = foxglove_live.cable_rotation(top, tuple(t + 2.0 * d
                                                         for t, d in zip(top, direction)))
    assert math.isclose(x * x + y * y + z * z + w * w, 1.0, rel_tol=1e-12)
    # the rotated -z axis: -(third column of the rotation matrix)
    down = (-2.0 * (x * z + w * y), -2.0 * (y * z - w * x), -(1.0 - 2.0 * (x * x + y * y)))
    norm = math.sqrt(sum(d * d for d in direction))
    for got, want in zip(down, direction):
        assert got == pytest.approx(want / norm, abs=1e-12)


def test_client_json_fills_the_topics_message_or_is_refused_by_field():
    msg = foxglove_live.fill_message(Twist(), {'linear': {'x': 1, 'y': -0.5}}, 'cmd')
    assert (msg.linear.x, msg.linear.y, msg.angular.z) == (1.0, -0.5, 0.0)
    assert foxglove_live.fill_message(Float64(), {'data': 23}, 'hoist_length').data == 23.0
    for values, where in (({'dat': 1.0}, 'hoist_length.dat'),
                          ({'data': True}, 'hoist_length.data'),
                          ({'data': '1'}, 'hoist_length.data'), ([1.0], 'hoist_length')):
        with pytest.raises(foxglove_live.ParameterError, match=where.replace('.', r'\.')):
            foxglove_live.fill_message(Float64(), values, 'hoist_length')


def test_the_live_layout_names_the_served_channels_and_fields():
    config = json.loads((LAYOUT).read_text())
    schemas = {'/telemetry': foxglove_live.TELEMETRY_SCHEMA,
               '/swing_amplitude': foxglove_live.AMPLITUDE_SCHEMA,
               '/status': foxglove_live.STATUS_SCHEMA}
    assert {'/' + c for c in foxglove_live.CHANNELS} == set(schemas) | {'/scene', '/tf'}
    kinds = collections.Counter(key.split('!')[0] for key in config['configById'])
    assert kinds['3D'] == 1 and kinds['Parameters'] == 1 and kinds['Publish'] >= 1
    for key, panel in config['configById'].items():
        if key.startswith('3D!'):
            assert set(panel['topics']) == {'/scene', '/tf'}
        for item in panel.get('paths', []):
            topic, _, path = item['value'].partition('.')
            schema = schemas[topic]
            for field in path.split('.'):
                schema = schema['properties'][field]
        if key.startswith('Publish!'):
            topic = panel['topicName'].strip('/')
            assert topic in foxglove_live.COMMAND_TOPICS, topic
            json.loads(panel['value'])
        if key.startswith('RawMessages!'):
            assert panel['topicPath'] in schemas
    assert any(p['topicName'] == '/hoist_length' for k, p in config['configById'].items()
               if k.startswith('Publish!'))

    def leaves(node):
        return {node} if isinstance(node, str) else leaves(node['first']) | leaves(node['second'])

    assert leaves(config['layout']) == set(config['configById'])


# --- the node's server ---------------------------------------------------------------------------

@needs_server
@domain(3)
def test_a_foxglove_client_sees_sets_and_drives_the_crane(ros):
    port = free_port()
    node = ros.start(**{'foxglove.port': port, 'real_time_factor': 5.0})
    client = Client(port)
    try:
        assert ros.spin_until(lambda: len(client.channels()) == 5, WAIT)
        info, = client.ops('serverInfo')
        assert {'clientPublish', 'parameters'} <= set(info['capabilities'])
        assert set(client.channels()) == {'/scene', '/tf', '/telemetry', '/swing_amplitude',
                                          '/status'}
        client.subscribe('/scene', '/tf', '/telemetry', '/swing_amplitude')
        assert ros.spin_until(lambda: all(len(client.messages(t)) >= 2 for t in (
            '/scene', '/tf', '/telemetry', '/swing_amplitude')), WAIT)

        # the scene: the crane's parts in the URDF's frames, the payload a cable length down
        seen = {}
        for payload in client.messages('/scene'):
            seen.update(entities(payload))
        assert {'girder', 'trolley', 'cable', 'payload'} <= set(seen)
        assert seen['cable'][2][0] == b'suspension' and 11 in seen['cable'] and 9 in seen['cable']
        tree = transforms(client.messages('/tf')[-1])
        assert tree['bridge_carriage'][0] == 'crane'
        assert tree['suspension'][0] == 'bridge_carriage'
        parent, (x, y, z) = tree['payload']
        assert parent == 'suspension' and z == pytest.approx(-20.0, abs=0.05)
        assert client.json_messages('/telemetry')[0]['cable_length'] == 20.0

        # parameters: read; set through the node's checks; a refused one stays, with a reason
        client.send(op='getParameters', parameterNames=['hoist.max_speed', 'foxglove.port'],
                    id='get')
        assert ros.spin_until(lambda: client.answer('get') is not None, WAIT)
        assert client.answer('get') == {'hoist.max_speed': 0.5, 'foxglove.port': port}
        client.send(op='setParameters', id='fast',
                    parameters=[{'name': 'hoist.max_speed', 'value': 1.0, 'type': 'float64'}])
        assert ros.spin_until(lambda: client.answer('fast') is not None, WAIT)
        assert client.answer('fast') == {'hoist.max_speed': 1.0}
        assert node.get_parameter('hoist.max_speed').value == 1.0
        for request, name, value, reason in (
                ('far', 'hoist.target_length', 400.0, 'within the hoist limits'),
                ('port', 'foxglove.port', 1, 'read-only')):
            client.send(op='setParameters', id=request,
                        parameters=[{'name': name, 'value': value}])
            assert ros.spin_until(lambda: client.answer(request) is not None, WAIT)
            kept = node.get_parameter(name).value
            assert client.answer(request) == {name: kept} and kept != value
            assert any(reason in m['message'] for m in client.ops('status')), reason

        # a hoist command published by the client changes the cable length
        client.send(op='advertise', channels=[
            {'id': 1, 'topic': 'hoist_length', 'encoding': 'json',
             'schemaName': 'std_msgs/msg/Float64'},
            {'id': 2, 'topic': '/bogus', 'encoding': 'json',
             'schemaName': 'std_msgs/msg/Float64'}])
        assert ros.spin_until(lambda: len(node._foxglove._inbox.channels) == 2, WAIT)
        client.publish(1, b'{"data": 23.0}')
        assert ros.spin_until(
            lambda: client.json_messages('/telemetry')[-1]['cable_length'] > 21.0, WAIT)
        assert node.get_parameter('hoist.target_length').value == 23.0

        # malformed, oversized, unknown: rejected and counted; the loop goes on
        ticks, before = node._ticks, dict(node.sim.rejected)
        reasons = node.sim.last_reasons

        def counted(source):
            return node.sim.rejected.get(source, 0) - before.get(source, 0)

        for n, (channel, payload, source, reason) in enumerate((
                (1, b'{"data": ' + b'9' * 100_000 + b'}', 'foxglove hoist_length',
                 'client message of 100010 bytes, longer than any valid command'),
                (1, b'not json', 'foxglove hoist_length', 'is not JSON (Expecting value'),
                (1, b'{"data": 21.0, "x": 1}', 'foxglove hoist_length',
                 'hoist_length.x = 1 is not allowed: expected a field of std_msgs/msg/Float64'),
                (2, b'{"data": 30.0}', 'foxglove', "'/bogus' (14 bytes): not a command topic"))):
            client.publish(channel, payload)
            assert ros.spin_until(lambda: reason in reasons.get(source, ''), WAIT), reason
        assert counted('foxglove hoist_length') == 3 and counted('foxglove') == 1
        assert ros.spin_until(lambda: node._ticks > ticks + 20, WAIT)
        assert node.get_parameter('hoist.target_length').value == 23.0
    finally:
        client.close()


@needs_server
@domain(3)
def test_a_client_drives_the_trolley_and_the_tuning_in_a_namespace(ros):
    port = free_port()
    node = ros.start(namespace='crane1', **{'foxglove.port': port, 'model.spatial': True,
                                            'travel.command_timeout': 0.0})
    client = Client(port)
    try:
        assert ros.spin_until(lambda: '/crane1/tf' in client.channels(), WAIT)
        client.subscribe('/crane1/tf', '/crane1/status')
        client.send(op='advertise', channels=[
            {'id': 5, 'topic': '/crane1/suspension/cmd_vel', 'encoding': 'json',
             'schemaName': 'geometry_msgs/msg/Twist'},
            {'id': 6, 'topic': 'tuning/mode', 'encoding': 'json',
             'schemaName': 'std_msgs/msg/String'}])
        assert ros.spin_until(lambda: len(node._foxglove._inbox.channels) == 2, WAIT)
        client.publish(5, b'{"linear": {"x": 0.5, "y": -0.3}}')
        client.publish(6, b'{"data": "optimal"}')
        assert ros.spin_until(lambda: node.get_parameter('tuning.mode').value == 'optimal', WAIT)

        def travelled():
            messages = client.messages('/crane1/tf')
            if not messages:
                return False
            tree = transforms(messages[-1])
            return tree['crane1/suspension'][1][0] > 0.1 and \
                tree['crane1/bridge_carriage'][1][1] < -0.05

        assert ros.spin_until(travelled, WAIT)
        assert ros.spin_until(lambda: any(m['tuning_mode'] == 'optimal'
                                          for m in client.json_messages('/crane1/status')), WAIT)
    finally:
        client.close()
