"""
Drive a running simulator from a shell: one command, the node's answer, an exit status.

Usage::

    crane hoist 30                        # hoist.target_length = 30 m
    crane mode optimal                    # tuning.mode
    crane set absorber.damping 250        # any parameter (typed as the node declares it)
    crane get absorber.damping [NAME ...]
    crane record on [DIR]                 # or: crane record off
    crane lock on                         # the absorber rigid to the payload; off frees it
    crane travel 0.5 [0.0] [--for 10]     # trolley (x) and bridge (y) speeds, m/s
    crane gust [FX [FY]] [--duration 2]   # an external force on the payload, N, then calm
    crane reset
    crane status [--all]                  # the next diagnostics message of the node

It talks to the node over DDS as the ros2 CLI does (the parameter services, the node's
topics and services), so it needs no ``ros2`` command: ``ROS_DOMAIN_ID`` selects the domain,
``--namespace`` and ``--node`` the simulator. Parameters are set through the node's
``set_parameters`` service, so a value goes through the same checks as ``ros2 param set``.

Exit status: 0 when the node accepted (or, for ``travel`` and ``gust``, took the message),
1 when it refused (its reason printed) or when no node answered within ``--timeout``, 2 for a
usage error.
"""

import difflib
import math
import os
import re
import sys
import time

from crane_absorber.errors import check_positive, ConfigError, cut, InputError
from crane_absorber.errors import MissingDependencyError, shown
from crane_absorber.tools import _args, _exits

DEFAULT_NODE = 'crane_absorber'
DEFAULT_TIMEOUT = 5.0
"""Seconds to wait for the node (its services, its subscriptions, a diagnostics message)."""

GUST_WEIGHT_FRACTION = 0.02
"""The default gust: this fraction of the payload's weight (payload.mass g), along x."""

GUST_DURATION = 2.0
GRAVITY = 9.81
RESEND_PERIOD = 0.1
"""Longest period of a repeated velocity command (``travel --for``, teleop), s of wall clock."""

SHORTEST_RESEND = 0.005

REPEATS = 3
"""A zero command (the end of a gust, of ``travel --for``) is sent this many times."""

SWITCHES = {'on': True, 'true': True, '1': True, 'yes': True,
            'off': False, 'false': False, '0': False, 'no': False}

_NAME = re.compile(r'[A-Za-z_][A-Za-z0-9_]*$')


def namespace_of(text):
    """Return ``text`` as an absolute namespace without a trailing slash ('' for the root)."""
    parts = [part for part in str(text).strip().split('/') if part]
    bad = [part for part in parts if not _NAME.match(part)]
    if bad:
        raise InputError(f'--namespace {shown(text)} is not allowed: expected names of '
                         'letters, digits and underscores separated by /, e.g. /crane1')
    return ''.join('/' + part for part in parts)


def node_name_of(text):
    """Return a valid node name or raise :class:`InputError`."""
    if not _NAME.match(str(text)):
        raise InputError(f'--node {shown(text)} is not allowed: expected a node name of '
                         f'letters, digits and underscores, e.g. {DEFAULT_NODE}')
    return str(text)


