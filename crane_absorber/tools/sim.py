"""
Run the live crane simulator: the ROS 2 node ``crane_absorber``.

Usage::

    ros2 run crane_absorber sim                       # config/default.yaml
    sim --config case3                                # config/case3.yaml (paper Case III)
    sim --config ./my_crane.yaml --ros-args -r __ns:=/crane1 -p real_time_factor:=5.0

``--config NAME`` selects ``config/NAME.yaml`` from the installed package (its share
directory, found through the ament index) or, when running from a source tree, the repository's
``config/``; a value with a ``/`` or ending in ``.yaml`` is a path. Everything after
``--ros-args`` goes to ROS: remappings, ``-p name:=value`` and ``--params-file`` override the
config file, in their order. The config files are keyed ``/**`` (``/**: ros__parameters:``):
passed with ``--params-file`` they apply in any namespace too. Every override must apply: a name
the node does not have (a typo, a parameter of another absorber kind), a value of the wrong
type or out of range, a parameters file without a section for the node stop the start with
``ERROR: parameter NAME: ...`` naming where the value came from. A ``ros2 param dump`` of the
node starts it again, as ``--config`` or ``--params-file``: its read-only ``tuning.active.*``
values are skipped (one INFO line names them), rclpy's own parameters are accepted.

Exit status: 0 after SIGINT, SIGTERM or SIGHUP (any recording finished; further signals during
the shutdown are ignored), 1 for an invalid configuration (the message names the parameter) or
when a recording of the run did not end whole, 2 for invalid command-line options.
"""

import argparse
import os
from pathlib import Path
import re
import signal
import sys
import tempfile

from crane_absorber import cases
from crane_absorber.errors import ConfigError, ConfigFileError, cut, ParameterError, shown
from crane_absorber.live import settings as live_settings
from crane_absorber.ros import overrides
from crane_absorber.tools import _exits
from crane_absorber.tools import _start_signals
import yaml


PACKAGE = 'crane_absorber'
DEFAULT_CONFIG = 'default'


def config_dirs():
    """Directories searched for ``<name>.yaml``: the installed share dir, then the repo."""
    dirs = []
    try:
        from ament_index_python.packages import get_package_share_directory
        from ament_index_python.packages import PackageNotFoundError
        try:
            dirs.append(Path(get_package_share_directory(PACKAGE)) / 'config')
        except (PackageNotFoundError, OSError):   # OSError: no AMENT_PREFIX_PATH at all
            pass
    except ImportError:
        pass
    dirs.append(Path(__file__).resolve().parents[2] / 'config')
    return [d for d in dirs if d.is_dir()]


def available_configs():
    """Names of the config files found in :func:`config_dirs`, sorted, without duplicates."""
    return sorted({p.stem for d in config_dirs() for p in d.glob('*.yaml')})


def find_config(name):
    """Return the path of a config given by name (``config/<name>.yaml``) or by path."""
    if os.sep in name or '/' in name or name.endswith(('.yaml', '.yml')):
        path = Path(name).expanduser()
        if not path.is_file():
            raise ConfigFileError(f'config file {overrides.shown_path(path)} does not exist')
        return path
    for directory in config_dirs():
        path = directory / (name + '.yaml')
        if path.is_file():
            return path
    known = ', '.join(available_configs()) or 'none found'
    raise ConfigFileError(f'no config named {shown(name)} (available: {known})')


