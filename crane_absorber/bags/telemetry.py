"""
Reading a recorded crane run into arrays: :func:`load` and the :class:`Telemetry` it returns.

Works on the bags of the ``crane_absorber`` node and on any rosbag2 MCAP that holds a
``sensor_msgs/msg/JointState`` topic, without a running ROS graph: :func:`load` reads the
JointState topic into one array per joint name (position and velocity), the node's
``*/swing_amplitude`` Float64 topics, the commands it received (``hoist_length``,
``tuning/*``, ``external_force``, ``suspension/acceleration``), its ``diagnostics``
(rejected commands) and the parameter changes of ``/parameter_events``, all on one time
axis: seconds since the first message of the bag, in the recording's simulated time when it
differs from the log time (from ``/clock``, the JointState header stamps or the node's
``simulation`` diagnostics, :mod:`crane_absorber.bags.timebase`), else the log time;
``time_base`` forces one.

The JointState and Float64 topics are read by :mod:`crane_absorber.bags.fast_reader` and
decoded by :mod:`crane_absorber.bags.cdr`; rclpy's deserializer is imported lazily, and only to
decode the few command and diagnostics messages (without it those are skipped with a note).
"""

from dataclasses import dataclass, field
from typing import Dict, List, Optional

from crane_absorber.bags import cdr, timebase
from crane_absorber.bags.fast_reader import read_topics
from crane_absorber.bags.reader import open_bag
from crane_absorber.bags.schema import message_class
from crane_absorber.errors import AnalysisError, cut, MessageTypeError, NoJointStateError, shown
import numpy as np

JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
FLOAT64_TYPE = 'std_msgs/msg/Float64'
DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
PARAMETER_EVENT_TYPE = 'rcl_interfaces/msg/ParameterEvent'
#: Where rclpy publishes every parameter change (``ros2 param set`` included); absolute.
PARAMETER_EVENTS_TOPIC = '/parameter_events'
VECTOR3_STAMPED_TYPE = 'geometry_msgs/msg/Vector3Stamped'

#: Joint names of the node and the role of each.
PAYLOAD_JOINT = 'payload_swing'
ABSORBER_JOINT = 'absorber_swing'
#: The out-of-plane angles of the spatial model (swing towards +y, REP 103).
PAYLOAD_LATERAL_JOINT = 'payload_swing_lateral'
ABSORBER_LATERAL_JOINT = 'absorber_swing_lateral'
BASELINE_JOINT = 'baseline_swing'
HOIST_JOINT = 'hoist'
#: The trolley's and the bridge's travel (prismatic: m, m/s), last in the node's joint_states
#: since the robot description; not swing angles. Bags without them read as before.
TROLLEY_JOINT = 'trolley'
BRIDGE_JOINT = 'bridge'
TRAVEL_JOINTS = (TROLLEY_JOINT, BRIDGE_JOINT)
JOINT_ROLES = {PAYLOAD_JOINT: 'payload', ABSORBER_JOINT: 'absorber',
               BASELINE_JOINT: 'baseline', PAYLOAD_LATERAL_JOINT: 'payload_lateral',
               ABSORBER_LATERAL_JOINT: 'absorber_lateral'}

#: The node's amplitude topics (relative to its namespace) and the body each belongs to.
AMPLITUDE_TOPICS = {'payload': 'payload/swing_amplitude',
                    'absorber': 'absorber/swing_amplitude',
                    'baseline': 'baseline/swing_amplitude'}
#: The node's per-axis amplitude topics (Vector3Stamped: x along x, y along y, rad).
AXES_TOPICS = {'payload': 'payload/swing_amplitude_axes',
               'baseline': 'baseline/swing_amplitude_axes'}

#: Command topics of the node, relative to its namespace; a trailing '/' is a prefix.
COMMAND_TOPICS = ('hoist_length', 'tuning/', 'external_force', 'suspension/acceleration',
                  'suspension/cmd_vel')