def number(text, what):
    """Return ``text`` as a finite float or raise :class:`InputError` naming ``what``."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = None
    if value is None or not math.isfinite(value):
        raise InputError(f'{what} {shown(text)} is not allowed: expected a finite number')
    return value


def switch(text, what):
    """Return ``text`` (on/off, true/false, yes/no, 1/0) as a bool."""
    try:
        return SWITCHES[str(text).strip().lower()]
    except KeyError:
        raise InputError(f'{what} {shown(text)} is not allowed: expected on or off') from None


def typed(text, type_name, name):
    """
    Return the command-line text ``text`` as a value of the parameter's declared type.

    ``type_name``: 'bool', 'integer', 'double' or 'string' (a double takes ``30`` as 30.0,
    where ``ros2 param set`` would send an INTEGER that the node refuses).
    """
    if type_name == 'double':
        try:
            return float(text)
        except ValueError:
            raise InputError(f'{name} = {shown(text)} is not allowed: {name} is a DOUBLE '
                             '(a number, e.g. 5.0)') from None
    if type_name == 'integer':
        try:
            return int(text)
        except ValueError:
            raise InputError(f'{name} = {shown(text)} is not allowed: {name} is an INTEGER '
                             '(e.g. 5)') from None
    if type_name == 'bool':
        return switch(text, name)
    return text


def resend_period(command_timeout, real_time_factor):
    """
    Return the wall-clock period of a repeated velocity command, s (None: no need to repeat).

    Three commands in every ``travel.command_timeout`` (simulated s, ``real_time_factor``
    simulated s a wall-clock second), at most one every :data:`RESEND_PERIOD` s and at least
    every :data:`SHORTEST_RESEND` s.
    """
    if not command_timeout:
        return None
    period = command_timeout / (real_time_factor or 1.0) / 3.0
    return max(SHORTEST_RESEND, min(RESEND_PERIOD, period))


def shown_value(value):
    """Return a parameter value for printing: strings plain, floats as Python writes them."""
    return value if isinstance(value, str) else repr(value)


class Link:
    """
    The tool's own ROS node, talking to one simulator node over DDS.

    Parameters
    ----------
    namespace, node : str
        The simulator's namespace ('' for the root) and node name.
    timeout : float
        Seconds any wait for the node lasts before :class:`ConfigError` says nobody answered.

    """

    def __init__(self, namespace='', node=DEFAULT_NODE, timeout=DEFAULT_TIMEOUT):
        """Start a ROS context and a node of the tool (rclpy's signal handlers left out)."""
        try:
            import rclpy
            from rclpy.executors import SingleThreadedExecutor
            from rclpy.signals import SignalHandlerOptions
        except ImportError as exc:
            raise MissingDependencyError(f'rclpy is not importable ({exc}): install the ROS 2 '
                                         'Python packages (bash .ci/setup does in .venv) or '
                                         'source a ROS 2 install') from None
        self._rclpy = rclpy
        self.namespace = namespace
        self.node_name = node
        self.fqn = f'{namespace}/{node}'
        self.timeout = float(timeout)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'crane_cli_{os.getpid()}', context=self.context,
                                      start_parameter_services=False,
                                      enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients = {}
        self._publishers = {}

    @property
    def domain(self):
        """Return the ROS domain ID of the link."""
        return self.context.get_domain_id()

    def close(self):
        """Destroy the node and shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        """Return the link."""
        return self

    def __exit__(self, *exc):
        """Close the link."""
        self.close()

    def name(self, relative):
        """Return the absolute name of the simulator's topic or service ``relative``."""
        return f'{self.namespace}/{relative}'

    def unreachable(self, what):
        """Return the :class:`ConfigError` of a node that did not answer ``what`` in time."""
        return ConfigError(
            f'no simulator node {self.fqn} answered ({what}) on ROS domain {self.domain} '
            f'within {self.timeout:g} s: start one with `sim`, or name it with --namespace, '
            '--node and ROS_DOMAIN_ID (a longer --timeout waits longer)')

    def spin(self, seconds=0.0):
        """Let DDS work for up to ``seconds`` (callbacks of the tool's node run)."""
        self.executor.spin_once(timeout_sec=seconds)

    # -- services ----------------------------------------------------------------------------

    def call(self, srv_type, relative, request, *, node_service=False):
        """
        Call the simulator's service ``relative`` (of its node when ``node_service``).

        Returns the response; raises :class:`ConfigError` when the service is not there or
        does not answer within the timeout.
        """
        name = f'{self.fqn}/{relative}' if node_service else self.name(relative)
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=self.timeout):
            raise self.unreachable(f'service {name}')
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=self.timeout)
        if not future.done():
            client.remove_pending_request(future)
            raise self.unreachable(f'a call of {name}')
        return future.result()

    def wait_for_node(self):
        """Raise :class:`ConfigError` unless the node's parameter services are there."""
        from rcl_interfaces.srv import GetParameters
        name = f'{self.fqn}/get_parameters'
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(GetParameters, name)
        if not client.wait_for_service(timeout_sec=self.timeout):
            raise self.unreachable(f'service {name}')

    def get(self, names):
        """Return ``{name: (type_name, value)}``; an undeclared name gets ``(None, None)``."""
        from rcl_interfaces.msg import ParameterType
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        kinds = {ParameterType.PARAMETER_BOOL: 'bool',
                 ParameterType.PARAMETER_INTEGER: 'integer',
                 ParameterType.PARAMETER_DOUBLE: 'double',
                 ParameterType.PARAMETER_STRING: 'string'}
        names = list(names)
        values = self.call(GetParameters, 'get_parameters', GetParameters.Request(names=names),
                           node_service=True).values
        if len(values) != len(names):     # rclpy answers nothing when one name is undeclared
            values = [next(iter(self.call(GetParameters, 'get_parameters',
                                          GetParameters.Request(names=[name]),
                                          node_service=True).values), None)
                      for name in names]
        found = {}
        for name, value in zip(names, values):
            if value is None or value.type == ParameterType.PARAMETER_NOT_SET:
                found[name] = (None, None)
                continue
            found[name] = (kinds.get(value.type, 'array'), parameter_value_to_python(value))
        return found

    def value(self, name, default=None):
        """Return the value of parameter ``name`` (``default`` when it is not declared)."""
        kind, value = self.get([name])[name]
        return default if kind is None else value

    def set_value(self, name, value):
        """Set parameter ``name`` through ``set_parameters``; return ``(accepted, reason)``."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        request = SetParameters.Request(parameters=[Parameter(name, value=value)
                                                    .to_parameter_msg()])
        result = self.call(SetParameters, 'set_parameters', request,
                           node_service=True).results[0]
        return bool(result.successful), result.reason

    def names(self):
        """Return the names of the node's parameters."""
        from rcl_interfaces.srv import ListParameters
        response = self.call(ListParameters, 'list_parameters', ListParameters.Request(),
                             node_service=True)
        return list(response.result.names)

    def switch_service(self, relative, on):
        """Call the std_srvs/SetBool service ``relative``; return ``(success, message)``."""
        from std_srvs.srv import SetBool
        response = self.call(SetBool, relative, SetBool.Request(data=bool(on)))
        return bool(response.success), response.message

    def trigger(self, relative):
        """Call the std_srvs/Trigger service ``relative``; return ``(success, message)``."""
        from std_srvs.srv import Trigger
        response = self.call(Trigger, relative, Trigger.Request())
        return bool(response.success), response.message

    # -- topics ------------------------------------------------------------------------------

    def publisher(self, msg_type, relative):
        """Return a reliable publisher on ``relative``, once the simulator subscribes to it."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        publisher = self._publishers.get(relative)
        if publisher is None:
            qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            publisher = self.node.create_publisher(msg_type, self.name(relative), qos)
            self._publishers[relative] = publisher
            deadline = time.monotonic() + self.timeout
            while publisher.get_subscription_count() == 0:
                if time.monotonic() > deadline:
                    raise self.unreachable(f'no subscriber of {self.name(relative)}')
                self.spin(0.02)
        return publisher

    def publish(self, msg_type, relative, msg):
        """Publish ``msg`` on ``relative`` (waiting for the simulator's subscription)."""
        self.publisher(msg_type, relative).publish(msg)

    def flush(self):
        """Wait (up to the timeout) until every reliable subscriber has every message."""
        from rclpy.duration import Duration
        for publisher in self._publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=self.timeout))

    def travel(self, vx, vy):
        """Send one velocity command to the trolley (x) and the bridge (y), m/s."""
        from geometry_msgs.msg import Twist
        msg = Twist()
        msg.linear.x, msg.linear.y = float(vx), float(vy)
        self.publish(Twist, 'suspension/cmd_vel', msg)

    def force(self, fx, fy):
        """Set the external force on the payload (N; unstamped, held until the next one)."""
        from geometry_msgs.msg import Vector3Stamped
        msg = Vector3Stamped()
        msg.vector.x, msg.vector.y = float(fx), float(fy)
        self.publish(Vector3Stamped, 'external_force', msg)

    def diagnostics(self):
        """
        Return the statuses of the next diagnostics message of the node.

        ``{status: (level, message, {key: value})}``, the status names without the node's
        prefix (``simulation``, ``inputs``, ...). Raises :class:`ConfigError` when none comes
        within the timeout.
        """
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        received = []

        def take(msg):
            if any(status.hardware_id == self.fqn for status in msg.status):
                received.append(msg)

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        subscription = self.node.create_subscription(
            DiagnosticArray, self.name('diagnostics'), take, qos)
        deadline = time.monotonic() + self.timeout
        try:
            while not received:
                if time.monotonic() > deadline:
                    raise self.unreachable(f'no message on {self.name("diagnostics")}')
                self.spin(0.05)
        finally:
            self.node.destroy_subscription(subscription)
        statuses = {}
        for status in received[0].status:
            if status.hardware_id != self.fqn:
                continue
            name = status.name.split(': ', 1)[-1]
            level = status.level[0] if isinstance(status.level, bytes) else int(status.level)
            statuses[name] = (level, status.message, {kv.key: kv.value for kv in status.values})
        return statuses