def load_config(path, node_name=None, whole=False):
    """
    Return the parameters of a config file, checked for known names; a dict.

    The file is read as ``--params-file`` files are (:func:`overrides.read_params_file`: rcl's
    typing of values and its matching of node keys). A ``ros2 param dump`` of the node is a
    config too: rclpy's own parameters (``use_sim_time``, ``start_type_description_service``)
    are accepted, and so are its read-only views (``tuning.active.*``), which the node skips
    with one INFO line.

    Parameters
    ----------
    path : str or pathlib.Path
        The config file.
    node_name : str, optional
        The node's fully qualified name (``/crane1/crane_absorber`` under ``-r
        __ns:=/crane1``: a dump of that node is keyed so); a file without a section for it is
        read for ``/crane_absorber``, as is every file without ``node_name``.
    whole : bool
        Also return what only the start hands on to the node: rclpy's
        ``start_type_description_service`` and the read-only views. By default the result
        holds the settings and ``use_sim_time`` only.

    """
    names = list(dict.fromkeys(n for n in (node_name, '/' + PACKAGE) if n))
    for number, name in enumerate(names, 1):
        try:
            params = overrides.read_params_file(str(path), name)
            break
        except ConfigError as exc:
            if number == len(names):
                raise ConfigFileError(f'config: {exc}') from None
    kind = params.get('absorber.kind', live_settings.SETTINGS_BY_NAME['absorber.kind'].default)
    if kind not in cases.KINDS:
        raise ConfigFileError(f'config {overrides.shown_path(path)}: absorber.kind = '
                              f'{shown(kind)} is not allowed: expected one of '
                              f'{", ".join(cases.KINDS)}')
    known = _start_names(kind, params)
    unknown = sorted(set(params) - known)
    if unknown:
        raise ConfigFileError(f'config {overrides.shown_path(path)}: unknown parameter(s) for '
                              f'absorber.kind {kind!r}: {_names(unknown)}')
    if whole:
        return params
    settings = {s.name for s in live_settings.settings_for_kind(kind)} | {'use_sim_time'}
    return {name: value for name, value in params.items() if name in settings}


def _start_names(kind, params):
    """Return the names a start of ``kind`` takes: its settings, rclpy's, the views given."""
    return ({s.name for s in live_settings.settings_for_kind(kind)} |
            set(overrides.RCL_PARAMETERS) | set(overrides.views(params)))


def write_params_file(params, directory=None):
    """
    Write ``params`` as a ROS parameters file for the process's one node.

    Keyed ``/**``: it applies in any namespace and under any node name (``-r __node:=...``);
    a key ``crane_absorber`` would only match the node in the root namespace.
    """
    handle, path = tempfile.mkstemp(prefix='crane_absorber_', suffix='.yaml', dir=directory)
    with os.fdopen(handle, 'w') as stream:
        yaml.safe_dump({'/**': {'ros__parameters': params}}, stream)
    return path


def _stopped_line(start, err):
    """Print the one line of a start that a signal (or a shut-down ROS) stopped."""
    line = (_start_signals.start_line(start.received[0]) if start.received
            else '[crane_absorber] ROS shut down during start-up: stopped')
    print(line, file=err, flush=True)


KERNEL_COMPILE_S = 5
"""About how long the first run's compilation of the live kernels takes, s (order of)."""


def _warm_kernels(kind, given, err):
    """
    Compile or load the live stepper's kernels now, before ROS starts (a signal ends it).

    When numba's cache does not hold them yet (:func:`crane_absorber.kernels.cached`: the
    first run on a machine, a new numba) one line says that this is the first run's
    compilation and about how long it takes; loading them is quiet.
    """
    from crane_absorber import kernels, rhs

    if not kernels.available():
        return
    spatial = given.get('model.spatial')
    if spatial is not None and spatial.value:
        from crane_absorber.spatial import kernels as spatial_kernels

        parts = ((spatial_kernels.crane_source(), 'spatial'),
                 (spatial_kernels.pendulum_source(), 'pendulum'))
        warm = (spatial_kernels.crane_stepper, spatial_kernels.pendulum_stepper)
    else:
        parts = ((kernels.stepper_source(rhs.STILL), 'stepper'),
                 (kernels.stepper_source(), 'stepper'))
        warm = (lambda: kernels.warm_stepper(rhs.STILL), kernels.warm_stepper)
    if not all(kernels.cached(source, tag) for source, tag in parts):
        print(f'[crane_absorber] compiling the simulation kernels: the first run on this '
              f'machine does this once, about {KERNEL_COMPILE_S} s (numba cache in '
              f'{kernels.ENV_CACHE}, default ~/.cache/crane_absorber)', file=err, flush=True)
    for function in warm:
        function()


def build_parser():
    parser = argparse.ArgumentParser(
        prog='sim', description='Live crane payload simulator with a pendulum absorber '
        '(ROS 2 node crane_absorber).', epilog='ROS arguments follow --ros-args, e.g. '
        '--ros-args -r __ns:=/crane1 -p real_time_factor:=5.0')
    parser.add_argument('--config', default=DEFAULT_CONFIG, metavar='NAME|PATH',
                        help='config/NAME.yaml of the package, or a parameters file '
                        '(default: %(default)s)')
    parser.add_argument('--executor', choices=('events', 'single'), default='events',
                        help="rclpy executor: 'events' (EventsExecutor, less CPU) or "
                        "'single' (SingleThreadedExecutor) (default: %(default)s)")
    parser.add_argument('--list-configs', action='store_true',
                        help='print the available config names and exit')
    return parser


