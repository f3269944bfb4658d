"""
Republishing a bag with its original timing, and /clock: the engine of the ``replay`` tool.

:class:`Replay` publishes the recorded topics of an open
:class:`~crane_absorber.bags.reader.BagReader` on an rclpy node under their recorded names
and types, with QoS derived from the recorded offered profiles (:func:`replay_qos`), at the
spacing of the recorded log times divided by ``rate``; /clock carries the time of the
messages as they go out (and, during gaps, the bag time reached): the recording's simulated
time where it differs from the log time (:func:`time_base`), else the log time.  The pacing
stays on the log time: a run recorded at real_time_factor 5 replayed at rate 1 goes out as
fast as it was recorded, its /clock advancing 5 simulated seconds per second, as the
recorded nodes saw it.  rclpy and the message types are imported when a :class:`Replay` is
made.
"""

import threading
import time

from crane_absorber.bags import telemetry, timebase
from crane_absorber.bags.fast_reader import read_topics
from crane_absorber.bags.schema import message_class
from crane_absorber.errors import MessageTypeError, NoJointStateError

#: QoS of the /clock publisher: reliable (a best-effort subscriber, like rclpy's time source,
#: receives it too), keep last 10.
CLOCK_DEPTH = 10
#: Smallest history depth of a replayed topic: at a high --rate a reliable publisher keeps
#: this many messages for subscribers that fall behind (depth is not part of QoS matching).
MIN_DEPTH = 100


