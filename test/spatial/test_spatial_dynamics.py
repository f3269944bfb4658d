"""
Oracles for the spatial crane: point masses, the planar model, energy, momentum, precession.

Nothing here trusts the spatial equations: the point-mass Lagrangian of ``spatial_oracles``
is differentiated numerically; the planar model is the exact special case; energy and the
angular momentum about the vertical are computed from the point masses; the precession of a
spherical pendulum's orbit is compared with its closed form.
"""

import math
import zlib

from crane_absorber import dynamics, integrate, linear, model
from crane_absorber.errors import ParameterError
from crane_absorber.spatial import dynamics as sdyn
from crane_absorber.spatial import integrate as sint
from crane_absorber.spatial import linear as slin
from crane_absorber.spatial import model as smod
import numpy as np
import pytest
from spatial_oracles import G, si_cranes, SpatialPointMasses, VARIANTS


def spatial_pair(name, damping=0.0, mode='relative', force=None, **inputs):
    """Return (SpatialParams, SpatialPointMasses) of one variant with the same inputs."""
    crane_name, heading, second = VARIANTS[name]
    crane = si_cranes(damping, mode)[crane_name]
    velocity = inputs.pop('suspension_velocity', (0.0, 0.0, 0.0))
    p = smod.make_params(crane, force, heading=heading, second_unit=second, **inputs)
    ref = SpatialPointMasses(crane, force, heading=heading, second_unit=second,
                             suspension_velocity=velocity, **inputs)
    return p, ref


def random_state(rng, p, angle=1.0, rate=1.0):
    """Return a random spatial state; placeholder coordinates stay 0."""
    x = np.concatenate([rng.uniform(-angle, angle, 4), rng.uniform(-rate, rate, 4)])
    for j, present in ((2, p.has_a), (3, p.has_b)):
        if not present:
            x[j] = x[j + 4] = 0.0
    return x


LARGE = np.array([0.7, -0.5, -0.8, 0.6, 0.25, 0.3, -0.6, 0.4])


def large_state(p):
    x = LARGE.copy()
    for j, present in ((2, p.has_a), (3, p.has_b)):
        if not present:
            x[j] = x[j + 4] = 0.0
    return x


# --------------------------------------------------------------------------------------------
# The equations against the point-mass Lagrangian


@pytest.mark.parametrize('name', VARIANTS)
@pytest.mark.parametrize('mode', model.DAMPING_MODES)
@pytest.mark.parametrize('direction', model.FORCE_DIRECTIONS)
def test_equations_match_point_mass_lagrangian(name, mode, direction):
    rng = np.random.default_rng(zlib.crc32(f'{name}{mode}{direction}'.encode()))
    for _ in range(3):
        force = model.SideForce(rng.uniform(100.0, 3000.0), rng.uniform(0.2, 2.0),
                                rng.uniform(-3.0, 3.0), direction)
        length = si_cranes()[VARIANTS[name][0]].payload.cable_length * rng.uniform(0.6, 1.2)
        inputs = {'ext_force': tuple(rng.uniform(-800.0, 800.0, 3)),
                  'force_heading': rng.uniform(-3.0, 3.0),
                  'suspension_accel': tuple(rng.uniform(-2.0, 2.0, 3)),
                  'suspension_velocity': tuple(rng.uniform(-1.0, 1.0, 3)),
                  'length': length, 'length_rate': rng.uniform(-1.0, 1.0),
                  'length_accel': rng.uniform(-0.3, 0.3), 't_ref': rng.uniform(-2.0, 2.0)}
        p, ref = spatial_pair(name, 350.0, mode, force, **inputs)
        x = random_state(rng, p, angle=1.2, rate=1.2)
        t = rng.uniform(0.0, 3.0)
        got = sdyn.accelerations(t, x, p)
        want = ref.accelerations(x, t)
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7 * np.max(np.abs(want)))


def test_point_mass_reference_can_tell_a_wrong_model():
    """A 1 % error in the first moment, or a unit at the wrong heading, is caught."""
    p, ref = spatial_pair('case3_heading', force=model.SideForce(500.0, 0.7, 0.0))
    x = np.array([0.4, -0.3, -0.7, 0.0, 0.3, -0.2, 0.8, 0.0])
    want = ref.accelerations(x, 0.4)
    scale = np.max(np.abs(want))
    assert np.max(np.abs(sdyn.accelerations(0.4, x, p) - want)) < 1e-6 * scale
    for bad in (p._replace(first_moment=1.01 * p.first_moment), p._replace(heading=0.69)):
        assert np.max(np.abs(sdyn.accelerations(0.4, x, bad) - want)) > 1e-3 * scale