def command(config, ros_argv=(), executor='events', out=None, err=None):
    """Run the node with a config until SIGINT/SIGTERM; return the exit status."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    try:
        path = find_config(config)
        params = load_config(path, overrides.parse_ros_arguments(list(ros_argv))
                             .fully_qualified_name, whole=True)
        given, arguments = _checked_overrides(path, params, list(ros_argv))
    except ConfigError as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    start = _start_signals.current()
    if start is None:           # main() called in a process of its own (a test, a bench)
        start = _start_signals.StartSignals(immediate=False).install()
    _warm_kernels(overrides.kind_of(given), given, err)
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    from crane_absorber.ros import callback_reports
    from crane_absorber.ros.node import CraneAbsorberNode, spin

    kind = overrides.kind_of(given)
    names = _start_names(kind, params)
    params_file = write_params_file({k: v for k, v in params.items() if k in names})
    start.paths.add(params_file)
    recording = given.get('record.enabled')
    if recording is not None and recording.value:
        start.defer()           # the node opens a bag: a signal ends it as a shutdown does
    try:
        # No rclpy signal handlers: they would shut ROS down under the node being built; the
        # start's handlers, then the spin loop's (ros/signals.py), end the process.
        rclpy.init(args=['sim', '--ros-args', '--params-file', params_file, '--']
                   + list(ros_argv), signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:    # rclpy's RCLError: arguments that rcl cannot parse
        print(f'ERROR: invalid ROS arguments: {cut(str(exc).splitlines()[0], 300)}', file=err)
        return 2
    finally:
        os.unlink(params_file)
        start.paths.discard(params_file)
    node = None
    try:
        try:
            node = CraneAbsorberNode()
        except ConfigError as exc:
            print(f'ERROR: {exc}{_source_note(str(exc), given, path)}', file=err)
            return 1
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            print(f'ERROR: parameter {cut(_exception_name(exc))}: {cut(exc, 300)}', file=err)
            return 1
        # An exception in a callback is the package's to report (spin, tools._exits): rclpy's
        # FATAL line and traceback of it go to DEBUG.
        callback_reports.quiet(node)
        if start.requested or not rclpy.ok():      # a signal while the node was being built
            _stopped_line(start, err)
            return 0
        node.get_logger().info(_start_line(path, arguments, given))
        if executor == 'events':
            from rclpy.experimental import EventsExecutor
            spinner = EventsExecutor()
        else:
            spinner = SingleThreadedExecutor()
        spinner.add_node(node)
        stop = spin(node, spinner, pending=start.received)
        signals = stop.received or stop.pending
        if signals:
            print(f'[crane_absorber] {signal.Signals(signals[0]).name}: stopping', file=err,
                  flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # ROS shut down under the node being built (by another owner of the context): that
        # is an end, not an error; anything else is.
        if not (start.requested or not rclpy.ok()):
            raise
        _stopped_line(start, err)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    # A recording that did not end whole (disk full, bag deleted) is not a clean exit: its
    # ERROR line was printed; the exit status says so too.
    return 1 if node is not None and node.recording_failures else 0


def _checked_overrides(path, params, ros_argv):
    """
    Return ``(overrides, arguments)`` of a start after checking every override.

    The ``--config`` values of another absorber kind than the one started (``-p
    absorber.kind:=...``) are left out; every value the user gives must apply. Raises
    :class:`ConfigError` (``parameter NAME: ...``) otherwise.

    Parameters
    ----------
    path : pathlib.Path
        The config file.
    params : dict
        Its parameters.
    ros_argv : list of str
        The ROS arguments.

    """
    given, arguments = overrides.collect(path, params, ros_argv)
    kind = overrides.kind_of(given)
    if kind in cases.KINDS:
        names = _start_names(kind, given)
        for name in overrides.from_config_only(given, path) - names:
            del given[name]
    overrides.check(given)
    _check_periods(given, kind)
    return given, arguments


def _check_periods(given, kind):
    """
    Raise :class:`ConfigError` for an output period shorter than one tick of the loop.

    :func:`crane_absorber.live.settings.check_periods` on the start's values (the defaults
    filled in), before ROS starts; the message names the source of the value.
    """
    names = {s.name for s in live_settings.settings_for_kind(kind)}
    values = live_settings.complete_settings(
        {n: o.value for n, o in given.items() if n in names}, checked=True)
    try:
        live_settings.check_periods(values)
    except ParameterError as exc:
        where = [f'from {given[exc.name].source}'] if exc.name in given else []
        loop = given.get('loop_rate')
        if loop is not None and (exc.name not in given or
                                 loop.source != given[exc.name].source):
            where.append(f'loop_rate from {loop.source}')
        raise ConfigError(f'parameter {exc.name}: {exc}' +
                          ''.join(f'; {w}' for w in where)) from None


def _source_note(message, given, path):
    """
    Return ``' (from <source>)'`` of the parameter a node error names.

    The parameter after ``parameter NAME:``, else the value the user gave among those the
    message names (a cross check of a user value against the config blames the user value),
    else the config.

    Parameters
    ----------
    message : str
        The error.
    given : dict
        ``{name: Override}`` of the start.
    path : pathlib.Path
        The config file.

    """
    match = re.match(r'parameter ([\w.]+):', message)
    if match and match.group(1) in given:
        return f' (from {given[match.group(1)].source})'
    named = sorted((message.find(n), n) for n in given
                   if re.search(r'(?<![\w.])' + re.escape(n) + r'(?![\w.])', message))
    users = [n for _, n in named if not given[n].source.startswith('config ')]
    if users:
        return f' (from {given[users[0]].source})'
    return f' (config {cut(path, overrides.PATH_LIMIT)})'


def _exception_name(exc):
    """Return the parameter name an rclpy parameter exception is about."""
    return str(exc).rsplit(': ', 1)[-1] if ': ' in str(exc) else '?'


def _start_line(path, arguments, given):
    """Return the start log line: the config, the user's parameters files and -p values."""
    parts = [f'config {cut(path, overrides.PATH_LIMIT)}']
    if arguments.files:
        parts.append('parameters files ' + _names(arguments.files, limit=overrides.PATH_LIMIT))
    command_line = sorted(name for name, o in given.items()
                          if o.source.startswith('the command line'))
    if command_line:
        parts.append('command-line parameters ' + _names(command_line))
    return '; '.join(parts)