def replay_qos(profiles):
    """
    Return an rclpy QoSProfile for republishing a topic recorded with these offered profiles.

    Like ``ros2 bag play``: reliable only if every recorded publisher was, transient local
    only if every one was; keep last with the largest recorded depth, at least
    :data:`MIN_DEPTH`.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    profiles = [p for p in profiles or [] if isinstance(p, dict)]
    reliable = all(p.get('reliability') == 'reliable' for p in profiles)
    transient = bool(profiles) and all(p.get('durability') == 'transient_local'
                                       for p in profiles)
    depth = max([MIN_DEPTH] + [int(p.get('depth') or 0) for p in profiles
                               if isinstance(p.get('depth'), int)])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))


def time_base(reader, mode='auto'):
    """
    Return the :class:`~crane_absorber.bags.timebase.TimeBase` of an open bag.

    Chosen as :func:`crane_absorber.bags.telemetry.load` chooses it (``/clock``, the header
    stamps of the JointState topic, the node's ``simulation`` diagnostics); a bag without a
    JointState topic has only ``/clock``.

    Raises
    ------
    crane_absorber.errors.AnalysisError
        A bad ``mode``, or ``mode='sim'`` and no simulated time in the bag.

    """
    topics = reader.topics
    try:
        joint_topic, _ = telemetry._pick_joint_topic(topics, None, reader.path)
    except NoJointStateError:
        joint_topic = None
    diagnostics_topic = None
    if joint_topic is not None:
        diagnostics_topic = telemetry._node_topics(
            topics, telemetry._namespace_of(joint_topic))[2]
    clock_topic = telemetry._clock_topic(topics)
    wanted = [t for t in (joint_topic, diagnostics_topic, *clock_topic) if t]
    raw = read_topics(reader, wanted) if wanted else {}
    clock = stamps = reports = None
    if clock_topic:
        try:
            clock = (raw[clock_topic[0]].log_time, timebase.clock_values(raw[clock_topic[0]]))
        except ValueError:
            clock = None
    joint_log = None
    if joint_topic is not None:
        joint_log = raw[joint_topic].log_time
        try:
            stamps = timebase.header_stamps(raw[joint_topic])
        except ValueError:
            stamps = None
    if diagnostics_topic is not None:
        reports = timebase.simulation_reports(raw[diagnostics_topic])
    return timebase.choose(mode, reader.start_time_ns, reader.end_time_ns, clock=clock,
                           joint_log_ns=joint_log, joint_stamp_ns=stamps, reports=reports,
                           simulated=diagnostics_topic is not None,
                           joint_topic=joint_topic or 'the JointState topic')


def clock_time(reader, mode='auto'):
    """
    Return the time a /clock made for this bag carries (a ``TimeBase``).

    :func:`time_base`, except that with ``mode='auto'`` a simulated time known only from
    the diagnostics that runs with the log time (``differs`` False) gives way to the log
    time: it would differ from the log time by an offset only, and the replayed header
    stamps (the node's, without ``publish_clock``) are log times.
    """
    time = time_base(reader, mode)
    if mode == 'auto' and time.source == 'diagnostics' and not time.differs:
        return timebase.log_time(mode, reader.start_time_ns, reader.end_time_ns,
                                 'log time (the simulated time runs with it)')
    return time


class Replay:
    """
    Publishes one bag on a node; :meth:`run` blocks until done or ``stop`` is set.

    Parameters
    ----------
    node : rclpy.node.Node
    reader : crane_absorber.bags.reader.BagReader
    topics : list of str or None
        Topics to publish; None is all.
    rate : float
        Bag seconds per wall-clock second.
    loop : bool
    start_offset, duration : float
        Selection in bag time, s after the first message; duration None is to the end.
    clock : bool
        Publish /clock: the bag's own /clock topic if it has one (also when ``topics`` does
        not list it), else one in the recording's time (``time``). False: no /clock at all,
        unless ``topics`` lists the recorded one.
    clock_period : float
        Largest wall-clock gap, s, between two /clock messages while waiting.
    stop : threading.Event
    time : crane_absorber.bags.timebase.TimeBase or str
        The time a derived /clock carries: a :func:`clock_time` of this bag, or the mode to
        find it with (:data:`crane_absorber.bags.timebase.MODES`).

    """

    def __init__(self, node, reader, topics=None, rate=1.0, loop=False, start_offset=0.0,
                 duration=None, clock=True, clock_period=0.02, stop=None, time='auto'):
        from rosgraph_msgs.msg import Clock
        self.node = node
        self.reader = reader
        self.rate = float(rate)
        self.loop = loop
        self.stop = stop if stop is not None else threading.Event()
        self.clock_period = clock_period
        self._clock_cls = Clock
        recorded = reader.topics
        self.topics = list(recorded) if topics is None else list(topics)
        self.clock_kept = False
        if '/clock' in recorded:
            if clock and '/clock' not in self.topics:
                self.topics.append('/clock')    # a selection keeps the recorded time
                self.clock_kept = True
            elif not clock and topics is None:
                self.topics.remove('/clock')
        self.begin_ns = reader.start_time_ns + int(round(start_offset * 1e9))
        self.end_ns = (reader.end_time_ns if duration is None
                       else min(reader.end_time_ns, self.begin_ns + int(round(duration * 1e9))))
        self.publishers = {}
        self.skipped = {}
        for name in self.topics:
            info = recorded[name]
            try:
                cls = message_class(info.type)
            except MessageTypeError as exc:
                self.skipped[name] = str(exc)
                continue
            self.publishers[name] = node.create_publisher(
                cls, name, replay_qos(info.offered_qos_profiles))
        self.topics = [t for t in self.topics if t in self.publishers]
        self.clock_publisher = None
        self.time = None
        if clock and '/clock' not in recorded:
            self.time = time if isinstance(time, timebase.TimeBase) else \
                clock_time(reader, time)
            self.clock_publisher = node.create_publisher(Clock, '/clock', CLOCK_DEPTH)
        self.published = dict.fromkeys(self.topics, 0)
        self.clock_messages = 0
        self.passes = 0

    def wait_for_subscribers(self, timeout):
        """Wait until every publisher has a subscriber, at most ``timeout`` s; True if so."""
        deadline = time.monotonic() + timeout
        publishers = list(self.publishers.values())
        if self.clock_publisher is not None:
            publishers.append(self.clock_publisher)
        while not self.stop.is_set():
            if all(p.get_subscription_count() > 0 for p in publishers):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.02)
        return False

    def wait_for_acks(self, timeout):
        """
        Wait up to ``timeout`` s until every subscriber acknowledged what went out.

        Only reliable publishers are waited on (a best-effort one has nothing to
        acknowledge).  Without this, the last messages of a replay can still be in flight
        when the process ends and the node is destroyed.  Return the topics whose messages
        are not all acknowledged.
        """
        from rclpy.duration import Duration
        from rclpy.qos import ReliabilityPolicy
        deadline = time.monotonic() + timeout
        pending = []
        publishers = dict(self.publishers)
        if self.clock_publisher is not None:
            publishers['/clock'] = self.clock_publisher
        for name, publisher in publishers.items():
            if publisher.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
                continue
            left = max(0.0, deadline - time.monotonic())
            if not publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                pending.append(name)
        return pending

    def sleep(self, seconds):
        """Sleep ``seconds`` of wall-clock time, or until stopped; False if stopped."""
        deadline = time.monotonic() + seconds
        while not self.stop.is_set():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return True
            time.sleep(min(remaining, 0.05))
        return False

    def _publish_clock(self, ns):
        if self.clock_publisher is None:
            return
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(self.time.ns(ns), 1_000_000_000)
        self.clock_publisher.publish(msg)
        self.clock_messages += 1

    def _wait_until(self, wall_target, wall_start):
        """Sleep until ``wall_target``, ticking /clock; False if stopped meanwhile."""
        while True:
            if self.stop.is_set():
                return False
            remaining = wall_target - time.monotonic()
            if remaining <= 0:
                return True
            time.sleep(min(remaining, self.clock_period))
            if self.clock_publisher is not None and wall_target - time.monotonic() > 0:
                reached = self.begin_ns + (time.monotonic() - wall_start) * self.rate * 1e9
                self._publish_clock(min(int(reached), self.end_ns))

    def _one_pass(self):
        wall_start = time.monotonic()
        last_clock = None
        for message in self.reader.messages(topics=self.topics, raw=True):
            ns = message.log_time_ns
            if ns < self.begin_ns:
                continue
            if ns > self.end_ns:
                break
            target = wall_start + (ns - self.begin_ns) / 1e9 / self.rate
            if not self._wait_until(target, wall_start):
                return False
            if ns != last_clock:
                self._publish_clock(ns)
                last_clock = ns
            self.publishers[message.topic].publish(message.message)
            self.published[message.topic] += 1
        return True

    def run(self):
        """Replay (every pass with --loop); return the number of messages published."""
        while not self.stop.is_set():
            completed = self._one_pass()
            if completed:
                self.passes += 1
            if not (completed and self.loop) or not self.topics:
                break
        return sum(self.published.values())