@dataclass
class JointSeries:
    """
    One JointState topic as arrays: one entry per joint name, NaN where a sample lacks it.

    Attributes
    ----------
    topic : str
    t : numpy.ndarray
        Sample times, s since the first message of the bag.
    names : list of str
    position, velocity, effort : dict of str to numpy.ndarray
        Per joint, rad or m (position), rad/s or m/s (velocity); a field the messages leave
        empty is absent from its dict.

    """

    topic: str
    t: np.ndarray
    names: List[str]
    position: Dict[str, np.ndarray]
    velocity: Dict[str, np.ndarray]
    effort: Dict[str, np.ndarray]


@dataclass
class ScalarSeries:
    """A Float64 topic: ``t`` (s since the bag start) and ``value``."""

    topic: str
    t: np.ndarray
    value: np.ndarray


@dataclass
class AxesSeries:
    """A per-axis amplitude topic (Vector3Stamped): ``t`` (s), ``x`` and ``y`` (rad)."""

    topic: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray


@dataclass
class Command:
    """A command message the node received (and recorded)."""

    t: float
    topic: str
    type: str  # noqa: A003 (the message type, as in TopicInfo)
    value: object


@dataclass
class ParameterChange:
    """
    One parameter of a recorded ``rcl_interfaces/msg/ParameterEvent``.

    Attributes
    ----------
    t : float
        s on the telemetry's time axis (the event's log time, as for the commands).
    node : str
        The node whose parameter it is (fully qualified, e.g. ``/crane_absorber``).
    name : str
    value : object
        The new value, JSON-friendly (bool, int, float, str, list; None when deleted).
    kind : str
        ``'new'``, ``'changed'`` or ``'deleted'``, as the event lists it; ``'initial'`` for
        the initial values (:attr:`Telemetry.initial_parameters`).
    old : object
        The value before, from an earlier event of the bag (None when not known).
    old_known : bool
        True when ``old`` comes from an earlier event.

    """

    t: float
    node: str
    name: str
    value: object
    kind: str
    old: object = None
    old_known: bool = False


@dataclass
class Rejection:
    """Rejections reported by the node's diagnostics between two reports."""

    t: float
    count: int
    total: int
    sources: Dict[str, int]
    last: str


@dataclass
class Telemetry:
    """What :func:`load` reads from a bag."""

    path: str
    start_time_ns: int
    duration: float
    topics: Dict[str, str]
    joints: JointSeries
    amplitudes: Dict[str, ScalarSeries]
    commands: List[Command]
    rejections: List[Rejection]
    diagnostics: Dict[str, Dict[str, str]]
    namespace: str
    time_base: str
    notes: List[str] = field(default_factory=list)
    #: ``{'payload' | 'baseline': AxesSeries}`` of the node's ``*/swing_amplitude_axes``.
    amplitude_axes: Dict[str, AxesSeries] = field(default_factory=dict)
    #: The parameter changes of ``/parameter_events``, by time (see :class:`ParameterChange`).
    parameter_changes: List[ParameterChange] = field(default_factory=list)
    #: The values of the parameters at the start of the recording (``kind`` 'initial'; see
    #: :func:`_parameter_events`): not changes, the old values of the first changes.
    initial_parameters: List[ParameterChange] = field(default_factory=list)
    #: The time axis of every ``t`` and of ``duration``, and why (``time_base`` is its
    #: ``base``: 'sim', 'log' or 'header').
    time: Optional[timebase.TimeBase] = None


def _listed(names, most=10):
    """Return ``names`` joined by commas, each bounded, at most ``most`` (then a count)."""
    names = list(names)
    text = ', '.join(cut(n) for n in names[:most])
    return text + (f' and {len(names) - most} more' if len(names) > most else '')


