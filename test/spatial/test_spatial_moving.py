"""
Moving absorber masses in the spatial model: the point-mass oracle, the energy balance, the plane.

The spatial counterpart of ``test/test_moving_masses.py``: S'' d + 2 S' d' on the hub rows,
J' D^T d' on the rows of the body whose masses move (docs/model.md, *Moving absorber masses*),
against the point masses in space with moving distances, the energy balance against the
actuators' work from point-mass kinematics, and the planar model as the exact special case.
"""

import zlib

from crane_absorber import dynamics, integrate, model
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.spatial_rig import SpatialRig
from crane_absorber.spatial import dynamics as sdyn
from crane_absorber.spatial import integrate as sint
from crane_absorber.spatial import model as smod
import moving_oracles
from moving_oracles import crane_and_force, oracle_rk4, run_retune, STEP
import numpy as np
import pytest
from spatial_oracles import G, si_cranes, SpatialPointMasses, VARIANTS
from test_moving_masses import polynomial_motion, still

MOVING_VARIANTS = ('case1', 'case2', 'case3', 'case3_heading', 'case3_two_units')


@pytest.mark.parametrize('variant', MOVING_VARIANTS)
@pytest.mark.parametrize('mode', model.DAMPING_MODES)
def test_moving_mass_equations_match_point_mass_lagrangian(variant, mode):
    name, heading, second = VARIANTS[variant]
    rng = np.random.default_rng(zlib.crc32(f'spatial moving {variant}{mode}'.encode()))
    crane = si_cranes(damping=300.0, mode=mode)[name]
    for k in range(4):
        accelerating = k % 2 == 0        # J(t) exact at t_ref, or at constant speed anywhere
        t_ref = rng.uniform(-2.0, 2.0)
        t = t_ref if accelerating else t_ref + rng.uniform(-0.5, 0.5)
        funcs, motion = polynomial_motion(crane, rng, t_ref, accelerating)
        direction = model.FORCE_DIRECTIONS[k // 2]
        force = None
        if crane.kind != 'cable' or accelerating:    # Case I: the lever is held over a step
            force = model.SideForce(rng.uniform(100.0, 2000.0), rng.uniform(0.2, 2.0),
                                    rng.uniform(-3.0, 3.0), direction)
        common = {'heading': heading, 'second_unit': second,
                  'force_heading': rng.uniform(-3.0, 3.0),
                  'suspension_accel': tuple(rng.uniform(-1.5, 1.5, 3)),
                  'length': crane.payload.cable_length * rng.uniform(0.7, 1.2),
                  'length_rate': rng.uniform(-0.8, 0.8), 'length_accel': rng.uniform(-0.3, 0.3),
                  't_ref': t_ref}
        p = smod.make_params(crane, force, motion=motion, **common)
        ref = SpatialPointMasses(crane, force, motion=funcs,
                                 suspension_velocity=tuple(rng.uniform(-1.0, 1.0, 3)), **common)
        x = np.concatenate([rng.uniform(-0.9, 0.9, 4), rng.uniform(-0.8, 0.8, 4)])
        if not second and crane.kind not in smod.SPHERICAL_KINDS:
            x[[3, 7]] = 0.0
        got = sdyn.accelerations(t, x, p)
        want = ref.accelerations(x, t)
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7 * np.max(np.abs(want)))
        wrong = sdyn.accelerations(t, x, smod.with_motion(p, still(motion)))
        assert np.max(np.abs(wrong - want)) > 1e-4 * np.max(np.abs(want))


def energy_balance(variant, rates=True, t_end=16.0, samples=1601):
    """
    (E - E0, W, largest lateral swing) of ``variant`` under the smooth schedule.

    ``rates=False``: the quasi-static update. The swing starts in both axes.
    """
    name, heading, second = VARIANTS[variant]
    crane = si_cranes()[name]
    motion = moving_oracles.schedule(crane)
    ref = SpatialPointMasses(crane, heading=heading, second_unit=second,
                             motion={n: f[0] for n, f in motion.items()})
    base = smod.make_params(crane, heading=heading, second_unit=second)
    both = second or crane.kind in smod.SPHERICAL_KINDS
    x0 = (0.3, 0.2, -0.4, 0.3 if both else 0.0, 0.1, -0.2, 0.5, 0.3 if both else 0.0)

    def rhs_at(t, x):
        m = moving_oracles.motion_at(crane, motion, t)
        p = smod.with_motion(base._replace(t_ref=t), m if rates else still(m))
        return sdyn.dynamics(t, x, p)

    sol, t = moving_oracles.integrate(rhs_at, x0, t_end, samples)
    gained, work = moving_oracles.energy_balance(ref, sol, t, np.array([0.0, 0.0, G]), motion)
    return gained, work, float(np.max(np.abs(sol.sol(t)[1])))


@pytest.mark.slow
@pytest.mark.parametrize('variant', ('case1', 'case2', 'case3_heading', 'case3_two_units'))
def test_moving_mass_energy_balance_closes_in_space(variant):
    """
    No damping, no forcing, still suspension, constant cable, swings in both axes.

    Measured (16 s; ``bench/bench_moving_masses.py`` prints it): closes to 2e-10 ... 6e-8 of
    the largest |W|; with the rate fields zeroed it misses by 0.52 to 2.29 times the largest
    |W|.
    """
    gained, work, lateral = energy_balance(variant)
    assert lateral > 0.1                                   # out of the plane, really
    scale = np.max(np.abs(work))
    assert scale > 100.0
    assert np.max(np.abs(gained - work)) < 1e-6 * scale
    gained, work, _ = energy_balance(variant, rates=False)
    assert np.max(np.abs(gained - work)) > 0.2 * np.max(np.abs(work))


