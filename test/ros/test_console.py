"""
The node's console story (crane_absorber/ros/console.py, live/outputs.py), domain 4.

One INFO line per accepted change, at most one a second per source under a flood, with the
count of the others; the status line's tuning and its note while the baseline builds up.
"""

import math
import os

import numpy as np
import pytest

from crane_absorber import linear  # noqa: I100
from crane_absorber.live import outputs
from crane_absorber.live import settings as table
from crane_absorber.live.engine import LiveSim
from crane_absorber.ros import console

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_one_line_per_change_with_its_source_and_values():
    lines, clock = [], Clock()
    log = console.ChangeLog(lines.append, clock)
    log.changed('hoist_length', {'hoist.target_length': 30.0}, {'hoist.target_length': 20.0})
    log.changed(None, {'tuning.mode': 'optimal'}, {'tuning.mode': 'manual'})
    log.changed('absorber/lock', {'absorber.locked': True}, {'absorber.locked': False})
    log.changed('tuning/damping', {'absorber.damping': 5.0}, {'absorber.damping': 5.0})
    assert lines == ['hoist.target_length 20 -> 30 (topic hoist_length)',
                     "tuning.mode 'manual' -> 'optimal' (parameter service)",
                     'absorber.locked false -> true (service absorber/lock)']
    assert not log.pending


def test_a_flood_writes_at_most_one_line_a_second_per_source_with_the_count():
    lines, clock = [], Clock()
    log = console.ChangeLog(lines.append, clock)
    value = 20.0
    for i in range(3000):                 # 3 s of changes every millisecond
        log.changed('hoist_length', {'hoist.target_length': value + 0.5},
                    {'hoist.target_length': value})
        value += 0.5
        clock.now += 0.001
        if i % 10 == 0 and log.pending:   # the tick's flush, every 10 ms
            log.flush()
    clock.now += 1.0
    log.flush()
    assert 3 <= len(lines) <= 5, lines
    assert lines[0] == 'hoist.target_length 20 -> 20.5 (topic hoist_length)'
    counted = lines[1:]
    assert all(line.startswith('topic hoist_length: ') and ' more changes in the last '
               in line for line in counted), lines
    total = 1 + sum(int(line.split(': ')[1].split()[0]) for line in counted)
    assert total == 3000
    assert counted[-1].endswith(f'last hoist.target_length {value - 0.5:g} -> {value:g}')
    assert not log.pending
    # Another source has its own window.
    log.changed('tuning/mode', {'tuning.mode': 'optimal'}, {'tuning.mode': 'manual'})
    assert lines[-1].endswith('(topic tuning/mode)')


def test_the_baseline_time_constant_is_that_of_its_linearisation():
    for config in ({}, {'payload.cable_length': 35.0, 'payload.damping': 12000.0}):
        values = table.complete_settings(config)
        sim = LiveSim(values, background=False)
        try:
            crane = sim._rig.crane
            tau = outputs.baseline_time_constant(crane)
            model = linear.linearize(crane.baseline())
            m, c, k = (float(np.ravel(a)[0])
                       for a in (model.mass, model.damping, model.stiffness))
            zeta_omega = c / (2.0 * m)            # poles -zeta omega +- i omega_d
            assert tau == pytest.approx(1.0 / zeta_omega, rel=1e-9)
            assert math.sqrt(k / m) > 0.0
        finally:
            sim.close()