def _pick_joint_topic(topics, wanted, path):
    candidates = sorted(name for name, info in topics.items() if info.type == JOINT_STATE_TYPE)
    if wanted is not None:
        if wanted not in topics:
            raise NoJointStateError(
                f'topic {shown(wanted)} is not in {path}; JointState topics: '
                f'{_listed(candidates) or "none"}')
        if topics[wanted].type != JOINT_STATE_TYPE:
            raise NoJointStateError(
                f'topic {shown(wanted)} in {path} is {cut(topics[wanted].type)}, not '
                f'{JOINT_STATE_TYPE}; JointState topics: {_listed(candidates) or "none"}')
        return wanted, None
    if not candidates:
        listed = _listed(f'{n} ({cut(i.type)})' for n, i in sorted(topics.items())) or 'none'
        raise NoJointStateError(f'{path} holds no {JOINT_STATE_TYPE} topic; topics: {listed}')
    if len(candidates) == 1:
        return candidates[0], None
    named = [c for c in candidates if c.rstrip('/').endswith('joint_states')] or candidates
    chosen = max(named, key=lambda c: (topics[c].message_count, c))
    return chosen, (f'{len(candidates)} JointState topics ({_listed(candidates)}): '
                    f'using {cut(chosen)}; choose another with --topic')


def _namespace_of(joint_topic):
    if joint_topic.endswith('joint_states'):
        return joint_topic[:-len('joint_states')]
    return joint_topic.rsplit('/', 1)[0] + '/'


def _deserializer():
    try:
        from rclpy.serialization import deserialize_message
    except ImportError:
        return None
    return deserialize_message


def _command_value(message):
    """Return a JSON-friendly value of a command message."""
    if hasattr(message, 'vector'):
        vector = message.vector
        return [float(vector.x), float(vector.y), float(vector.z)]
    if hasattr(message, 'linear'):           # geometry_msgs/Twist: the velocity command
        linear = message.linear
        return [float(linear.x), float(linear.y), float(linear.z)]
    if hasattr(message, 'data'):
        data = message.data
        if isinstance(data, (bool, int, float, str)):
            return data
        try:
            return [float(v) for v in data]
        except (TypeError, ValueError):
            return str(data)
    return str(message)


def _seconds(log_time, start_ns):
    return (np.asarray(log_time, dtype=np.int64) - start_ns) / 1e9


def load(path, joint_topic=None, time_base='auto'):
    """
    Read a bag into :class:`Telemetry`.

    Parameters
    ----------
    path : str or Path
        Bag directory (with or without ``metadata.yaml``) or ``.mcap`` file.
    joint_topic : str, optional
        The JointState topic; by default the only one, or the one named ``*joint_states``
        with the most messages (a note says so).
    time_base : {'auto', 'sim', 'log', 'header'}
        The time axis of every topic (:func:`crane_absorber.bags.timebase.choose`): 'auto'
        the simulated time where the bag gives it (``/clock``, else JointState header stamps
        that are not the log times, else the ``simulation`` diagnostics), else the log time;
        'sim' the simulated time or an error; 'log' the log (receive) time; 'header' the
        JointState header stamps (the log time when they are zero).

    Raises
    ------
    crane_absorber.errors.BagError
        The bag is missing, damaged, unfinished (run ``salvage``) or not a rosbag2 MCAP.
    NoJointStateError
        No JointState topic, or ``joint_topic`` is not one.
    AnalysisError
        The JointState topic holds no decodable message.

    """
    if time_base not in timebase.MODES:
        raise AnalysisError(f'time_base must be one of {", ".join(timebase.MODES)}, got '
                            f'{time_base!r}')
    notes = []
    with open_bag(path, skip_damaged=True) as reader:  # damaged chunks: skipped, warned
        topics = reader.topics
        if reader.metadata is None and reader.recording is None:
            notes.append('the bag has no metadata.yaml (read from the MCAP summary)')
        joint_topic, note = _pick_joint_topic(topics, joint_topic, path)
        if note:
            notes.append(note)
        namespace = _namespace_of(joint_topic)
        node_topics = _node_topics(topics, namespace)
        amplitude_topics, command_topics, diagnostics_topic = node_topics
        axes_topics = _axes_topics(topics, namespace)
        events_topic = PARAMETER_EVENTS_TOPIC if PARAMETER_EVENTS_TOPIC in topics and \
            topics[PARAMETER_EVENTS_TOPIC].type == PARAMETER_EVENT_TYPE else None
        raw = read_topics(reader, [joint_topic, *amplitude_topics.values(), *command_topics,
                                   *([events_topic] if events_topic else []),
                                   *axes_topics.values(),
                                   *([diagnostics_topic] if diagnostics_topic else []),
                                   *_clock_topic(topics)])
        start_ns, end_ns = reader.start_time_ns, reader.end_time_ns
        type_names = {name: info.type for name, info in topics.items()}
        # still being recorded, metadata.yaml not matching, damaged chunks skipped
        notes[:0] = reader.warnings

    decoded = _decode_joints(joint_topic, raw[joint_topic], path)
    time = _time_base(time_base, raw, joint_topic, decoded, diagnostics_topic, start_ns,
                      end_ns, notes)
    joints = _joint_series(joint_topic, raw[joint_topic], decoded, time, notes)
    amplitudes = {}
    for role, name in amplitude_topics.items():
        series = raw[name]
        try:
            amplitudes[role] = ScalarSeries(name, _seconds(series.log_time, start_ns),
                                            cdr.decode_float64(series))
        except ValueError as exc:
            notes.append(f'{cut(name)} skipped: {cut(exc, 300)}')
    amplitude_axes = {}
    for role, name in axes_topics.items():
        series = raw[name]
        try:
            vectors = cdr.decode_vector3_stamped(series)
        except ValueError as exc:
            notes.append(f'{cut(name)} skipped: {cut(exc, 300)}')
            continue
        amplitude_axes[role] = AxesSeries(name, _seconds(series.log_time, start_ns),
                                          vectors[:, 0], vectors[:, 1])
    commands, rejections, diagnostics = _commands_and_diagnostics(
        raw, command_topics, diagnostics_topic, type_names, start_ns, notes)
    parameter_changes, initial_parameters = _parameter_events(
        raw[events_topic], start_ns, raw[joint_topic].log_time, notes) \
        if events_topic else ([], [])
    telemetry = Telemetry(str(path), int(start_ns), time.duration, type_names, joints,
                          amplitudes, commands, rejections, diagnostics, namespace, time.base,
                          notes, amplitude_axes=amplitude_axes,
                          parameter_changes=parameter_changes,
                          initial_parameters=initial_parameters, time=time)
    _put_on_axis(telemetry, time)
    return telemetry


