"""
Replay a recorded run: republish a bag's topics with their original timing, and /clock.

Every recorded topic (or those given with --topics) is published under its recorded name and
type, with the QoS it was recorded with, at the spacing of the recorded log times divided by
--rate. /clock carries the time of the messages as they go out (and, during gaps, the bag
time reached), so nodes started with use_sim_time:=true and Foxglove follow the replayed
time: the recording's simulated time where it differs from the log time (a run at
real_time_factor 5 without /clock: from the JointState header stamps or the simulation
diagnostics, as analyze finds it), else the log time; --time-base log keeps the log time.
The pacing stays on the log time divided by --rate. A bag that recorded /clock itself is
replayed as it is, without a second /clock: the replay keeps /clock by default, also with a
--topics selection that does not list it; --no-clock drops it (the recorded /clock too,
unless --topics lists it).

Usage::

    replay sample                            # the sample bag installed with the package
    replay bags/sample --rate 2 --loop       # twice as fast, over and over (Ctrl-C stops)
    replay bags/sample --topics /joint_states /markers --start-offset 5 --duration 10
    replay bags/sample --ros-args -r /joint_states:=/replayed/joint_states

With --loop, /clock jumps back to the start of the selection at every pass, as the recorded
stamps do. SIGINT and SIGTERM stop the replay between two messages and exit with status 0.
"""

import signal
import sys
import threading
import time

from crane_absorber import bags
from crane_absorber import errors
from crane_absorber.bags.player import clock_time, Replay
from crane_absorber.errors import check_non_negative, check_positive
from crane_absorber.tools import _args, _exits, _share
from crane_absorber.tools._share import BAG_HELP

NODE_NAME = 'crane_absorber_replay'
#: Default --wait-for-acks: seconds the replay waits at the end for subscribers to
#: acknowledge the last messages of reliable topics (as ``ros2 bag play
#: --wait-for-all-acked`` does).
ACK_TIMEOUT = 3.0


RATE_NOTE = 'bag seconds per wall-clock second'
"""What --rate counts, after its range in a refusal."""

_NUMBER_OPTIONS = {
    'rate': (check_positive, RATE_NOTE),
    'start_offset': (check_non_negative, 's'),
    'duration': (check_non_negative, 's'),
    'delay': (check_non_negative, 's'),
    'wait_for_subscribers': (check_non_negative, 's'),
    'wait_for_acks': (check_non_negative, 's'),
}
"""The numeric options: the validator of each and its unit (one refusal for each range)."""


def _option_type(key):
    check, note = _NUMBER_OPTIONS[key]
    return _args.number(check, note=note)


def _clock_note(player, clock):
    if player.clock_publisher is not None:
        time = player.time
        if time.base == 'log':
            return f', /clock from the log times ({time.description})'
        return f", /clock in the recording's time ({time.summary()})"
    if player.clock_kept:
        return ', /clock as recorded (kept with the --topics selection; --no-clock drops it)'
    if '/clock' in player.topics:
        return ', /clock as recorded'
    return ', no /clock'


