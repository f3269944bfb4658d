"""
Benchmark of the live node under a flood of oversized commands, next to a bare rclpy node.

Three processes on one domain, started by this script: ``sim`` (config/default.yaml, real
time, recording on into a temporary directory), a bare rclpy node that subscribes to
``/tuning/mode`` like the node does (reliable, depth 10; its callback only measures the
string) and publishes a stamped ``std_msgs/Header`` from a 100 Hz steady-clock timer (its
``frame_id`` the number of ticks so far, so that its rate needs no message to arrive), and a
flood publisher that sends ``std_msgs/String`` messages of ``--size`` characters (default
1 MB) on ``/tuning/mode`` as fast as it can for ``--duration`` s. Both nodes see the same
flood at the same time.

Printed for a quiet window and for the flood window:

* the node's loop rate (its ``ticks`` diagnostic over the stamps of two diagnostics reports),
  the publish-period error of ``joint_states`` (p50 / p99), the overruns it reports;
* the bare node's timer rate and period error from its stamps;
* the ratio bare rate / node rate (goal <= 2), the node's RSS (start, end, peak), the bag's
  growth (MB/s on disk), what the recorder dropped by its budget, the load average.

Usage::

    PYTHONPATH=. python3 bench/bench_flood.py [--duration 20] [--size 1000000]
                                              [--executor events|single] [--no-record]

Domain 29, localhost only, shifted by CRANE_TEST_DOMAIN_SHIFT (modulo 233) when it is set.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_node import percentile, period_errors, Probe, spin_bare, spin_both, stamp  # noqa: E402, E501

DOMAIN = (29 + int(os.environ.get('CRANE_TEST_DOMAIN_SHIFT', '0') or 0)) % 233
PERIOD = 0.01
GOAL_RATIO = 2.0


def _env():
    return dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(DOMAIN),
                PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get('PYTHONPATH'))
                                           if p))


def bare_node(executor_kind):
    """Child mode: subscribe to /tuning/mode as the node does; publish a Header at 100 Hz."""
    import rclpy
    from rclpy.clock import Clock, ClockType
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header, String

    rclpy.init()
    node = rclpy.create_node('bare_flood_node')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    publisher = node.create_publisher(Header, 'bare/ticks', qos)
    received = [0]
    ticks = [0]

    def on_mode(msg):
        if len(msg.data) > 1024:        # what the node checks first
            received[0] += 1

    node.create_subscription(String, 'tuning/mode', on_mode, qos)

    def tick():
        ticks[0] += 1
        publisher.publish(Header(stamp=node.get_clock().now().to_msg(), frame_id=str(ticks[0])))

    node.create_timer(PERIOD, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return spin_bare(node, executor_kind)


def flooder(duration, size):
    """Child mode: publish ``size``-character strings on /tuning/mode for ``duration`` s."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node('bench_flooder')
    publisher = node.create_publisher(
        String, 'tuning/mode', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    start = time.monotonic()
    while publisher.get_subscription_count() < 2 and time.monotonic() - start < 60.0:
        time.sleep(0.05)
    msg = String(data=(os.urandom(size // 2 + 1).hex())[:size])   # hardly compressible
    sent = 0
    start = time.monotonic()
    while time.monotonic() - start < duration:
        publisher.publish(msg)
        sent += 1
    took = time.monotonic() - start
    print(f'flood: {sent} messages of {size} characters in {took:.1f} s '
          f'({sent / took:.1f}/s, {sent * size / took / 1e6:.1f} MB/s)', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def rss_mb(pid):
    """Return the resident set size of a process, MB (0 when it is gone)."""
    try:
        with open(f'/proc/{pid}/status') as status:
            for line in status:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def tree_bytes(directory):
    """Return the bytes of every file under ``directory``."""
    total = 0
    for root, _, files in os.walk(directory):
        for name in files:
            try:
                total += os.path.getsize(os.path.join(root, name))
            except OSError:
                pass
    return total


def statuses(diagnostics, suffix):
    """Return [(stamp s, {key: value})] of the node's status named ``*: suffix``."""
    found = []
    for array in diagnostics:
        for status in array.status:
            if status.name.endswith(': ' + suffix):
                found.append((stamp(array.header.stamp), {kv.key: kv.value
                                                          for kv in status.values}))
    return found


def loop_rate(diagnostics):
    """Return (rate Hz, overruns) of the node from the first and last 'simulation' reports."""
    reports = statuses(diagnostics, 'simulation')
    if len(reports) < 2:
        return float('nan'), 0
    (t0, first), (t1, last) = reports[0], reports[-1]
    ticks = int(last['ticks']) - int(first['ticks'])
    return ticks / (t1 - t0), int(last['overruns']) - int(first['overruns'])


def stamp_figures(stamps, counts=None):
    """Return (rate Hz, p50 s, p99 s) of publication stamps (and the publisher's counts)."""
    if len(stamps) < 3:
        return float('nan'), float('nan'), float('nan')
    errors = period_errors(stamps, PERIOD)
    ticks = len(stamps) - 1 if counts is None else counts[-1] - counts[0]
    rate = ticks / (stamps[-1] - stamps[0])
    return rate, percentile(errors, 50), percentile(errors, 99)


def measure(probe, sim, bags, joints, bare, diagnostics, label, duration, action=None):
    """Spin ``duration`` s (running ``action`` first); print and return the window's figures."""
    joints.clear()
    bare.clear()
    diagnostics.clear()
    rss_start, disk_start = rss_mb(sim.pid), tree_bytes(bags)
    load = os.getloadavg()
    started = time.monotonic()
    child = action() if action else None
    peak = rss_start
    end = started + duration
    while time.monotonic() < end:
        spin_both([probe], 0.25)
        peak = max(peak, rss_mb(sim.pid))
    elapsed = time.monotonic() - started
    if child is not None:
        child.wait(timeout=60)
    rss_end, disk_end = rss_mb(sim.pid), tree_bytes(bags)
    rate, overruns = loop_rate(diagnostics)
    _, p50, p99 = stamp_figures([stamp(m.header.stamp) for m in joints])
    bare_rate, bare_p50, bare_p99 = stamp_figures([stamp(m.stamp) for m in bare],
                                                  [int(m.frame_id) for m in bare])
    recording = statuses(diagnostics, 'recording')
    dropped = recording[-1][1].get('budget_dropped', '?') if recording else '?'
    inputs = statuses(diagnostics, 'inputs')
    rejected = inputs[-1][1].get('rejected_commands', '?') if inputs else '?'
    written = recording[-1][1].get('written', '?') if recording else '?'
    ratio = bare_rate / rate if rate > 0 else float('inf')
    verdict = 'PASS' if ratio <= GOAL_RATIO else 'FAIL'
    print(f'{label}:\n'
          f'  node: loop {rate:.1f} Hz, {overruns} overrun(s), joint_states period error p50 '
          f'{p50 * 1e3:.2f} ms p99 {p99 * 1e3:.2f} ms\n'
          f'  bare rclpy node: timer {bare_rate:.1f} Hz, period error p50 {bare_p50 * 1e3:.2f} '
          f'ms p99 {bare_p99 * 1e3:.2f} ms\n'
          f'  ratio bare / node rate {ratio:.2f} (goal <= {GOAL_RATIO:g}: {verdict})\n'
          f'  node RSS {rss_start:.0f} -> {rss_end:.0f} MB (peak {peak:.0f} MB); bag growth '
          f'{(disk_end - disk_start) / elapsed / 1e6:.3f} MB/s; dropped by the budget '
          f'(total) {dropped}; {written} message(s) written; the node counted {rejected} '
          f'rejection(s) in all\n'
          f'  load average {load[0]:.2f} at the start, {os.getloadavg()[0]:.2f} at the end',
          flush=True)
    return ratio <= GOAL_RATIO


def run(args):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    with tempfile.TemporaryDirectory(prefix='bench_flood_') as bags:
        record = ['-p', 'record.enabled:=true', '-p', f'record.directory:={bags}'] \
            if args.record else []
        sim = subprocess.Popen(
            [sys.executable, '-m', 'crane_absorber.tools.sim', '--executor', args.executor,
             '--ros-args', '-p', 'publish.status_period:=0.0', *record,
             '--log-level', 'error'], env=_env(), stdin=subprocess.DEVNULL)
        children = [sim, subprocess.Popen(
            [sys.executable, __file__, '--bare', '--executor', args.executor], env=_env(),
            stdin=subprocess.DEVNULL)]
        probe = Probe(rclpy, DOMAIN)
        try:
            joints, bare, diagnostics = [], [], []
            deep = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
            probe.node.create_subscription(JointState, '/joint_states', joints.append, deep)
            probe.node.create_subscription(Header, '/bare/ticks', bare.append, deep)
            probe.subscribe(DiagnosticArray, '/diagnostics', diagnostics.append)
            start = time.monotonic()
            while not (joints and bare and diagnostics) and time.monotonic() - start < 60.0:
                spin_both([probe], 0.1)
            spin_both([probe], 3.0)                      # warm-up
            print(f'recording: {"on" if args.record else "off"}; executor {args.executor}',
                  flush=True)
            measure(probe, sim, bags, joints, bare, diagnostics, 'quiet (reference)', 5.0)

            def flood():
                child = subprocess.Popen(
                    [sys.executable, __file__, '--flood', str(args.duration), str(args.size)],
                    env=_env(), stdin=subprocess.DEVNULL)
                children.append(child)
                return child
            passed = measure(probe, sim, bags, joints, bare, diagnostics,
                             f'flood of {args.size}-character strings on /tuning/mode',
                             args.duration + 1.0, flood)
        finally:
            for child in children:
                if child.poll() is None:
                    child.terminate()
                try:
                    child.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    child.kill()
            probe.close()
    return 0 if passed else 1


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=20.0, help='flood length, s')
    parser.add_argument('--size', type=int, default=1_000_000, help='characters per string')
    parser.add_argument('--executor', choices=('events', 'single'), default='events')
    parser.add_argument('--no-record', dest='record', action='store_false')
    parser.add_argument('--bare', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--flood', nargs=2, metavar=('SECONDS', 'SIZE'), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.bare:
        return bare_node(args.executor)
    if args.flood:
        return flooder(float(args.flood[0]), int(args.flood[1]))
    return run(args)


if __name__ == '__main__':
    sys.exit(main())
