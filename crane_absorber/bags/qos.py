"""
QoS profiles as rosbag2 version 9 writes them (``offered_qos_profiles``).

A profile is a dict of the policy names (``keep_last``, ``reliable`` ...), the depth and
the durations as ``{'sec', 'nsec'}``; rmw's 'unspecified' duration 0 is written as infinite,
as DDS offers it. A value outside what rosbag2 writes raises
:class:`~crane_absorber.errors.BagOptionError` (a ``ValueError``).
"""

from crane_absorber.errors import BagOptionError

#: rmw's RMW_DURATION_INFINITE, as rosbag2 writes it.
_INFINITE_NS = 0x7FFFFFFFFFFFFFFF
_HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
_RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
_DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
_LIVELINESS = ('system_default', 'automatic', None, 'manual_by_topic', 'unknown',
               'best_available')

#: rclpy's default publisher profile (depth 10), as a rosbag2 offered profile.
DEFAULT_QOS = {
    'history': 'keep_last', 'depth': 10, 'reliability': 'reliable', 'durability': 'volatile',
    'deadline': {'sec': 9223372036, 'nsec': 854775807},
    'lifespan': {'sec': 9223372036, 'nsec': 854775807},
    'liveliness': 'automatic',
    'liveliness_lease_duration': {'sec': 9223372036, 'nsec': 854775807},
    'avoid_ros_namespace_conventions': False,
}


def _policy_name(value, names, policy):
    if isinstance(value, str):
        if value.lower() in names:
            return value.lower()
    else:
        number = getattr(value, 'value', value)
        if isinstance(number, int) and 0 <= number < len(names) and names[number]:
            return names[number]
    allowed = [n for n in names if n]
    raise BagOptionError(f'QoS {policy}', value, f'one of {allowed}')


def _duration_dict(value, policy):
    """``{'sec', 'nsec'}``; 0 (rmw's 'unspecified') is written as infinite, as DDS offers."""
    if isinstance(value, dict):
        try:
            nanoseconds = int(value['sec']) * 1_000_000_000 + int(value['nsec'])
        except (KeyError, TypeError, ValueError):
            raise BagOptionError(f'QoS {policy}', value,
                                 "a duration {'sec': integer, 'nsec': integer}") from None
    else:
        nanoseconds = getattr(value, 'nanoseconds', value)
        if not isinstance(nanoseconds, int):
            raise BagOptionError(f'QoS {policy}', value, 'a duration (integer ns or a Duration)')
    if nanoseconds < 0:
        raise BagOptionError(f'QoS {policy}', value, 'a duration >= 0')
    if nanoseconds == 0 or nanoseconds >= _INFINITE_NS:
        nanoseconds = _INFINITE_NS
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def qos_profile_dict(profile=None):
    """
    Return an offered QoS profile as the dict rosbag2 version 9 writes.

    Parameters
    ----------
    profile : rclpy.qos.QoSProfile or dict or None
        A publisher's profile (``publisher.qos_profile`` or
        ``TopicEndpointInfo.qos_profile``), or a dict with the keys of :data:`DEFAULT_QOS`
        (missing keys take its values), or None for :data:`DEFAULT_QOS`.

    """
    if profile is None:
        return {k: (dict(v) if isinstance(v, dict) else v) for k, v in DEFAULT_QOS.items()}
    if isinstance(profile, dict):
        unknown = set(profile) - set(DEFAULT_QOS)
        if unknown:
            raise BagOptionError('QoS profile keys', sorted(unknown),
                                 f'keys among {list(DEFAULT_QOS)}')
        merged = dict(DEFAULT_QOS, **profile)

        def get(key):
            return merged[key]
    else:
        def get(key):
            return getattr(profile, key)
    depth = int(get('depth'))
    if depth < 0:
        raise BagOptionError('QoS depth', depth, 'an integer >= 0')
    return {
        'history': _policy_name(get('history'), _HISTORY, 'history'),
        'depth': depth,
        'reliability': _policy_name(get('reliability'), _RELIABILITY, 'reliability'),
        'durability': _policy_name(get('durability'), _DURABILITY, 'durability'),
        'deadline': _duration_dict(get('deadline'), 'deadline'),
        'lifespan': _duration_dict(get('lifespan'), 'lifespan'),
        'liveliness': _policy_name(get('liveliness'), _LIVELINESS, 'liveliness'),
        'liveliness_lease_duration': _duration_dict(
            get('liveliness_lease_duration'), 'liveliness_lease_duration'),
        'avoid_ros_namespace_conventions': bool(get('avoid_ros_namespace_conventions')),
    }