def _names(names, most=10, limit=None):
    """Return ``names`` joined by commas, each bounded (:func:`cut`), at most ``most`` of them."""
    names = list(names)
    text = ', '.join(cut(n) if limit is None else cut(n, limit) for n in names[:most])
    return text + (f' and {len(names) - most} more' if len(names) > most else '')


@_exits.guarded
def main(argv=None):
    """Entry point of ``ros2 run crane_absorber sim``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_argv, own = [], argv
    if '--ros-args' in argv:
        index = argv.index('--ros-args')
        own, ros_argv = argv[:index], argv[index:]
    args = build_parser().parse_args(own)
    if args.list_configs:
        for name in available_configs():
            print(name)
        return 0
    return command(args.config, ros_argv, args.executor)


def run(argv=None):
    """
    Entry point of the ``sim`` executable: :func:`main`, then leave the process at once.

    Once :func:`main` has returned, the node is destroyed (its bag finished and closed)
    and ROS is shut down. What is left is the interpreter's teardown of its modules and the
    middleware's C++ destructors: 0.4-0.6 s of one core here, which under load broke the
    promise that SIGINT and SIGTERM end the process within a second. This flushes Python's
    and C's output buffers and exits with ``main``'s status, without that teardown: about
    0.06 s from the signal to the exit (bench/bench_sim_exit.py).
    """
    if _start_signals.current() is None:    # crane_absorber.tools installs them first
        _start_signals.install()
    status = main(argv)
    leave(0 if status is None else int(status))


def leave(status):
    """Flush stdout and stderr (Python's and C's stdio), then ``os._exit(status)``."""
    _start_signals.flush_output()
    os._exit(status)


if __name__ == '__main__':
    run()