# -- the commands ----------------------------------------------------------------------------

def set_parameter(link, name, value, out, err, unit=''):
    """Set one parameter; print ``NAME: OLD -> NEW`` or the node's reason; return the status."""
    kind, before = link.get([name])[name]
    accepted, reason = link.set_value(name, value)
    if not accepted:
        what = '' if reason and reason.startswith(name) else f' {name} = {shown(value)}'
        print(_exits.one_line(f'ERROR: {link.fqn} refused{what}: {reason or "no reason given"}'),
              file=err)
        return 1
    was = 'not set' if kind is None else shown_value(before)
    print(f'{name}: {was} -> {shown_value(value)}{unit}', file=out)
    return 0


def do_set(link, args, out, err):
    """``crane set NAME VALUE``: typed as the node declares NAME."""
    kind, _ = link.get([args.name])[args.name]
    if kind is None:
        return _not_a_parameter(link, args.name, err)
    if kind == 'array':
        raise InputError(f'{args.name} is an array parameter: crane set takes single values')
    return set_parameter(link, args.name, typed(args.value, kind, args.name), out, err)


def _not_a_parameter(link, name, err):
    close = difflib.get_close_matches(name, link.names(), n=1)
    hint = f'; did you mean {close[0]}?' if close else ' (crane status --all shows the node)'
    print(_exits.one_line(f'ERROR: {link.fqn} has no parameter {shown(name)}{hint}'),
          file=err)
    return 1


