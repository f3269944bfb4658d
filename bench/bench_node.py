"""
Benchmark of the live node, ratios measured in one run on this machine.

Three figures, each against its goal:

1. CPU of the node at the defaults (config/default.yaml, real time) against a bare rclpy node
   that publishes one stamped message at the node's telemetry rate with the same executor
   and spin loop. Both run at the same time, as separate processes, so they see the same
   machine load; CPU is read from /proc/<pid>/stat. Goal: ratio <= 2.
2. Publish-period error of joint_states, p50 and p99 of |stamp interval - period| (the stamps
   are taken at publication), and the same for the bare publisher. Goal: p99 <= 3 ms.
3. The highest real-time factor the node sustains with every publisher on and a subscriber
   on every topic: the real_time_factor parameter is raised through the SetParameters
   service (what ``ros2 param set`` uses) and a level counts as sustained when the simulated
   time advances at >= 97 % of it with no overrun over a measurement window. Also reported:
   the as-fast-as-possible rate. Goal: >= 50x.

Usage::

    PYTHONPATH=. python3 bench/bench_node.py [--duration 15] [--executor events|single]
                                             [--config default|spatial|NAME|PATH]
                                             [--foxglove PORT] [--estimator]

``--config spatial`` measures the node with the spatial model (config/spatial.yaml: wind from
45 deg, both sway angles, the extra joints and axis topics) against the same bare publisher.

``--foxglove PORT`` runs the node with its Foxglove server on (``foxglove.port``, needs
foxglove-sdk) and a Foxglove WebSocket client in the benchmark subscribed to every channel it
serves (scene, transforms, telemetry, amplitudes, status); the CPU figure is then the node's
with Foxglove on, reported against the same goal for comparison (the goal is for Foxglove
off).

``--estimator`` runs the node with its sway estimator on (``estimator.enabled:=true``) and
retuning from the measurement (``tuning.source:=measured``, ``tuning.mode:=den_hartog``), fed
by the benchmark at 100 Hz on ``measured/sway`` (sensor_msgs/JointState stamped when sent):
the payload swing of a second engine, the "real" crane (6000 kg on an effective 22 m where the
node believes 5000 kg on 20 m), started at 0.03 rad and pushed by random gusts. The CPU figure
is then the node's with the estimator on (samples taken by the tick, an estimate on a worker
at 2 Hz), against the same bare publisher and the same goal. Also printed: the samples the
node accepted, the estimates it published and the last one.

Domains 25 (node) and 26 (bare publisher), localhost only; both shifted by
CRANE_TEST_DOMAIN_SHIFT (modulo 233) when it is set, as the DDS tests are.
"""

import argparse
import math
import os
from pathlib import Path
import subprocess
import sys
import time

REPO = Path(__file__).resolve().parents[1]
DOMAIN_SHIFT = int(os.environ.get('CRANE_TEST_DOMAIN_SHIFT', '0') or 0)
NODE_DOMAIN, BARE_DOMAIN = (25 + DOMAIN_SHIFT) % 233, (26 + DOMAIN_SHIFT) % 233
TELEMETRY_RATE = 100.0         # Hz, the default publish.rate (joint_states) and loop_rate


