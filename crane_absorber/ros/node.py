"""
The rclpy node ``crane_absorber``: ROS glue around :class:`crane_absorber.live.engine.LiveSim`.

Parameters come from :data:`crane_absorber.live.settings.SETTINGS` (one descriptor each, with
unit and range); topics, services and diagnostics are described in ``docs/ros_interface.md``.
Every name is relative, so ``-r __ns:=/crane1`` gives one simulator per crane.

Every parameter change, from ``ros2 param set``, a topic or a service, goes through the node's
:class:`.parameter_gate.ParameterGate` (checked once, then queued to the simulation).
"""

import os
import sys
import time

from builtin_interfaces.msg import Time
from crane_absorber.errors import CdrError, ConfigError, cut, ModelError, ParameterError, shown
from crane_absorber.live import description
from crane_absorber.live import outputs
from crane_absorber.live import settings as table
from crane_absorber.live.engine import LiveSim
from crane_absorber.live.pacing import Pacer, RateMeter
from crane_absorber.live.rig import ERROR
from crane_absorber.ros import commands
from crane_absorber.ros import console
from crane_absorber.ros import estimator as sway_estimator
from crane_absorber.ros import foxglove_live
from crane_absorber.ros import inbox
from crane_absorber.ros import parameter_gate
from crane_absorber.ros import parameters
from crane_absorber.ros import recording
from crane_absorber.ros import robot_description
from crane_absorber.ros import signals
from crane_absorber.ros import wire
from crane_absorber.ros.diagnostics import diagnostic_array
from crane_absorber.ros.markers import Markers
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, Twist, Vector3Stamped
from rcl_interfaces.msg import ParameterEvent
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, qos_profile_parameter_events, QoSProfile,
    ReliabilityPolicy,
)
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

NODE_NAME = 'crane_absorber'
JOINT_NAMES = description.PLANAR_JOINTS
LATERAL_JOINT_NAMES = description.LATERAL_JOINTS
"""Joints appended with ``model.spatial``: the out-of-plane angles, positive towards +y."""
TRAVEL_JOINT_NAMES = description.TRAVEL_JOINTS
"""``trolley``, ``bridge`` (m, m/s), last. joint_states: ``description.joint_names``, these
in this order without the joints the crane lacks (the URDF's movable joints)."""
ZERO_EFFORT = (0.0, 0.0, 0.0)     # the joints are not driven: no effort is modelled

