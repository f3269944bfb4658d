"""
Moving absorber masses in the planar model: the point-mass oracle and the energy balance.

While a retune moves the absorber masses along their arms, S(t) and J(t) change and the
Lagrangian gives the terms 2 S' l c th2' - S'' l s (cable row) and J' th2' (body-2 row)
(docs/model.md, *Moving absorber masses*). Checked against the point-mass Lagrangian of
``test_dynamics`` with moving distances, and by the energy balance E(t) - E(0) = work of the
actuators that move the masses, computed from point-mass kinematics alone
(``moving_oracles``).
"""

import math
import zlib

from crane_absorber import dynamics, integrate, kernels, model, rhs
import moving_oracles
import numpy as np
import pytest
from test_dynamics import PointMasses, si_cranes

MOVING_CASES = ('case1', 'case2', 'case3')


def still(motion):
    """Return ``motion`` with the rates zeroed: the quasi-static update."""
    return motion._replace(first_moment_rate=0.0, first_moment_accel=0.0, inertia_rate=0.0,
                           inertia_accel=0.0)


def polynomial_motion(crane, rng, t_ref, accelerating):
    """Random h(t) = h + h' tau + h'' tau^2 / 2 of each moving field; with its Body2Motion."""
    masses = model.moving_masses(crane)
    dist = {n: getattr(crane.absorber, n) for n, _, _ in masses}
    rate = {n: rng.uniform(-0.6, 0.6) for n in dist}
    accel = {n: rng.uniform(-0.8, 0.8) if accelerating else 0.0 for n in dist}
    funcs = {n: (lambda t, n=n: dist[n] + rate[n] * (t - t_ref)
                 + 0.5 * accel[n] * (t - t_ref) ** 2) for n in dist}
    return funcs, model.body2_motion(masses, dist, rate, accel)


@pytest.mark.parametrize('case', MOVING_CASES)
@pytest.mark.parametrize('mode', model.DAMPING_MODES)
@pytest.mark.parametrize('direction', model.FORCE_DIRECTIONS)
def test_moving_mass_equations_match_point_mass_lagrangian(case, mode, direction):
    rng = np.random.default_rng(zlib.crc32(f'moving{case}{mode}{direction}'.encode()))
    crane = si_cranes(damping=350.0, mode=mode)[case]
    for k in range(6):
        # Accelerating masses at the step's reference time (where the model's J(t) is exact),
        # masses at constant speed anywhere in the step (J exactly quadratic then).
        accelerating = k % 2 == 0
        t_ref = rng.uniform(-2.0, 2.0)
        t = t_ref if accelerating else t_ref + rng.uniform(-0.5, 0.5)
        funcs, motion = polynomial_motion(crane, rng, t_ref, accelerating)
        force = model.SideForce(rng.uniform(100.0, 3000.0), rng.uniform(0.2, 2.0),
                                rng.uniform(-3.0, 3.0), direction)
        inputs = {'ext_force': tuple(rng.uniform(-800.0, 800.0, 2)),
                  'suspension_accel': tuple(rng.uniform(-2.0, 2.0, 2)),
                  'length': crane.payload.cable_length * rng.uniform(0.6, 1.2),
                  'length_rate': rng.uniform(-1.0, 1.0), 'length_accel': rng.uniform(-0.3, 0.3),
                  't_ref': t_ref}
        velocity = tuple(rng.uniform(-1.0, 1.0, 2))
        p = dynamics.make_params(crane.reduce(), force, motion=motion, **inputs)
        if crane.kind == 'cable' and not accelerating:
            # The force's lever (the payload drop) is held at its t_ref value over a step.
            force = None
            p = p._replace(force_amplitude=0.0, ext_fx=0.0, ext_fy=0.0)
            inputs['ext_force'] = (0.0, 0.0)
        ref = PointMasses(crane, force, suspension_velocity=velocity, motion=funcs, **inputs)
        x = (rng.uniform(-1.3, 1.3), rng.uniform(-1.3, 1.3), rng.uniform(-1.0, 1.0),
             rng.uniform(-1.5, 1.5))
        got = np.array(dynamics.dynamics(t, x, p)[2:])
        want = ref.accelerations(x, t)
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7 * np.max(np.abs(want)))
        # The quasi-static update (S and J of the instant, no rates) is visibly off.
        wrong = np.array(dynamics.dynamics(t, x, dynamics.with_motion(p, still(motion)))[2:])
        assert np.max(np.abs(wrong - want)) > 1e-4 * np.max(np.abs(want))


def energy_balance(case, rates=True, t_end=16.0, samples=1601):
    """(E - E0, W) of ``case`` under the smooth schedule; ``rates=False``: the old update."""
    crane = si_cranes()[case]
    motion = moving_oracles.schedule(crane)
    ref = PointMasses(crane, motion={n: f[0] for n, f in motion.items()})
    base = dynamics.make_params(crane.reduce())

    def rhs_at(t, x):
        m = moving_oracles.motion_at(crane, motion, t)
        p = dynamics.with_motion(base._replace(t_ref=t), m if rates else still(m))
        return dynamics.dynamics(t, x, p)

    sol, t = moving_oracles.integrate(rhs_at, (0.3, -0.4, 0.1, 0.5), t_end, samples)
    return moving_oracles.energy_balance(ref, sol, t, np.array([0.0, model.GRAVITY]), motion)


