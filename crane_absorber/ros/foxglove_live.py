"""
Live Foxglove: the node's crane, telemetry, parameters and commands on a Foxglove WebSocket.

With ``foxglove.port`` other than 0 the node serves the Foxglove WebSocket protocol through the
optional ``foxglove-sdk`` (:data:`SDK_PIN`; without it the node logs what to install and runs
on). :func:`start` makes the :class:`FoxgloveLive` of a node; the node calls :meth:`take` at
the start of each tick and :meth:`publish` after its own topics, and :meth:`stop` when it ends.

Served (channel names under the node's namespace, ``/`` in the root one; docs/ros_interface.md,
*Foxglove*):

- ``scene`` (``foxglove.SceneUpdate``) and ``tf`` (``foxglove.FrameTransforms``) at
  :data:`SCENE_RATE` at most: the girder, trolley, cable, payload and absorber masses, sized
  from the configuration as :mod:`crane_absorber.live.description` sizes them, in the frames
  ``crane`` -> ``bridge_carriage`` -> ``suspension`` -> ``payload`` (the URDF's link names);
- ``telemetry`` (JSON) at the same rate, ``swing_amplitude`` at ``publish.amplitude_rate``,
  ``status`` at ``publish.diagnostics_rate``;
- the node's parameters: read from a copy the tick refreshes, set through the node's
  :class:`.parameter_gate.ParameterGate` like ``ros2 param set`` (a refused value stays, its
  reason goes back to the client as a status message);
- client publishing (JSON) on the command topics ``hoist_length``, ``tuning/mode``,
  ``tuning/<field>`` and ``suspension/cmd_vel``: each message becomes the ROS message of the
  topic and goes to the very callback the DDS subscription calls. A message longer than
  :data:`MAX_CLIENT_BYTES`, one that is not the topic's JSON, or one on another topic is
  rejected (counted, one rate-limited warning per source naming the channel and the size or
  the value, bounded by :func:`crane_absorber.errors.shown`).

Threads: the SDK calls the listener on its own threads. They only put bytes and requests in
bounded queues (:class:`_Inbox`); the tick converts, checks and applies them, so no node state
changes off the timer thread. A ``setParameters`` waits (at most :data:`SET_TIMEOUT`) on the
SDK's thread for the tick's verdict. The SDK's ``log`` copies the message into each client's
queue and returns (a slow client loses its oldest messages, the loop does not wait); messages
are built only for channels a client subscribes to.
"""

from collections import deque
import json
import math
import threading

from crane_absorber.errors import cut, ParameterError, shown
from crane_absorber.live import description
from crane_absorber.live import settings as table
from rclpy.exceptions import ParameterException

SDK_PIN = 'foxglove-sdk==0.30.3'
"""The optional package (and version) the server needs."""

SCENE_RATE = 25.0
"""Hz: the most the scene, the transforms and the telemetry are sent (never above
``publish.rate``)."""

FIXED_PERIOD = 1.0
"""s: how often the scene's fixed entities (girder, trolley, payload, each locked to its
frame) are sent again; the cable and the absorber's masses go with every update, and a new
subscriber gets the fixed ones with the next."""

PARAMETER_PERIOD = 0.5
"""s: how often the tick refreshes the parameters served (and sends the changed ones)."""

MAX_CLIENT_BYTES = 4096
"""Longest client message read, bytes; no valid command is near it (a longer one is rejected
unread, its size named)."""

CLIENT_DEPTH = 10
"""Messages kept per client channel between two ticks (the DDS commands' history depth);
older ones are dropped, as the middleware drops them."""

MAX_REJECTIONS = 32
"""Rejections kept between two ticks; more are counted in one further rejection."""

SET_TIMEOUT = 1.0
"""s: longest a client's setParameters waits for the tick (then it is answered with the values
as they are; the change still applies at the next tick)."""

COMMAND_TOPICS = ('hoist_length', 'tuning/mode', 'suspension/cmd_vel')
"""The command topics a client may publish on, besides ``tuning/<field>``."""