def _clock_topic(topics):
    """``['/clock']`` when the bag recorded it with its type, else ``[]``."""
    info = topics.get(timebase.CLOCK_TOPIC)
    return [timebase.CLOCK_TOPIC] if info is not None and info.type == timebase.CLOCK_TYPE \
        else []


def _time_base(mode, raw, joint_topic, decoded, diagnostics_topic, start_ns, end_ns, notes):
    """Return the :class:`~crane_absorber.bags.timebase.TimeBase` of the bag (notes added)."""
    clock = None
    if timebase.CLOCK_TOPIC in raw and timebase.CLOCK_TOPIC != joint_topic:
        series = raw[timebase.CLOCK_TOPIC]
        try:
            clock = (series.log_time, timebase.clock_values(series))
        except ValueError as exc:
            notes.append(f'{timebase.CLOCK_TOPIC} not used as the time base: {exc}')
    reports = timebase.simulation_reports(raw[diagnostics_topic]) if diagnostics_topic \
        else None
    stamp_ns, names = decoded[0], decoded[1]
    time = timebase.choose(mode, start_ns, end_ns, clock=clock,
                           joint_log_ns=raw[joint_topic].log_time, joint_stamp_ns=stamp_ns,
                           reports=reports,
                           simulated=PAYLOAD_JOINT in names or diagnostics_topic is not None,
                           joint_topic=joint_topic)
    notes.extend(time.notes)
    return time


def _put_on_axis(telemetry, time):
    """Move every time but the joints' (already there) from log seconds onto ``time``."""
    if time.log_s is None:
        return
    for name in telemetry.__dataclass_fields__:
        value = getattr(telemetry, name)
        if name == 'joints':
            continue
        items = value.values() if isinstance(value, dict) else value \
            if isinstance(value, list) else ()
        for item in items:
            t = getattr(item, 't', None)
            if isinstance(t, np.ndarray):
                item.t = time.from_log_seconds(t)
            elif isinstance(t, float):
                item.t = float(time.from_log_seconds(t))


