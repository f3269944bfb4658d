"""
The node's sway estimator over real DDS (domain 45): a measured sway in, estimates out.

A second engine, the "real" crane (a LiveSim of 6000 kg on an effective 22 m, driven by
random gusts), makes the measured sway; the test publishes it as JointState messages stamped
with their simulated times (faster than real time: the estimator takes the stamps) to a node
that believes 5000 kg on 20 m and retunes from the measurement (``tuning.source: measured``).
The same sway fed while the absorber is locked (one mode: the model does not hold) retunes
nothing; after the unlock the estimator starts afresh and retunes again.
"""

import functools
import math
import os

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from builtin_interfaces.msg import Time  # noqa: E402, I100
from crane_absorber.live import settings as table  # noqa: E402
from crane_absorber.live.engine import LiveSim  # noqa: E402
from crane_absorber.ros.estimator import FIELDS  # noqa: E402
from crane_absorber.tuning import retune  # noqa: E402
from node_harness import domain  # noqa: E402 (test helper module)
import numpy as np  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

REAL = {'payload.mass': 6000.0, 'payload.cable_length': 22.0, 'hoist.target_length': 22.0,
        'force.amplitude': 0.0, 'tuning.mode': 'manual'}
NODE = {'payload.mass': 5000.0, 'payload.cable_length': 20.0, 'force.amplitude': 0.0,
        'tuning.mode': 'den_hartog', 'tuning.source': 'measured', 'estimator.enabled': True,
        'estimator.window': 1500.0, 'estimator.publish_rate': 10.0,
        'publish.diagnostics_rate': 5.0}
RATE = 4.0            # Hz of the measured samples
DURATION = 1500.0     # s of measured sway


@functools.lru_cache(maxsize=1)
def measured_sway():
    """Return (t, angle) of the real crane's payload under gusts, RATE samples a second."""
    real = LiveSim(REAL)
    rng = np.random.default_rng(11)
    t, angle = [], []
    steps = int(round(1.0 / (RATE * real.step)))
    for _ in range(int(DURATION * RATE)):
        real.submit_input('external_force', (rng.normal(0.0, 1200.0), 0.0, 0.0))
        real.run(steps)
        t.append(real.t)
        angle.append(real.state[0])
    return t, angle


def joint_state(t, angle, name='payload_swing'):
    msg = JointState(name=[name], position=[angle])
    msg.header.stamp = Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)) % 1_000_000_000)
    return msg


def feed(ros, sway, link, t, angle, offset, count):
    """Publish the sway stamped ``t + offset`` in bursts; wait until ``count()`` took each."""
    burst = 40                              # within the subscription's history of 50
    before = count()
    for start in range(0, len(t), burst):
        for k in range(start, min(start + burst, len(t))):
            sway.publish(joint_state(t[k] + offset, angle[k]))
        sent = min(start + burst, len(t))
        assert ros.spin_until(lambda: count() >= before + sent - 2, timeout=20.0)


def arm_length_at(length):
    crane, _ = table.build_crane(table.complete_settings(NODE))
    return retune(crane, 'den_hartog', length).absorber.arm_length


