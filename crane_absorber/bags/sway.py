"""
One sway channel of a bag as arrays: what ``identify`` reads from a recording.

:func:`read_channel` reads one topic of any rosbag2 MCAP into a :class:`SwayChannel`: times
(s since the first sample), values, their units, and the hoist's cable length when the bag
records it beside the sway. The topic types and their fields (``--field``):

=================================  ==========================================  ===========
type                               fields (the first is the default)           units
=================================  ==========================================  ===========
``sensor_msgs/msg/JointState``     ``position``, ``velocity`` of ``--joint``   rad, rad/s
                                   (default ``payload_swing``)
``sensor_msgs/msg/Imu``            ``pitch``, ``roll`` (angles from the        rad, rad/s,
                                   orientation), ``angular_velocity.x|y|z``,   m/s^2
                                   ``linear_acceleration.x|y|z``
``geometry_msgs/msg/PointStamped``  ``x``, ``y``, ``z``                         m
``geometry_msgs/msg/Vector3Stamped``  ``x``, ``y``, ``z``                       rad
``std_msgs/msg/Float64``           ``data``                                    rad
=================================  ==========================================  ===========

The Imu's angles come from its orientation quaternion through the rotation matrix R (body to
world): ``pitch = atan2(R[0, 2], R[2, 2])`` is the tilt of the sensor's z axis towards +x,
the swing in the x-z plane (the sim's ``payload_swing`` plane); ``roll = atan2(-R[1, 2],
R[2, 2])`` its tilt towards -y (a rotation about x). A mounting offset is a constant and
drops out with the mean. Vector3Stamped and Float64 carry no unit: rad is assumed, and the
caller may say otherwise.

Time: a JointState topic is read by :func:`crane_absorber.bags.telemetry.load`, on its time
axis (the recording's simulated time when the bag gives it, else the log time); its hoist
joint (``hoist``: the cable length, m) comes with it. The other types take their header
stamps when every one is set and they increase (the sensor's own time; Float64 has none),
else the log time, said in ``notes``.
"""

from dataclasses import dataclass, field
import math
from typing import List, Optional

from crane_absorber.bags import telemetry
from crane_absorber.bags.reader import open_bag
from crane_absorber.errors import cut, MessageTypeError, shown, TopicError
import numpy as np

JOINT_STATE = 'sensor_msgs/msg/JointState'
IMU = 'sensor_msgs/msg/Imu'
POINT_STAMPED = 'geometry_msgs/msg/PointStamped'
VECTOR3_STAMPED = 'geometry_msgs/msg/Vector3Stamped'
FLOAT64 = 'std_msgs/msg/Float64'

_AXES = ('x', 'y', 'z')
FIELDS = {
    JOINT_STATE: {'position': 'rad', 'velocity': 'rad/s'},
    IMU: dict({'pitch': 'rad', 'roll': 'rad'},
              **{f'angular_velocity.{a}': 'rad/s' for a in _AXES},
              **{f'linear_acceleration.{a}': 'm/s^2' for a in _AXES}),
    POINT_STAMPED: dict.fromkeys(_AXES, 'm'),
    VECTOR3_STAMPED: dict.fromkeys(_AXES, 'rad'),
    FLOAT64: {'data': 'rad'},
}
"""The readable types, their fields (the first the default) and the units of each."""

PAYLOAD_JOINT = telemetry.PAYLOAD_JOINT
HOIST_JOINT = telemetry.HOIST_JOINT


@dataclass
class SwayChannel:
    """
    One channel of a bag: ``values`` (``units``) at ``time`` (s since the first sample).

    ``hoist``: ``(time, length)`` arrays of the cable length (m) on the same axis, or None.
    ``name`` says what was read (``/joint_states payload_swing position``).
    """

    time: np.ndarray
    values: np.ndarray
    name: str
    units: str
    topic: str
    type: str  # noqa: A003 (the message type, as in TopicInfo)
    field: str
    time_base: str
    hoist: Optional[tuple] = None
    notes: List[str] = field(default_factory=list)


def _listed(names, most=12):
    names = list(names)
    text = ', '.join(cut(n) for n in names[:most])
    return text + (f' and {len(names) - most} more' if len(names) > most else '')


def _pick_topic(topics, topic, path):
    """Return ``(topic, type)``: the given one, or the bag's JointState topic by default."""
    readable = sorted(f'{n} ({cut(i.type)})' for n, i in topics.items() if i.type in FIELDS)
    if topic is None:
        joint = sorted(n for n, i in topics.items() if i.type == JOINT_STATE)
        if not joint:
            raise TopicError(f'{path} holds no {JOINT_STATE} topic (the default sway source, '
                             f'joint {PAYLOAD_JOINT}); topics it can read: '
                             f'{_listed(readable) or "none"}: choose one with --topic')
        return None, JOINT_STATE
    if topic not in topics:
        raise TopicError(f'topic {shown(topic)} is not in {path}; topics it can read: '
                         f'{_listed(readable) or "none"}')
    kind = topics[topic].type
    if kind not in FIELDS:
        raise MessageTypeError(f'topic {shown(topic)} is {cut(kind)}: one of '
                               + ', '.join(FIELDS) + ' would do')
    return topic, kind


