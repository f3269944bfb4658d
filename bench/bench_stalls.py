"""
Benchmark of the live node under retunes and command floods (issue 9): period error.

Starts ``sim`` (config/default.yaml, real time) as a process and measures the publish-period
error of ``joint_states``, |stamp interval - 10 ms| (the stamps are taken at publication),
p50 / p99 / max, in three windows, each against the goal p99 <= 3 ms:

1. ``tuning.mode`` switched to ``optimal`` through the SetParameters service (what
   ``ros2 param set`` uses; the call's duration is printed too), then a hoist 20 -> 30 m in
   ``optimal`` (21 grid lengths retuned), then a switch to ``den_hartog``.
2. 10 000 ``hoist_length`` messages published as fast as possible (reliable, depth 10, like
   ``ros2 topic pub``), alternating 20.0 / 20.5 m.
3. 10 000 ``tuning/damping`` messages as fast as possible (manual mode).
4. The retune child killed (``--kills`` SIGKILLs, default 2, each of a new child, while the
   hoist goes back to 20 m in ``den_hartog``), then window 1 again towards 12 m: the p99
   after the kills beside the p99 of window 1 before them (and the quiet reference); the
   ``tuning`` diagnostic's level, death count and message are printed after the kills.
   With ``--only child-killed``: the quiet reference, window 1 (the "before") and this.

Also printed: the overruns and dropped simulated time the node reports in its diagnostics,
and the p99 of the stamp intervals themselves (``period p99``).

Usage::

    PYTHONPATH=. python3 bench/bench_stalls.py [--executor events|single]
        [--only child-killed] [--kills 2]

Domain 27, localhost only, shifted by CRANE_TEST_DOMAIN_SHIFT (modulo 233) when it is set.
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_node import percentile, period_errors, Probe, spin_both, stamp  # noqa: E402

DOMAIN = (27 + int(os.environ.get('CRANE_TEST_DOMAIN_SHIFT', '0') or 0)) % 233
PERIOD = 0.01
FLOOD = 10_000
GOAL_P99 = 3e-3


def start_node(executor_kind):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(DOMAIN),
               PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get('PYTHONPATH'))
                                          if p))
    command = [sys.executable, '-m', 'crane_absorber.tools.sim', '--executor', executor_kind,
               '--ros-args', '-p', 'publish.status_period:=0.0', '-p', 'hoist.max_speed:=1.0',
               '--log-level', 'warn']
    return subprocess.Popen(command, env=env, stdin=subprocess.DEVNULL)


def loop_figures(diagnostics):
    """Return {key: value} of the node's 'simulation' status in the latest diagnostics."""
    for status in diagnostics[-1].status:
        if status.name.endswith(': simulation'):
            return {kv.key: kv.value for kv in status.values}
    return {}


def tuning_figures(diagnostics):
    """Return (level, message, {key: value}) of the 'tuning' status in the latest diagnostics."""
    for status in diagnostics[-1].status:
        if status.name.endswith(': tuning'):
            level = status.level[0] if isinstance(status.level, bytes) else status.level
            return level, status.message, {kv.key: kv.value for kv in status.values}
    return None, '', {}


def retune_children(parent):
    """Return the process ids of the retune children of process ``parent`` (from /proc)."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
            command = (entry / 'cmdline').read_bytes()
        except OSError:
            continue
        if int(stat.rsplit(')', 1)[1].split()[1]) == parent and \
                b'crane_absorber.live.child' in command:
            found.append(int(entry.name))
    return found


def set_parameter(probe, name, value):
    """Call /crane_absorber/set_parameters; return (successful, seconds the call took)."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    client = probe.node.create_client(SetParameters, '/crane_absorber/set_parameters')
    assert client.wait_for_service(timeout_sec=30.0)
    start = time.perf_counter()
    future = client.call_async(SetParameters.Request(
        parameters=[Parameter(name, value=value).to_parameter_msg()]))
    probe.executor.spin_until_future_complete(future, timeout_sec=60.0)
    took = time.perf_counter() - start
    probe.node.destroy_client(client)
    return future.result().results[0].successful, took