@pytest.mark.slow
@domain(45)
def test_a_measured_sway_gives_estimates_and_retunes_towards_the_measured_length(ros):
    estimates = ros.collect(Float64MultiArray, '/estimator/estimate')
    sway = ros.publisher(JointState, '/measured/sway')
    node = ros.start(**NODE)
    link = node._estimator
    assert ros.spin_until(lambda: len(estimates) >= 2)
    first = estimates[-1]
    assert first.layout.dim[0].label == ','.join(FIELDS)
    assert len(first.data) == len(FIELDS)
    assert math.isnan(first.data[FIELDS.index('cable_length_m')])     # no sample yet
    assert ros.get_parameter('/crane_absorber', 'tuning.active.arm_length') == \
        pytest.approx(arm_length_at(20.0), rel=1e-6)
    t, angle = measured_sway()
    burst = 40                              # within the subscription's history of 50
    for start in range(0, len(t), burst):
        for k in range(start, min(start + burst, len(t))):
            sway.publish(joint_state(t[k] + 1000.0, angle[k]))
        accepted = min(start + burst, len(t))
        assert ros.spin_until(lambda: link.accepted >= accepted - 2, timeout=20.0)
    # Bad samples: counted, rejected, the state unchanged; the node goes on publishing.
    state = (link.estimator.samples, list(link.estimator._arma.theta))
    last_t = t[-1] + 1000.0
    sway.publish(joint_state(last_t + 1.0, math.nan))
    sway.publish(joint_state(last_t - 5.0, 0.0))
    sway.publish(joint_state(last_t + 2.0, 0.0, name='hook'))
    assert ros.spin_until(lambda: sum(link.rejected.values()) >= 3)
    assert link.rejected == {'not finite': 1, 'out of order': 1, 'missing joint': 1}
    assert (link.estimator.samples, list(link.estimator._arma.theta)) == state
    count = len(estimates)
    assert ros.spin_until(lambda: len(estimates) >= count + 3)
    values = dict(zip(FIELDS, estimates[-1].data))
    assert values['cable_length_m'] == pytest.approx(22.0, rel=0.05)
    assert 0.0 < values['cable_length_var'] < 1.0
    assert 0.0 < values['frequency_var'] and values['damping_var'] > 0.0
    assert values['forced'] == 0.0
    # The retune: tuning.active.arm_length moves from the 20 m tuning towards the measured.
    assert link.used > 0
    target = arm_length_at(values['cable_length_m'])

    def moved():
        active = node.get_parameter('tuning.active.arm_length').value    # as ros2 param get
        return abs(active - target) < 0.25 * abs(arm_length_at(20.0) - target)

    assert ros.spin_until(moved, timeout=30.0)


@pytest.mark.slow
@domain(45)
def test_a_locked_absorber_sets_the_sway_aside_and_the_estimator_restarts_on_unlock(ros):
    estimates = ros.collect(Float64MultiArray, '/estimator/estimate')
    sway = ros.publisher(JointState, '/measured/sway')
    node = ros.start(**NODE)
    link = node._estimator
    arm_20 = arm_length_at(20.0)
    assert ros.call(SetBool, '/absorber/lock', SetBool.Request(data=True)).success
    assert ros.spin_until(lambda: link.locked)
    assert link.restarts == 1
    # Locked: the sway that retunes the free absorber (the test above) is set aside.
    t, angle = measured_sway()
    feed(ros, sway, link, t, angle, 1000.0, lambda: link.set_aside)
    count = len(estimates)
    assert ros.spin_until(lambda: len(estimates) >= count + 3)
    assert link.accepted == 0 and link.estimator.samples == 0
    assert link.used == 0 and node.sim.measured_length is None
    locked = [dict(zip(FIELDS, m.data)) for m in estimates[count:]]
    assert all(v['locked'] == 1.0 and math.isnan(v['cable_length_m']) and v['samples'] == 0
               for v in locked)
    active = node.get_parameter('tuning.active.arm_length').value
    assert active == pytest.approx(arm_20, rel=1e-6)
    # Unlocked: a fresh estimator (no bin of the locked record), estimates and a retune again.
    assert ros.call(SetBool, '/absorber/lock', SetBool.Request(data=False)).success
    assert ros.spin_until(lambda: not link.locked)
    assert link.restarts == 2 and link.estimator.samples == 0
    set_aside = link.set_aside
    feed(ros, sway, link, t, angle, 1000.0 + t[-1] + 10.0, lambda: link.accepted)
    assert link.set_aside == set_aside
    bins = DURATION / node.sim.settings['estimator.sample_period']
    assert link.estimator.samples <= bins + 1                  # this record's bins only
    count = len(estimates)
    assert ros.spin_until(lambda: len(estimates) >= count + 3)
    values = dict(zip(FIELDS, estimates[-1].data))
    assert values['locked'] == 0.0
    assert values['cable_length_m'] == pytest.approx(22.0, rel=0.05)
    assert link.used > 0 and node.sim.measured_length == pytest.approx(22.0, rel=0.05)