def spin_bare(node, executor_kind):
    """Spin a bare child node on the chosen executor until a signal; return 0."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from crane_absorber.ros.node import spin

    if executor_kind == 'events':
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        spin(node, executor)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def bare_publisher(rate, executor_kind):
    """Child mode: a node that only publishes a std_msgs/Header at ``rate`` Hz."""
    import rclpy
    from rclpy.clock import Clock, ClockType
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Header

    sys.path.insert(0, str(REPO))
    rclpy.init()
    node = rclpy.create_node('bare_publisher')
    publisher = node.create_publisher(
        Header, 'joint_states', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    def tick():
        publisher.publish(Header(stamp=node.get_clock().now().to_msg()))

    node.create_timer(1.0 / rate, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return spin_bare(node, executor_kind)


def cpu_seconds(pid):
    """Return the CPU time (utime + stime) of a process, s."""
    with open(f'/proc/{pid}/stat') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def percentile(values, q):
    ordered = sorted(values)
    index = min(len(ordered) - 1, max(0, int(round(q / 100.0 * (len(ordered) - 1)))))
    return ordered[index]


def period_errors(stamps, period):
    intervals = [b - a for a, b in zip(stamps, stamps[1:])]
    return [abs(d - period) for d in intervals]


class Probe:
    """Subscribers in one domain, spun by the benchmark."""

    def __init__(self, rclpy, domain):
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f'bench_probe_{domain}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def subscribe(self, msg_type, topic, callback):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.node.create_subscription(
            msg_type, topic, callback,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


def spin_both(probes, duration):
    end = time.monotonic() + duration
    while time.monotonic() < end:
        for probe in probes:
            probe.executor.spin_once(timeout_sec=0.002)


def stamp(msg_stamp):
    return msg_stamp.sec + msg_stamp.nanosec * 1e-9


def start_processes(executor_kind, config='default', foxglove_port=0, with_estimator=False):
    """Start the node (``config``) and the bare publisher, each on its domain."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get('PYTHONPATH'))
                                          if p))
    node_cmd = [sys.executable, '-m', 'crane_absorber.tools.sim', '--executor', executor_kind,
                '--config', config, '--ros-args', '-p', 'publish.status_period:=0.0',
                '--log-level', 'warn']
    if foxglove_port:
        node_cmd[-2:-2] = ['-p', f'foxglove.port:={foxglove_port}']
    if with_estimator:
        node_cmd[-2:-2] = ['-p', 'estimator.enabled:=true', '-p', 'tuning.source:=measured',
                           '-p', 'tuning.mode:=den_hartog']
    bare_cmd = [sys.executable, __file__, '--bare-publisher', '--executor', executor_kind]
    node_proc = subprocess.Popen(node_cmd, env=dict(env, ROS_DOMAIN_ID=str(NODE_DOMAIN)),
                                 stdin=subprocess.DEVNULL)
    bare_proc = subprocess.Popen(bare_cmd, env=dict(env, ROS_DOMAIN_ID=str(BARE_DOMAIN)),
                                 stdin=subprocess.DEVNULL)
    return node_proc, bare_proc