CHANNELS = ('scene', 'tf', 'telemetry', 'swing_amplitude', 'status')
"""The channels served, under the node's namespace."""

SOURCE = 'foxglove'
"""The source of the changes and rejections of Foxglove clients (log lines, diagnostics)."""

_COLORS = description.COLORS


def start(node):
    """
    Return the node's :class:`FoxgloveLive`, or None (``foxglove.port`` 0, or no server).

    A missing ``foxglove-sdk`` or a port that cannot be bound is one ERROR line; the node
    runs on without the server.
    """
    settings = node.sim.settings
    port = settings.get('foxglove.port', 0)
    if not port:
        return None
    host = settings.get('foxglove.host', '127.0.0.1')
    try:
        import foxglove
    except ImportError as exc:
        node.get_logger().error(
            f'foxglove.port = {port}: the Foxglove server needs the optional package '
            f'foxglove-sdk ({cut(str(exc), 120)}): pip install {SDK_PIN}; running without it')
        return None
    try:
        return FoxgloveLive(node, foxglove, host, port)
    except Exception as exc:      # noqa: BLE001 - the SDK's bind errors have no common type
        node.get_logger().error(
            f'foxglove.port = {port}, foxglove.host = {shown(host)}: the Foxglove server '
            f'cannot start ({type(exc).__name__}: {cut(str(exc), 200)}); running without it')
        return None


class _Every:
    """Deadline schedule: due() is True once per period (never in bursts after a stall)."""

    def __init__(self, rate):
        self.period = 1.0 / rate if rate > 0.0 else 0.0
        self._next = None

    def due(self, now):
        if self.period <= 0.0:
            return False
        if self._next is None or now >= self._next + self.period:
            self._next = now
        if now < self._next:
            return False
        self._next += self.period
        return True


def _finite(value):
    """Return a float for JSON, None for nan or inf (JSON has neither)."""
    return value if math.isfinite(value) else None


def _point(p):
    """Return (x, y, z) of a geometry point: (x, z) in the plane, (x, y, z) in space."""
    return (p[0], 0.0, p[1]) if len(p) == 2 else tuple(p)


def cable_rotation(top, bottom):
    """
    Return the quaternion (x, y, z, w) that turns the downward vertical along a cable.

    The cable runs from ``top`` to ``bottom`` (REP 103 points); the rotation is the URDF's
    Cardan pair (:mod:`crane_absorber.live.description`): ``ps`` about +x, then ``th`` about
    -y, so that the direction is (sin th, cos th sin ps, -cos th cos ps).
    """
    d = [b - a for a, b in zip(top, bottom)]
    norm = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if norm == 0.0:
        return 0.0, 0.0, 0.0, 1.0
    th = math.asin(max(-1.0, min(1.0, d[0] / norm)))
    ps = math.atan2(d[1], -d[2])
    sx, cx = math.sin(0.5 * ps), math.cos(0.5 * ps)
    sy, cy = math.sin(0.5 * th), math.cos(0.5 * th)
    return sx * cy, -cx * sy, -sx * sy, cx * cy


def fill_message(msg, values, topic, path=''):
    """
    Set the fields of a ROS message from JSON ``values``; raise :class:`ParameterError`.

    Numbers go to float fields, strings to string fields, objects to nested messages; a
    field the message lacks, or a value of another type, is refused with its name.
    """
    where = f'{topic}{"." if path else ""}{path}'
    if not isinstance(values, dict):
        raise ParameterError(where, values, f'a JSON object of {_type_name(msg)}')
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        kind = fields.get(key)
        name = f'{where}.{cut(str(key), 40)}'
        if kind is None:
            raise ParameterError(name, value, f'a field of {_type_name(msg)} '
                                              f'({", ".join(fields)})')
        if kind in ('double', 'float'):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(name, value, 'a number')
            value = float(value)
        elif kind == 'string':
            if not isinstance(value, str):
                raise ParameterError(name, value, 'a string')
        elif hasattr(getattr(msg, key), 'get_fields_and_field_types'):
            fill_message(getattr(msg, key), value, topic, f'{path}{"." if path else ""}{key}')
            continue
        else:
            raise ParameterError(name, value, f'no value: a field of type {kind} is not '
                                              'accepted from a client')
        try:
            setattr(msg, key, value)
        except (AssertionError, TypeError, ValueError) as exc:
            raise ParameterError(name, value, f'a value of {kind} ({cut(str(exc), 80)})') \
                from None
    return msg