@pytest.mark.parametrize('name', VARIANTS)
def test_energy_function_is_the_point_mass_energy(name):
    p, ref = spatial_pair(name)
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    for x in (large_state(p), random_state(rng, p), np.zeros(8)):
        assert float(sdyn.energy(x, p)) == pytest.approx(ref.energy(x), rel=1e-12, abs=1e-9)


# --------------------------------------------------------------------------------------------
# The planar model is the exact special case


PLANAR_CASES = ('baseline', 'case1', 'case2', 'case3', 'arms')


@pytest.mark.parametrize('mode', model.DAMPING_MODES)
@pytest.mark.parametrize('direction', model.FORCE_DIRECTIONS)
def test_in_plane_equations_are_the_planar_equations(mode, direction):
    """At in-plane states with in-plane inputs: ps'' = qb'' = 0 exactly, the rest planar."""
    rng = np.random.default_rng(zlib.crc32(f'plane{mode}{direction}'.encode()))
    for case, crane in si_cranes(350.0, mode).items():
        for _ in range(4):
            force = model.SideForce(rng.uniform(100.0, 3000.0), rng.uniform(0.2, 2.0),
                                    rng.uniform(-3.0, 3.0), direction)
            fx, fz, ax, aup = rng.uniform(-800.0, 800.0, 2).tolist() + rng.uniform(
                -2.0, 2.0, 2).tolist()
            hoist = {'length': crane.payload.cable_length * rng.uniform(0.6, 1.2),
                     'length_rate': rng.uniform(-1.0, 1.0),
                     'length_accel': rng.uniform(-0.3, 0.3), 't_ref': rng.uniform(-2.0, 2.0)}
            planar = dynamics.make_params(crane.reduce(), force, ext_force=(fx, fz),
                                          suspension_accel=(ax, aup), **hoist)
            spatial = smod.make_params(crane, force, ext_force=(fx, 0.0, fz),
                                       suspension_accel=(ax, 0.0, aup), **hoist)
            x = rng.uniform(-1.3, 1.3, 4)
            t = rng.uniform(0.0, 3.0)
            want = np.array(dynamics.dynamics(t, x, planar)[2:])
            got = sdyn.accelerations(t, smod.from_planar_state(x), spatial)
            assert got[1] == 0.0 and got[3] == 0.0, case
            assert got[[0, 2]] == pytest.approx(want, rel=1e-12, abs=1e-12 * np.max(abs(want)))


@pytest.mark.parametrize('direction', model.FORCE_DIRECTIONS)
def test_in_plane_trajectories_are_the_planar_trajectories(direction):
    """Every case, nonlinear, damped and forced, hoisting, trolley travel and heave."""
    cranes = si_cranes(250.0)
    force = model.SideForce(900.0, 0.8, 0.4, direction)
    inputs = {'length_rate': -0.3, 'length_accel': 0.02}
    x0 = np.array([0.6, -0.5, 0.2, -0.3])
    groups = {0.0: ('baseline', 'case3', 'arms'), 1.0: ('case1', 'case2')}
    for spherical, names in groups.items():
        planar = dynamics.stack_params([dynamics.make_params(
            cranes[n].reduce(), force, ext_force=(150.0, -80.0), suspension_accel=(0.9, -0.6),
            **inputs) for n in names])
        spatial = smod.stack_params([smod.make_params(
            cranes[n], force, ext_force=(150.0, 0.0, -80.0), suspension_accel=(0.9, 0.0, -0.6),
            **inputs) for n in names])
        assert spatial.spherical == spherical
        t_p, x_p = integrate.integrate_batch(planar, x0, 15.0, 0.01, record_every=100)
        t_s, x_s = sint.integrate_batch(spatial, smod.from_planar_state(x0), 15.0, 0.01,
                                        record_every=100)
        assert np.array_equal(t_p, t_s)
        assert np.all(x_s[..., [1, 3, 5, 7]] == 0.0)
        assert smod.to_planar_state(x_s) == pytest.approx(x_p, rel=0, abs=1e-12)
        assert np.max(np.abs(x_p[..., :2])) > 0.4      # nonlinear swing, not the linear limit