def command(path, topics=None, rate=1.0, loop=False, start_offset=0.0, duration=None,
            clock=True, delay=0.0, wait_for_subscribers=0.0, wait_for_acks=ACK_TIMEOUT,
            ros_args=None, stop=None, out=None, err=None, time_base='auto'):
    """Check the inputs, replay the bag, print a summary; return 0, or 1 after ``ERROR:``."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err

    def fail(message):
        print(_exits.one_line(f'ERROR: {message}'), file=err)
        return 1

    problem = _option_problem(rate=rate, start_offset=start_offset, duration=duration,
                              delay=delay, wait_for_subscribers=wait_for_subscribers,
                              wait_for_acks=wait_for_acks)
    if problem:
        return fail(problem)
    try:
        path = _share.find_bag(path)
    except bags.BagError as exc:
        return fail(str(exc))
    try:
        reader = bags.open_bag(path)
    except bags.BagError as exc:
        return fail(bags.error_message(exc, path, 'replay'))
    with reader:
        for warning in reader.warnings:  # still being recorded, metadata.yaml not matching
            print(f'WARNING: {warning}', file=err)
        problem = _selection_problem(reader, path, topics, start_offset)
        if problem:
            return fail(problem)
        time = None
        if clock and '/clock' not in reader.topics:
            try:
                time = clock_time(reader, time_base)
            except errors.AnalysisError as exc:
                return fail(str(exc))
            except bags.BagError as exc:
                return fail(bags.error_message(exc, path, 'replay'))
            for note in time.notes:
                print(f'note: {note}', file=err)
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
                            stop=stop, time=time or time_base)
            for name, reason in player.skipped.items():
                print(f'warning: {name} is not replayed: {reason}', file=err)
            if not player.topics:
                return fail('none of the selected topics has an installed message type')
            return _play(player, path, start_offset, clock, delay, wait_for_subscribers,
                         wait_for_acks, fail, out, err)
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown(context=context)


def _option_problem(**options):
    """Return why a numeric option cannot be used (rate > 0, the others >= 0), or None."""
    for key, value in options.items():
        check, note = _NUMBER_OPTIONS[key]
        text = _args.problem('--' + key.replace('_', '-'), value, check, note=note)
        if text:
            return text
    return None


def _selection_problem(reader, path, topics, start_offset):
    """Return why the topics or the start offset do not select anything, or None."""
    recorded = reader.topics
    if topics:
        unknown = [t for t in topics if t not in recorded]
        if unknown:
            return f'topics {unknown} are not in {path}; recorded: {sorted(recorded)}'
    span = (reader.end_time_ns - reader.start_time_ns) / 1e9
    if reader.message_count == 0:
        return f'{path} holds no message'
    if start_offset > span:
        return (f'start offset {start_offset} s is beyond the end of {path} '
                f'({span:.3f} s long)')
    return None


def _play(player, path, start_offset, clock, delay, wait_for_subscribers, wait_for_acks,
          fail, out, err):
    """Run the replay and print what it published; return the exit status."""
    print(f'replaying {path}: {len(player.topics)} topics, '
          f'{(player.end_ns - player.begin_ns) / 1e9:.3f} s of bag time from '
          f'{start_offset:g} s at rate {player.rate:g}'
          f'{", looping" if player.loop else ""}'
          f'{_clock_note(player, clock)}', file=out)
    if wait_for_subscribers > 0 and not player.wait_for_subscribers(wait_for_subscribers):
        if not player.stop.is_set():
            print(f'warning: not every topic has a subscriber after '
                  f'{wait_for_subscribers:g} s; replaying anyway', file=err)
    if delay > 0:
        player.sleep(delay)
    wall = time.monotonic()
    try:
        total = player.run()
    except bags.BagError as exc:
        return fail(f'replay stopped: {exc}')
    wall = time.monotonic() - wall
    if wait_for_acks > 0 and not player.stop.is_set():
        pending = player.wait_for_acks(wait_for_acks)
        if pending:
            print(f'warning: a subscriber did not acknowledge every message on {pending} '
                  f'within {wait_for_acks:g} s of the end; it may have missed some',
                  file=err)
    state = 'stopped' if player.stop.is_set() else 'done'
    print(f'{state}: published {total} messages and {player.clock_messages} /clock '
          f'in {wall:.3f} s wall time, {player.passes} complete pass(es)', file=out)
    for name in player.topics:
        print(f'  {name}: {player.published[name]}', file=out)
    return 0


@_exits.guarded
def main(argv=None):
    """Entry point of ``replay``."""
    from rclpy.utilities import remove_ros_args
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = _args.parser('replay', __doc__,
                          epilog='ROS arguments (remapping, namespace) follow --ros-args.')
    parser.add_argument('bag', help=BAG_HELP)
    parser.add_argument('--rate', type=_option_type('rate'), default=1.0,
                        help='playback speed: bag seconds per wall-clock second (default 1)')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='replay only these recorded topics (default: all)')
    parser.add_argument('--start-offset', type=_option_type('start_offset'), default=0.0,
                        metavar='S', help='start S seconds after the first message')
    parser.add_argument('--duration', type=_option_type('duration'), metavar='S',
                        help='replay S seconds of bag time (default: to the end)')
    parser.add_argument('--no-clock', dest='clock', action='store_false',
                        help='publish no /clock: by default the replay keeps /clock (the '
                        "bag's own, also when --topics does not list it, else one from the "
                        'log times); with --no-clock a recorded /clock goes out only if '
                        '--topics lists it')
    parser.add_argument('--time-base', choices=('auto', 'sim', 'log', 'header'),
                        default='auto',
                        help='time of a /clock made for a bag without one: auto (default) the '
                             'simulated time when the bag gives it (JointState header stamps '
                             'that are not the log times, else the simulation diagnostics), '
                             'else the log time; sim: the simulated time or an error; log: the '
                             'log time; header: the JointState header stamps. The pacing is '
                             'the log time / --rate in every case')
    parser.add_argument('--delay', type=_option_type('delay'), default=0.0, metavar='S',
                        help='wait S wall-clock seconds before the first message')
    parser.add_argument('--wait-for-subscribers', type=_option_type('wait_for_subscribers'),
                        default=0.0,
                        metavar='S', help='wait up to S seconds until every replayed topic '
                                          'has a subscriber')
    parser.add_argument('--wait-for-acks', type=_option_type('wait_for_acks'),
                        default=ACK_TIMEOUT,
                        metavar='S', help='at the end, wait up to S seconds until every '
                        'subscriber of a reliable topic acknowledged every message, so the '
                        f'tail is not lost when the replay exits (default {ACK_TIMEOUT:g}; '
                        '0: do not wait)')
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
                       wait_for_acks=args.wait_for_acks, ros_args=['replay'] + argv, stop=stop,
                       time_base=args.time_base)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


if __name__ == '__main__':
    sys.exit(main())