def _type_name(msg):
    """Return the ROS type name of a message, e.g. ``std_msgs/msg/Float64``."""
    module = type(msg).__module__.split('.')[0]
    return f'{module}/msg/{type(msg).__name__}'


class _Inbox:
    """
    What the SDK's threads hand to the tick: client messages, rejections, parameter sets.

    Every method takes the one lock briefly; nothing here touches the node.
    """

    def __init__(self):
        self.lock = threading.Lock()
        self.channels = {}           # (client id, channel id) -> topic as advertised
        self.messages = {}           # topic -> deque of (size, bytes), CLIENT_DEPTH at most
        self.rejections = deque()    # (source, reason)
        self.more_rejections = 0
        self.sets = deque()          # _SetRequest
        self.subscribed = set()      # parameter names clients subscribed to
        self.fresh_scene = True      # a client subscribed to the scene: send it whole

    def reject(self, source, reason):
        with self.lock:
            if len(self.rejections) < MAX_REJECTIONS:
                self.rejections.append((source, reason))
            else:
                self.more_rejections += 1

    def take(self):
        """Return (messages, rejections, more_rejections, sets) and empty the inbox."""
        with self.lock:
            taken = (self.messages, self.rejections, self.more_rejections, self.sets)
            self.messages, self.rejections, self.more_rejections = {}, deque(), 0
            self.sets = deque()
        return taken


class _SetRequest:
    """A client's setParameters: the values asked, then the tick's answer."""

    def __init__(self, values):
        self.values = values         # [(name, native value or None)]
        self.answer = None           # [(name, value)] after the tick
        self.done = threading.Event()