# Telemetry and commands from tools like `ros2 topic pub` are reliable; a best-effort
# subscriber also receives from reliable publishers, so streamed inputs (IMU-like) use it.
TELEMETRY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
MARKER_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
DESCRIPTION_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""robot_description's, as robot_state_publisher's: a late subscriber gets the URDF."""
STREAM_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                        history=HistoryPolicy.KEEP_LAST)

TUNABLE_FIELDS = ('mass', 'payload_drop', 'length', 'arm_mass', 'arm_length',
                  'side_arm_length', 'damping')
"""Absorber fields with a ``tuning/<field>`` topic (when the kind has them)."""

MAX_COMMAND_BYTES = {String: commands.MAX_BYTES['std_msgs/msg/String'],
                     Vector3Stamped: commands.MAX_BYTES['geometry_msgs/msg/Vector3Stamped']}
"""CDR bytes beyond which a command of these types is rejected unread (see ros/commands.py)."""

PARAMETER_EVENTS = parameter_gate.PARAMETER_EVENTS

SPIN_TIMEOUT = 0.05
"""Longest wait of one ``spin_once``, s: how late a signal may end the spin loop."""


class _Every:
    """Deadline schedule: due() is True once per period (never in bursts after a stall)."""

    def __init__(self, period, tolerance):
        self.period = period
        self.tolerance = tolerance
        self._next = None

    def due(self, now):
        if self.period <= 0.0:
            return False
        if self._next is None:
            self._next = now
        if now + self.tolerance < self._next:
            return False
        self._next += self.period
        if self._next < now:
            self._next = now + self.period
        return True


class CraneAbsorberNode(Node):
    """
    Live crane payload simulator with a pendulum absorber and a no-absorber baseline.

    Keyword arguments go to :class:`rclpy.node.Node` (``context``, ``cli_args``,
    ``parameter_overrides``, ...). Raises :class:`ConfigError` for invalid parameters.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._rejections = commands.RejectionLog()
        self._recorder = None
        self._stopped_recorder = None
        self._record_path = None
        self._record_error = ''       # why the last recording stopped by itself, until acted on
        self._record_failures = 0
        self._gate = parameter_gate.ParameterGate(self)     # pre-set and on-set callbacks
        values = self._gate.declare_settings()
        try:
            # Retunes on a worker thread on the wall clock; with /clock the loop may wait for
            # them (no wall-clock deadline, and the trajectory stays deterministic).
            self.sim = LiveSim(values, checked=True,   # each value checked as declared
                               background=not self.get_parameter('use_sim_time').value)
        except ModelError as exc:
            raise ConfigError(f'invalid parameters: {exc}') from None
        self._external_clock = self.get_parameter('use_sim_time').value
        self._publish_clock = values['publish_clock']
        if self._external_clock and values['publish_clock']:
            raise ConfigError('publish_clock = true is not allowed with use_sim_time = true: '
                              'the simulator would follow its own clock')
        self._gate.start(self.sim, self._external_clock, self._use_settings)   # post-set too
        self._gate.changes = console.ChangeLog(self.get_logger().info)   # a line per change
        self._frame_id = self._resolve_frame_id()
        self._crane_frame_id = self._resolve_frame_id(
            self.sim.settings['publish.crane_frame_id'], 'crane')
        self._make_publishers()
        self._make_subscriptions()
        self._estimator = sway_estimator.start(self)     # None: estimator.enabled false
        self._make_services()
        self._start_loop()
        self._parameter_views = parameters.attach(self)   # checks the overrides too
        if values['record.enabled']:
            reason = self._start_recording(values['record.directory'])
            if reason:
                raise ConfigError(f'record.enabled = true: {reason}')
        for fallback in (outputs.kernels_fallback(), self._subs.fallback):
            if fallback:                         # once here; the diagnostics warn meanwhile
                self.get_logger().warning(fallback)
        worker = self.sim.retune_worker          # its child's deaths: logged by the tick
        self._worker_events = () if worker is None else worker.events
        self.get_logger().info(
            f"simulating {self.sim.kind} absorber, cable {values['payload.cable_length']} m, "
            f"loop {values['loop_rate']} Hz, step {self.sim.step} s, "
            f'time source: {self._time_mode}; {console.forcing_text(values)}')
        self.get_logger().info(console.served_text(
            self._pubs.values(), self._subs.values(), self._service_handles))
        self._foxglove = foxglove_live.start(self)     # None: foxglove.port 0, or no SDK

    # -- parameters --------------------------------------------------------------------------

    def _use_settings(self, changes):
        """After a change is stored and queued: refresh what the node itself uses."""
        if changes:
            self._configure_loop(self.sim.pending)
        if any(name.startswith('publish.') for name in changes):
            self._make_schedules()
        if 'publish.frame_id' in changes:
            self._frame_id = self._resolve_frame_id(changes['publish.frame_id'])
            self._markers.frame_id = self._frame_id
            self._templates = None
        if 'publish.crane_frame_id' in changes:
            self._crane_frame_id = self._resolve_frame_id(changes['publish.crane_frame_id'],
                                                          'crane')
            self._templates = None

    def _set(self, source, name, value, checked=False):
        """Set one parameter on behalf of a topic or service; return (ok, reason)."""
        return self._gate.change(source, name, value, checked)

    def _reject(self, source, reason):
        """
        Count a rejection and warn; one source warns at most once a second, whatever the value.

        The reason echoes the value bounded (:func:`crane_absorber.errors.shown`); the
        warnings left out are counted in the next one.
        """
        source = cut(source, 200)
        self.sim.note_rejection(source, reason)
        suppressed = self._rejections.admit(source)
        if suppressed is not None:
            more = f' (and {suppressed} more since the last warning)' if suppressed else ''
            self.get_logger().warning(f'rejected {source}: {cut(reason, 400)}{more}')

    # -- interface ---------------------------------------------------------------------------

    def _resolve_frame_id(self, frame=None, default='suspension'):
        frame = self.sim.settings['publish.frame_id'] if frame is None else frame
        if frame:
            return frame
        namespace = self.get_namespace().strip('/')
        return f'{namespace}/{default}' if namespace else default

    def _make_publishers(self):
        self._pubs = {}
        for key, msg_type, topic, qos in (
                ('joint_states', JointState, 'joint_states', TELEMETRY_QOS),
                ('payload_amplitude', Float64, 'payload/swing_amplitude', TELEMETRY_QOS),
                ('absorber_amplitude', Float64, 'absorber/swing_amplitude', TELEMETRY_QOS),
                ('baseline_amplitude', Float64, 'baseline/swing_amplitude', TELEMETRY_QOS),
                ('payload_axes', Vector3Stamped, 'payload/swing_amplitude_axes', TELEMETRY_QOS),
                ('baseline_axes', Vector3Stamped, 'baseline/swing_amplitude_axes',
                 TELEMETRY_QOS),
                ('position', PointStamped, 'payload/position', TELEMETRY_QOS),
                ('suspension_position', PointStamped, 'suspension/position', TELEMETRY_QOS),
                ('diagnostics', DiagnosticArray, 'diagnostics', TELEMETRY_QOS),
                ('markers', MarkerArray, 'markers', MARKER_QOS)):
            self._pubs[key] = self.create_publisher(msg_type, topic, qos)
        if self.sim.settings['publish_clock']:
            self._pubs['clock'] = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
        # The URDF of the crane in use (live/description.py), again when its geometry changes.
        self._description = robot_description.DescriptionPublisher(self, self.sim,
                                                                   DESCRIPTION_QOS)
        self._spatial = self.sim.spatial
        self._joint_names = description.joint_names(self.sim.settings)    # fixed per run
        self._joint_values = description.telemetry_getters(self._joint_names)
        self._templates = None
        self._markers = Markers(self._spatial, self._frame_id)

    def _make_templates(self):
        """
        Return the CDR templates of the fixed-layout messages (see :mod:`.wire`), by key.

        Made again when a frame id changes. The numbers to fill are the stamp's (sec,
        nanosec), then the message's own in the order of its fields.
        """
        def stamped(msg, frame_id):
            msg.header.stamp = Time(sec=wire.sentinel('i', 0), nanosec=wire.sentinel('I', 1))
            msg.header.frame_id = frame_id
            return msg

        names = self._joint_names
        n = len(names)
        numbers = [wire.sentinel('d', i) for i in range(2, 2 + max(2 * n, 3))]
        joints = stamped(JointState(name=names, position=numbers[:n],
                                    velocity=numbers[n:2 * n], effort=(0.0,) * n), '')
        x, y, z = numbers[:3]
        position = stamped(PointStamped(), self._frame_id)
        position.point.x, position.point.y, position.point.z = x, y, z
        suspension = stamped(PointStamped(), self._crane_frame_id)
        suspension.point.x, suspension.point.y = x, y
        axes = stamped(Vector3Stamped(), self._frame_id)
        axes.vector.x, axes.vector.y = x, y
        return {'joint_states': wire.Template(joints, 'iI' + 'd' * (2 * n)),
                'position': wire.Template(position, 'iIddd'),
                'suspension_position': wire.Template(suspension, 'iIdd'),
                'axes': wire.Template(axes, 'iIdd'),
                'amplitude': wire.Template(Float64(data=wire.sentinel('d', 0)), 'd')}

    def _make_subscriptions(self):
        # Read by the tick, not called by the executor: a flood costs no executor wake-ups
        # (see ros/inbox.py).
        self._subs = inbox.Inbox(self)

        def subscribe(msg_type, topic, callback, qos=COMMAND_QOS):
            bound = MAX_COMMAND_BYTES.get(msg_type)      # oversized: rejected by its length
            self._subs.subscribe(msg_type, topic, callback, qos, bound,
                                 lambda data: self._on_oversized(topic, data))

        subscribe(Float64, 'hoist_length', self._on_hoist_length)
        subscribe(String, 'tuning/mode', self._on_tuning_mode)
        for field in TUNABLE_FIELDS:
            name = 'absorber.' + field
            if name in self.sim.settings:
                subscribe(Float64, 'tuning/' + field,
                          lambda msg, name=name, field=field: self._on_tunable(msg, field, name))
        subscribe(Twist, 'suspension/cmd_vel', self._on_cmd_vel)
        subscribe(Vector3Stamped, 'external_force',
                  lambda msg: self._on_vector(msg, 'external_force', 'external_force'),
                  STREAM_QOS)
        subscribe(Vector3Stamped, 'suspension/acceleration',
                  lambda msg: self._on_vector(msg, 'suspension/acceleration',
                                              'suspension_acceleration'), STREAM_QOS)

    def _make_services(self):
        self._service_handles = [
            self.create_service(Trigger, 'reset', self._on_reset),
            self.create_service(SetBool, 'absorber/lock', self._on_lock),
            self.create_service(SetBool, 'record', self._on_record),
        ]

    def _start_loop(self):
        s = self.sim.settings
        self._tick_period = 1.0 / s['loop_rate']
        if self._external_clock:
            self._time_mode = 'external /clock (use_sim_time)'
            clock = self.get_clock()
        else:
            self._time_mode = 'simulator /clock' if s['publish_clock'] else 'wall clock'
            clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._pacer = Pacer(self.sim.step, s['real_time_factor'], s['max_catch_up'])
        self._configure_loop(s)
        self._meter = RateMeter()
        self._work_sum = self._work_max = 0.0
        self._work_ticks = 0
        self._ticks = 0                          # timer ticks since the start
        self._last_overruns = 0
        self._steps_last_tick = 0
        self._commands = commands.Mailbox()      # the latest command of each topic
        self._make_schedules()
        self._timer = self.create_timer(self._tick_period, self._tick, clock=clock)

    def _make_schedules(self):
        s = {name: self.get_parameter(name).value for name in (
            'publish.rate', 'publish.position_rate', 'publish.amplitude_rate',
            'publish.marker_rate', 'publish.diagnostics_rate', 'publish.status_period')}
        tolerance = 0.5 * self._tick_period

        def every(rate):
            return _Every(1.0 / rate if rate > 0.0 else 0.0, tolerance)

        self._telemetry_due = every(s['publish.rate'])
        self._position_due = every(s['publish.position_rate'])
        self._amplitude_due = every(s['publish.amplitude_rate'])
        self._marker_due = every(s['publish.marker_rate'])
        self._diagnostics_due = every(s['publish.diagnostics_rate'])
        period = s['publish.status_period']
        self._status_due = _Every(period, 0.0)
        self._status_due.due(time.monotonic())        # the first line after one period

    # -- loop --------------------------------------------------------------------------------

    def _loop_now(self):
        if self._external_clock:
            return self.get_clock().now().nanoseconds * 1e-9
        return time.monotonic()

    def _tick(self):
        start = time.perf_counter()
        sim = self.sim
        self._subs.take()
        if self._estimator is not None:
            self._estimator.tick()     # samples taken above; an estimate off the loop
        foxglove = self._foxglove
        if foxglove is not None:
            foxglove.take()        # client commands: into the same callbacks
        if self._commands:
            self._apply_commands()
        if self._gate.changes.pending:
            self._gate.changes.flush()
        now = self._loop_now()
        if self._afap:
            steps = sim.run_budget(self._afap_budget)
            self._pacer.restart(now)
        else:
            steps = sim.run(self._pacer.steps_due(now))
        self._meter.add(time.monotonic(), sim.t)
        self._steps_last_tick = steps
        try:
            recorder = self._recorder
            if recorder is not None and recorder.state == 'error':
                self._recording_failed(recorder)
            self._publish_due(now)
            if foxglove is not None:
                foxglove.publish(now)
            self._description.check(sim)            # identities; a new URDF off the loop
            if sim.events or sim.changed_by_sim or self._worker_events:
                self._drain_sim()
        except Exception:
            if self.context.ok():
                raise
            return          # SIGINT/SIGTERM invalidated the context during this tick
        work = time.perf_counter() - start
        self._work_sum += work
        self._work_ticks += 1
        self._ticks += 1
        if work > self._work_max:
            self._work_max = work

    def _configure_loop(self, settings):
        """Loop settings take effect at the next tick (the pacer is the node's, not the sim's)."""
        self._afap = settings['as_fast_as_possible'] and not self._external_clock
        self._afap_budget = settings['afap_budget'] * self._tick_period
        self._pacer.real_time_factor = 1.0 if self._external_clock else \
            settings['real_time_factor']
        self._pacer.max_catch_up = settings['max_catch_up']

    def _drain_sim(self):
        logger = self.get_logger()
        while self.sim.events:
            level, message = self.sim.events.popleft()
            (logger.error if level == ERROR else logger.warning)(message)
        while self.sim.changed_by_sim:
            name, value = self.sim.changed_by_sim.popitem()
            self._set('simulation', name, value)
        while self._worker_events:
            logger.warning(self._worker_events.popleft())

    def _stamp(self):
        """(builtin_interfaces/Time, ns) of the messages published now."""
        ns = self._stamp_ns()
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), ns

    def _stamp_ns(self):
        """Return the stamp of the messages published now, ns."""
        if self._publish_clock:
            return int(round(self.sim.t * 1e9))
        if self._external_clock:
            return self.get_clock().now().nanoseconds
        return time.time_ns()       # the node's ROS clock without sim time: system time

    def _publish(self, key, msg, stamp_ns):
        publisher = self._pubs[key]
        publisher.publish(msg)
        recorder = self._recorder
        if recorder is not None:
            recorder.record(publisher.topic_name, msg, stamp_ns)

    def _publish_cdr(self, key, data, stamp_ns):
        """Publish (and record) the CDR bytes of a message packed from its template."""
        publisher = self._pubs[key]
        handle = publisher.handle            # rclpy's Publisher.publish, for bytes
        with handle:
            handle.publish_raw(data)
        recorder = self._recorder
        if recorder is not None:
            recorder.record(publisher.topic_name, data, stamp_ns)

    def _publish_due(self, now):
        joints = self._telemetry_due.due(now)
        position = self._position_due.due(now)
        amplitudes = self._amplitude_due.due(now)
        markers = self._marker_due.due(now)
        diagnostics = self._diagnostics_due.due(now)
        clock = self._publish_clock
        if not (joints or position or amplitudes or markers or diagnostics or clock):
            return
        stamp_ns = self._stamp_ns()
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        if clock or diagnostics:
            stamp = Time(sec=sec, nanosec=nanosec)
        if clock:
            self._publish('clock', ClockMsg(clock=stamp), stamp_ns)
        if joints or position or amplitudes:
            tel = self.sim.telemetry()
            templates = self._templates
            if templates is None:
                templates = self._templates = self._make_templates()
            publish = self._publish_cdr
            if joints:
                positions, velocities = self._joint_values    # the layout of _joint_names
                travel = self.sim.travel
                data = templates['joint_states'].pack(
                    sec, nanosec, *positions(tel), *travel.position, *velocities(tel),
                    *travel.velocity)
                publish('joint_states', data, stamp_ns)
            if position:
                x, z = tel.payload_position
                publish('position', templates['position'].pack(sec, nanosec, x, tel.payload_y, z),
                        stamp_ns)
                x, y = self.sim.travel.position
                publish('suspension_position',
                        templates['suspension_position'].pack(sec, nanosec, x, y), stamp_ns)
            if amplitudes:
                pack = templates['amplitude'].pack
                publish('payload_amplitude', pack(tel.payload_amplitude), stamp_ns)
                publish('absorber_amplitude', pack(tel.absorber_amplitude), stamp_ns)
                publish('baseline_amplitude', pack(tel.baseline_amplitude), stamp_ns)
                pack = templates['axes'].pack
                publish('payload_axes', pack(sec, nanosec, *tel.payload_axes), stamp_ns)
                publish('baseline_axes', pack(sec, nanosec, *tel.baseline_axes), stamp_ns)
        if markers:
            self._publish_cdr('markers', self._markers.pack(self.sim.geometry(), sec, nanosec),
                              stamp_ns)
        if diagnostics:
            self._publish('diagnostics', diagnostic_array(self, stamp), stamp_ns)
        if self._status_due.due(time.monotonic()):
            self.get_logger().info(self.sim.status_line(self._meter.value))

    # -- commands ----------------------------------------------------------------------------

    def _record_input(self, topic, msg):
        recorder = self._recorder
        if recorder is not None:
            recorder.record(self._subs[topic].topic_name, msg, self._stamp()[1])

    def _on_hoist_length(self, msg):
        self._record_input('hoist_length', msg)
        self._command('hoist_length', 'hoist.target_length', msg.data)

    def _on_tuning_mode(self, msg):
        text = msg.data
        if len(text) > table.MAX_STRING_LENGTH:      # rejected below: recorded cut, its size
            self._record_input('tuning/mode', String(
                data=commands.truncated(text, len(text.encode('utf-8')))))
        else:
            self._record_input('tuning/mode', msg)
        self._command('tuning/mode', 'tuning.mode', text)

    def _on_oversized(self, topic, data):
        """
        Reject a command longer than any valid one, unread; record it cut, with its size.

        The recorded copy is a valid message of its type whose long string is cut with
        :func:`.commands.truncated`'s marker (the string's true size in bytes); the rejection
        reason names that size too.
        """
        msg_type = self._subs[topic].msg_type
        limit = f'at most {table.MAX_STRING_LENGTH} characters'
        try:
            if msg_type is String:
                size, prefix = commands.string_parts(data)
                name = 'tuning.mode'
                allowed = f'{table.SETTINGS_BY_NAME[name].allowed()}, {limit}'
                copy = String(data=commands.truncated(prefix, size))
            else:
                sec, nanosec, size, prefix, vector = commands.stamped_vector_parts(data)
                name, allowed = f'{topic}.header.frame_id', limit
                copy = Vector3Stamped()
                copy.header.stamp = Time(sec=sec, nanosec=nanosec)
                copy.header.frame_id = commands.truncated(prefix, size)
                copy.vector.x, copy.vector.y, copy.vector.z = vector
        except CdrError as exc:
            self._reject(topic, f'a message of {len(data)} bytes that is not a valid '
                                f'{msg_type.__name__}: {exc}')
            return
        self._record_input(topic, copy)
        self._reject(topic, f'{name} = {shown(prefix[:50])} + ... (a string of {size} bytes, '
                            f'not read) is not allowed: expected {allowed}')

    def _on_tunable(self, msg, field, name):
        self._record_input('tuning/' + field, msg)
        self._command('tuning/' + field, name, msg.data)

    def _command(self, topic, name, value):
        """
        Check a command's value alone, then keep it for the next tick: the last one wins.

        Every message gets its own verdict on its value (a bad one is rejected and counted
        here); the tick checks the latest valid one against the other settings.
        """
        try:
            value = table.check_value(name, value)
        except ParameterError as exc:
            self._reject(topic, str(exc))
            return
        self._commands.put(topic, name, value)

    def _apply_commands(self):
        """Set the latest command of each topic (at most one each), in their order."""
        for topic, name, value in self._commands.take():
            self._set(topic, name, value, checked=True)

    def _on_vector(self, msg, topic, name):
        self._record_input(topic, msg)
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        now = self._stamp()[1] * 1e-9
        vector = (msg.vector.x, msg.vector.y, msg.vector.z)
        try:
            table.check_stamp(f'{topic}.header.stamp', stamp, now,
                              self.sim.settings['limits.future_stamp'])
            self.sim.submit_input(name, vector)
        except ParameterError as exc:
            self._reject(topic, str(exc))

    def _on_cmd_vel(self, msg):
        self._record_input('suspension/cmd_vel', msg)
        try:
            self.sim.submit_travel(msg.linear.x, msg.linear.y)
        except ParameterError as exc:
            self._reject('suspension/cmd_vel', str(exc))

    def _on_reset(self, request, response):
        self.sim.reset()
        self._pacer.restart(self._loop_now())
        self._meter.reset()
        response.success = True
        response.message = 'reset to the initial state; simulated time restarts at 0'
        self.get_logger().info(response.message)
        return response

    def _on_lock(self, request, response):
        if 'absorber.locked' not in self.sim.settings:
            response.success = False
            response.message = 'absorber.kind is none: there is no absorber to lock'
            self._reject('absorber/lock', response.message)
            return response
        ok, reason = self._set('absorber/lock', 'absorber.locked', bool(request.data))
        response.success = ok
        response.message = reason or ('absorber locked rigid' if request.data
                                      else 'absorber free')
        return response

    def _on_record(self, request, response):
        failure = self._record_error
        ok, reason = self._set('record', 'record.enabled', bool(request.data))
        response.success = ok
        if ok and not request.data and self._record_error:
            response.success = False        # this stop found the bag not whole
            response.message = self._record_error
        elif ok and not request.data and failure:
            response.message = f'recording had already stopped after a write error: {failure}'
        elif ok:
            response.message = (f'recording into {self._record_path}' if request.data
                                else f'recording stopped: {self._record_path}')
        else:
            response.message = reason
        return response

    # -- recording ---------------------------------------------------------------------------

    def _recording_change(self, changes):
        """Start or stop recording for a record.enabled change; return None or the reason."""
        if 'record.enabled' not in changes:
            return None
        wanted = changes['record.enabled']
        if wanted and self._recorder is None:
            directory = changes.get('record.directory',
                                    self.get_parameter('record.directory').value)
            return self._start_recording(directory)
        if not wanted:
            self._record_error = ''     # an explicit stop acknowledges a failed recording
            if self._recorder is not None:
                self._stop_recording()
        return None

    def _start_recording(self, directory):
        try:
            from crane_absorber.bags import recorder as recorder_module
        except ImportError as exc:
            return f'recording is not available: {exc}'
        directory = directory or os.path.join(os.getcwd(), 'bags')
        recorder = recorder_module.Recorder(
            name_prefix=recording.bag_name_prefix(self.get_fully_qualified_name()))
        for publisher in self._pubs.values():
            recorder.add_topic(publisher.topic_name, publisher.msg_type, publisher.qos_profile)
        for subscription in self._subs.values():          # each its own budget
            recorder.add_topic(subscription.topic_name, subscription.msg_type,
                               subscription.qos_profile, budget=recorder_module.RecordBudget())
        recorder.add_topic(PARAMETER_EVENTS, ParameterEvent, qos_profile_parameter_events)
        try:
            os.makedirs(directory, exist_ok=True)
            self._record_path = str(recorder.start(directory))
        except (OSError, recorder_module.BagError) as exc:
            return f'cannot record into {directory!r}: {exc}'
        self._recorder = recorder
        self._stopped_recorder = None
        self._record_error = ''
        self._gate.record_snapshot(recorder)
        self.get_logger().info(f'recording into {self._record_path}')
        return None

    def _stop_recording(self):
        """
        Finish the bag; a bag that did not end whole is an ERROR, counted and kept.

        The verdict is read after :meth:`Recorder.stop`, which closes the bag: a failure while
        closing (disk full, bag deleted) is caught there. It stays in the ``recording``
        diagnostic (and the ``record`` service's answer) until recording starts again.
        """
        recorder, self._recorder = self._recorder, None
        if recorder is None:
            return
        stats = recorder.stop()
        self._stopped_recorder = recorder
        whole, message = recording.end_verdict(stats)
        if not whole:
            self._record_failures += 1
            self._record_error = message
        if self.context.ok():
            if whole:                # one call site per severity (rclpy's logger wants it)
                self.get_logger().info(message)
            else:
                self.get_logger().error(message)
        else:                       # after shutdown the ROS logger cannot reach /rosout
            level = '' if whole else 'ERROR: '
            print(f'[{self.get_name()}] {level}{message}', file=sys.stderr)

    def _recording_failed(self, recorder):
        """
        Stop after a write failure (disk full, I/O error): log once, clear record.enabled.

        The recorder has already closed what it could (a finished bag, or complete chunks for
        ``salvage``); the simulation goes on. The ``recording`` diagnostic stays ERROR until
        recording is started again or stopped explicitly.
        """
        self._recorder = None
        stats = recorder.stop()
        self._stopped_recorder = recorder
        self._record_failures += 1
        reason = stats.last_error or f'the bag writer of {stats.path} stopped'
        where = '' if str(stats.path) in reason else f' into {stats.path}'
        self.get_logger().error(
            f'recording{where} failed ({stats.written} messages written, {stats.dropped} '
            f'dropped); record.enabled is now false: {reason}')
        self._set('recording', 'record.enabled', False)
        self._record_error = reason     # after the change, which clears it for user stops

    def _recording_status(self):
        return recording.recording_status(
            self._recorder or self._stopped_recorder, self._recorder is not None,
            self._record_error if self._recorder is None else '', self._record_failures)

    @property
    def recording_failures(self):
        """Count the recordings of this node that did not end whole (see ``recording``)."""
        return self._record_failures

    def destroy_node(self):
        """Finish any recording (a complete bag), stop the retune worker, destroy the node."""
        self._stop_recording()
        foxglove, self._foxglove = getattr(self, '_foxglove', None), None
        if foxglove is not None:
            foxglove.stop()
        published = getattr(self, '_description', None)
        if published is not None:
            published.close()
        link = getattr(self, '_estimator', None)
        if link is not None:
            link.close()
        sim = getattr(self, 'sim', None)     # None when the start failed before it existed
        if sim is not None:
            sim.close()
        subscriptions = getattr(self, '_subs', None)
        if subscriptions is not None:
            subscriptions.destroy()
        return super().destroy_node()


def spin(node, executor, pending=()):
    """
    Spin until shutdown: SIGINT, SIGTERM and SIGHUP end it (see :mod:`.signals`).

    ``pending``: the signals the process took before (a live list its earlier handler
    appends to, ``tools.sim``); one there ends the loop as a signal here does.

    The first of them ends the loop between callbacks (within :data:`SPIN_TIMEOUT`, sooner
    when a callback runs);
    the caller then destroys the node (which finishes the bag) and shuts ROS down, while
    later signals are ignored. ``spin_once`` in a loop rather than ``spin``: the
    EventsExecutor's ``spin`` does not return on a signal, its ``spin_once`` does.
    """
    context = node.context
    stop = signals.ShutdownSignals(node.get_name(), pending=pending)
    while context.ok() and not stop.requested:
        try:
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
        except Exception:
            if context.ok() and not stop.requested:
                raise
            # The context was shut down while a callback was running: the callback's
            # publish or the executor's next take fails; that is the normal end.
    stop.finishing()
    return stop


__all__ = ['ConfigError', 'CraneAbsorberNode', 'JOINT_NAMES', 'LATERAL_JOINT_NAMES', 'NODE_NAME',
           'spin', 'TRAVEL_JOINT_NAMES']