def _axes_topics(topics, namespace):
    """Return ``{role: topic}`` of the node's per-axis amplitude topics in the bag."""
    named = {role: namespace + relative for role, relative in AXES_TOPICS.items()}
    return {role: name for role, name in named.items()
            if name in topics and topics[name].type == VECTOR3_STAMPED_TYPE}


def _node_topics(topics, namespace):
    """
    Return the node's topics next to its JointState topic.

    ``({role: amplitude topic}, [command topics], diagnostics topic or None)``, each only
    where it is recorded with the node's message type.
    """
    amplitude_topics = {}
    for role, relative in AMPLITUDE_TOPICS.items():
        name = namespace + relative
        if name in topics and topics[name].type == FLOAT64_TYPE:
            amplitude_topics[role] = name
    command_topics = [
        name for name in sorted(topics)
        if name.startswith(namespace) and any(
            name[len(namespace):] == c or (c.endswith('/') and
                                           name[len(namespace):].startswith(c))
            for c in COMMAND_TOPICS)]
    diagnostics_topic = namespace + 'diagnostics'
    if diagnostics_topic not in topics or topics[diagnostics_topic].type != \
            DIAGNOSTICS_TYPE:
        diagnostics_topic = None
    return amplitude_topics, command_topics, diagnostics_topic


def _commands_and_diagnostics(raw, command_topics, diagnostics_topic, type_names, start_ns,
                              notes):
    """Deserialise the command and diagnostics topics: (commands, rejections, diagnostics)."""
    commands, rejections, diagnostics = [], [], {}
    small = [n for n in command_topics if len(raw[n])]
    if diagnostics_topic and len(raw[diagnostics_topic]):
        small.append(diagnostics_topic)
    deserialize = _deserializer() if small else None
    if small and deserialize is None:
        notes.append(f'commands and diagnostics not decoded ({", ".join(small)}): rclpy is '
                     f'not installed')
        small = []
    for name in small:
        try:
            cls = message_class(type_names[name])
        except MessageTypeError as exc:
            notes.append(f'{cut(name)} not decoded: {cut(exc, 300)}')
            continue
        series = raw[name]
        times = _seconds(series.log_time, start_ns)
        messages = []
        for data in series.items:
            try:
                messages.append(deserialize(data, cls))
            except Exception as exc:  # rclpy raises bare exceptions on bad CDR
                notes.append(f'{cut(name)}: a message does not deserialise ({cut(exc, 300)}); '
                             'topic skipped')
                messages = None
                break
        if messages is None:
            continue
        if name == diagnostics_topic:
            rejections, diagnostics = _diagnostics(times, messages)
        else:
            commands.extend(Command(float(t), name, type_names[name], _command_value(m))
                            for t, m in zip(times.tolist(), messages))
    commands.sort(key=lambda c: (c.t, c.topic))
    return commands, rejections, diagnostics


def _parameter_value(value):
    """Return a JSON-friendly value of an ``rcl_interfaces/msg/ParameterValue``."""
    from rclpy.parameter import parameter_value_to_python
    python = parameter_value_to_python(value)
    if python is None or isinstance(python, (bool, int, float, str)):
        return python
    return [int.from_bytes(v, 'little') if isinstance(v, bytes) else v for v in python]


