"""
Synthetic crane recordings with analytically known content, for the analysis and replay tests.

Written with :class:`crane_absorber.bags.writer.BagWriter`, in the node's topic layout.

The payload swings as ``PAYLOAD_AMPLITUDE * sin(2 pi PAYLOAD_FREQUENCY t)``, the absorber as
``ABSORBER_AMPLITUDE * sin(2 pi ABSORBER_FREQUENCY t + 0.3)``; the amplitude topics carry the
exact amplitudes and the baseline a constant ``BASELINE_AMPLITUDE``, so the reduction is
``1 - PAYLOAD_AMPLITUDE / BASELINE_AMPLITUDE``. The hoist holds ``LENGTH_START`` until
``RAMP_START``, pays out at ``HOIST_SPEED`` to ``LENGTH_END`` and holds it.
"""

import math

from builtin_interfaces.msg import Time
from crane_absorber import bags
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, Vector3Stamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from visualization_msgs.msg import Marker, MarkerArray

T0_NS = 1_000_000_000_000  # sim time of the first sample, ns (1000 s)
RATE = 50.0
DURATION = 60.0
PAYLOAD_AMPLITUDE = 0.05
PAYLOAD_FREQUENCY = 0.25
ABSORBER_AMPLITUDE = 0.2
ABSORBER_FREQUENCY = 0.4
BASELINE_AMPLITUDE = 0.125
#: The baseline's amplitude along x and y (spatial bags): a radius of BASELINE_AMPLITUDE.
BASELINE_AXES = (0.1, 0.075)
LENGTH_START = 10.0
LENGTH_END = 20.0
RAMP_START = 20.0
HOIST_SPEED = 0.5
RAMP_END = RAMP_START + (LENGTH_END - LENGTH_START) / HOIST_SPEED

#: (time s, relative topic, message factory) of the commands written.
COMMANDS = (
    (5.0, 'tuning/mode', lambda: String(data='optimal')),
    (19.5, 'hoist_length', lambda: Float64(data=LENGTH_END)),
    (30.0, 'external_force', lambda: _vector(100.0, 0.0, -5.0)),
    (45.0, 'suspension/acceleration', lambda: _vector(0.5, 0.0, 0.0)),
)
#: (time s, total, per source) of the rejection counters in diagnostics.
REJECTIONS = ((10.0, 1, {'hoist_length': 1}),
              (25.0, 3, {'hoist_length': 1, 'tuning/mode': 2}))
LAST_REJECTION = {1: 'hoist_length: 500 m is outside [1, 100] m',
                  3: 'tuning/mode: mode bogus is not one of manual, optimal'}


def _vector(x, y, z):
    msg = Vector3Stamped()
    msg.vector.x, msg.vector.y, msg.vector.z = x, y, z
    return msg


def stamp(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def hoist(t):
    """Cable length, m, and hoist speed, m/s, at time t s."""
    if t < RAMP_START:
        return LENGTH_START, 0.0
    if t < RAMP_END:
        return LENGTH_START + HOIST_SPEED * (t - RAMP_START), HOIST_SPEED
    return LENGTH_END, 0.0


def spatial_angles(t, heading):
    """
    (th, ps) of a payload swinging in the vertical plane at ``heading`` deg from x.

    The horizontal direction of the cable is PAYLOAD_AMPLITUDE sin(w t) (cos h, sin h):
    sin th = its x, cos th sin ps = its y.
    """
    offset = PAYLOAD_AMPLITUDE * math.sin(2 * math.pi * PAYLOAD_FREQUENCY * t)
    u = offset * math.cos(math.radians(heading))
    v = offset * math.sin(math.radians(heading))
    th = math.asin(u)
    return th, math.asin(v / math.cos(th))


def joint_state(t, ns, frame_id='suspension', heading=None):
    wp, wa = 2 * math.pi * PAYLOAD_FREQUENCY, 2 * math.pi * ABSORBER_FREQUENCY
    length, speed = hoist(t)
    msg = JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                     position=[PAYLOAD_AMPLITUDE * math.sin(wp * t),
                               ABSORBER_AMPLITUDE * math.sin(wa * t + 0.3), length],
                     velocity=[PAYLOAD_AMPLITUDE * wp * math.cos(wp * t),
                               ABSORBER_AMPLITUDE * wa * math.cos(wa * t + 0.3), speed],
                     effort=[0.0, 0.0, 0.0])
    if heading is not None:                 # the spatial node's joints: two more, appended
        th, ps = spatial_angles(t, heading)
        msg.name = ['payload_swing', 'absorber_swing', 'hoist', 'payload_swing_lateral',
                    'absorber_swing_lateral']
        msg.position = [th, msg.position[1], length, ps, 0.0]
        msg.velocity = list(msg.velocity) + [0.0, 0.0]
        msg.effort = [0.0] * 5
    msg.header.stamp = stamp(ns)
    msg.header.frame_id = frame_id
    return msg