def get_parameter(probe, name):
    """Return the value of the node's parameter ``name`` (GetParameters)."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python
    client = probe.node.create_client(GetParameters, '/crane_absorber/get_parameters')
    assert client.wait_for_service(timeout_sec=30.0)
    future = client.call_async(GetParameters.Request(names=[name]))
    probe.executor.spin_until_future_complete(future, timeout_sec=60.0)
    probe.node.destroy_client(client)
    return parameter_value_to_python(future.result().values[0])


def figures(stamps, label, diagnostics, before):
    errors = period_errors(stamps, PERIOD)
    after = loop_figures(diagnostics)
    overruns = int(after.get('overruns', 0)) - int(before.get('overruns', 0))
    dropped = float(after.get('dropped_time', 0)) - float(before.get('dropped_time', 0))
    p50, p99, worst = (percentile(errors, 50), percentile(errors, 99), max(errors))
    intervals = [b - a for a, b in zip(stamps, stamps[1:])]
    verdict = 'PASS' if p99 <= GOAL_P99 else 'FAIL'
    print(f'{label}: {len(stamps)} joint_states, period error p50 {p50 * 1e3:.3f} ms, '
          f'p99 {p99 * 1e3:.3f} ms, max {worst * 1e3:.2f} ms (period p99 '
          f'{percentile(intervals, 99) * 1e3:.2f} ms, max {max(intervals) * 1e3:.2f} ms); '
          f'{overruns} overrun(s), {dropped:.3f} s dropped (goal p99 <= 3 ms: {verdict})',
          flush=True)
    return p99 <= GOAL_P99


def window(probe, stamps, diagnostics, label, action, settle):
    """Run ``action()``, then spin ``settle`` s; print the figures of that window."""
    spin_both([probe], 1.0)
    before = loop_figures(diagnostics)
    stamps.clear()
    action()
    spin_both([probe], settle)
    return figures(list(stamps), label, diagnostics, before)


def retune_scenario(probe, stamps, diagnostics, hoist, target=30.0, label=''):
    def switch_and_hoist():
        ok, took = set_parameter(probe, 'tuning.mode', 'optimal')
        print(f'set tuning.mode optimal: successful {ok}, the call took {took * 1e3:.1f} ms',
              flush=True)
        spin_both([probe], 3.0)
        hoist.publish(hoist.msg_type(data=target))
        spin_both([probe], 14.0)
        ok, took = set_parameter(probe, 'tuning.mode', 'den_hartog')
        print(f'set tuning.mode den_hartog: successful {ok}, the call took '
              f'{took * 1e3:.1f} ms', flush=True)
    start = get_parameter(probe, 'hoist.target_length')
    return window(probe, stamps, diagnostics,
                  f'{label}mode switch + hoist {start:g} -> {target:g} m in optimal',
                  switch_and_hoist, 3.0)


def print_tuning(diagnostics, when):
    level, message, values = tuning_figures(diagnostics)
    names = {0: 'OK', 1: 'WARN', 2: 'ERROR'}
    print(f'  tuning diagnostic {when}: level {names.get(level, level)}, retune_process_deaths '
          f"{values.get('retune_process_deaths')}, retune_process "
          f"{values.get('retune_process')!r}, message {message!r}", flush=True)


def killed_scenario(probe, stamps, diagnostics, hoist, node_pid, kills, before=None):
    """
    Run window 1 with the child alive, ``kills`` SIGKILLs of the child, window 1 again.

    ``before``: the verdict of window 1 when it ran already (it is not run again).
    """
    if before is None:
        before = retune_scenario(probe, stamps, diagnostics, hoist, 30.0,
                                 'child killed, before: ')
    hoist.publish(hoist.msg_type(data=20.0))    # den_hartog grid lengths: new children
    killed = []
    for _ in range(kills):
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            alive = [pid for pid in retune_children(node_pid) if pid not in killed]
            if alive:
                os.kill(alive[0], signal.SIGKILL)
                killed.append(alive[0])
                break
            spin_both([probe], 0.01)
        spin_both([probe], 0.2)
    print(f'  killed the retune child {len(killed)} time(s) (pids {killed})', flush=True)
    spin_both([probe], 2.0)
    print_tuning(diagnostics, 'after the kills')
    spin_both([probe], 10.0)                    # the hoist back at 20 m
    after = retune_scenario(probe, stamps, diagnostics, hoist, 12.0,
                            f'child killed, after {len(killed)} SIGKILLs: ')
    print_tuning(diagnostics, 'at the end')
    return before and after


def flood_scenario(probe, stamps, diagnostics, publisher, values, label, parameter):
    before = loop_figures(diagnostics)

    def flood():
        start = time.perf_counter()
        for i in range(FLOOD):
            publisher.publish(publisher.msg_type(data=values[i % 2]))
            if i % 500 == 0:
                spin_both([probe], 0.0)
        print(f'{label}: {FLOOD} messages published in {time.perf_counter() - start:.2f} s',
              flush=True)
    passed = window(probe, stamps, diagnostics, f'{FLOOD}-message {label} flood', flood, 2.0)
    after = loop_figures(diagnostics)
    taken = int(after.get('commands_taken', 0)) - int(before.get('commands_taken', 0))
    last, now = values[(FLOOD - 1) % 2], get_parameter(probe, parameter)
    print(f'  the node took {taken} of the {FLOOD} messages; {parameter} = {now:g} '
          f'(the last one sent: {last:g}: {"ok" if now == last else "WRONG"})', flush=True)
    return passed and now == last


def run(executor_kind, only=None, kills=2):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    node = start_node(executor_kind)
    probe = Probe(rclpy, DOMAIN)
    try:
        stamps, diagnostics = [], []
        probe.node.create_subscription(
            JointState, '/joint_states', lambda m: stamps.append(stamp(m.header.stamp)),
            QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
        probe.subscribe(DiagnosticArray, '/diagnostics', diagnostics.append)
        command_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        hoist = probe.node.create_publisher(Float64, '/hoist_length', command_qos)
        damping = probe.node.create_publisher(Float64, '/tuning/damping', command_qos)
        hoist.msg_type = damping.msg_type = Float64
        start = time.monotonic()
        while not (stamps and diagnostics and hoist.get_subscription_count() and
                   damping.get_subscription_count()) and time.monotonic() - start < 60.0:
            spin_both([probe], 0.1)
        spin_both([probe], 3.0)                      # warm-up
        results = [window(probe, stamps, diagnostics, 'quiet (reference)', lambda: None, 5.0)]
        if only is None:
            results += [flood_scenario(probe, stamps, diagnostics, hoist, (20.0, 20.5),
                                       'hoist_length', 'hoist.target_length'),
                        flood_scenario(probe, stamps, diagnostics, damping, (150.0, 160.0),
                                       'tuning/damping', 'absorber.damping'),
                        retune_scenario(probe, stamps, diagnostics, hoist)]
        results.append(killed_scenario(probe, stamps, diagnostics, hoist, node.pid, kills,
                                       results[-1] if only is None else None))
    finally:
        node.terminate()
        try:
            node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node.kill()
        probe.close()
    return 0 if all(results) else 1


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--executor', choices=('events', 'single'), default='events')
    parser.add_argument('--only', choices=('child-killed',), default=None,
                        help='only the quiet reference and the child-killed case')
    parser.add_argument('--kills', type=int, default=2, help='SIGKILLs of the retune child')
    args = parser.parse_args(argv)
    return run(args.executor, args.only, args.kills)


if __name__ == '__main__':
    sys.exit(main())