def subscribe_all(node_probe, bare_probe):
    """Subscribe to every topic of the node and to the bare publisher; return the lists."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Header
    from visualization_msgs.msg import MarkerArray

    streams = {'joints': [], 'bare': [], 'diagnostics': []}
    node_probe.subscribe(JointState, '/joint_states',
                         lambda m: streams['joints'].append(stamp(m.header.stamp)))
    node_probe.subscribe(DiagnosticArray, '/diagnostics', streams['diagnostics'].append)
    for msg_type, topic in ((Float64, '/payload/swing_amplitude'),
                            (Float64, '/absorber/swing_amplitude'),
                            (Float64, '/baseline/swing_amplitude'),
                            (PointStamped, '/payload/position'),
                            (MarkerArray, '/markers'),
                            (Vector3Stamped, '/payload/swing_amplitude_axes'),
                            (Vector3Stamped, '/baseline/swing_amplitude_axes'),
                            (PointStamped, '/suspension/position')):
        node_probe.subscribe(msg_type, topic, lambda m: None)
    bare_probe.subscribe(Header, '/joint_states',
                         lambda m: streams['bare'].append(stamp(m.stamp)))
    probes = [node_probe, bare_probe]
    start = time.monotonic()
    while (not streams['joints'] or not streams['bare']) and time.monotonic() - start < 60.0:
        spin_both(probes, 0.1)
    if not streams['joints'] or not streams['bare']:
        raise RuntimeError('the node or the bare publisher did not start within 60 s')
    spin_both(probes, 3.0)          # warm-up
    return streams


def cpu_and_period(procs, probes, streams, duration):
    """Figures 1 and 2: CPU of both processes and their publish-period errors, together."""
    joint_stamps, bare_stamps = streams['joints'], streams['bare']
    joint_stamps.clear()
    bare_stamps.clear()
    cpu0 = [cpu_seconds(proc.pid) for proc in procs]
    wall0 = time.monotonic()
    spin_both(probes, duration)
    wall = time.monotonic() - wall0
    cpu1 = [cpu_seconds(proc.pid) for proc in procs]
    period = 1.0 / TELEMETRY_RATE
    return {'node_cpu': (cpu1[0] - cpu0[0]) / wall, 'bare_cpu': (cpu1[1] - cpu0[1]) / wall,
            'node_err': period_errors(joint_stamps, period),
            'bare_err': period_errors(bare_stamps, period),
            'counts': (len(joint_stamps), len(bare_stamps)), 'wall': wall}


SWAY_RATE = 100.0          # Hz, the measured sway the benchmark feeds to the estimator
REAL_CRANE = {'payload.mass': 6000.0, 'payload.cable_length': 22.0,
              'hoist.target_length': 22.0, 'payload.initial_angle': 0.03,
              'force.amplitude': 0.0, 'tuning.mode': 'manual'}


def real_sway(duration, seed=7):
    """Return ``duration`` s of the real crane's payload swing at SWAY_RATE, rad (gusts)."""
    import random

    from crane_absorber.live.engine import LiveSim

    real = LiveSim(REAL_CRANE)
    rng = random.Random(seed)
    steps = int(round(1.0 / (SWAY_RATE * real.step)))
    gust_every = int(round(0.25 * SWAY_RATE))           # a new gust force every 0.25 s
    angles = []
    for k in range(int(duration * SWAY_RATE)):
        if k % gust_every == 0:
            real.submit_input('external_force', (rng.gauss(0.0, 1200.0), 0.0, 0.0))
        real.run(steps)
        angles.append(float(real.state[0]))
    return angles


class SwayFeeder:
    """Publish the real crane's swing on measured/sway at SWAY_RATE from the probe node."""

    def __init__(self, probe, angles):
        from rclpy.clock import Clock, ClockType
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node, self.angles, self.sent = probe.node, angles, 0
        self.estimates = []
        self._msg_type = JointState
        self._start = None
        self._publisher = self.node.create_publisher(
            JointState, '/measured/sway', QoSProfile(depth=50,
                                                     reliability=ReliabilityPolicy.BEST_EFFORT))
        probe.subscribe(Float64MultiArray, '/estimator/estimate', self.estimates.append)
        self.node.create_timer(1.0 / SWAY_RATE, self._send,
                               clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _send(self):
        now = self.node.get_clock().now()
        if self._start is None:
            self._start = now.nanoseconds
        k = int(round((now.nanoseconds - self._start) * 1e-9 * SWAY_RATE))   # the sway's own
        msg = self._msg_type(name=['payload_swing'],                          # time line: a
                             position=[self.angles[k % len(self.angles)]])    # late send is
        msg.header.stamp = now.to_msg()                                       # not stretched
        self._publisher.publish(msg)
        self.sent += 1

    def summary(self):
        """Return what the node made of the sway: a dict of counts and the last estimate."""
        from crane_absorber.ros.estimator import FIELDS
        last = dict(zip(FIELDS, self.estimates[-1].data)) if self.estimates else {}
        return {'sent': self.sent, 'estimates': len(self.estimates), 'last': last}


class FoxgloveClient:
    """A Foxglove WebSocket client subscribed to every channel; a thread counts messages."""

    def __init__(self, port, timeout=60.0):
        import json
        import threading
        from websockets.sync.client import connect

        deadline = time.monotonic() + timeout
        while True:
            try:
                self.ws = connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                                  max_size=None, open_timeout=5.0)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        self.count = 0
        self.topics = []
        channels = []
        while len(channels) < 5 and time.monotonic() < deadline:
            message = self.ws.recv(timeout=5.0)
            if isinstance(message, str) and json.loads(message)['op'] == 'advertise':
                channels += json.loads(message)['channels']
        self.topics = sorted(c['topic'] for c in channels)
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': i, 'channelId': c['id']} for i, c in enumerate(channels)]}))
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        try:
            for message in self.ws:
                if isinstance(message, bytes):
                    self.count += 1
        except Exception:       # noqa: BLE001 - the node ended the connection
            pass

    def close(self):
        self.ws.close()
        self._thread.join(10.0)