class FoxgloveLive:
    """
    The Foxglove WebSocket server of one node (see the module's text).

    Parameters
    ----------
    node : CraneAbsorberNode
        The node; it uses ``sim``, ``_subs`` (the command subscriptions' callbacks),
        ``_set``, ``_reject``, ``_stamp_ns`` and the rclpy parameter API.
    foxglove : module
        The imported ``foxglove`` package.
    host, port : str, int
        Where the server listens.

    """

    def __init__(self, node, foxglove, host, port):
        from foxglove import channels, messages
        from foxglove.websocket import Capability, ServerListener

        self.node = node
        self._fg = foxglove
        self._msg = messages
        self._inbox = _Inbox()
        namespace = node.get_namespace().rstrip('/')
        self.topics = {key: f'{namespace}/{key}' for key in CHANNELS}
        prefix = namespace.strip('/')
        prefix = f'{prefix}/' if prefix else ''
        self.frames = {name: prefix + name
                       for name in ('crane', 'bridge_carriage', 'suspension', 'payload')}
        self._namespace = namespace.strip('/')
        self._sizes = _sizes(node.sim.settings)
        self._parameters = {}        # name -> foxglove.Parameter, replaced by the tick
        self._values = {}            # name -> value of the copy above
        self._context = foxglove.Context()
        context = self._context
        self._scene = channels.SceneUpdateChannel(self.topics['scene'], context=context)
        self._tf = channels.FrameTransformsChannel(self.topics['tf'], context=context)
        self._telemetry = foxglove.Channel(self.topics['telemetry'], schema=TELEMETRY_SCHEMA,
                                           context=context)
        self._amplitude = foxglove.Channel(self.topics['swing_amplitude'],
                                           schema=AMPLITUDE_SCHEMA, context=context)
        self._status = foxglove.Channel(self.topics['status'], schema=STATUS_SCHEMA,
                                        context=context)
        self._schedules()
        self._parameters_due = _Every(1.0 / PARAMETER_PERIOD)
        self._fixed_due = _Every(1.0 / FIXED_PERIOD)
        self._parts = self._scene_parts()
        self._refresh_parameters(publish=False)
        inbox = self._inbox
        live = self

        class Listener(ServerListener):
            """The SDK's callbacks: queue, never act (they run on the SDK's threads)."""

            def on_client_advertise(self, client, channel):
                with inbox.lock:
                    if len(inbox.channels) < 1000:
                        inbox.channels[(client.id, channel.id)] = (channel.topic,
                                                                   channel.encoding)

            def on_client_unadvertise(self, client, client_channel_id):
                with inbox.lock:
                    inbox.channels.pop((client.id, client_channel_id), None)

            def on_subscribe(self, client, channel):
                inbox.fresh_scene = True         # a flag: set here, cleared by the tick

            def on_message_data(self, client, client_channel_id, data):
                live._on_message(client.id, client_channel_id, data)

            def on_get_parameters(self, client, param_names, request_id=None):
                return live._get_parameters(param_names)

            def on_set_parameters(self, client, parameters, request_id=None):
                return live._set_parameters(parameters)

            def on_parameters_subscribe(self, param_names):
                with inbox.lock:
                    inbox.subscribed.update(param_names)

            def on_parameters_unsubscribe(self, param_names):
                with inbox.lock:
                    inbox.subscribed.difference_update(param_names)

        self._server = foxglove.start_server(
            name=node.get_fully_qualified_name(), host=host, port=port, context=context,
            server_listener=Listener(), supported_encodings=['json'],
            capabilities=[Capability.ClientPublish, Capability.Parameters])
        self.port = self._server.port
        node.get_logger().info(
            f'Foxglove: ws://{host}:{self.port} (Foxglove app: Open connection, Foxglove '
            'WebSocket; layout docs/layouts/foxglove_live.json)')

    # -- the SDK's threads -------------------------------------------------------------------

    def _on_message(self, client_id, channel_id, data):
        """Queue a client message (bounded); reject an oversized or unknown one unread."""
        inbox = self._inbox
        size = len(data)
        with inbox.lock:
            advertised = inbox.channels.get((client_id, channel_id))
        topic_given = advertised[0] if advertised else f'<client channel {channel_id}>'
        topic = self._command_topic(topic_given)
        if topic is None:
            inbox.reject(SOURCE, f'client message on {shown(topic_given)} ({size} bytes): not a '
                                 f'command topic; expected one of {", ".join(self._accepted())}')
            return
        source = f'{SOURCE} {topic}'
        if advertised[1] != 'json':
            inbox.reject(source, f'client message of {size} bytes in encoding '
                                 f'{shown(advertised[1])}: expected json')
            return
        if size > MAX_CLIENT_BYTES:
            inbox.reject(source, f'client message of {size} bytes, longer than any valid '
                                 f'command ({MAX_CLIENT_BYTES} bytes): not read; it begins '
                                 f'{shown(bytes(data[:40]))}')
            return
        with inbox.lock:
            queue = inbox.messages.get(topic)
            if queue is None:
                queue = inbox.messages[topic] = deque(maxlen=CLIENT_DEPTH)
            queue.append(bytes(data))

    def _get_parameters(self, names):
        parameters = self._parameters          # the tick replaces the dict whole
        if not names:
            return list(parameters.values())
        return [parameters[n] for n in names if n in parameters]

    def _set_parameters(self, parameters):
        request = _SetRequest([(p.name, p.get_value()) for p in parameters])
        with self._inbox.lock:
            self._inbox.sets.append(request)
        request.done.wait(SET_TIMEOUT)
        answer = request.answer
        if answer is None:                      # the tick did not come in time
            current = self._parameters
            return [current[name] for name, _ in request.values if name in current]
        return [_parameter(self._fg, name, value) for name, value in answer]

    # -- the tick ----------------------------------------------------------------------------

    def _command_topic(self, topic):
        """Return the node's command topic a client's topic names, or None."""
        name = topic.strip('/')
        if self._namespace and name.startswith(self._namespace + '/'):
            name = name[len(self._namespace) + 1:]
        return name if name in self._accepted() else None

    def _accepted(self):
        subscriptions = self.node._subs
        return [t for t in COMMAND_TOPICS if t in subscriptions.subscriptions] + sorted(
            t for t in subscriptions.subscriptions if t.startswith('tuning/') and
            t != 'tuning/mode')

    def take(self):
        """On the tick, first thing: hand the client commands and parameter sets to the node."""
        messages, rejections, more, sets = self._inbox.take()
        node = self.node
        for source, reason in rejections:
            node._reject(source, reason)
        if more:
            node._reject(SOURCE, f'{more} further client messages rejected since the last '
                                 'tick (not itemised)')
        for topic, queue in messages.items():
            subscription = node._subs[topic]
            for data in queue:
                try:
                    values = json.loads(data)
                    msg = fill_message(subscription.msg_type(), values, topic)
                except (ValueError, RecursionError) as exc:   # JSON errors, ParameterError
                    reason = str(exc) if isinstance(exc, ParameterError) else \
                        f'client message of {len(data)} bytes is not JSON ({cut(str(exc), 80)})' \
                        f': {shown(data)}'
                    node._reject(f'{SOURCE} {topic}', reason)
                    continue
                subscription.callback(msg)
        for request in sets:
            request.answer = [self._set_one(name, value) for name, value in request.values]
            request.done.set()

    def _set_one(self, name, value):
        """Set one parameter for a client; return (name, value as it is now)."""
        node = self.node
        spec = table.SETTINGS_BY_NAME.get(name)
        if spec is not None and spec.value_type is float and isinstance(value, int) and \
                not isinstance(value, bool):
            value = float(value)                # JSON has one number type
        rejected = sum(node.sim.rejected.values())
        if value is None:
            ok, reason = False, f'{cut(name)}: a value is needed (a parameter is not deleted)'
        elif not node.has_parameter(name):
            ok, reason = False, f'{cut(name)}: not a parameter of this node'
        else:
            try:
                ok, reason = node._set(SOURCE, name, value)
            except (ParameterException, TypeError, ValueError) as exc:
                ok, reason = False, f'{cut(name)} = {shown(value)}: {cut(str(exc), 200)}'
        if not ok:
            if sum(node.sim.rejected.values()) == rejected:    # the gate did not count it
                node._reject(SOURCE, reason)
            self._server.publish_status(f'{cut(name)} = {shown(value)} rejected: '
                                        f'{cut(reason, 400)}', self._fg.StatusLevel.Warning)
        current = node.get_parameter(name).value if node.has_parameter(name) else None
        self._store_parameter(name, current)
        return name, current

    def _store_parameter(self, name, value):
        values = dict(self._values)
        values[name] = value
        parameters = dict(self._parameters)
        parameters[name] = _parameter(self._fg, name, value)
        self._values, self._parameters = values, parameters

    def _refresh_parameters(self, publish=True):
        """Copy the node's parameters for the SDK's threads; send the changed ones."""
        node = self.node
        names = node.list_parameters([], 0).names
        values = {p.name: p.value for p in node.get_parameters(names)}
        old = self._values
        changed = [n for n, v in values.items() if n not in old or old[n] != v]
        if not changed and len(values) == len(old):
            return changed
        parameters = {n: p for n, p in self._parameters.items() if n in values}
        for name in changed:
            parameters[name] = _parameter(self._fg, name, values[name])
        self._values, self._parameters = values, parameters
        if publish and changed:
            with self._inbox.lock:
                subscribed = [n for n in changed if n in self._inbox.subscribed]
            if subscribed:
                self._server.publish_parameter_values([parameters[n] for n in subscribed])
        return changed

    def _schedules(self):
        s = self.node.sim.settings
        rate = min(SCENE_RATE, s['publish.rate'])
        self._scene_due = _Every(rate)
        self._telemetry_due = _Every(rate)
        self._amplitude_due = _Every(min(SCENE_RATE, s['publish.amplitude_rate']))
        self._status_due = _Every(s['publish.diagnostics_rate'])
        self._rates = (s['publish.rate'], s['publish.amplitude_rate'],
                       s['publish.diagnostics_rate'])

    def publish(self, now):
        """On the tick, after the node's topics: send what is due to the subscribed clients."""
        if self._parameters_due.due(now):
            s = self.node.sim.settings
            if self._rates != (s['publish.rate'], s['publish.amplitude_rate'],
                               s['publish.diagnostics_rate']):
                self._schedules()
            self._refresh_parameters()
        scene = self._scene_due.due(now)
        telemetry = self._telemetry_due.due(now)
        amplitude = self._amplitude_due.due(now)
        status = self._status_due.due(now)
        if not (scene or telemetry or amplitude or status):
            return
        stamp = self.node._stamp_ns()
        sim = self.node.sim
        if scene and (self._scene.has_sinks() or self._tf.has_sinks()):
            self._publish_scene(sim, stamp, now)
        if telemetry and self._telemetry.has_sinks():
            self._telemetry.log(self.telemetry_message(sim), log_time=stamp)
        if amplitude and self._amplitude.has_sinks():
            tel = sim.telemetry()
            self._amplitude.log({'t': tel.t, 'payload': _finite(tel.payload_amplitude),
                                 'absorber': _finite(tel.absorber_amplitude),
                                 'baseline': _finite(tel.baseline_amplitude),
                                 'reduction': _finite(sim.reduction())}, log_time=stamp)
        if status and self._status.has_sinks():
            self._status.log(self.status_message(sim), log_time=stamp)

    def telemetry_message(self, sim):
        """Return the ``telemetry`` message (a dict) of the simulation now."""
        tel = sim.telemetry()
        x, z = tel.payload_position
        travel = sim.travel
        return {'t': tel.t, 'payload_angle': tel.payload_angle,
                'payload_rate': tel.payload_rate, 'payload_lateral': tel.payload_lateral,
                'absorber_angle': tel.absorber_angle, 'absorber_rate': tel.absorber_rate,
                'absorber_lateral': tel.absorber_lateral, 'cable_length': tel.cable_length,
                'hoist_speed': tel.hoist_speed,
                'payload_position': {'x': x, 'y': tel.payload_y, 'z': z},
                'trolley': {'position': travel.trolley.position,
                            'speed': travel.trolley.speed},
                'bridge': {'position': travel.bridge.position, 'speed': travel.bridge.speed}}

    def status_message(self, sim):
        """Return the ``status`` message (a dict): what the node's status line tells."""
        s = sim.settings
        rejected = sim.rejected
        return {'t': sim.t, 'absorber_kind': sim.kind, 'tuning_mode': s['tuning.mode'],
                'target_length': s['hoist.target_length'],
                'locked': bool(s.get('absorber.locked', False)),
                'retune_waiting': bool(sim.retune_waiting),
                'absorber_in_use': {k: v for k, v in sim.absorber_state.items()
                                    if isinstance(v, float)},
                'rejected': sum(rejected.values()),
                'last_rejection': cut(sim.last_rejection or '', 400)}

    def _scene_parts(self):
        """Build once what every scene update reuses: colours, sizes, the fixed primitives."""
        m = self._msg
        sizes = self._sizes
        colors = {name: m.Color(r=r, g=g, b=b, a=a) for name, (r, g, b, a) in _COLORS.items()}
        identity = m.Quaternion(w=1.0)

        def pose(xyz=(0.0, 0.0, 0.0)):
            return m.Pose(position=m.Vector3(x=xyz[0], y=xyz[1], z=xyz[2]), orientation=identity)

        def box(size, xyz=(0.0, 0.0, 0.0), material='steel'):
            return m.CubePrimitive(pose=pose(xyz), size=m.Vector3(x=size[0], y=size[1],
                                                                  z=size[2]),
                                   color=colors[material])

        side = sizes['payload']
        return {'colors': colors, 'identity': identity, 'origin': pose(),
                'diameters': [m.Vector3(x=2.0 * r, y=2.0 * r, z=2.0 * r)
                              for r in sizes['masses']],
                'fixed': (('girder', 'bridge_carriage',
                           [box(sizes['girder'], (0.0, 0.0, sizes['girder_z'])),
                            box(sizes['carriage'])]),
                          ('trolley', 'suspension', [box(sizes['trolley'])]),
                          ('payload', 'payload',
                           [box((side, side, side), (0.0, 0.0, -0.5 * side), 'payload')]))}

    def _publish_scene(self, sim, stamp, now):
        """Send the transforms and the scene: the cable and masses each time, the rest 1 Hz."""
        m = self._msg
        parts = self._parts
        geometry = sim.geometry()
        cable = [_point(p) for p in geometry.cable]
        payload = _point(geometry.payload)
        trolley_x, bridge_y = sim.travel.position
        sec, nanosec = divmod(stamp, 1_000_000_000)
        time = m.Timestamp(sec=sec, nsec=nanosec)
        frames = self.frames
        identity = parts['identity']
        if self._tf.has_sinks():
            qx, qy, qz, qw = cable_rotation(cable[-2], cable[-1])

            def transform(parent, child, xyz, rotation=identity):
                return m.FrameTransform(timestamp=time, parent_frame_id=frames[parent],
                                        child_frame_id=frames[child],
                                        translation=m.Vector3(x=xyz[0], y=xyz[1], z=xyz[2]),
                                        rotation=rotation)

            self._tf.log(m.FrameTransforms(transforms=[
                transform('crane', 'bridge_carriage', (0.0, bridge_y, 0.0)),
                transform('bridge_carriage', 'suspension', (trolley_x, 0.0, 0.0)),
                transform('suspension', 'payload', payload,
                          m.Quaternion(x=qx, y=qy, z=qz, w=qw))]), log_time=stamp)
        if not self._scene.has_sinks():
            return
        colors = parts['colors']
        origin = parts['origin']
        lines = [m.LinePrimitive(type=m.LinePrimitiveLineType.LineStrip, pose=origin,
                                 thickness=self._sizes['cable'],
                                 points=[m.Point3(x=x, y=y, z=z) for x, y, z in cable],
                                 color=colors['cable'])]
        links = [_point(p) for link in geometry.absorber_links for p in link]
        if links:
            lines.append(m.LinePrimitive(type=m.LinePrimitiveLineType.LineList, pose=origin,
                                         thickness=self._sizes['arm'],
                                         points=[m.Point3(x=x, y=y, z=z) for x, y, z in links],
                                         color=colors['steel']))
        diameters = parts['diameters']
        spheres = [m.SpherePrimitive(
            pose=m.Pose(position=m.Vector3(x=x, y=y, z=z), orientation=identity),
            size=diameters[i % len(diameters)], color=colors['absorber'])
            for i, (x, y, z) in enumerate(_point(p) for p in geometry.absorber_masses)] \
            if diameters else []
        entities = [m.SceneEntity(timestamp=time, frame_id=frames['suspension'], id='cable',
                                  frame_locked=True, lines=lines, spheres=spheres)]
        fresh = self._inbox.fresh_scene
        if fresh or self._fixed_due.due(now):
            self._inbox.fresh_scene = False
            entities += [m.SceneEntity(timestamp=time, frame_id=frames[frame], id=name,
                                       frame_locked=True, cubes=cubes)
                         for name, frame, cubes in parts['fixed']]
        self._scene.log(m.SceneUpdate(entities=entities), log_time=stamp)

    def stop(self):
        """Stop the server; a client's setParameters still waiting is answered."""
        server, self._server = self._server, None
        if server is not None:
            server.stop()
        _, _, _, sets = self._inbox.take()
        for request in sets:
            request.done.set()


