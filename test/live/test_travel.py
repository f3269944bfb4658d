"""
Trolley and bridge travel (issue 11 item 5): limits, timeout, and what the payload feels.

The trolley's acceleration is the suspension acceleration the dynamics get: a trolley move
must give the trajectory of the same acceleration history fed as ``suspension_acceleration``
(to 1e-12: the ramp's last step accelerates by (v* - v) / h with v summed in floating point, a
few ulp from the limit), and a payload at rest must lag by the quasi-static angle of that
acceleration.
"""

import math

from crane_absorber.errors import ParameterError
from crane_absorber.live.engine import LiveSim
from crane_absorber.live.travel import Travel, TravelAxis
import pytest

H = 0.005


def test_an_axis_ramps_to_its_speed_within_its_limits_and_lands_on_it():
    axis = TravelAxis(max_speed=1.0, max_acceleration=0.5)
    axis.target_speed = 3.0                         # beyond the limit: held to 1 m/s
    speeds = []
    for _ in range(600):
        a = axis.plan(H)
        assert abs(a) <= 0.5
        axis.advance(H)
        speeds.append(axis.speed)
        assert abs(axis.speed) <= 1.0
    assert speeds[399] == 1.0 and speeds[398] < 1.0     # 2 s at 0.5 m/s^2, then exactly 1
    assert axis.position == pytest.approx(0.5 * 0.5 * 2.0 ** 2 + 1.0 * 1.0, rel=1e-12)
    axis.target_speed = 0.0
    for _ in range(400):
        axis.plan(H)
        axis.advance(H)
    assert axis.speed == 0.0 and axis.plan(H) == 0.0 and not axis.moving


def test_a_command_times_out_and_both_axes_brake_to_a_stop():
    travel = Travel((1.0, 0.5), (1.0, 0.3), command_timeout=0.5)
    travel.command(0.2, -0.2, t=0.0)
    t = 0.0
    peak = (0.0, 0.0)
    while t < 3.0:
        travel.plan(H, t)
        travel.advance(H)
        t += H
        if t < 0.5:
            peak = travel.velocity
    assert peak[0] > 0.0 and peak[1] < 0.0
    assert travel.timeouts == 1 and travel.velocity == (0.0, 0.0) and not travel.moving
    assert travel.idle                              # a sub-step has nothing left to plan
    travel.command(0.1, 0.0, t=t)
    assert not travel.idle
    forever = Travel((1.0, 0.5), (1.0, 0.3), command_timeout=0.0)
    forever.command(0.2, 0.0, t=0.0)
    for k in range(2000):
        forever.plan(H, k * H)
        forever.advance(H)
    assert forever.velocity == (0.2, 0.0) and forever.timeouts == 0


def test_the_trolley_is_the_suspension_acceleration_the_dynamics_feel():
    settings = {'travel.command_timeout': 0.0, 'trolley.max_acceleration': 0.4,
                'trolley.max_speed': 0.6, 'force.amplitude': 80.0}
    moved = LiveSim(settings)
    moved.submit_travel(0.6, 0.3)                   # 1.5 s at 0.4 m/s^2, then cruising
    fed = LiveSim(settings)
    fed.submit_input('suspension_acceleration', (0.4, 0.0, 0.0))
    fed.submit_input('suspension_acceleration', (0.0, 0.0, 0.0), at=1.5)
    for _ in range(10):
        moved.run(100)
        fed.run(100)
        assert moved.state == pytest.approx(fed.state, rel=0, abs=1e-12)
    assert moved.travel.velocity == (0.6, 0.3)
    assert moved.travel.position[0] == pytest.approx(0.5 * 0.4 * 1.5 ** 2 + 0.6 * 3.5)
    assert moved.inputs['suspension_acceleration'] == (0.0, 0.0)   # the topic's input alone
    assert fed.travel.position == (0.0, 0.0)


def test_a_payload_lags_its_accelerating_trolley_by_twice_the_quasi_static_angle_at_most():
    sim = LiveSim({'absorber.kind': 'none', 'force.amplitude': 0.0, 'payload.damping': 0.0,
                   'travel.command_timeout': 0.0, 'trolley.max_acceleration': 0.3,
                   'trolley.max_speed': 10.0})
    sim.submit_travel(10.0, 0.0)
    angles = []
    for _ in range(2000):                           # 10 s, about one swing period (9 s)
        sim.run(1)
        angles.append(sim.state[0])
    static = math.atan(0.3 / 9.81)
    assert min(angles) == pytest.approx(-2.0 * static, rel=0.01)   # from rest: 1 - cos
    assert max(angles) <= 1e-12


def test_bad_speeds_are_rejected_by_name_and_fast_ones_held_and_counted():
    sim = LiveSim()
    for vx, vy, name in ((math.nan, 0.0, 'linear.x'), (0.0, math.inf, 'linear.y'),
                         ('fast', 0.0, 'linear.x')):
        with pytest.raises(ParameterError) as raised:
            sim.submit_travel(vx, vy)
        assert f'suspension/cmd_vel.{name}' in str(raised.value)
        assert 'a finite speed' in str(raised.value)
    sim.run(10)
    assert not sim.travel.moving and sim.travel.position == (0.0, 0.0)
    sim.submit_travel(50.0, 0.0)
    sim.run(2000)
    assert sim.travel_clamped == 1 and sim.travel.velocity[0] <= 1.0
    sim.reset()
    sim.run(1)
    assert sim.travel.position == (0.0, 0.0) and not sim.travel.moving