def do_get(link, args, out, err):
    """``crane get NAME [NAME ...]``: one value alone, several as ``NAME: VALUE`` lines."""
    found = link.get(args.names)
    for name in args.names:
        if found[name][0] is None:
            return _not_a_parameter(link, name, err)
    for name in args.names:
        value = shown_value(found[name][1])
        print(value if len(args.names) == 1 else f'{name}: {value}', file=out)
    return 0


def do_hoist(link, args, out, err):
    """``crane hoist LENGTH``: the hoist's target cable length, m."""
    return set_parameter(link, 'hoist.target_length', number(args.length, 'hoist length'),
                         out, err, ' m')


def do_mode(link, args, out, err):
    """``crane mode MODE``: the tuning mode (the node lists the allowed ones when refusing)."""
    return set_parameter(link, 'tuning.mode', args.mode, out, err)


def _answer(link, what, success, message, out, err):
    if success:
        print(message or f'{what}: done', file=out)
        return 0
    print(_exits.one_line(f'ERROR: {link.fqn} refused {what}: {message or "no reason given"}'),
          file=err)
    return 1


def do_record(link, args, out, err):
    """``crane record on [DIR]`` / ``crane record off``: the record service."""
    on = switch(args.state, 'record')
    if args.directory is not None:
        if not on:
            raise InputError('record off takes no directory (the bag is where it was started)')
        directory = os.path.abspath(args.directory)
        accepted, reason = link.set_value('record.directory', directory)
        if not accepted:
            return _answer(link, f'record.directory = {shown(directory)}', False, reason,
                           out, err)
    success, message = link.switch_service('record', on)
    return _answer(link, f'record {args.state}', success, message, out, err)


def do_lock(link, args, out, err):
    """``crane lock on|off``: the absorber/lock service."""
    success, message = link.switch_service('absorber/lock', switch(args.state, 'lock'))
    return _answer(link, f'lock {args.state}', success, message, out, err)


def do_reset(link, args, out, err):
    """``crane reset``: the reset service."""
    success, message = link.trigger('reset')
    return _answer(link, 'reset', success, message, out, err)


