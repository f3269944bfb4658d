"""
Regenerate the sample bag ``bags/sample``: a short run of the simulator, recorded by itself.

Starts the ``sim`` node in a subprocess (its own ROS domain, localhost discovery only) with
recording on and the simulated time on /clock, sends it a scripted sequence of commands at
given simulated times (some accepted, some rejected on purpose) and stops it after
``--duration`` simulated seconds; the node's recorder finishes the bag. The bag is then
moved to the output directory as ``<output>/<output name>_0.mcap`` plus ``metadata.yaml``
and checked by analysing it.

A maintainer's tool, installed as the command ``make_sample_bag`` (``ros2 run crane_absorber
make_sample_bag`` with colcon). Usage (from the repository root; about ``--duration`` seconds
of wall-clock time)::

    .venv/bin/make_sample_bag --force                      # rewrites bags/sample
    .venv/bin/make_sample_bag --output /tmp/sample --force

The scenario: default crane (``config/default.yaml``) on a 10 m cable with the absorber tuned
for it, released from 0.06 rad without the harmonic side force; see :data:`SCRIPT` in
crane_absorber/tools/make_sample_bag.py.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from crane_absorber import bags
from crane_absorber.errors import check_finite, check_positive_int, ParameterError
from crane_absorber.tools import _args, _exits

DEFAULT_OUTPUT = 'bags/sample'
DEFAULT_DURATION = 30.0
DEFAULT_DOMAIN_ID = 77

#: Parameter overrides of the sample run (on top of ``--config``).
PARAMETERS = {
    'publish_clock': True,
    'payload.cable_length': 10.0,
    'hoist.target_length': 10.0,
    'payload.initial_angle': 0.06,
    'force.amplitude': 0.0,
    'tuning.mode': 'den_hartog',
    'amplitude.window': 7.0,
    'publish.status_period': 0.0,
}

#: (simulated time s, topic, value) of the commands sent; values as in ``ros2 topic pub``.
SCRIPT = (
    (4.0, 'tuning/mode', 'optimal'),
    (6.0, 'hoist_length', 14.0),
    (8.0, 'hoist_length', 100.0),            # rejected: above hoist.max_length
    (10.0, 'tuning/mode', 'bogus'),          # rejected: not a tuning mode
    (16.0, 'external_force', (2000.0, 0.0, 0.0)),
    (17.0, 'external_force', (0.0, 0.0, 0.0)),
    (22.0, 'suspension/acceleration', (0.5, 0.0, 0.0)),
    (22.5, 'suspension/acceleration', (0.0, 0.0, 0.0)),
)


def _parameter_arguments():
    arguments = []
    for name, value in PARAMETERS.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        arguments += ['-p', f'{name}:={text}']
    return arguments


def _message(topic, value, stamp):
    from geometry_msgs.msg import Vector3Stamped
    from std_msgs.msg import Float64, String
    if topic == 'tuning/mode':
        return String(data=value)
    if isinstance(value, tuple):
        msg = Vector3Stamped()
        msg.header.stamp = stamp
        msg.vector.x, msg.vector.y, msg.vector.z = value
        return msg
    return Float64(data=float(value))


class _Commander:
    """Follows the sim's /clock and publishes :data:`SCRIPT` at its simulated times."""

    def __init__(self, domain_id):
        import rclpy
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('crane_absorber_sample_script', context=self.context)
        self.now = None
        self.stamp = None
        self.node.create_subscription(Clock, '/clock', self._on_clock,
                                      QoSProfile(depth=10,
                                                 reliability=ReliabilityPolicy.BEST_EFFORT))
        from geometry_msgs.msg import Vector3Stamped
        from std_msgs.msg import Float64, String
        types = {'tuning/mode': String, 'hoist_length': Float64,
                 'external_force': Vector3Stamped, 'suspension/acceleration': Vector3Stamped}
        self.publishers = {topic: self.node.create_publisher(types[topic], topic, 10)
                           for topic in dict.fromkeys(topic for _, topic, _ in SCRIPT)}
        from rclpy.executors import SingleThreadedExecutor
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_clock(self, msg):
        self.stamp = msg.clock
        self.now = msg.clock.sec + msg.clock.nanosec * 1e-9

    def spin(self, seconds):
        self.executor.spin_once(timeout_sec=seconds)

    def matched(self):
        return all(p.get_subscription_count() > 0 for p in self.publishers.values())

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def finish(recorded_dir, output):
    """Move the recorded bag to ``output``, name its file after it and check it opens."""
    new = bags.move_bag(recorded_dir, output)
    with bags.open_bag(output, require_metadata=True):
        pass  # the renamed bag opens
    return new


LONGEST_DURATION = 600.0
"""Longest run, simulated s."""
DURATION_NOTE = 'simulated s, after the last scripted command'


def check_duration(name, value):
    """Return ``value`` as float if it is a duration in (last command, 600] s, else raise."""
    allowed = f'a finite number in ({SCRIPT[-1][0]:g}, {LONGEST_DURATION:g}]'
    number = check_finite(name, value, allowed)
    if not SCRIPT[-1][0] < number <= LONGEST_DURATION:
        raise ParameterError(name, value, allowed)
    return number