def _check_field(kind, name):
    fields = FIELDS[kind]
    if name is None:
        return next(iter(fields))
    if name not in fields:
        raise MessageTypeError(f'--field {shown(name)} for {kind}: one of '
                               + ', '.join(fields) + ' would do')
    return name


def read_channel(path, topic=None, joint=None, field=None, time_base='auto',
                 hoist_joint=HOIST_JOINT):
    """
    Read one sway channel of a bag.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file.
    topic : str, optional
        The topic (default: the bag's JointState topic, see
        :func:`crane_absorber.bags.telemetry.load`).
    joint : str, optional
        JointState only: the joint (default ``payload_swing``).
    field : str, optional
        The field (:data:`FIELDS`; default the type's first).
    time_base : str
        JointState only: the time axis (:func:`crane_absorber.bags.telemetry.load`).
    hoist_joint : str
        JointState only: the joint whose position is the cable length.

    Raises
    ------
    crane_absorber.errors.BagError
        A missing, damaged or unfinished bag; a topic that is not in it or of another type;
        a field or joint it does not have.

    """
    with open_bag(path, skip_damaged=True) as reader:
        topics = reader.topics
        topic, kind = _pick_topic(topics, topic, path)
        name = _check_field(kind, field)
        if kind != JOINT_STATE:
            if joint is not None:
                raise MessageTypeError(f'--joint {shown(joint)}: {cut(topic)} is {kind}, not '
                                       f'a JointState; --field picks its value (one of '
                                       + ', '.join(FIELDS[kind]) + ')')
            return _read_messages(reader, topic, kind, name, path)
    return _read_joint(path, topic, joint or PAYLOAD_JOINT, name, time_base, hoist_joint)


def _read_joint(path, topic, joint, name, time_base, hoist_joint):
    data = telemetry.load(path, joint_topic=topic, time_base=time_base)
    series = data.joints
    values = getattr(series, name).get(joint)
    if values is None:
        raise TopicError(f'joint {shown(joint)} has no {name} in {cut(series.topic)} of '
                         f'{path}; joints: {_listed(series.names) or "none"}')
    notes = [str(n) for n in data.notes]
    keep = np.isfinite(series.t)
    hoist = None
    length = series.position.get(hoist_joint)
    if length is not None and joint != hoist_joint:
        ok = keep & np.isfinite(length)
        hoist = (series.t[ok], length[ok])
    return SwayChannel(series.t[keep], values[keep], f'{series.topic} {joint} {name}',
                       FIELDS[JOINT_STATE][name], series.topic, JOINT_STATE, name,
                       data.time.description if data.time is not None else data.time_base,
                       hoist, notes)


def _value(kind, name, message):
    if kind == FLOAT64:
        return message.data
    if kind == POINT_STAMPED:
        return getattr(message.point, name)
    if kind == VECTOR3_STAMPED:
        return getattr(message.vector, name)
    if name in ('pitch', 'roll'):
        q = message.orientation
        x, y, z, w = q.x, q.y, q.z, q.w
        norm = x * x + y * y + z * z + w * w
        if not norm > 0:
            return math.nan
        s = 2.0 / norm
        r02, r12, r22 = s * (x * z + w * y), s * (y * z - w * x), 1.0 - s * (x * x + y * y)
        return math.atan2(r02, r22) if name == 'pitch' else math.atan2(-r12, r22)
    part, axis = name.split('.')
    return getattr(getattr(message, part), axis)


def _read_messages(reader, topic, kind, name, path):
    log, stamps, values = [], [], []
    for item in reader.messages(topics=[topic]):
        message = item.message
        log.append(item.log_time_ns)
        header = getattr(message, 'header', None)
        stamps.append(header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
                      if header is not None else 0)
        values.append(_value(kind, name, message))
    if not values:
        raise TopicError(f'topic {cut(topic)} in {path} holds no message')
    log, stamps = np.asarray(log, dtype=np.int64), np.asarray(stamps, dtype=np.int64)
    notes = []
    if kind != FLOAT64 and (stamps > 0).all() and (np.diff(stamps) > 0).all():
        ns, base = stamps, 'header stamps'
    else:
        ns, base = log, 'log time'
        if kind != FLOAT64:
            notes.append(f'{cut(topic)}: header stamps unset or not increasing; the log '
                         '(receive) time is used')
    time = (ns - ns[0]) / 1e9
    return SwayChannel(time, np.asarray(values, dtype=float), f'{topic} {name}',
                       FIELDS[kind][name], topic, kind, name, base, None, notes)
