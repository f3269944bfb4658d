"""
No fallback of the node is silent (issue 25 item 1): one log line each, a WARN diagnostic key.

In-process node over real DDS, localhost only, ROS domains 47-49: a retune child killed with
SIGKILL (the ``tuning`` status), the compiled kernels turned off (``CRANE_ABSORBER_JIT=0``:
the ``simulation`` status, the command inbox polled), an rmw without the arrival callback.
"""

import os
import signal

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

from crane_absorber import kernels  # noqa: E402, I100
from crane_absorber.ros import inbox  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from node_harness import domain  # noqa: E402 (test helper module)
from rclpy.impl.rcutils_logger import RcutilsLogger  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402


@pytest.fixture
def warnings(monkeypatch):
    """Return the list of every warning logged from now on (the node's start included)."""
    lines = []
    warning = RcutilsLogger.warning

    def keep(self, message, **kwargs):
        lines.append(message)
        return warning(self, message, **kwargs)
    monkeypatch.setattr(RcutilsLogger, 'warning', keep)
    return lines


def status(array, section):
    for item in array.status:
        if item.name.endswith(': ' + section):
            return item, {kv.key: kv.value for kv in item.values}
    raise KeyError(section)


def latest(ros, diagnostics, section, predicate):
    """Wait for a diagnostics message whose ``section`` satisfies predicate(status, values)."""
    assert ros.spin_until(lambda: diagnostics and predicate(*status(diagnostics[-1], section)))
    return status(diagnostics[-1], section)


@pytest.mark.slow
@domain(47)
def test_a_killed_retune_child_is_logged_once_warned_and_the_retune_completes(ros, warnings):
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    node = ros.start(**{'tuning.mode': 'den_hartog', 'tuning.mass_speed': 10.0,
                        'hoist.max_speed': 1.0, 'publish.diagnostics_rate': 10.0})
    worker = node.sim.retune_worker
    hoist = ros.publisher(Float64, '/hoist_length')
    assert ros.spin_until(lambda: hoist.get_subscription_count() > 0)
    hoist.publish(Float64(data=20.5))                 # grid lengths for the child
    assert ros.spin_until(lambda: worker.child_pid is not None and worker.process_jobs > 0)
    item, values = latest(ros, diagnostics, 'tuning',
                          lambda s, v: v['retune_process'].startswith('child process '))
    assert item.level == DiagnosticStatus.OK and values['retune_process_deaths'] == '0'
    pid = worker.child_pid
    os.kill(pid, signal.SIGKILL)
    item, values = latest(ros, diagnostics, 'tuning',
                          lambda s, v: v['retune_process_deaths'] == '1')
    assert item.level == DiagnosticStatus.WARN
    assert 'killed by SIGKILL' in item.message
    assert 'killed by SIGKILL' in values['retune_process_last_death']
    retunes = node.sim.retunes
    hoist.publish(Float64(data=21.0))                 # more grid lengths: a new child
    assert ros.spin_until(lambda: node.sim.hoist.length == 21.0 and not node.sim.retune_waiting
                          and node.sim.retunes > retunes and worker.queued == 0)
    assert worker.child_pid not in (None, pid) and worker.process_failures == 1
    assert worker.thread_jobs == 0                    # every retune computed in a child
    ros.spin_for(0.3)                                 # further ticks and diagnostics
    died = [w for w in warnings if w.startswith('retune process ')]
    assert len(died) == 1 and 'killed by SIGKILL' in died[0], died
    _, values = status(diagnostics[-1], 'tuning')
    assert values['retune_process_deaths'] == '1'


@domain(48)
def test_without_compiled_kernels_each_fallback_is_one_line_and_a_warn(
        ros, warnings, monkeypatch):
    monkeypatch.setenv(kernels.ENV_JIT, '0')
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    ros.start(**{'publish.diagnostics_rate': 10.0})
    item, values = latest(ros, diagnostics, 'simulation', lambda s, v: True)
    ros.spin_for(0.5)                                 # several reports: still one line each
    assert item.level == DiagnosticStatus.WARN
    assert values['compiled_kernels'] == ('no compiled kernels (CRANE_ABSORBER_JIT=0): the '
                                          'Python RK4 steps the crane, slower')
    assert values['command_inbox'] == 'every topic polled every tick'
    assert values['compiled_kernels'] in item.message
    assert 'polled every tick, no arrival flags: no compiled kernels' in item.message
    kernel_lines = [w for w in warnings if w.startswith('no compiled kernels')]
    inbox_lines = [w for w in warnings if 'no arrival flags' in w]
    assert kernel_lines == [values['compiled_kernels']]
    assert len(inbox_lines) == 1 and inbox_lines[0] in item.message


@pytest.mark.skipif(not kernels.available(), reason='arrival flags need numba')
@domain(49)
def test_an_rmw_without_the_arrival_callback_is_one_line_and_a_warn(
        ros, warnings, monkeypatch):
    monkeypatch.setattr(inbox, '_set_callback', lambda *args: False)
    diagnostics = ros.collect(DiagnosticArray, '/diagnostics')
    node = ros.start(**{'publish.diagnostics_rate': 10.0})
    item, values = latest(ros, diagnostics, 'simulation', lambda s, v: True)
    ros.spin_for(0.5)
    count = len(node._subs.subscriptions)
    expected = (f'{count} of {count} command topic(s) polled every tick, no arrival flags: '
                'the rmw has no on-new-message callback')
    assert item.level == DiagnosticStatus.WARN and item.message == expected
    assert values['compiled_kernels'].startswith('numba ')
    assert [w for w in warnings if 'no arrival flags' in w] == [expected]