def test_the_status_line_shows_the_tuning_and_the_baseline_note_until_it_settles():
    values = table.complete_settings({'real_time_factor': 4.0})
    sim = LiveSim(values, background=False)
    try:
        tau = outputs.baseline_time_constant(sim._rig.crane)
        line = sim.status_line(4.0)
        assert 'tuning manual: ' in line
        for field in ('arm_length', 'damping'):
            assert f'{field} {sim.absorber_state[field]:.4g} {outputs.TUNED_UNITS[field]}' in line
        assert outputs.TUNED_UNITS['damping'] == table.SETTINGS_BY_NAME['absorber.damping'].unit
        assert f'baseline building up: time constant ~{tau:.0f} s simulated' in line
        assert 'at real_time_factor 4' in line and 'raise real_time_factor' in line
    finally:
        sim.close()
    settled = outputs.BASELINE_SETTLED * tau
    assert 3.0 <= outputs.BASELINE_SETTLED <= 5.0
    assert outputs.baseline_note(tau, settled - 60.0, True, 2.0).startswith(
        f'baseline building up: time constant ~{tau:.0f} s simulated, steady in ~30 s')
    assert outputs.baseline_note(tau, 0.0, True, 1.0).count(f'~{settled / 60:.0f} min') == 1
    assert outputs.baseline_note(tau, settled, True, 1.0) == ''
    assert outputs.baseline_note(tau, 0.0, False, 1.0) == ''      # nothing forces it
    assert outputs.baseline_note(math.inf, 0.0, True, 1.0) == ''  # undamped: never steady


def test_the_start_up_summary_names_the_forcing():
    values = table.complete_settings({'force.amplitude': 250.0, 'force.frequency': 0.5,
                                      'force.direction': 'follower'})
    assert console.forcing_text(values) == (
        'harmonic force 250 N at 0.5 rad/s (period 12.6 s), follower')
    assert console.forcing_text(dict(values, **{'force.amplitude': 0.0})) == \
        'no harmonic force'


rclpy = pytest.importorskip('rclpy')

from node_harness import domain  # noqa: E402, I100 (test helper module)
from rclpy.impl.rcutils_logger import RcutilsLogger  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402


@pytest.fixture
def infos(monkeypatch):
    """Return the list of every INFO line logged from now on."""
    lines = []
    info = RcutilsLogger.info

    def keep(self, message, **kwargs):
        lines.append(message)
        return info(self, message, **kwargs)
    monkeypatch.setattr(RcutilsLogger, 'info', keep)
    return lines


@domain(4)
def test_the_node_logs_each_accepted_change_once_and_a_flood_bounded(ros, infos):
    node = ros.start()
    assert any('harmonic force 80 N' in line for line in infos), infos
    assert any(line.startswith('publishing ') and '/joint_states' in line and
               '/hoist_length' in line for line in infos), infos
    hoist = ros.publisher(Float64, '/hoist_length')
    mode = ros.publisher(String, '/tuning/mode')
    assert ros.spin_until(lambda: hoist.get_subscription_count() > 0 and
                          mode.get_subscription_count() > 0)
    del infos[:]
    hoist.publish(Float64(data=25.0))
    assert ros.spin_until(lambda: node.sim.settings['hoist.target_length'] == 25.0)
    ros.spin_for(0.1)
    changes = [line for line in infos if 'hoist' in line]
    assert changes == ['hoist.target_length 20 -> 25 (topic hoist_length)'], infos
    results = ros.set_parameters('/crane_absorber', **{'absorber.damping': 150.0})
    assert results[0].successful
    assert any(line.startswith('absorber.damping ') and line.endswith(
        ' -> 150 (parameter service)') for line in infos), infos
    assert not any('tuning.active.' in line for line in infos), infos   # views: not changes
    # A flood of 400 commands, one every 5 ms (each tick takes the latest: ~200 accepted),
    # after the window of the first command.
    ros.spin_for(1.1)
    del infos[:]
    for i in range(400):
        hoist.publish(Float64(data=26.0 + 0.01 * i))
        ros.spin_for(0.005)
    last = 26.0 + 0.01 * 399
    assert ros.spin_until(lambda: node.sim.settings['hoist.target_length'] == last)
    ros.spin_for(1.2)                            # the last window's count is written
    lines = [line for line in infos if 'hoist' in line]
    assert 2 <= len(lines) <= 6, lines           # ~2-3 s of flood: a line a second
    assert lines[0].endswith('(topic hoist_length)')
    assert all(' more changes in the last ' in line for line in lines[1:]), lines
    assert lines[-1].endswith(f'-> {last:.6g}'), lines
    mode.publish(String(data='den_hartog'))
    wanted = "tuning.mode 'manual' -> 'den_hartog' (topic tuning/mode)"
    assert ros.spin_until(lambda: any(wanted in line for line in infos)), infos