def test_stepper_equals_batch_and_the_planar_stepper():
    crane = si_cranes(200.0)['case2']
    force = model.SideForce(700.0, 0.9, 0.0, 'follower')
    planar = integrate.Stepper(dynamics.make_params(crane.reduce(), force, length_rate=0.2),
                               (0.5, -0.4, 0.0, 0.1), step=0.01)
    p = smod.make_params(crane, force, length_rate=0.2)
    stepper = sint.Stepper(p, smod.from_planar_state((0.5, -0.4, 0.0, 0.1)), step=0.01)
    assert stepper.advance(5.0) == planar.advance(5.0) == 500
    assert smod.to_planar_state(stepper.state) == pytest.approx(planar.state, abs=1e-11)
    x3 = LARGE.copy()
    stepper.reset(x3, 0.0)
    stepper.advance(2.0)
    _, xb = sint.integrate_batch(p, x3, 2.0, 0.01)
    assert stepper.state == pytest.approx(xb[-1], rel=0, abs=1e-12)


def test_batch_equals_one_by_one():
    rng = np.random.default_rng(7)
    names = ('baseline', 'case3', 'case3_heading', 'case3_two_units', 'arms_two_units')
    plist = [spatial_pair(n, 300.0, force=model.SideForce(500.0, 0.6, 0.1),
                          ext_force=(10.0, 20.0, 0.0), force_heading=0.3)[0] for n in names]
    batch = smod.stack_params(plist)
    x = np.array([random_state(rng, p) for p in plist])
    got = sdyn.dynamics(1.3, x, batch)
    for i, p in enumerate(plist):
        assert got[i] == pytest.approx(sdyn.dynamics(1.3, x[i], p), rel=1e-13, abs=1e-13)


# --------------------------------------------------------------------------------------------
# Energy, angular momentum, precession


@pytest.mark.parametrize('name', VARIANTS)
def test_energy_conserved_at_large_angles_in_both_axes(name):
    p, ref = spatial_pair(name)
    x0 = large_state(p)
    t = np.linspace(0.0, 30.0, 301)
    states = sint.integrate_reference(p, x0, t)
    energies = np.array([ref.energy(x) for x in states])
    scale = p.hub_mass * G * p.length + p.first_moment * G + p.second_moment * G
    assert np.max(np.abs(energies - energies[0])) / scale < 1e-8
    assert np.max(np.abs(states[:, 1])) > 0.3            # it really swings out of the plane


@pytest.mark.parametrize('name', ('baseline', 'case1', 'case2'))
def test_angular_momentum_about_the_vertical_is_conserved_when_isotropic(name):
    p, ref = spatial_pair(name)
    x0 = large_state(p)
    t = np.linspace(0.0, 30.0, 151)
    states = sint.integrate_reference(p, x0, t)
    momenta = np.array([ref.angular_momentum_z(x) for x in states])
    assert abs(momenta[0]) > 100.0
    assert np.max(np.abs(momenta - momenta[0])) < 1e-8 * abs(momenta[0])


def test_angular_momentum_is_not_conserved_by_a_planar_unit():
    """The check can fail: a tri-pendulum unit on its fixed-heading bearing breaks symmetry."""
    p, ref = spatial_pair('case3_heading')
    t = np.linspace(0.0, 30.0, 151)
    states = sint.integrate_reference(p, large_state(p), t)
    momenta = np.array([ref.angular_momentum_z(x) for x in states])
    assert np.max(np.abs(momenta - momenta[0])) > 1e-3 * abs(momenta[0])


def orbit_orientation(xy):
    """Principal-axis angle of a closed orbit sampled over one period, rad (mod pi)."""
    centred = xy - xy.mean(axis=0)
    sxx, syy = np.mean(centred[:, 0] ** 2), np.mean(centred[:, 1] ** 2)
    sxy = np.mean(centred[:, 0] * centred[:, 1])
    return 0.5 * math.atan2(2.0 * sxy, sxx - syy)


