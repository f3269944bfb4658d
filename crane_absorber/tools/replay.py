"""
Replay a recorded run: republish a bag's topics with their original timing, and /clock.

Every recorded topic (or those given with --topics) is published under its recorded name and
type, with the QoS it was recorded with, at the spacing of the recorded log times divided by
--rate. /clock carries the log time of the messages as they go out (and, during gaps, the
bag time reached), so nodes started with use_sim_time:=true and Foxglove follow the replayed
time. A bag that recorded /clock itself is replayed as it is, without a second /clock.

Usage::

    replay bags/sample                       # once, real time
    replay bags/sample --rate 2 --loop       # twice as fast, over and over (Ctrl-C stops)
    replay bags/sample --topics /joint_states /markers --start-offset 5 --duration 10
    replay bags/sample --ros-args -r /joint_states:=/replayed/joint_states

With --loop, /clock jumps back to the start of the selection at every pass, as the recorded
stamps do. SIGINT and SIGTERM stop the replay between two messages and exit with status 0.
"""

import argparse
import math
import signal
import sys
import threading
import time

from crane_absorber.bags import rosbag2 as bag

#: QoS of the /clock publisher: reliable (a best-effort subscriber, like rclpy's time source,
#: receives it too), keep last 10.
CLOCK_DEPTH = 10
#: Smallest history depth of a replayed topic: at a high --rate a reliable publisher keeps
#: this many messages for subscribers that fall behind (depth is not part of QoS matching).
MIN_DEPTH = 100
NODE_NAME = 'crane_absorber_replay'


def _non_negative_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f'{text!r} must be a finite number >= 0')
    return value


def _positive_float(text):
    value = _non_negative_float(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f'{text!r} must be > 0')
    return value