def check_domain_id(name, value):
    """Return ``value`` as int if it is a ROS domain id in [0, 101], else raise."""
    allowed = 'an integer in [0, 101]'
    try:
        number = check_positive_int(name, value, minimum=0)
    except ParameterError:
        raise ParameterError(name, value, allowed) from None
    if number > 101:
        raise ParameterError(name, value, allowed)
    return number


def command(output=DEFAULT_OUTPUT, duration=DEFAULT_DURATION, domain_id=DEFAULT_DOMAIN_ID,
            config='default', force=False, out=None, err=None):
    """Record the sample; return 0, or 1 after ``ERROR: ...``."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err

    def fail(message):
        print(_exits.one_line(f'ERROR: {message}'), file=err)
        return 1

    output = Path(output)
    problem = (_args.problem('--duration', duration, check_duration, note=DURATION_NOTE)
               or _args.problem('--domain-id', domain_id, check_domain_id))
    if problem:
        return fail(problem)
    if output.exists() and not force:
        return fail(f'{output} already exists; use --force to replace it')
    scratch = Path(tempfile.mkdtemp(prefix='crane_absorber_sample_'))
    try:
        recorded, problem = _record(scratch, duration, domain_id, config, out)
        if problem:
            return fail(problem)
        if output.exists():
            shutil.rmtree(output)
        mcap_file = finish(recorded, output)
    except (bags.BagError, OSError, subprocess.TimeoutExpired) as exc:
        return fail(str(exc))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    size = sum(p.stat().st_size for p in output.iterdir())
    print(f'wrote {output} ({mcap_file.name}, {size / 1e3:.0f} kB)', file=out)
    from crane_absorber.bags import analysis
    from crane_absorber.tools.analyze import format_table
    print(format_table(analysis.analyze_bag(output)), file=out)
    return 0


def _record(scratch, duration, domain_id, config, out):
    """
    Run the sim with recording into ``scratch`` and play :data:`SCRIPT` to it.

    Returns ``(bag directory, None)``, or ``(None, why it failed)``.
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    sim = [sys.executable, '-m', 'crane_absorber.tools.sim', '--config', config,
           '--ros-args', '-p', 'record.enabled:=true', '-p', f'record.directory:={scratch}',
           *_parameter_arguments()]
    previous_domain = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    process = subprocess.Popen(sim, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
    commander = None
    try:
        commander = _Commander(domain_id)
        deadline = time.monotonic() + 60.0
        while (commander.now is None or not commander.matched()) and \
                time.monotonic() < deadline and process.poll() is None:
            commander.spin(0.05)
        if commander.now is None or not commander.matched():
            process.kill()
            log = process.communicate()[0]
            return None, f'the simulator did not come up within 60 s:\n{log}'
        pending = list(SCRIPT)
        print(f'recording {duration:g} s of simulated time ...', file=out)
        while process.poll() is None and commander.now < duration:
            commander.spin(0.01)
            while pending and commander.now >= pending[0][0]:
                _, topic, value = pending.pop(0)
                commander.publishers[topic].publish(_message(topic, value, commander.stamp))
        process.send_signal(signal.SIGINT)
        log = process.communicate(timeout=60)[0]
        if process.returncode != 0:
            return None, f'the simulator exited with status {process.returncode}:\n{log}'
        recorded = [p for p in scratch.iterdir() if p.is_dir()]
        if len(recorded) != 1:
            return None, f'expected one bag in {scratch}, found {len(recorded)}:\n{log}'
        return recorded[0], None
    finally:
        if commander is not None:
            commander.close()
        if process.poll() is None:
            process.kill()
            process.wait()
        if previous_domain is None:
            os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)
        else:
            os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = previous_domain


@_exits.guarded
def main(argv=None):
    """Entry point: ``python3 -m crane_absorber.tools.make_sample_bag [--output DIR]``."""
    parser = _args.parser('make_sample_bag', __doc__)
    parser.add_argument('--output', default=DEFAULT_OUTPUT,
                        help=f'bag directory to write (default {DEFAULT_OUTPUT})')
    parser.add_argument('--duration', type=_args.number(check_duration, note=DURATION_NOTE),
                        default=DEFAULT_DURATION,
                        help=f'simulated seconds (default {DEFAULT_DURATION:g})')
    parser.add_argument('--domain-id', type=_args.number(check_domain_id),
                        default=DEFAULT_DOMAIN_ID,
                        help=f'ROS domain of the run (default {DEFAULT_DOMAIN_ID})')
    parser.add_argument('--config', default='default', help='sim config (default: default)')
    parser.add_argument('--force', action='store_true', help='replace an existing output')
    args = parser.parse_args(argv)
    return command(args.output, args.duration, args.domain_id, args.config, args.force)


if __name__ == '__main__':
    sys.exit(main())