def _diagnostics(t, ns):
    total, sources = 0, {}
    for t_reject, count, per_source in REJECTIONS:
        if t >= t_reject:
            total, sources = count, per_source
    values = [KeyValue(key='rejected_commands', value=str(total))]
    values += [KeyValue(key=f'rejected.{k}', value=str(v)) for k, v in sorted(sources.items())]
    values.append(KeyValue(key='last_rejection', value=LAST_REJECTION.get(total, '')))
    msg = DiagnosticArray(status=[
        DiagnosticStatus(level=DiagnosticStatus.OK, name='crane_absorber: inputs',
                         message='inputs accepted', values=values),
        DiagnosticStatus(level=DiagnosticStatus.OK, name='crane_absorber: simulation',
                         message='running', values=[KeyValue(key='sim_time',
                                                             value=f'{t:.3f}')])])
    msg.header.stamp = stamp(ns)
    return msg


def _markers(ns, x, length):
    cable = Marker(ns='cable', id=0, type=Marker.LINE_STRIP)
    cable.points = [PointStamped().point, PointStamped().point]
    cable.points[1].x, cable.points[1].z = x, -length
    payload = Marker(ns='payload', id=1, type=Marker.SPHERE)
    payload.pose.position.x, payload.pose.position.z = x, -length
    for marker in (cable, payload):
        marker.header.frame_id = 'suspension'
        marker.header.stamp = stamp(ns)
    return MarkerArray(markers=[cable, payload])


def write_bag(path, namespace='/', duration=DURATION, rate=RATE, commands=True,
              diagnostics=True, baseline=True, amplitude_topics=True, markers=True,
              joint_topic='joint_states', heading=None, axes=True, **writer_options):
    """
    Write the synthetic recording; return the number of JointState messages.

    Samples are at ``i / rate`` for ``i = 0 .. duration * rate`` (both ends included, so a
    whole number of swing periods). ``heading`` (deg): the spatial node's five joints, the
    payload swinging in the vertical plane at that heading (:func:`spatial_angles`), and
    with ``axes`` the per-axis amplitude topics: the payload's PAYLOAD_AMPLITUDE along the
    heading, projected on x and y, the baseline's BASELINE_AXES.
    """
    ns_prefix = namespace if namespace.endswith('/') else namespace + '/'
    topics = {'joints': ns_prefix + joint_topic}
    writer_options.setdefault('flush_period', 3600.0)
    count = int(round(duration * rate)) + 1
    axes = axes and heading is not None and amplitude_topics and baseline
    if axes:
        h = math.radians(heading)
        axis_values = {'payload': (PAYLOAD_AMPLITUDE * abs(math.cos(h)),
                                   PAYLOAD_AMPLITUDE * abs(math.sin(h)), 0.0),
                       'baseline': (*BASELINE_AXES, 0.0)}
    with bags.BagWriter(path, **writer_options) as writer:
        writer.add_topic(topics['joints'], JointState)
        if amplitude_topics:
            for body in ('payload', 'absorber'):
                writer.add_topic(f'{ns_prefix}{body}/swing_amplitude', Float64)
        if baseline:
            writer.add_topic(f'{ns_prefix}baseline/swing_amplitude', Float64)
        if axes:
            for body in axis_values:
                writer.add_topic(f'{ns_prefix}{body}/swing_amplitude_axes', Vector3Stamped)
        writer.add_topic(f'{ns_prefix}payload/position', PointStamped)
        if markers:
            writer.add_topic(f'{ns_prefix}markers', MarkerArray)
        if diagnostics:
            writer.add_topic(f'{ns_prefix}diagnostics', DiagnosticArray)
        pending = sorted(COMMANDS, key=lambda c: c[0]) if commands else []
        for _, relative, make in pending:
            writer.add_topic(ns_prefix + relative, type(make()))
        for i in range(count):
            t = i / rate
            ns = T0_NS + int(round(t * 1e9))
            while pending and pending[0][0] <= t:
                t_command, relative, make = pending.pop(0)
                command_ns = T0_NS + int(round(t_command * 1e9))
                writer.write(ns_prefix + relative, make(), command_ns)
            js = joint_state(t, ns, heading=heading)
            writer.write(topics['joints'], js, ns)
            if amplitude_topics:
                writer.write(f'{ns_prefix}payload/swing_amplitude',
                             Float64(data=PAYLOAD_AMPLITUDE), ns)
                writer.write(f'{ns_prefix}absorber/swing_amplitude',
                             Float64(data=ABSORBER_AMPLITUDE), ns)
            if baseline:
                writer.write(f'{ns_prefix}baseline/swing_amplitude',
                             Float64(data=BASELINE_AMPLITUDE), ns)
            if axes:
                for body, vector in axis_values.items():
                    msg = _vector(*vector)
                    msg.header = js.header
                    writer.write(f'{ns_prefix}{body}/swing_amplitude_axes', msg, ns)
            length = js.position[2]
            position = PointStamped()
            position.header = js.header
            position.point.x = length * math.sin(js.position[0])
            position.point.z = -length * math.cos(js.position[0])
            writer.write(f'{ns_prefix}payload/position', position, ns)
            if markers and i % int(rate // 10) == 0:
                writer.write(f'{ns_prefix}markers', _markers(ns, position.point.x, length), ns)
            if diagnostics and i % int(rate) == 0:
                writer.write(f'{ns_prefix}diagnostics', _diagnostics(t, ns), ns)
    return count