def do_travel(link, args, out, err):
    """``crane travel VX [VY] [--for S]``: velocity commands of the trolley and the bridge."""
    vx, vy = number(args.vx, 'trolley speed'), number(args.vy, 'bridge speed')
    duration = None if args.duration is None else number(args.duration, '--for')
    if duration is not None and duration < 0:
        raise InputError(f'--for {shown(args.duration)} is not allowed: expected seconds >= 0')
    limits = link.get(['trolley.max_speed', 'bridge.max_speed', 'travel.command_timeout',
                       'real_time_factor'])
    notes = []
    for axis, speed, name in (('trolley', vx, 'trolley.max_speed'),
                              ('bridge', vy, 'bridge.max_speed')):
        limit = limits[name][1]
        if limit is not None and abs(speed) > limit:
            notes.append(f'the {axis} is held to {name} = {limit:g} m/s')
    link.travel(vx, vy)
    if duration is None:
        hold = limits['travel.command_timeout'][1]
        how = ('it holds until the next command (travel.command_timeout = 0)' if not hold else
               f'it holds for travel.command_timeout = {hold:g} s of simulated time, then the '
               'crane brakes (--for S keeps it going)')
    else:
        period = resend_period(limits['travel.command_timeout'][1],
                               limits['real_time_factor'][1]) or RESEND_PERIOD
        end = time.monotonic() + duration
        while time.monotonic() < end:
            link.spin(min(period, max(0.0, end - time.monotonic())))
            link.travel(vx, vy)
        for _ in range(REPEATS):
            link.travel(0.0, 0.0)
        how = f'sent for {duration:g} s, then a stop'
    link.flush()
    print('; '.join([f'travel: trolley {vx:g} m/s, bridge {vy:g} m/s: {how}'] + notes),
          file=out)
    return 0


def do_gust(link, args, out, err):
    """``crane gust [FX [FY]] [--duration S]``: an external force on the payload, then 0."""
    duration = number(args.duration, '--duration')
    if duration < 0:
        raise InputError(f'--duration {shown(args.duration)} is not allowed: expected '
                         'seconds >= 0')
    if args.fx is None:
        mass = link.value('payload.mass')
        fx = GUST_WEIGHT_FRACTION * GRAVITY * (mass or 0.0)
    else:
        fx = number(args.fx, 'gust force x')
    fy = 0.0 if args.fy is None else number(args.fy, 'gust force y')
    limit = link.value('limits.external_force')
    if limit is not None and math.hypot(fx, fy) > limit:
        print(_exits.one_line(
            f'ERROR: a gust of {math.hypot(fx, fy):.6g} N is refused by {link.fqn}: '
            f'expected a magnitude <= limits.external_force = {limit:g} N'), file=err)
        return 1
    link.force(fx, fy)
    end = time.monotonic() + duration
    while time.monotonic() < end:
        link.spin(max(0.0, min(0.1, end - time.monotonic())))
    for _ in range(REPEATS):
        link.force(0.0, 0.0)
    link.flush()
    print(f'gust: {fx:.6g} N along x, {fy:.6g} N along y for {duration:g} s (wall clock), '
          'then 0', file=out)
    return 0


_LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


def _degrees(text):
    try:
        return f'{math.degrees(float(text)):.3f} deg'
    except (TypeError, ValueError):
        return str(text)


def status_lines(fqn, domain, statuses):
    """Return the summary lines of ``crane status`` from the node's diagnostic statuses."""
    def key(status, name):
        return statuses.get(status, (0, '', {}))[2].get(name, '?')

    try:
        reduction = f'{100.0 * float(key("amplitude", "reduction")):.1f} %'
    except ValueError:
        reduction = key('amplitude', 'reduction')
    lines = [
        f'{fqn} on ROS domain {domain}: sim time {key("simulation", "sim_time")} s, '
        f'real-time factor {key("simulation", "real_time_factor")} (achieved '
        f'{key("simulation", "real_time_factor_achieved")}), '
        f'{key("simulation", "time_source")}',
        f'  hoist:     cable {key("inputs", "cable_length")} m, target '
        f'{key("inputs", "hoist_target")} m, speed {key("inputs", "hoist_speed")} m/s',
        f'  travel:    trolley {key("simulation", "trolley")}; bridge '
        f'{key("simulation", "bridge")}',
        f'  swing:     payload {_degrees(key("amplitude", "payload_amplitude"))}, no absorber '
        f'{_degrees(key("amplitude", "baseline_amplitude"))}, reduction {reduction}; absorber '
        f'{_degrees(key("amplitude", "absorber_amplitude"))}',
        f'  tuning:    {key("simulation", "absorber_kind")}, mode {key("tuning", "mode")}, '
        f'locked {key("tuning", "locked")}',
        f'  recording: {key("recording", "state")} {key("recording", "path")}'.rstrip(' ?'),
        '  health:    ' + '; '.join(
            f'{name} {_LEVEL_NAMES.get(level, level)} ({cut(message, 60)})'
            for name, (level, message, _) in statuses.items()),
    ]
    return lines