def rtf_sweep(node_probe, diagnostics):
    """Figure 3: the highest sustained real-time factor, and the as-fast-as-possible one."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    client = node_probe.node.create_client(SetParameters, '/crane_absorber/set_parameters')
    client.wait_for_service(timeout_sec=10.0)

    def set_parameter(name, value):
        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()])
        future = client.call_async(request)
        node_probe.executor.spin_until_future_complete(future, timeout_sec=10.0)
        return future.result().results[0].successful

    def sim_figures():
        status = next(s for s in diagnostics[-1].status if s.name.endswith('simulation'))
        values = {kv.key: kv.value for kv in status.values}
        return (stamp(diagnostics[-1].header.stamp), float(values['sim_time']),
                int(values['overruns']))

    def measure(window):
        set_parameter('publish.diagnostics_rate', 2.0)
        spin_both([node_probe], 1.5)                    # settle
        first = sim_figures()
        spin_both([node_probe], window)
        last = sim_figures()
        return (last[1] - first[1]) / (last[0] - first[0]), last[2] - first[2]

    def sustained(factor):
        assert set_parameter('real_time_factor', float(factor))
        achieved, overruns = measure(3.0)
        ok = achieved >= 0.97 * factor and overruns == 0
        print(f'  real_time_factor {factor:7.1f}: achieved {achieved:7.1f}, '
              f'overruns {overruns}  {"sustained" if ok else "NOT sustained"}', flush=True)
        return ok

    print('real-time factor sweep (all publishers on):', flush=True)
    passed, failed = 1.0, None
    for factor in (25.0, 50.0, 100.0, 200.0, 400.0, 800.0):
        if sustained(factor):
            passed = factor
        else:
            failed = factor
            break
    if failed is not None:
        for _ in range(3):
            middle = round(0.5 * (passed + failed))
            if middle in (passed, failed):
                break
            if sustained(middle):
                passed = middle
            else:
                failed = middle
    assert set_parameter('as_fast_as_possible', True)
    afap, _ = measure(3.0)
    return passed, afap


def report(executor_kind, figures, passed, afap, config='default', foxglove=None,
           sway=None):
    """Print the three figures against their goals; return the exit status."""
    node_cpu, bare_cpu = figures['node_cpu'], figures['bare_cpu']
    ratio = node_cpu / bare_cpu if bare_cpu > 0 else float('inf')
    node_err, bare_err = figures['node_err'], figures['bare_err']
    p50, p99 = percentile(node_err, 50) * 1e3, percentile(node_err, 99) * 1e3
    b50, b99 = percentile(bare_err, 50) * 1e3, percentile(bare_err, 99) * 1e3
    counts = figures['counts']
    print()
    print(f'config: {config}; executor: {executor_kind}; '
          f'measurement window {figures["wall"]:.1f} s; {counts[0]} joint_states, '
          f'{counts[1]} bare messages')
    if foxglove is not None:
        print(f'Foxglove on: a client subscribed to {", ".join(foxglove["topics"])} received '
              f'{foxglove["messages"]} messages in the window '
              f'({foxglove["messages"] / figures["wall"]:.0f} per s)')
    if sway is not None:
        last = sway['last']
        print(f'estimator on: {sway["window_sent"]} sway samples sent at {SWAY_RATE:g} Hz in the '
              f'window, {sway["window_estimates"]} estimates published; in all '
              f'{sway["sent"]} sent, {sway["estimates"]} estimates, the last: '
              f'{last.get("samples", 0):.0f} bins, cable length '
              f'{last.get("cable_length_m", float("nan")):.2f} m '
              f'(sd {math.sqrt(last.get("cable_length_var", float("nan"))):.2f} m, '
              f'real crane 22 m)')
    print(f'CPU: node {node_cpu * 100:.2f} %, bare publisher {bare_cpu * 100:.2f} % of one '
          f'core at {TELEMETRY_RATE:g} Hz -> ratio {ratio:.2f} (goal <= 2)  '
          f'{"PASS" if ratio <= 2.0 else "FAIL"}')
    print(f'publish-period error of joint_states: p50 {p50:.3f} ms, p99 {p99:.3f} ms '
          f'(goal p99 <= 3 ms)  {"PASS" if p99 <= 3.0 else "FAIL"};  '
          f'bare publisher p50 {b50:.3f} ms, p99 {b99:.3f} ms')
    print(f'highest sustained real-time factor with telemetry on: {passed:g}x '
          f'(goal >= 50x)  {"PASS" if passed >= 50 else "FAIL"};  as fast as possible: '
          f'{afap:.1f}x')
    return 0 if ratio <= 2.0 and p99 <= 3.0 and passed >= 50 else 1


def run(duration, executor_kind, config='default', foxglove_port=0, with_estimator=False):
    """Measure the three figures (see the module docstring); return the exit status."""
    import rclpy

    angles = real_sway(duration + 240.0) if with_estimator else None   # before the node
    node_proc, bare_proc = start_processes(executor_kind, config, foxglove_port,
                                           with_estimator)
    node_probe = Probe(rclpy, NODE_DOMAIN)
    bare_probe = Probe(rclpy, BARE_DOMAIN)
    client, foxglove, feeder, sway = None, None, None, None
    try:
        if with_estimator:
            feeder = SwayFeeder(node_probe, angles)
        streams = subscribe_all(node_probe, bare_probe)
        if foxglove_port:
            client = FoxgloveClient(foxglove_port)
            spin_both([node_probe, bare_probe], 2.0)        # the subscriptions settle
        before = client.count if client else 0
        fed = feeder.summary() if feeder else None
        figures = cpu_and_period((node_proc, bare_proc), [node_probe, bare_probe], streams,
                                 duration)
        if client:
            foxglove = {'topics': client.topics, 'messages': client.count - before}
        if feeder:
            sway = feeder.summary()
            sway['window_sent'] = sway['sent'] - fed['sent']
            sway['window_estimates'] = sway['estimates'] - fed['estimates']
        bare_proc.terminate()
        passed, afap = rtf_sweep(node_probe, streams['diagnostics'])
        node_proc.terminate()
    finally:
        if client is not None:
            client.close()
        for proc in (node_proc, bare_proc):
            if proc.poll() is None:
                proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        node_probe.close()
        bare_probe.close()
    return report(executor_kind, figures, passed, afap, config, foxglove, sway)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=15.0,
                        help='CPU/period measurement window, s (default %(default)s)')
    parser.add_argument('--executor', choices=('events', 'single'), default='events')
    parser.add_argument('--config', default='default',
                        help="the node's config: a name in config/ or a parameters file "
                             '(default %(default)s)')
    parser.add_argument('--foxglove', type=int, default=0, metavar='PORT',
                        help="the node's Foxglove server on this port, with a client "
                             'subscribed to every channel (default: off)')
    parser.add_argument('--estimator', action='store_true',
                        help="the node's sway estimator on, fed the measured sway of a second "
                             'engine at 100 Hz, retuning from it (default: off)')
    parser.add_argument('--bare-publisher', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--rate', type=float, default=TELEMETRY_RATE, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.bare_publisher:
        return bare_publisher(args.rate, args.executor)
    return run(args.duration, args.executor, args.config, args.foxglove, args.estimator)


if __name__ == '__main__':
    sys.exit(main())