def replay_qos(profiles):
    """
    An rclpy QoSProfile for republishing a topic recorded with these offered profiles.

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


class Replay:
    """
    Publishes one bag on a node; :meth:`run` blocks until done or ``stop`` is set.

    Parameters
    ----------
    node : rclpy.node.Node
    reader : crane_absorber.bags.rosbag2.BagReader
    topics : list of str or None
        Topics to publish; None is all.
    rate : float
        Bag seconds per wall-clock second.
    loop : bool
    start_offset, duration : float
        Selection in bag time, s after the first message; duration None is to the end.
    clock : bool
        Publish /clock (unless the bag has its own /clock topic).
    clock_period : float
        Largest wall-clock gap, s, between two /clock messages while waiting.
    stop : threading.Event

    """

    def __init__(self, node, reader, topics=None, rate=1.0, loop=False, start_offset=0.0,
                 duration=None, clock=True, clock_period=0.02, stop=None):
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
        self.begin_ns = reader.start_time_ns + int(round(start_offset * 1e9))
        self.end_ns = (reader.end_time_ns if duration is None
                       else min(reader.end_time_ns, self.begin_ns + int(round(duration * 1e9))))
        self.publishers = {}
        self.skipped = {}
        for name in self.topics:
            info = recorded[name]
            try:
                cls = bag.message_class(info.type)
            except bag.MessageTypeError as exc:
                self.skipped[name] = str(exc)
                continue
            self.publishers[name] = node.create_publisher(
                cls, name, replay_qos(info.offered_qos_profiles))
        self.topics = [t for t in self.topics if t in self.publishers]
        self.clock_publisher = None
        if clock and '/clock' not in recorded:
            self.clock_publisher = node.create_publisher(Clock, '/clock', CLOCK_DEPTH)
        self.published = {name: 0 for name in self.topics}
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
        msg.clock.sec, msg.clock.nanosec = divmod(int(ns), 1_000_000_000)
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


def _clock_note(player, clock):
    if player.clock_publisher is not None:
        return ', /clock from the log times'
    if clock and '/clock' in player.topics:
        return ', /clock as recorded'
    return ', no /clock'


def command(path, topics=None, rate=1.0, loop=False, start_offset=0.0, duration=None,
            clock=True, delay=0.0, wait_for_subscribers=0.0, ros_args=None, stop=None,
            out=None, err=None):
    """Check the inputs, replay the bag, print a summary; return 0, or 1 after ``ERROR:``."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err

    def fail(message):
        print(f'ERROR: {message}', file=err)
        return 1

    for name, value, low in (('rate', rate, 0.0), ('start offset', start_offset, None),
                             ('duration', duration, None), ('delay', delay, None),
                             ('wait for subscribers', wait_for_subscribers, None)):
        if value is None:
            continue
        if not math.isfinite(value) or value < 0 or (low is not None and value <= low):
            bound = '> 0' if low is not None else '>= 0'
            return fail(f'{name} must be a finite number {bound}, got {value!r}')
    try:
        reader = bag.open_bag(path)
    except (bag.UnfinishedBagError, bag.MissingMetadataError) as exc:
        return fail(f'{exc} (e.g. `salvage {path}`, then replay again)')
    except bag.BagError as exc:
        return fail(str(exc))
    with reader:
        recorded = reader.topics
        if topics:
            unknown = [t for t in topics if t not in recorded]
            if unknown:
                return fail(f'topics {unknown} are not in {path}; recorded: {sorted(recorded)}')
        span = (reader.end_time_ns - reader.start_time_ns) / 1e9
        if reader.message_count == 0:
            return fail(f'{path} holds no message')
        if start_offset > span:
            return fail(f'start offset {start_offset} s is beyond the end of {path} '
                        f'({span:.3f} s long)')
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        context = rclpy.Context()
        rclpy.init(args=ros_args, context=context,
                   signal_handler_options=SignalHandlerOptions.NO)
        node = None
        try:
            node = rclpy.create_node(NODE_NAME, context=context)
            player = Replay(node, reader, topics=topics or None, rate=rate, loop=loop,
                            start_offset=start_offset, duration=duration, clock=clock,
                            stop=stop)
            for name, reason in player.skipped.items():
                print(f'warning: {name} is not replayed: {reason}', file=err)
            if not player.topics:
                return fail('none of the selected topics has an installed message type')
            print(f'replaying {path}: {len(player.topics)} topics, '
                  f'{(player.end_ns - player.begin_ns) / 1e9:.3f} s of bag time from '
                  f'{start_offset:g} s at rate {rate:g}'
                  f'{", looping" if loop else ""}'
                  f'{_clock_note(player, clock)}', file=out)
            if wait_for_subscribers > 0 and not player.wait_for_subscribers(
                    wait_for_subscribers):
                if not player.stop.is_set():
                    print(f'warning: not every topic has a subscriber after '
                          f'{wait_for_subscribers:g} s; replaying anyway', file=err)
            if delay > 0:
                player.sleep(delay)
            wall = time.monotonic()
            try:
                total = player.run()
            except bag.BagError as exc:
                return fail(f'replay stopped: {exc}')
            wall = time.monotonic() - wall
            state = 'stopped' if player.stop.is_set() else 'done'
            print(f'{state}: published {total} messages and {player.clock_messages} /clock '
                  f'in {wall:.3f} s wall time, {player.passes} complete pass(es)', file=out)
            for name in player.topics:
                print(f'  {name}: {player.published[name]}', file=out)
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown(context=context)
    return 0


def main(argv=None):
    """Entry point of ``replay``."""
    from rclpy.utilities import remove_ros_args
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog='replay', description=__doc__.strip().split('\n\n')[0],
        epilog='ROS arguments (remapping, namespace) follow --ros-args.',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--rate', type=_positive_float, default=1.0,
                        help='playback speed: bag seconds per wall-clock second (default 1)')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='replay only these recorded topics (default: all)')
    parser.add_argument('--start-offset', type=_non_negative_float, default=0.0,
                        metavar='S', help='start S seconds after the first message')
    parser.add_argument('--duration', type=_non_negative_float, metavar='S',
                        help='replay S seconds of bag time (default: to the end)')
    parser.add_argument('--no-clock', dest='clock', action='store_false',
                        help='do not publish /clock')
    parser.add_argument('--delay', type=_non_negative_float, default=0.0, metavar='S',
                        help='wait S wall-clock seconds before the first message')
    parser.add_argument('--wait-for-subscribers', type=_non_negative_float, default=0.0,
                        metavar='S', help='wait up to S seconds until every replayed topic '
                                          'has a subscriber')
    args = parser.parse_args(remove_ros_args(['replay'] + argv)[1:])
    stop = threading.Event()

    def request_stop(signum, frame):
        stop.set()

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return command(args.bag, topics=args.topics, rate=args.rate, loop=args.loop,
                       start_offset=args.start_offset, duration=args.duration,
                       clock=args.clock, delay=args.delay,
                       wait_for_subscribers=args.wait_for_subscribers,
                       ros_args=['replay'] + argv, stop=stop)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


if __name__ == '__main__':
    sys.exit(main())