@pytest.mark.slow
@pytest.mark.parametrize('case', MOVING_CASES)
def test_moving_mass_energy_balance_closes_with_the_actuator_work(case):
    """
    No damping, no forcing, still suspension, constant cable: E(t) - E(0) = W(t).

    Measured (16 s, masses swinging by a quarter of their distance; ``bench/
    bench_moving_masses.py`` prints it): the balance closes to 2e-10 (Case III) ... 8e-8
    (Case I) of the largest |W|; with the rate fields zeroed (the quasi-static update) it
    misses by 0.53 to 1.21 times the largest |W|.
    """
    gained, work = energy_balance(case)
    scale = np.max(np.abs(work))
    assert scale > 100.0                         # the actuators did real work (J)
    assert np.max(np.abs(gained - work)) < 1e-6 * scale
    gained, work = energy_balance(case, rates=False)
    assert np.max(np.abs(gained - work)) > 0.2 * np.max(np.abs(work))


def test_energy_function_has_the_moving_cross_term():
    """dynamics.energy + the masses' own 1/2 m h'^2 is the point-mass energy while moving."""
    rng = np.random.default_rng(11)
    for case in MOVING_CASES:
        crane = si_cranes()[case]
        funcs, motion = polynomial_motion(crane, rng, 0.4, True)
        p = dynamics.make_params(crane.reduce(), motion=motion, t_ref=0.4)
        ref = PointMasses(crane, motion=funcs)
        own = sum(0.5 * mass * (float(np.imag(funcs[n](0.4 + 1e-30j))) / 1e-30) ** 2
                  for n, mass in zip(ref.fields, ref.masses) if n in funcs)
        for x in ((0.9, -1.1, 0.25, -0.6), (-0.3, 2.0, -1.0, 0.4)):
            assert dynamics.energy(x, p, 0.4) + own == pytest.approx(ref.energy(x, 0.4),
                                                                     rel=1e-12, abs=1e-9)


def test_still_masses_prune_the_moving_terms():
    """
    Zero rates fold away: no moving-mass field in the specialised source.

    The still kernel and the general one give the same bits (the terms add exact zeros).
    """
    crane = si_cranes(damping=300.0)['case3']
    p = dynamics.make_params(crane.reduce(), model.SideForce(800.0, 0.9, 0.2),
                             length_rate=0.4, length_accel=0.1)
    source = rhs.acceleration_source(rhs.spec_of(p))
    assert not any(f in source for f in dynamics.MOTION_FIELDS)
    assert not dynamics.masses_move(p)
    _, _, used = rhs.acceleration_lines(rhs.STILL)
    assert not set(used) & set(dynamics.MOTION_FIELDS)
    _, motion = polynomial_motion(crane, np.random.default_rng(3), 0.0, True)
    moving = dynamics.make_params(crane.reduce(), motion=motion)
    assert dynamics.masses_move(moving)
    source = rhs.acceleration_source(rhs.spec_of(moving))
    assert all(f in source for f in dynamics.MOTION_FIELDS)
    x = (0.3, -0.2, 0.1, 0.4)
    general = rhs.specialise(rhs.GENERAL)
    for t in (0.0, 0.37):
        assert general(t, *x, p, math.sin, math.cos) == rhs.specialise(rhs.STILL)(
            t, *x, p, math.sin, math.cos)
    if kernels.available():
        fields = tuple(map(float, p))
        a = kernels.stepper(rhs.STILL)(200, 0.0, 0, 0.005, *x, fields, 50.0)
        b = kernels.stepper(rhs.GENERAL)(200, 0.0, 0, 0.005, *x, fields, 50.0)
        assert a == b


@pytest.mark.parametrize('compiled', [False, True])
def test_stepper_with_moving_masses_equals_the_general_rk4(compiled):
    if compiled and not kernels.available():
        pytest.skip('numba is not installed')
    crane = si_cranes(damping=300.0, mode='relative')['case3']
    _, motion = polynomial_motion(crane, np.random.default_rng(5), 0.0, True)
    p = dynamics.make_params(crane.reduce(), model.SideForce(800.0, 0.9, 0.2), motion=motion)
    stepper = integrate.Stepper(p, (0.3, -0.2, 0.1, 0.4), 0.005, compiled=compiled)
    x = (0.3, -0.2, 0.1, 0.4)
    for k in range(100):
        x = integrate.rk4_step(k * 0.005, x, 0.005, p)
    stepper.advance(0.5)
    assert stepper.state == pytest.approx(x, rel=1e-12, abs=1e-13)
    # Still parameters again: the still kernel, the same as a fresh still stepper.
    fixed = dynamics.make_params(crane.reduce(), model.SideForce(800.0, 0.9, 0.2))
    stepper.params = fixed
    stepper.advance(0.5)
    fresh = integrate.Stepper(fixed, x, 0.005, 0.5, compiled=compiled)
    fresh.advance(0.5)
    assert stepper.state == fresh.state