@pytest.mark.slow
def test_spherical_pendulum_orbit_precesses_at_three_eighths_omega_a_b():
    """Small elliptic orbit with angular semi-axes a, b: the axes turn at (3/8) w0 a b."""
    crane = model.Crane(model.Payload(800.0, 12.0))
    p = smod.make_params(crane)
    omega0 = math.sqrt(G / 12.0)
    a, b = 0.08, 0.04
    period = 2.0 * math.pi / omega0
    per = 64
    n_periods = 120
    t = np.arange(n_periods * per + 1) * period / per
    states = sint.integrate_reference(p, (a, 0.0, 0.0, 0.0, 0.0, b * omega0, 0.0, 0.0), t)
    pos = np.stack(sdyn.payload_position(states, p)[:2], axis=-1)
    angles = np.unwrap(2.0 * np.array([orbit_orientation(pos[k * per:(k + 1) * per])
                                       for k in range(n_periods)])) / 2.0
    centres = (np.arange(n_periods) + 0.5) * period
    rate = np.polyfit(centres, angles, 1)[0]
    radius = np.hypot(pos[:, 0], pos[:, 1]) / 12.0
    a_seen, b_seen = np.arcsin(radius.max()), np.arcsin(radius.min())
    closed = 0.375 * omega0 * a_seen * b_seen
    assert rate > 0.0                                     # in the sense of the motion
    assert rate == pytest.approx(closed, rel=2e-3)   # measured: 7e-5
    assert angles[-1] - angles[0] > 0.5                   # turned far enough to measure


# --------------------------------------------------------------------------------------------
# Linearisation: the planar modes twice, and the right extra modes otherwise


@pytest.mark.parametrize('case', ('baseline', 'case1', 'case2'))
def test_isotropic_systems_have_the_planar_modes_twice(case):
    crane = si_cranes(300.0)[case]
    planar = linear.linearize_crane(crane)
    spatial = slin.linearize(smod.make_params(crane))
    want = np.repeat(planar.modes()[0], 2)
    assert spatial.modes()[0] == pytest.approx(want, rel=1e-7)
    omega = np.linspace(0.3, 3.0, 40)
    for heading in (0.0, 1.0, 2.5):
        assert spatial.payload_amplitude(omega, heading) == pytest.approx(
            np.abs(planar.payload_frf(omega)), rel=1e-6)


@pytest.mark.parametrize('case', ('case3', 'arms'))
@pytest.mark.parametrize('heading', (0.0, 0.7))
def test_one_unit_adds_the_bare_pendulum_mode_across_its_plane(case, heading):
    crane = si_cranes(300.0)[case]
    planar = linear.linearize_crane(crane)
    spatial = slin.linearize(smod.make_params(crane, heading=heading))
    across = math.sqrt(G / crane.payload.cable_length)
    want = np.sort(np.append(planar.modes()[0], across))
    assert spatial.modes()[0] == pytest.approx(want, rel=1e-7)
    omega = np.linspace(0.3, 2.0, 30)
    # Along its plane the unit works as in the planar model; across it the payload (with the
    # unit's mass) swings as a bare pendulum.
    assert spatial.payload_amplitude(omega, heading) == pytest.approx(
        np.abs(planar.payload_frf(omega)), rel=1e-6)
    tb = crane.reduce()
    bare = model.Crane(model.Payload(tb.hub_mass, tb.cable_length, tb.suspension_damping))
    assert spatial.payload_amplitude(omega, heading + 0.5 * math.pi) == pytest.approx(
        np.abs(linear.linearize_crane(bare).payload_frf(omega)), rel=1e-6)


def test_two_orthogonal_units_give_the_planar_modes_twice():
    crane = si_cranes(300.0)['case3']
    spatial = slin.linearize(smod.make_params(crane, heading=0.4, second_unit=True))
    # In each axis the hub also carries the other unit, which translates with it.
    heavier = crane.with_payload(mass=crane.payload.mass + crane.absorber.mass)
    want = np.repeat(linear.linearize_crane(heavier).modes()[0], 2)
    assert spatial.modes()[0] == pytest.approx(want, rel=1e-7)


# --------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize('kwargs, name', [
    ({'heading': float('nan')}, 'heading'),
    ({'force_heading': 'north'}, 'force_heading'),
    ({'ext_force': (1.0, 2.0)}, 'ext_force'),
    ({'suspension_accel': (0.0, float('inf'), 0.0)}, 'suspension_accel'),
    ({'second_unit': 1}, 'second_unit'),
])
def test_bad_parameters_name_the_value(kwargs, name):
    crane = si_cranes()['case3']
    with pytest.raises(ParameterError, match=name):
        smod.make_params(crane, **kwargs)


def test_a_second_unit_needs_a_tri_pendulum():
    with pytest.raises(ParameterError, match="second_unit = True .*'below'"):
        smod.make_params(si_cranes()['case2'], second_unit=True)


