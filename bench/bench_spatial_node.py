"""
Benchmark of the live node with the spatial model against the planar one, in one run.

The node runs in its own process (``python -m crane_absorber.tools.sim``, the default
tri-pendulum crane, every publisher at its default rate, ``publish_clock: true`` so that the
message stamps are simulated time), as ``bench_node.py`` runs it; this process subscribes to
every topic it publishes. For each model (``model.spatial`` false, then true; the spatial one
with the side force at 45 deg), two figures over the measurement window:

1. As fast as possible (``as_fast_as_possible: true``): simulated seconds per wall second,
   from the joint_states stamps, with the telemetry published on the wall-clock schedule.
2. Sustained at ``--factor`` (default 50) times real time: the same rate against the factor,
   and the overruns of the loop (the node's ``simulation`` diagnostic). Goal: >= 97 % of the
   factor with no overrun.

The ratio spatial / planar of the as-fast-as-possible rates is printed. The messages received
are counted, so the figures are with the telemetry really going out.

Usage::

    PYTHONPATH=. python3 bench/bench_spatial_node.py [--duration 10] [--factor 50]

Domain 27, localhost only, shifted by CRANE_TEST_DOMAIN_SHIFT (modulo 233) when it is set.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import time

REPO = Path(__file__).resolve().parents[1]
DOMAIN = (27 + int(os.environ.get('CRANE_TEST_DOMAIN_SHIFT', '0') or 0)) % 233


def measure(rclpy, spatial, afap, factor, duration):
    """Run one node process; return (simulated s per wall s, overruns, messages received)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from visualization_msgs.msg import MarkerArray

    args = ['model.spatial:=' + str(spatial).lower(), f'as_fast_as_possible:={str(afap).lower()}',
            f'real_time_factor:={float(factor)}', 'publish_clock:=true',
            'publish.status_period:=0.0', 'publish.diagnostics_rate:=2.0']
    if spatial:
        args.append('force.heading:=0.785398')
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(DOMAIN),
               PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get('PYTHONPATH'))
                                          if p))
    cmd = [sys.executable, '-m', 'crane_absorber.tools.sim', '--ros-args', '--log-level',
           'warn'] + [a for arg in args for a in ('-p', arg)]
    proc = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    probe = rclpy.create_node('bench_spatial_probe', context=context)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    received = [0]
    joints, overruns = [], []

    def count(_msg):
        received[0] += 1

    def on_joints(msg):
        received[0] += 1
        joints.append((time.monotonic(), msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9))

    def on_diagnostics(msg):
        received[0] += 1
        for status in msg.status:
            for kv in status.values:
                if kv.key == 'overruns':
                    overruns.append(int(kv.value))

    probe.create_subscription(JointState, 'joint_states', on_joints, qos)
    probe.create_subscription(DiagnosticArray, 'diagnostics', on_diagnostics, qos)
    for msg_type, topic in ((Float64, 'payload/swing_amplitude'),
                            (Float64, 'absorber/swing_amplitude'),
                            (Float64, 'baseline/swing_amplitude'),
                            (Vector3Stamped, 'payload/swing_amplitude_axes'),
                            (Vector3Stamped, 'baseline/swing_amplitude_axes'),
                            (PointStamped, 'payload/position'),
                            (PointStamped, 'suspension/position'),
                            (MarkerArray, 'markers')):
        probe.create_subscription(msg_type, topic, count, qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    try:
        end = time.monotonic() + 30.0                      # start-up and discovery
        while not (joints and overruns) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if not joints:
            raise RuntimeError('the node published nothing within 30 s')
        end = time.monotonic() + 2.0                       # warm-up
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        first, got, over = len(joints), received[0], overruns[-1]
        end = time.monotonic() + duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        window = joints[first - 1:]
        rate = (window[-1][1] - window[0][1]) / (window[-1][0] - window[0][0])
        return rate, overruns[-1] - over, received[0] - got
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=context)
        proc.terminate()
        proc.wait(timeout=20)


def main(argv=None):
    """Measure the planar and the spatial node; print the figures; 0 if the goals are met."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[1])
    parser.add_argument('--duration', type=float, default=10.0, help='window per figure, s')
    parser.add_argument('--factor', type=float, default=50.0,
                        help='real-time factor to sustain (goal), default 50')
    args = parser.parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy

    results = {}
    for spatial in (False, True):
        name = 'spatial' if spatial else 'planar'
        afap, _, afap_msgs = measure(rclpy, spatial, True, 1.0, args.duration)
        held, overruns, held_msgs = measure(rclpy, spatial, False, args.factor, args.duration)
        results[name] = (afap, held, overruns)
        print(f'{name:8s}: as fast as possible {afap:7.1f} simulated s per wall s '
              f'({afap_msgs} messages received); at {args.factor:g}x: {held:6.1f}x achieved, '
              f'{overruns} overruns ({held_msgs} messages)', flush=True)
    ratio = results['spatial'][0] / results['planar'][0]
    print(f'as fast as possible, spatial / planar: {ratio:.2f}')
    afap, held, overruns = results['spatial']
    ok = afap >= args.factor and held >= 0.97 * args.factor and overruns == 0
    print(f'spatial node >= {args.factor:g}x real time with all telemetry: '
          f'{"PASS" if ok else "FAIL"}')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