def _sizes(settings):
    """Return the scene's sizes, m, from the configured crane (as the URDF sizes it)."""
    crane, _ = table.build_crane(settings)
    scale = 0.01 * settings['payload.cable_length']
    absorber = crane.absorber
    if crane.kind == 'tri_pendulum':
        masses = [a.mass for a in absorber.arms()]
    elif crane.kind in ('cable', 'below'):
        masses = [absorber.mass]
    else:
        masses = []
    return {'scale': scale, 'cable': 2.0 * scale, 'arm': scale,
            'carriage': (4.0 * scale, 20.0 * scale, 2.0 * scale),
            'girder': (3.0 * settings['hoist.max_length'], 4.0 * scale, 2.0 * scale),
            'girder_z': 2.5 * scale,
            'trolley': (10.0 * scale, 6.0 * scale, 3.0 * scale),
            'payload': (crane.payload.mass / description.PAYLOAD_DENSITY) ** (1.0 / 3.0),
            'masses': [(3.0 * mass / (4.0 * math.pi * description.MASS_DENSITY)) ** (1.0 / 3.0)
                       for mass in masses]}


def _parameter(foxglove, name, value):
    """Return the foxglove.Parameter of a ROS parameter's value (floats typed as such)."""
    if isinstance(value, float):
        return foxglove.Parameter(name, value=value, type=foxglove.ParameterType.Float64)
    if value is None:
        return foxglove.Parameter(name)
    if isinstance(value, (list, tuple)):
        value = list(value)
        if value and all(isinstance(v, float) for v in value):
            return foxglove.Parameter(name, value=value,
                                      type=foxglove.ParameterType.Float64Array)
    return foxglove.Parameter(name, value=value)