def do_status(link, args, out, err):
    """``crane status [--all]``: wait for the node's next diagnostics message and print it."""
    statuses = link.diagnostics()
    if args.all:
        for name, (level, message, values) in statuses.items():
            print(f'{name}: {_LEVEL_NAMES.get(level, level)} {message}', file=out)
            for key, value in values.items():
                print(f'{name}.{key} = {value}', file=out)
    else:
        print('\n'.join(status_lines(link.fqn, link.domain, statuses)), file=out)
    return 0


def add_target_options(parser):
    """Add --namespace, --node and --timeout (shared with teleop)."""
    parser.add_argument('--namespace', '-n', default='', metavar='NS',
                        help="the simulator's namespace, e.g. /crane1 (default: the root)")
    parser.add_argument('--node', default=DEFAULT_NODE, metavar='NAME',
                        help="the simulator's node name (default: %(default)s)")
    parser.add_argument('--timeout', type=_args.number(check_positive, note='s'),
                        default=DEFAULT_TIMEOUT, metavar='S',
                        help='seconds to wait for the node before giving up '
                             '(default: %(default)s)')


def target_of(args):
    """Return ``(namespace, node, timeout)`` of the parsed options, checked."""
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise InputError(f'--timeout {shown(args.timeout)} is not allowed: expected seconds > 0')
    return namespace_of(args.namespace), node_name_of(args.node), args.timeout


def parser():
    """Return the argument parser of ``crane``."""
    main_parser = _args.parser('crane', __doc__)
    add_target_options(main_parser)
    sub = main_parser.add_subparsers(dest='command', metavar='COMMAND', required=True)

    def command(name, function, help_text):
        item = sub.add_parser(name, help=help_text, description=help_text)
        item.set_defaults(function=function)
        return item

    command('hoist', do_hoist, 'set the hoist target (hoist.target_length), m').add_argument(
        'length')
    command('mode', do_mode, 'set the tuning mode (tuning.mode)').add_argument(
        'mode', help='manual, den_hartog, optimal or paper_den_hartog')
    item = command('set', do_set, 'set a parameter, typed as the node declares it')
    item.add_argument('name')
    item.add_argument('value')
    command('get', do_get, 'print parameter values').add_argument('names', nargs='+',
                                                                  metavar='NAME')
    item = command('record', do_record, 'start (on) or stop (off) recording a bag')
    item.add_argument('state', metavar='on|off')
    item.add_argument('directory', nargs='?', metavar='DIR',
                      help='where the bag goes (record.directory; relative to here)')
    command('lock', do_lock, 'lock the absorber rigid to the payload (on) or free it (off)'
            ).add_argument('state', metavar='on|off')
    item = command('travel', do_travel, 'move the trolley (x) and the bridge (y), m/s')
    item.add_argument('vx', metavar='VX')
    item.add_argument('vy', metavar='VY', nargs='?', default='0')
    item.add_argument('--for', dest='duration', metavar='S',
                      help='repeat the command for S s (wall clock), then stop the crane; '
                           'default: one command, held for travel.command_timeout')
    item = command('gust', do_gust, 'an external force on the payload for a while, then 0')
    item.add_argument('fx', metavar='FX', nargs='?',
                      help='N along x (default: 2 %% of the payload weight)')
    item.add_argument('fy', metavar='FY', nargs='?', help='N along y (default: 0)')
    item.add_argument('--duration', default=str(GUST_DURATION), metavar='S',
                      help='seconds of wall clock (default: %(default)s)')
    command('reset', do_reset, 'restart the simulation from its initial state')
    command('status', do_status, "print the node's state from its next diagnostics message"
            ).add_argument('--all', action='store_true', help='every diagnostic value')
    return main_parser


@_exits.guarded
def main(argv=None, out=None, err=None):
    """Entry point: ``crane [--namespace NS] [--node NAME] [--timeout S] COMMAND ...``."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    args = parser().parse_args(argv)
    namespace, node, timeout = target_of(args)
    with Link(namespace, node, timeout) as link:
        link.wait_for_node()
        return args.function(link, args, out, err)


if __name__ == '__main__':
    sys.exit(main())