def test_energy_function_has_the_moving_cross_terms():
    rng = np.random.default_rng(21)
    for variant in MOVING_VARIANTS:
        name, heading, second = VARIANTS[variant]
        crane = si_cranes()[name]
        funcs, motion = polynomial_motion(crane, rng, 0.4, True)
        p = smod.make_params(crane, heading=heading, second_unit=second, motion=motion,
                             t_ref=0.4)
        ref = SpatialPointMasses(crane, heading=heading, second_unit=second, motion=funcs)
        own = sum(0.5 * mass * (float(np.imag(funcs[n](0.4 + 1e-30j))) / 1e-30) ** 2
                  for n, mass in zip(ref.fields, ref.masses) if n in funcs)
        x = np.array([0.7, -0.5, -0.8, 0.6, 0.3, -0.2, 0.5, 0.4])
        if not second and crane.kind not in smod.SPHERICAL_KINDS:
            x[[3, 7]] = 0.0
        assert sdyn.energy(x, p, 0.4) + own == pytest.approx(ref.energy(x, 0.4), rel=1e-12,
                                                             abs=1e-9)


@pytest.mark.parametrize('name', ('case1', 'case2', 'case3'))
def test_in_plane_moving_masses_are_the_planar_model(name):
    """Equations at random in-plane states, and trajectories: the planar model to rounding."""
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    crane = si_cranes(250.0)[name]
    force = model.SideForce(900.0, 0.8, 0.4, 'follower')
    _, motion = polynomial_motion(crane, rng, 0.0, True)
    inputs = {'length_rate': -0.3, 'length_accel': 0.02}
    planar = dynamics.make_params(crane.reduce(), force, ext_force=(150.0, -80.0),
                                  suspension_accel=(0.9, -0.6), motion=motion, **inputs)
    spatial = smod.make_params(crane, force, ext_force=(150.0, 0.0, -80.0),
                               suspension_accel=(0.9, 0.0, -0.6), motion=motion, **inputs)
    assert spatial.moving == 1.0
    for _ in range(5):
        x = rng.uniform(-1.0, 1.0, 4)
        t = rng.uniform(0.0, 1.0)
        acc = sdyn.accelerations(t, smod.from_planar_state(x), spatial)
        assert acc[1] == 0.0 and acc[3] == 0.0
        assert acc[[0, 2]] == pytest.approx(dynamics.dynamics(t, x, planar)[2:], rel=1e-12,
                                            abs=1e-12)
    # 3 s of masses accelerating along their arms (one parameter set: S quadratic in t, J its
    # Taylor polynomial, the same in both models).
    x0 = np.array([0.6, -0.5, 0.2, -0.3])
    t_p, x_p = integrate.integrate_batch(planar, x0, 3.0, 0.01, record_every=50)
    t_s, x_s = sint.integrate_batch(spatial, smod.from_planar_state(x0), 3.0, 0.01,
                                    record_every=50)
    assert np.all(x_s[..., [1, 3, 5, 7]] == 0.0)
    assert smod.to_planar_state(x_s) == pytest.approx(x_p, rel=0, abs=1e-12)
    # And the moving masses do change the trajectory.
    _, x_q = integrate.integrate_batch(dynamics.with_motion(planar, still(motion)), x0, 3.0,
                                       0.01, record_every=50)
    assert np.max(np.abs(x_q - x_p)) > 1e-3


def test_still_spatial_parameters_skip_the_moving_terms():
    """Rates of zero: ``moving`` is 0 and the step is the one of a crane that never moved."""
    crane = si_cranes(200.0)['case3']
    rng = np.random.default_rng(2)
    _, motion = polynomial_motion(crane, rng, 0.0, True)
    p = smod.make_params(crane, heading=0.3, second_unit=True)
    held = still(motion)._replace(first_moment=p.first_moment, inertia=p.inertia)
    q = smod.with_motion(p, held)
    assert q.moving == 0.0 and p.moving == 0.0
    x = (0.3, 0.1, -0.2, 0.2, 0.1, 0.0, 0.3, -0.1)
    assert sint.rk4_floats(0.2, x, 0.01, q) == sint.rk4_floats(0.2, x, 0.01, p)
    moving = smod.with_motion(p, motion)
    assert moving.moving == 1.0 and moving.second_moment_rate == motion.first_moment_rate
    assert smod.stack_params([p, moving]).moving == 1.0


@pytest.mark.slow
def test_the_spatial_rig_follows_the_point_masses_while_the_masses_move():
    crane, force = crane_and_force()
    x0 = (0.2, -0.1, 0.15, 0.1, 0.0, 0.05, 0.1, -0.2)
    rig = SpatialRig(crane, force, HoistController(20.0, 0.5, 0.3), heading=0.7,
                     second_unit=True, force_heading=0.3, step=STEP, mass_speed=0.2,
                     mass_acceleration=0.5, baseline=False, state=x0)
    plan, states = run_retune(rig, crane.absorber.arm_length - 0.2, 24)   # the oracle is slow
    assert rig.params.moving == 1.0 and rig.params.second_moment_rate != 0.0
    oracle = SpatialPointMasses(crane, force, heading=0.7, second_unit=True, force_heading=0.3,
                                motion={'arm_length': None})
    want = oracle_rk4(oracle, x0, plan)
    assert np.max(np.abs(states - want)) < 1e-8            # measured 7e-10 rad
    frozen = oracle_rk4(oracle, x0, plan, frozen=True)     # the quasi-static update
    assert np.max(np.abs(frozen - want)) > 2e-5            # measured 3e-4 rad in 0.12 s
