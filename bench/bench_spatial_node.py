"""
Benchmark of the live node with the spatial model against the planar one, in one run.

The node runs in this process (the default tri-pendulum crane, every publisher at its default
rate) with a probe node subscribed to every topic it publishes, on one executor. For each
model (``model.spatial`` false, then true), two figures:

1. As fast as possible (``as_fast_as_possible: true``): simulated seconds per wall second
   over the measurement window, with the telemetry published on the wall-clock schedule.
2. Sustained at ``--factor`` (default 50) times real time: the simulated time over the window
   against the requested factor, and the overruns (the loop could not keep up) counted by
   the node's pacer. Goal: >= 97 % of the factor with no overrun.

The ratio spatial / planar of the as-fast-as-possible rates is printed. Telemetry received
by the probe is counted, so the figures are with the messages really going out.

Usage::

    PYTHONPATH=. python3 bench/bench_spatial_node.py [--duration 10] [--factor 50]

Domain 27, localhost only, shifted by CRANE_TEST_DOMAIN_SHIFT (modulo 233) when it is set.
"""

import argparse
import os
from pathlib import Path
import sys
import time

REPO = Path(__file__).resolve().parents[1]
DOMAIN = (27 + int(os.environ.get('CRANE_TEST_DOMAIN_SHIFT', '0') or 0)) % 233


def measure(rclpy, spatial, afap, factor, duration):
    """Run one node; return (simulated s per wall s, overruns, messages received)."""
    from crane_absorber.ros.node import CraneAbsorberNode
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from visualization_msgs.msg import MarkerArray

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    overrides = [Parameter('model.spatial', value=spatial),
                 Parameter('as_fast_as_possible', value=afap),
                 Parameter('real_time_factor', value=float(factor)),
                 Parameter('force.amplitude', value=800.0),
                 Parameter('publish.status_period', value=0.0)]
    if spatial:
        overrides.append(Parameter('force.heading', value=0.785398))
    node = CraneAbsorberNode(context=context, parameter_overrides=overrides)
    probe = rclpy.create_node('bench_probe', context=context)
    received = [0]

    def count(_msg):
        received[0] += 1

    for msg_type, topic in ((JointState, 'joint_states'), (Float64, 'payload/swing_amplitude'),
                            (Float64, 'absorber/swing_amplitude'),
                            (Float64, 'baseline/swing_amplitude'),
                            (Vector3Stamped, 'payload/swing_amplitude_axes'),
                            (Vector3Stamped, 'baseline/swing_amplitude_axes'),
                            (PointStamped, 'payload/position'),
                            (PointStamped, 'suspension/position'),
                            (MarkerArray, 'markers')):
        probe.create_subscription(msg_type, topic, count, 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(probe)
    try:
        end = time.monotonic() + 2.0                       # warm-up and discovery
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        sim_start, wall_start = node.sim.t, time.monotonic()
        overruns, got = node._pacer.overruns, received[0]
        end = wall_start + duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        wall = time.monotonic() - wall_start
        rate = (node.sim.t - sim_start) / wall
        return rate, node._pacer.overruns - overruns, received[0] - got
    finally:
        executor.remove_node(node)
        executor.remove_node(probe)
        node.destroy_node()
        probe.destroy_node()
        executor.shutdown()
        rclpy.shutdown(context=context)


def main(argv=None):
    """Measure the planar and the spatial node; print the figures; 0 if the goals are met."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[1])
    parser.add_argument('--duration', type=float, default=10.0, help='window per figure, s')
    parser.add_argument('--factor', type=float, default=50.0,
                        help='real-time factor to sustain (goal), default 50')
    args = parser.parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    sys.path.insert(0, str(REPO))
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
