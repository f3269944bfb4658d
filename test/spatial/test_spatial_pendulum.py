"""
The live steps of the spatial model: the payload-alone baseline and the written-out RK4.

:class:`crane_absorber.spatial.pendulum.PendulumStepper` integrates the payload alone with its
closed-form rows; the general :class:`crane_absorber.spatial.integrate.Stepper` (checked
against an independent point-mass Lagrangian in ``test_spatial_dynamics.py``) is the oracle:
large swings in both axes, hoisting, a suspension acceleration in three axes, an extra force,
the side force at a heading, horizontal and follower.
"""

import math

from crane_absorber import model
from crane_absorber.errors import DivergenceError
from crane_absorber.spatial import integrate, model as spatial_model, pendulum
import pytest


def payload_alone(direction):
    crane = model.Crane(model.Payload(4000.0, 15.0, damping=20000.0))
    force = model.SideForce(3000.0, 0.9, 0.4, direction=direction)
    return spatial_model.make_params(
        crane, force, force_heading=0.7, ext_force=(300.0, -500.0, 200.0),
        suspension_accel=(0.8, -0.6, 0.5), length=15.0, length_rate=-0.4,
        length_accel=0.03, t_ref=0.0)


@pytest.mark.parametrize('direction', ['horizontal', 'follower'])
def test_the_payload_alone_stepper_is_the_general_model(direction):
    p = payload_alone(direction)
    x0 = (0.5, -0.4, 0.0, 0.0, 0.3, 0.2, 0.0, 0.0)
    general = integrate.Stepper(p, x0, 0.005)
    fast = pendulum.PendulumStepper(p, x0, 0.005)
    worst = 0.0
    for _ in range(2000):                          # 10 s
        general.step_once()
        fast.step_once()
        worst = max(worst, max(abs(a - b) for a, b in zip(general.state, fast.state)))
    assert fast.t == general.t
    assert max(abs(v) for v in general.state[:2]) > 0.1     # still a large swing
    assert worst < 1e-11, worst
    # The accelerations themselves, at the final state.
    x = general.state
    acc = pendulum.accelerations(3.3, x[0], x[1], x[4], x[5], p)
    ref = integrate.dynamics.accelerations_components(3.3, *x, p, math.sin, math.cos)
    assert acc == pytest.approx(ref[:2], rel=1e-12, abs=1e-13)


def test_a_runaway_state_raises_as_the_general_stepper_does():
    p = payload_alone('horizontal')
    with pytest.raises(DivergenceError):
        pendulum.PendulumStepper(p, (0.0, 0.0, 0.0, 0.0, 80.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize('kind', ['none', 'cable', 'below', 'tri_pendulum'])
def test_the_live_step_is_the_general_rk4_bit_for_bit(kind):
    """``rk4_floats`` (the Stepper's step) is ``rk4_components`` written out: equal results."""
    import random

    from crane_absorber.live.settings import build_crane, complete_settings

    crane, force = build_crane(complete_settings({'absorber.kind': kind}))
    rng = random.Random(7)
    for second in ((False, True) if kind == 'tri_pendulum' else (False,)):
        p = spatial_model.make_params(
            crane, force, heading=0.3 if kind == 'tri_pendulum' else 0.0, second_unit=second,
            force_heading=0.5, ext_force=(10.0, 20.0, 30.0), suspension_accel=(0.1, 0.2, 0.3),
            length_rate=0.2, length_accel=0.01)
        for _ in range(50):
            x = tuple(rng.uniform(-0.8, 0.8) for _ in range(8))
            assert integrate.rk4_floats(0.37, x, 0.005, p) == integrate.rk4_components(
                0.37, x, 0.005, p, math.sin, math.cos)