def _parameter_events(series, start_ns, joint_log_ns, notes):
    """
    Decode the ParameterEvent messages: ``(changes, initial)``, one ParameterChange each.

    A node's events that list only new parameters, logged no later than the first
    JointState message (``joint_log_ns``: its log times) and before any other event of that
    node, hold its initial values: the snapshot of every parameter the crane_absorber node
    records when a recording starts, or rclpy's declaration events when the recording
    started before the node. They are ``initial`` (kind 'initial'), not changes, and give
    the old values of the first changes.
    """
    if not len(series):
        return [], []
    deserialize = _deserializer()
    if deserialize is None:
        notes.append(f'{PARAMETER_EVENTS_TOPIC} not decoded: rclpy is not installed')
        return [], []
    cls = message_class(PARAMETER_EVENT_TYPE)
    changes, initial, last, changed_nodes = [], [], {}, set()
    telemetry_ns = int(np.min(joint_log_ns)) if len(joint_log_ns) else None
    stamps = np.asarray(series.log_time, dtype=np.int64)
    times = _seconds(stamps, start_ns).tolist()
    for ns, t, data in sorted(zip(stamps.tolist(), times, series.items),
                              key=lambda item: item[0]):
        try:
            event = deserialize(data, cls)
        except Exception as exc:  # rclpy raises bare exceptions on bad CDR
            notes.append(f'{PARAMETER_EVENTS_TOPIC}: a message does not deserialise ({exc}); '
                         f'topic skipped')
            return [], []
        if event.node not in changed_nodes and telemetry_ns is not None and \
                ns <= telemetry_ns and not event.changed_parameters and \
                not event.deleted_parameters:
            for parameter in event.new_parameters:
                value = _parameter_value(parameter.value)
                initial.append(ParameterChange(float(t), event.node, parameter.name, value,
                                               'initial'))
                last[(event.node, parameter.name)] = value
            continue
        changed_nodes.add(event.node)
        for kind, parameters in (('new', event.new_parameters),
                                 ('changed', event.changed_parameters),
                                 ('deleted', event.deleted_parameters)):
            for parameter in parameters:
                key = (event.node, parameter.name)
                value = None if kind == 'deleted' else _parameter_value(parameter.value)
                changes.append(ParameterChange(float(t), event.node, parameter.name, value,
                                               kind, last.get(key), key in last))
                if kind == 'deleted':
                    last.pop(key, None)
                else:
                    last[key] = value
    return changes, initial


def _decode_joints(topic, raw, path):
    """Return ``(stamp_ns, names, fields)`` of a JointState topic."""
    if len(raw) == 0:
        raise AnalysisError(f'{cut(topic)} in {path} holds no message')
    decoded = cdr.decode_joint_rows(raw)
    if decoded is None:
        try:
            decoded = cdr.decode_joint_items(raw)
        except ValueError as exc:
            raise AnalysisError(f'{cut(topic)} in {path}: {cut(exc, 300)}') from None
    if not decoded[1]:
        raise AnalysisError(f'{cut(topic)} in {path}: the JointState messages name no '
                            'joint')
    return decoded


def _joint_series(topic, raw, decoded, time, notes):
    stamp_ns, names, fields = decoded
    t = time.joint_seconds(raw.log_time, stamp_ns)
    if t.size > 1 and np.any(np.diff(t) < 0):
        order = np.argsort(t, kind='stable')
        t = t[order]
        fields = {k: (v[order] if v is not None else None) for k, v in fields.items()}
        notes.append(f'{cut(topic)}: samples reordered by time')
    per_field = {}
    for name in ('position', 'velocity', 'effort'):
        block = fields.get(name)
        per_field[name] = ({} if block is None else
                           {joint: block[:, i] for i, joint in enumerate(names)
                            if np.any(np.isfinite(block[:, i]))})
    return JointSeries(topic, t, list(names), per_field['position'], per_field['velocity'],
                       per_field['effort'])


def _diagnostics(times, messages):
    """Rejections (from 'rejected_commands' counters) and the last values per status."""
    rejections = []
    last_values = {}
    previous_total = 0
    previous_sources = {}
    for t, message in zip(times.tolist(), messages):
        for status in message.status:
            values = {kv.key: kv.value for kv in status.values}
            last_values[status.name] = dict(values, level=str(int.from_bytes(
                status.level, 'little') if isinstance(status.level, bytes) else
                int(status.level)), message=status.message)
            if 'rejected_commands' not in values:
                continue
            try:
                total = int(values['rejected_commands'])
            except ValueError:
                continue
            sources = {}
            for key, value in values.items():
                if key.startswith('rejected.'):
                    try:
                        sources[key[len('rejected.'):]] = int(value)
                    except ValueError:
                        pass
            if total > previous_total:
                fresh = {k: v - previous_sources.get(k, 0) for k, v in sources.items()
                         if v > previous_sources.get(k, 0)}
                rejections.append(Rejection(float(t), total - previous_total, total, fresh,
                                            values.get('last_rejection', '')))
            previous_total = total
            previous_sources = sources
    return rejections, last_values