def test_stacking_refuses_mixed_body_kinds_and_states_of_the_wrong_shape():
    cranes = si_cranes()
    with pytest.raises(ParameterError, match='one body-2 kind'):
        smod.stack_params([smod.make_params(cranes['case2']), smod.make_params(cranes['case3'])])
    p = smod.make_params(cranes['case3'])
    with pytest.raises(ParameterError, match=r'state = .*8 numbers'):
        sint.Stepper(p, (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match=r'x0 = .*shape \(\.\.\., 8\)'):
        sint.integrate_batch(p, np.zeros((3, 4)), 1.0, 0.01)


# --------------------------------------------------------------------------------------------
# A constant suspension acceleration in both axes; tiny forcing at a heading


@pytest.mark.parametrize('name', VARIANTS)
def test_constant_suspension_acceleration_tilts_everything_along_the_effective_gravity(name):
    """At rest in the accelerating frame every cable, link and unit axis lies along g_e."""
    accel = (1.2, -0.7, 0.8)
    p, _ = spatial_pair(name, 300.0, suspension_accel=accel)
    ge = np.array([-accel[0], -accel[1], G + accel[2]])
    e = ge / np.linalg.norm(ge)
    th, ps = math.asin(e[0]), math.atan2(e[1], e[2])
    x = np.zeros(8)
    x[:2] = th, ps
    if p.spherical:
        x[2:4] = th, ps
    else:
        for j, heading in ((2, p.heading), (3, p.heading + 0.5 * math.pi)):
            if (p.has_a, p.has_b)[j - 2]:
                x[j] = math.atan2(ge[0] * math.cos(heading) + ge[1] * math.sin(heading), ge[2])
    assert np.max(np.abs(sdyn.accelerations(0.0, x, p))) < 1e-12
    assert abs(ps) > 0.05 and abs(th) > 0.1


def harmonic_fit(t, y, omega):
    """Complex X with y(t) = Im(X e^{i omega t}) + const, by least squares."""
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef = np.linalg.lstsq(basis, y, rcond=None)[0]
    return coef[1] + 1j * coef[0]


@pytest.mark.parametrize('name', ('case2', 'case3_heading'))
def test_tiny_forcing_at_a_heading_reproduces_the_linear_response(name):
    """Started on the linear steady state, the nonlinear model stays on it, in both axes."""
    crane_name, heading, second = VARIANTS[name]
    crane = si_cranes(300.0)[crane_name]
    omega = 0.95 * math.sqrt(G / crane.reduce().payload_distance)
    lin = slin.linearize(smod.make_params(crane, heading=heading, second_unit=second))
    amplitude = 1e-3 / np.max(np.abs(lin.frf(omega, 0.3)))          # swings of 1e-3 rad
    force = model.SideForce(amplitude, omega, 0.0, 'horizontal')
    p = smod.make_params(crane, force, heading=heading, second_unit=second,
                         force_heading=0.3)
    response = np.zeros(4, dtype=complex)
    response[list(lin.coordinates)] = lin.frf(omega, 0.3)[0] * force.amplitude
    # F sin(omega t) drives Im(H F e^{i omega t}).
    x0 = np.concatenate([response.imag, omega * response.real])
    period = 2.0 * math.pi / omega
    t = np.linspace(4 * period, 12 * period, 321)
    states = sint.integrate_reference(p, x0, np.r_[0.0, t], rtol=1e-10, atol=1e-14)[1:]
    assert np.abs(response[1]) > 0.1 * np.abs(response[0])      # both axes swing
    for j in lin.coordinates:
        assert abs(harmonic_fit(t, states[:, j], omega) - response[j]) < 1e-4 * np.max(
            np.abs(response))


def test_direction_and_payload_helpers_follow_the_convention():
    from spatial_oracles import cardan, DOWN
    for th, ps in ((0.3, -0.7), (-1.2, 0.4), (0.0, 0.0)):
        assert smod.cable_direction(th, ps) == pytest.approx(cardan(th, ps) @ DOWN, abs=1e-15)
    x = np.array([0.1, -0.2, 0.3, 0.4, 0.0, 0.0, 0.0, 0.0])
    for name, want in (('case1', (0.3, 0.4)), ('case2', (0.1, -0.2)), ('case3', (0.1, -0.2))):
        p, ref = spatial_pair(name)
        assert tuple(float(a) for a in sdyn.payload_angles(x, p)) == want
        position = np.array(sdyn.payload_position(x, p))
        assert position == pytest.approx(np.real(ref.positions(x[:4], 0.0)[ref.payload]),
                                         abs=1e-12)