def _number(title):
    return {'type': ['number', 'null'], 'description': title}


TELEMETRY_SCHEMA = {
    'title': 'crane_absorber.Telemetry', 'type': 'object',
    'properties': {
        't': _number('simulated time, s'),
        'payload_angle': _number('payload swing angle, rad'),
        'payload_rate': _number('rad/s'),
        'payload_lateral': _number('payload sway towards +y (spatial model), rad'),
        'absorber_angle': _number('absorber angle, rad'),
        'absorber_rate': _number('rad/s'),
        'absorber_lateral': _number('rad'),
        'cable_length': _number('suspension point to hub, m'),
        'hoist_speed': _number('m/s'),
        'payload_position': {'type': 'object', 'properties': {
            k: _number('m, in the suspension frame') for k in 'xyz'}},
        'trolley': {'type': 'object', 'properties': {'position': _number('m'),
                                                     'speed': _number('m/s')}},
        'bridge': {'type': 'object', 'properties': {'position': _number('m'),
                                                    'speed': _number('m/s')}},
    }}
"""JSON schema of the ``telemetry`` channel."""

AMPLITUDE_SCHEMA = {
    'title': 'crane_absorber.SwingAmplitude', 'type': 'object',
    'properties': {'t': _number('simulated time, s'),
                   'payload': _number('payload swing amplitude, rad'),
                   'absorber': _number('absorber swing amplitude, rad'),
                   'baseline': _number('the payload alone under the same inputs, rad'),
                   'reduction': _number('1 - payload / baseline')}}
"""JSON schema of the ``swing_amplitude`` channel (null until an estimate exists)."""

STATUS_SCHEMA = {
    'title': 'crane_absorber.Status', 'type': 'object',
    'properties': {'t': _number('simulated time, s'),
                   'absorber_kind': {'type': 'string'},
                   'tuning_mode': {'type': 'string'},
                   'target_length': _number('hoist target, m'),
                   'locked': {'type': 'boolean'},
                   'retune_waiting': {'type': 'boolean'},
                   'absorber_in_use': {'type': 'object'},
                   'rejected': {'type': 'integer', 'description': 'rejected commands so far'},
                   'last_rejection': {'type': 'string'}}}
"""JSON schema of the ``status`` channel."""


__all__ = ['AMPLITUDE_SCHEMA', 'CHANNELS', 'COMMAND_TOPICS', 'FoxgloveLive', 'MAX_CLIENT_BYTES',
           'SDK_PIN', 'STATUS_SCHEMA', 'TELEMETRY_SCHEMA', 'cable_rotation', 'fill_message',
           'start']
