"""
Oracles for the equations of motion: energy, an independent Lagrangian, closed forms.

Nothing here re-derives the code's own formulas. The reference is the *point-mass* model:
every mass of the crane sits at its geometric position (hub on the cable, arm masses on their
arms), kinetic and potential energy are summed over those points, and the equations of motion
come from numerical differentiation of that Lagrangian. The paper's printed equations are
evaluated as printed, to show which are right and which are errata.
"""

import math
import zlib

from crane_absorber import dynamics, integrate, linear, model
import lagrange
import numpy as np
import pytest

G = model.GRAVITY
THIRD = 2.0 * math.pi / 3.0

# A general rigid absorber: four arms of unequal mass, distance and angle.
ODD_ARMS = (model.Arm(40.0, 1.3, 0.35), model.Arm(25.0, 0.9, 2.2),
            model.Arm(30.0, 1.6, -2.6), model.Arm(15.0, 0.6, 4.1))


def si_cranes(damping=0.0, mode='relative'):
    """One crane of every kind in SI units, with damping c1 = c2 = ``damping`` (N m s/rad)."""
    c = damping
    return {
        'baseline': model.Crane(model.Payload(1200.0, 18.0, c)),
        'case1': model.Crane(model.Payload(900.0, 11.0, c),
                             model.CableAbsorber(300.0, 7.0, c, mode)),
        'case2': model.Crane(model.Payload(1000.0, 16.0, c),
                             model.HangingAbsorber(150.0, 9.0, c, mode)),
        'case3': model.Crane(model.Payload(1500.0, 20.0, c),
                             model.TriPendulum(60.0, 2.6, 1.8, c, mode)),
        'arms': model.Crane(model.Payload(800.0, 14.0, c),
                            model.ArmAbsorber(ODD_ARMS, c, mode)),
    }


CASES = tuple(si_cranes())


def group_cranes(direction='follower', mode='absolute'):
    """One damped crane of every kind built from the paper's groups, l = 8 m."""
    kw = {'length': 8.0, 'damping_mode': mode, 'direction': direction}
    out = {
        'baseline': model.baseline_from_groups(d1=0.08, f1=1e-4, cable_length=8.0,
                                               direction=direction),
        'case1': model.case1_from_groups(0.5, 1.0, lam=1e-4, d1=0.08, d2=0.1, **kw),
        'case2': model.case2_from_groups(0.1, 1.2, lam=1e-3, d1=0.05, d2=0.1, **kw),
        'case3': model.case3_from_groups(0.05, 1.39, 10.0, f1=1e-4, d1=0.05, d2=0.1, **kw),
    }
    crane3, force3 = out['case3']
    out['arms'] = (model.Crane(crane3.payload, model.ArmAbsorber(ODD_ARMS, 200.0, mode),
                               crane3.gravity), force3)
    return out


# --------------------------------------------------------------------------------------------
# The independent reference: point masses at their positions


class PointMasses:
    """
    The crane as point masses, with hoisting and suspension motion as functions of time.

    Built from the physical description (payload, absorber masses and distances), not from
    :class:`~crane_absorber.model.TwoBody`. ``th2`` is the angle of the absorber's first-moment
    axis, so each arm sits at ``th2 + angle - offset``.
    """

    def __init__(self, crane, force=None, ext_force=(0.0, 0.0), suspension_accel=(0.0, 0.0),
                 suspension_velocity=(0.0, 0.0), length=None, length_rate=0.0,
                 length_accel=0.0, t_ref=0.0, motion=None):
        p, a = crane.payload, crane.absorber
        # Moving masses: {absorber field: h(t)} (complex-safe), the distance of the masses
        # that field sets, as a function of time.
        self.motion = dict(motion or {})
        self.g = crane.gravity
        self.force = force
        self.ext = ext_force
        self.acc = suspension_accel
        self.vel = suspension_velocity
        self.hoist = (p.cable_length if length is None else length, length_rate, length_accel,
                      t_ref)
        self.c1, self.c2 = p.damping, a.damping
        self.relative = a.damping_mode == 'relative'
        self.has_body2 = a.kind != 'none'
        # Each point: (mass, distance from the hub along body 2, angle from the th2 axis), and
        # the absorber field that sets its distance (None: it does not move).
        if a.kind == 'none':
            self.points, self.payload = [(p.mass, 0.0, 0.0)], 0
            self.fields = [None]
        elif a.kind == 'cable':
            self.points, self.payload = [(a.mass, 0.0, 0.0), (p.mass, a.payload_drop, 0.0)], 1
            self.fields = [None, 'payload_drop']
        elif a.kind == 'below':
            self.points, self.payload = [(p.mass, 0.0, 0.0), (a.mass, a.length, 0.0)], 0
            self.fields = [None, 'length']
        else:
            if a.kind == 'tri_pendulum':
                arms = [(a.arm_mass, a.arm_length, 0.0), (a.arm_mass, a.side_arm_length, THIRD),
                        (a.arm_mass, a.side_arm_length, -THIRD)]
                self.fields = [None, 'arm_length', 'side_arm_length', 'side_arm_length']
            else:
                arms = [(arm.mass, arm.distance, arm.angle) for arm in a.arms]
                self.fields = [None] * (1 + len(arms))
            sx = sum(m * r * math.sin(b) for m, r, b in arms)
            sy = sum(m * r * math.cos(b) for m, r, b in arms)
            offset = math.atan2(sx, sy)
            self.points = [(p.mass, 0.0, 0.0)] + [(m, r, b - offset) for m, r, b in arms]
            self.payload = 0
        self.masses = np.array([pt[0] for pt in self.points])
        assert set(self.motion) <= set(self.fields)

    def length(self, t):
        l0, rate, accel, t_ref = self.hoist
        tau = t - t_ref
        return l0 + rate * tau + 0.5 * accel * tau * tau

    def suspension(self, t):
        """Suspension point (x, y), m, y down; it accelerates a_up *upwards*."""
        return (self.vel[0] * t + 0.5 * self.acc[0] * t * t,
                self.vel[1] * t - 0.5 * self.acc[1] * t * t)

    def positions(self, q, t):
        """(n, 2) positions, y down; complex-safe for complex-step derivatives."""
        th1, th2 = q
        ox, oy = self.suspension(t)
        l = self.length(t)  # noqa: E741 (the paper's symbol)
        hx, hy = ox + l * np.sin(th1), oy + l * np.cos(th1)
        r_of = [self.motion[f](t) if f in self.motion else r
                for f, (_, r, _) in zip(self.fields, self.points)]
        return [(hx + r * np.sin(th2 + b), hy + r * np.cos(th2 + b))
                for r, (_, _, b) in zip(r_of, self.points)]

    def velocities(self, q, qd, t, h=1e-30):
        """Exact total time derivative of the positions along (q', 1), by complex step."""
        qc = (q[0] + 1j * h * qd[0], q[1] + 1j * h * qd[1])
        return [(x.imag / h, y.imag / h) for x, y in self.positions(qc, t + 1j * h)]

    def kinetic(self, q, qd, t):
        return sum(0.5 * m * (vx * vx + vy * vy)
                   for m, (vx, vy) in zip(self.masses, self.velocities(q, qd, t)))

    def potential(self, q, t):
        return -sum(m * self.g * y for m, (x, y) in zip(self.masses, self.positions(q, t)))

    def lagrangian(self, q, qd, t):
        return self.kinetic(q, qd, t) - self.potential(q, t)

    def energy(self, x, t=0.0):
        q, qd = (x[0], x[1]), (x[2], x[3])
        return self.kinetic(q, qd, t) + self.potential(q, t)

    def rayleigh(self, q, qd, t):
        w1, w2 = qd
        w2 = w2 - w1 if self.relative else w2
        return 0.5 * self.c1 * w1 * w1 + 0.5 * self.c2 * w2 * w2 * self.has_body2

    def applied_force(self, q, t):
        """Force on the payload point (Fx, Fy), N, y down."""
        fx, fy = self.ext
        if self.force is None:
            return fx, fy
        f = self.force.amplitude * math.sin(self.force.frequency * t + self.force.phase)
        if self.force.direction == 'horizontal':
            return fx + f, fy
        # Follower: perpendicular to the payload's own cable, towards its increasing angle.
        pos = self.positions(q, t)
        px, py = pos[self.payload]
        if self.payload == 0:
            ax, ay = self.suspension(t)
        else:
            ax, ay = pos[0]
        ux, uy = px - ax, py - ay
        norm = math.hypot(ux, uy)
        return fx + f * uy / norm, fy - f * ux / norm

    def generalized_force(self, q, t, h=1e-30):
        """Virtual work of the applied force on the payload: Q_j = F . d r_payload / d q_j."""
        fx, fy = self.applied_force(q, t)
        out = []
        for j in range(2):
            qc = [complex(q[0]), complex(q[1])]
            qc[j] += 1j * h
            x, y = self.positions(qc, t)[self.payload]
            out.append(fx * x.imag / h + fy * y.imag / h)
        return np.array(out)

    def accelerations(self, x, t):
        """Return q'' from d/dt dL/dq' - dL/dq = Q - dR/dq', by numerical differentiation."""
        q, qd = np.array(x[:2], float), np.array(x[2:], float)
        return lagrange.accelerations(self, q, qd, t, [0, 1] if self.has_body2 else [0])


def params_for(crane, force=None, **inputs):
    """Return matching (Params, PointMasses) for the same crane and inputs."""
    velocity = inputs.pop('suspension_velocity', (0.0, 0.0))
    p = dynamics.make_params(crane.reduce(), force, **inputs)
    return p, PointMasses(crane, force, suspension_velocity=velocity, **inputs)


def swing_energy_scale(p):
    """Energy above the hanging rest, J, of a state: the scale for relative drift."""
    return p.hub_mass * p.gravity * p.length + p.first_moment * p.gravity


LARGE_STATE = (0.9, -1.1, 0.25, -0.6)


# --------------------------------------------------------------------------------------------
# (2) Independent check of the equations of motion


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('mode', model.DAMPING_MODES)
@pytest.mark.parametrize('direction', model.FORCE_DIRECTIONS)
def test_equations_match_point_mass_lagrangian(case, mode, direction):
    rng = np.random.default_rng(zlib.crc32(f'{case}{mode}{direction}'.encode()))
    crane = si_cranes(damping=350.0, mode=mode)[case]
    for _ in range(6):
        force = model.SideForce(rng.uniform(100.0, 3000.0), rng.uniform(0.2, 2.0),
                                rng.uniform(-3.0, 3.0), direction)
        inputs = {'ext_force': tuple(rng.uniform(-800.0, 800.0, 2)),
                  'suspension_accel': tuple(rng.uniform(-2.0, 2.0, 2)),
                  'suspension_velocity': tuple(rng.uniform(-1.0, 1.0, 2)),
                  'length': crane.payload.cable_length * rng.uniform(0.6, 1.2),
                  'length_rate': rng.uniform(-1.0, 1.0), 'length_accel': rng.uniform(-0.3, 0.3),
                  't_ref': rng.uniform(-2.0, 2.0)}
        p, ref = params_for(crane, force, **inputs)
        x = (rng.uniform(-1.3, 1.3), rng.uniform(-1.3, 1.3), rng.uniform(-1.0, 1.0),
             rng.uniform(-1.5, 1.5))
        t = rng.uniform(0.0, 3.0)
        got = np.array(dynamics.dynamics(t, x, p)[2:])
        want = ref.accelerations(x, t)
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7 * np.max(np.abs(want)))


def test_point_mass_reference_can_tell_a_wrong_model():
    """The reference is sensitive: a 1 % error in the absorber's first moment is caught."""
    crane = si_cranes(damping=0.0)['case3']
    p, ref = params_for(crane, model.SideForce(500.0, 0.7, 0.0, 'horizontal'))
    x = (0.4, -0.7, 0.3, 0.8)
    bad = p._replace(first_moment=1.01 * p.first_moment)
    want = ref.accelerations(x, 0.4)
    good = np.array(dynamics.dynamics(0.4, x, p)[2:])
    wrong = np.array(dynamics.dynamics(0.4, x, bad)[2:])
    assert np.max(np.abs(good - want)) < 1e-6 * np.max(np.abs(want))
    assert np.max(np.abs(wrong - want)) > 1e-3 * np.max(np.abs(want))


@pytest.mark.parametrize('case', CASES)
def test_energy_function_is_the_point_mass_energy(case):
    crane = si_cranes()[case]
    p, ref = params_for(crane)
    for x in (LARGE_STATE, (-0.3, 2.0, -1.0, 0.4), (0.0, 0.0, 0.0, 0.0)):
        if not crane.reduce().has_body2:
            x = (x[0], 0.0, x[2], 0.0)
        assert dynamics.energy(x, p) == pytest.approx(ref.energy(x), rel=1e-12, abs=1e-9)


# --------------------------------------------------------------------------------------------
# (1) Energy conservation, undamped and unforced


@pytest.mark.parametrize('case', CASES)
def test_energy_conserved_at_large_angles(case):
    crane = si_cranes()[case]
    p, ref = params_for(crane)
    x0 = LARGE_STATE if crane.reduce().has_body2 else (LARGE_STATE[0], 0.0, LARGE_STATE[2], 0.0)
    t = np.linspace(0.0, 60.0, 601)
    states = integrate.integrate_reference(p, x0, t)
    energies = np.array([ref.energy(x) for x in states])
    drift = np.max(np.abs(energies - energies[0])) / swing_energy_scale(p)
    assert drift < 1e-8
    # Large angles really were visited (the test is not in the linear regime).
    assert np.max(np.abs(states[:, 0])) > 0.5


# --------------------------------------------------------------------------------------------
# (3) Constant trolley acceleration


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('accel', [(1.2, 0.0), (-0.8, 1.5)])
def test_constant_suspension_acceleration_settles_at_tilt(case, accel):
    crane = group_cranes(mode='absolute')[case][0]
    crane = crane.with_payload(damping=4.0 * crane.payload.damping)
    if crane.kind != 'none':
        crane = crane.with_absorber(damping=4.0 * crane.absorber.damping)
    p = dynamics.make_params(crane.reduce(), suspension_accel=accel)
    tilt = -math.atan2(accel[0], G + accel[1])
    # At the predicted tilt nothing accelerates ...
    assert dynamics.dynamics(0.0, (tilt, tilt, 0.0, 0.0), p)[2:] == pytest.approx(
        (0.0, 0.0), abs=1e-12)
    # ... and starting from rest the swing settles there.
    period = 2.0 * math.pi / math.sqrt(G / crane.reduce().payload_distance)
    t = np.linspace(0.0, 60.0 * period, 3)
    end = integrate.integrate_reference(p, (0.0, 0.0, 0.0, 0.0), t, rtol=1e-10)[-1]
    assert end[0] == pytest.approx(tilt, abs=1e-6)
    if crane.reduce().has_body2:
        assert end[1] == pytest.approx(tilt, abs=1e-6)
    assert abs(tilt) > 0.05


# --------------------------------------------------------------------------------------------
# (4) Slow hoisting: the adiabatic invariant


def pendulum_amplitude(x, p):
    """Swing amplitude of a single pendulum at fixed length, from its energy, rad."""
    l = p.length  # noqa: E741 (the paper's symbol)
    e = 0.5 * l * l * x[2] ** 2 + G * l * (1.0 - math.cos(x[0]))
    return math.acos(1.0 - e / (G * l))


@pytest.mark.parametrize('l0, l1', [(20.0, 10.0), (10.0, 20.0)])
def test_slow_hoisting_follows_minus_three_quarter_power(l0, l1):
    crane = model.Crane(model.Payload(1000.0, l0))
    tb = crane.reduce()
    rate = 0.05 * math.copysign(1.0, l1 - l0)
    t_hoist = (l1 - l0) / rate
    still0 = dynamics.make_params(tb, length=l0)
    x = integrate.integrate_reference(still0, (0.04, 0.0, 0.0, 0.0), [0.0, 20.0])[-1]
    a0 = pendulum_amplitude(x, still0)
    hoist = dynamics.make_params(tb, length=l0, length_rate=rate, t_ref=20.0)
    x = integrate.integrate_reference(hoist, x, [20.0, 20.0 + t_hoist])[-1]
    still1 = dynamics.make_params(tb, length=l1, t_ref=20.0 + t_hoist)
    a1 = pendulum_amplitude(x, still1)
    assert a1 / a0 == pytest.approx((l1 / l0) ** -0.75, rel=0.01)


# --------------------------------------------------------------------------------------------
# (5) Tiny forcing: the nonlinear steady state is the linear FRF


def harmonic_fit(t, y, omega):
    """Complex X with y(t) = Im(X e^{i omega t}) + const, by least squares."""
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef = np.linalg.lstsq(basis, y, rcond=None)[0]
    return coef[1] + 1j * coef[0]


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('n', [0.9, 1.12])
def test_tiny_forcing_reproduces_linear_frf(case, n):
    """From rest, 60 forcing periods of the nonlinear model, then fit the last 8 periods."""
    direction = 'horizontal' if case in ('case2', 'arms') else 'follower'
    crane, force = group_cranes(direction=direction)[case]
    tb = crane.reduce()
    force = model.SideForce(force.amplitude, n * math.sqrt(G / tb.payload_distance), 0.0,
                            direction)
    lin = linear.linearize_crane(crane, force)
    p = dynamics.make_params(tb, force)
    period = 2.0 * math.pi / force.frequency
    t = np.linspace(52 * period, 60 * period, 401)
    states = integrate.integrate_reference(p, (0.0, 0.0, 0.0, 0.0), np.r_[0.0, t], rtol=1e-9,
                                           atol=1e-14)[1:]
    payload = states[:, 1 if tb.payload_on_body2 else 0]
    # F sin(omega t) drives Im(H F e^{i omega t}): the fit returns H F, phase included.
    want = lin.payload_frf(force.frequency)[0] * force.amplitude
    assert 1e-5 < abs(want) < 1e-2       # tiny, but well above the integrator's tolerance
    assert abs(harmonic_fit(t, payload, force.frequency) - want) < 2e-3 * abs(want)
    assert np.max(np.abs(payload)) == pytest.approx(abs(want), rel=0.01)
    if tb.has_body2:
        absorber = states[:, 0 if tb.payload_on_body2 else 1]
        want2 = lin.absorber_frf(force.frequency)[0] * force.amplitude
        assert abs(harmonic_fit(t, absorber, force.frequency) - want2) < 2e-3 * abs(want2)
        assert np.max(np.abs(absorber)) == pytest.approx(abs(want2), rel=0.01)


# --------------------------------------------------------------------------------------------
# (6) Locked absorber: the rigid compound pendulum


def rigid_frequency(crane):
    """sqrt(g (m_t l + S) / (m_t l^2 + 2 S l + J)) from the physical masses, rad/s."""
    ref = PointMasses(crane)
    l = crane.payload.cable_length  # noqa: E741 (the paper's symbol)
    # Static moment and inertia of every point about the suspension point, first-moment
    # axis along the cable.
    first = sum(m * (l + r * math.cos(b)) for m, r, b in ref.points)
    inertia = sum(m * ((l + r * math.cos(b)) ** 2 + (r * math.sin(b)) ** 2)
                  for m, r, b in ref.points)
    return math.sqrt(crane.gravity * first / inertia)


def zero_crossing_period(t, y):
    idx = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))
    tz = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    return np.mean(np.diff(tz))


@pytest.mark.parametrize('case', ['case1', 'case2', 'case3', 'arms'])
def test_locked_absorber_swings_as_a_rigid_compound_pendulum(case):
    crane = si_cranes()[case]
    tb = crane.reduce()
    p = dynamics.make_params(tb, locked=True)
    # The closed form written with the reduced quantities agrees with the point masses.
    m, s, j, l = tb.hub_mass, tb.first_moment, tb.inertia, tb.cable_length  # noqa: E741
    closed = math.sqrt(G * (m * l + s) / (m * l * l + 2 * s * l + j))
    assert closed == pytest.approx(rigid_frequency(crane), rel=1e-12)
    period = 2.0 * math.pi / closed
    t = np.linspace(0.0, 12.0 * period, 4801)
    amp = 0.01
    states = integrate.integrate_reference(p, (amp, amp, 0.0, 0.0), t)
    # A pendulum's frequency at amplitude A is omega (1 - A^2 / 16 + ...).
    assert 2.0 * math.pi / zero_crossing_period(t, states[:, 0]) == pytest.approx(
        closed * (1.0 - amp * amp / 16.0), rel=1e-7)
    assert np.max(np.abs(states[:, 1] - states[:, 0])) < 1e-12
    # Unlocked, the same crane has other frequencies: the lock really is what is measured.
    free = linear.linearize(tb).modes()[0]
    assert np.min(np.abs(free - closed)) > 1e-3 * closed


@pytest.mark.parametrize('case', ['case2', 'arms'])
def test_locked_relative_angle_stays_constant_at_large_swing(case):
    crane = si_cranes(damping=200.0)[case]
    p = dynamics.make_params(crane.reduce(), model.SideForce(900.0, 0.8), locked=True)
    t = np.linspace(0.0, 40.0, 401)
    states = integrate.integrate_reference(p, (0.7, 1.0, -0.2, -0.2), t)
    assert np.max(np.abs(states[:, 1] - states[:, 0] - 0.3)) < 1e-10
    assert np.max(np.abs(states[:, 0])) > 0.3


# --------------------------------------------------------------------------------------------
# (7) The batch path is the scalar path


def random_params(rng):
    case = CASES[rng.integers(len(CASES))]
    mode = model.DAMPING_MODES[rng.integers(2)]
    crane = si_cranes(damping=rng.uniform(0.0, 500.0), mode=mode)[case]
    force = model.SideForce(rng.uniform(0.0, 2000.0), rng.uniform(0.0, 2.0),
                            rng.uniform(-3.0, 3.0), model.FORCE_DIRECTIONS[rng.integers(2)])
    return dynamics.make_params(
        crane.reduce(), force, ext_force=tuple(rng.uniform(-500, 500, 2)),
        suspension_accel=tuple(rng.uniform(-2, 2, 2)),
        length=crane.payload.cable_length * rng.uniform(0.5, 1.5),
        length_rate=rng.uniform(-1, 1), length_accel=rng.uniform(-0.2, 0.2),
        t_ref=rng.uniform(-1, 1), locked=bool(rng.integers(2)))


def test_dynamics_batch_equals_dynamics():
    rng = np.random.default_rng(7)
    plist = [random_params(rng) for _ in range(40)]
    batch = dynamics.stack_params(plist)
    x = rng.uniform(-1.5, 1.5, (40, 4))
    t = 1.7
    got = dynamics.dynamics_batch(t, x, batch)
    want = np.array([dynamics.dynamics(t, tuple(xi), pi) for xi, pi in zip(x, plist)])
    assert got.shape == (40, 4)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # Many states of one crane, and one time per state, broadcast too.
    times = rng.uniform(0.0, 5.0, 40)
    got = dynamics.dynamics_batch(times, x, plist[0])
    want = np.array([dynamics.dynamics(ti, tuple(xi), plist[0]) for ti, xi in zip(times, x)])
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # The random sets really differ (locked and free, with and without body 2).
    assert len({float(v) for v in batch.locked}) == 2


# --------------------------------------------------------------------------------------------
# (8) The paper's nondimensional equations: Eq 21 is right, Eqs 10, 18, 19, A34 are errata


def eq21_accelerations(x, tau, g, printed_eq19=False):
    """
    Paper Eq 21 (time in 1/Omega1, Omega1 = 1), solved for (th1'', th2'').

    The paper's f1 is ``-f1 sin(n tau)`` for our force ``+F sin(omega t)``.
    """
    th1, th2, w1, w2 = x
    a = g['mu'] * (g['gamma'] - 1.0) / g['eta']
    b = g['eta'] * (g['gamma'] - 1.0) / (g['gamma'] ** 2 + 2.0)
    c, s = math.cos(th1 - th2), math.sin(th1 - th2)
    f1 = -g['f1'] * math.sin(g['n'] * tau)
    r1 = -a * s * w2 * w2 - math.sin(th1) - g['d1'] * w1 - f1
    r2 = b * s * w1 * w1 - b * math.sin(th2) - g['d2'] * w2
    if printed_eq19:
        r2 -= 2.0 * b * s * w1 * w1
    return np.linalg.solve([[1.0, a * c], [b * c, 1.0]], [r1, r2])


def test_case3_dynamics_is_paper_eq21():
    rng = np.random.default_rng(21)
    for _ in range(20):
        g = {'mu': rng.uniform(0.01, 0.3), 'gamma': rng.uniform(1.05, 3.0),
             'eta': rng.uniform(2.0, 25.0), 'f1': rng.uniform(0.0, 0.01),
             'n': rng.uniform(0.5, 1.5), 'd1': rng.uniform(0.0, 0.2), 'd2': rng.uniform(0.0, 0.3)}
        length = rng.uniform(5.0, 40.0)
        crane, force = model.case3_from_groups(length=length, damping_mode='absolute',
                                               direction='follower', **g)
        p = dynamics.make_params(crane.reduce(), force)
        omega1 = math.sqrt(G / length)
        x = rng.uniform(-1.2, 1.2, 4)
        tau = rng.uniform(0.0, 50.0)
        xd = (x[0], x[1], x[2] * omega1, x[3] * omega1)
        got = np.array(dynamics.dynamics(tau / omega1, xd, p)[2:]) / omega1 ** 2
        assert got == pytest.approx(eq21_accelerations(x, tau, g), rel=1e-9, abs=1e-12)


def conserved_drift(rhs, crane, x0, t_end):
    """Largest |E - E0| / (swing energy scale) of the point-mass energy along rhs's flow."""
    from scipy.integrate import solve_ivp

    ref = PointMasses(crane)
    p = dynamics.make_params(crane.reduce())
    t = np.linspace(0.0, t_end, 401)

    def runaway(t, x):                      # a wrong equation may spin up: stop it early
        return 20.0 - max(abs(x[2]), abs(x[3]))

    runaway.terminal = True
    sol = solve_ivp(rhs, (0.0, t_end), x0, method='DOP853', t_eval=t, rtol=1e-12, atol=1e-13,
                    events=runaway)
    energies = np.array([ref.energy(x) for x in sol.y.T])
    return np.max(np.abs(energies - energies[0])) / swing_energy_scale(p)


@pytest.mark.slow
def test_printed_eq19_does_not_conserve_energy_ours_does():
    """Erratum 4: Eq 19 line 2 prints +M l1 (h1-h2) th1'^2 sin(th1-th2); it must be minus."""
    g = {'mu': 0.05, 'gamma': 1.39, 'eta': 10.0, 'f1': 0.0, 'n': 1.0, 'd1': 0.0, 'd2': 0.0}
    crane, _ = model.case3_from_groups(length=9.81, **g)    # Omega1 = 1 rad/s: tau = t
    x0 = (0.5, -1.0, 0.2, 0.9)

    def printed(t, x):
        return (x[2], x[3], *eq21_accelerations(x, t, g, printed_eq19=True))

    def eq21(t, x):
        return (x[2], x[3], *eq21_accelerations(x, t, g))

    p = dynamics.make_params(crane.reduce())
    ours = conserved_drift(lambda t, x: dynamics.dynamics(t, x, p), crane, x0, 60.0)
    assert ours < 1e-8
    assert conserved_drift(eq21, crane, x0, 60.0) < 1e-8
    assert conserved_drift(printed, crane, x0, 60.0) > 1e-3


def test_printed_a34_does_not_conserve_energy():
    """Erratum 4: A34's th2'^2 term carries sin(th2 - th1) where sin(th1 - th2) is right."""
    crane = si_cranes()['case3']
    tb = crane.reduce()
    l = tb.cable_length  # noqa: E741 (the paper's symbol)

    def printed(t, x):
        # (m+3M) l1^2 th1'' + M l1 (h1-h2) th2'' c + M l1 (h1-h2) th2'^2 sin(th2-th1) + ...
        th1, th2, w1, w2 = x
        c, sn = math.cos(th2 - th1), math.sin(th2 - th1)
        sl = tb.first_moment * l
        r1 = -sl * w2 * w2 * sn - tb.hub_mass * G * l * math.sin(th1)
        r2 = -sl * w1 * w1 * sn - tb.first_moment * G * math.sin(th2)
        a = np.linalg.solve([[tb.hub_mass * l * l, sl * c], [sl * c, tb.inertia]], [r1, r2])
        return (w1, w2, a[0], a[1])

    def corrected(t, x):
        th1, th2, w1, w2 = x
        c, sn = math.cos(th2 - th1), math.sin(th2 - th1)
        sl = tb.first_moment * l
        r1 = sl * w2 * w2 * sn - tb.hub_mass * G * l * math.sin(th1)
        r2 = -sl * w1 * w1 * sn - tb.first_moment * G * math.sin(th2)
        a = np.linalg.solve([[tb.hub_mass * l * l, sl * c], [sl * c, tb.inertia]], [r1, r2])
        return (w1, w2, a[0], a[1])

    x0 = (0.5, -1.0, 0.2, 0.9)
    p = dynamics.make_params(tb)
    for x in (x0, (-0.2, 1.3, 0.5, -0.4)):
        assert corrected(0.0, x)[2:] == pytest.approx(dynamics.dynamics(0.0, x, p)[2:],
                                                      rel=1e-12)
    assert conserved_drift(corrected, crane, x0, 60.0) < 1e-8
    assert conserved_drift(printed, crane, x0, 60.0) > 1e-3


def eq8_accelerations(x, mu, eta, omega2_sq, f_hub=0.0, f_payload=0.0, printed_eq10=False):
    """
    Paper Eq 8 (Cases I and II, time in s), solved for (th1'', th2'').

    ``f_hub`` = F1/(M2 L2) and ``f_payload`` = F2/(M2 L2) with the paper's sign (-F).
    ``printed_eq10`` puts th1' where Eq 10 prints it in place of th1'' (erratum 1).
    """
    th1, th2, w1, w2 = x
    c, sn = math.cos(th2 - th1), math.sin(th2 - th1)
    r2 = -f_payload - eta * w1 * w1 * sn - omega2_sq * math.sin(th2)
    r1 = -mu * f_payload * c - mu * f_hub - omega2_sq * math.sin(th1) + mu * w2 * w2 * sn
    if printed_eq10:
        # th2'' + eta th1' c = r2  and  eta th1'' + mu th2'' c = r1
        a2 = r2 - eta * w1 * c
        return np.array([(r1 - mu * c * a2) / eta, a2])
    return np.linalg.solve([[eta, mu * c], [eta * c, 1.0]], [r1, r2])


@pytest.mark.parametrize('case', ['case1', 'case2'])
def test_cases_1_and_2_dynamics_is_paper_eq8(case):
    rng = np.random.default_rng(8)
    for _ in range(10):
        mu, eta, lam, n = rng.uniform(0.05, 0.95), rng.uniform(0.3, 4.0), rng.uniform(0, 0.02), 1.1
        build = model.case1_from_groups if case == 'case1' else model.case2_from_groups
        crane, force = build(mu, eta, lam=lam, n=n, direction='follower')
        tb = crane.reduce()
        l2 = tb.payload_lever if case == 'case1' else crane.absorber.length
        m2 = crane.payload.mass if case == 'case1' else crane.absorber.mass
        p = dynamics.make_params(tb, force)
        x = rng.uniform(-1.2, 1.2, 4)
        t = rng.uniform(0.0, 30.0)
        f = -force.amplitude * math.sin(force.frequency * t) / (m2 * l2)    # paper's sign
        kw = {'f_payload': f} if case == 'case1' else {'f_hub': f}
        want = eq8_accelerations(x, mu, eta, G / l2, **kw)
        assert dynamics.dynamics(t, x, p)[2:] == pytest.approx(want, rel=1e-9, abs=1e-12)


@pytest.mark.slow
def test_printed_eq10_does_not_conserve_energy():
    """Erratum 1: Eq 10 prints eta th1' cos(th2 - th1) where eta th1'' is meant."""
    mu, eta = 0.75, 1.5
    crane, _ = model.case1_from_groups(mu, eta)
    l2 = crane.absorber.payload_drop
    x0 = (0.6, -0.9, 0.1, 0.4)

    def rhs(printed):
        return lambda t, x: (x[2], x[3], *eq8_accelerations(x, mu, eta, G / l2,
                                                            printed_eq10=printed))

    assert conserved_drift(rhs(False), crane, x0, 40.0) < 1e-8
    assert conserved_drift(rhs(True), crane, x0, 40.0) > 1e-3


@pytest.mark.slow
def test_printed_eq18_damping_pumps_energy_in():
    """
    Erratum 3: Eq 18 adds +d1 th1' and +d2 th2' on the right-hand side (negative damping).

    Erratum 1 (th1' for th1'') is corrected here, so only the printed damping is tested.
    """
    mu, eta, d = 0.05, 1.0, 0.05
    crane, _ = model.case2_from_groups(mu, eta, d1=d, d2=d, damping_mode='absolute')
    omega = math.sqrt(G / crane.payload.cable_length)
    ref = PointMasses(crane)
    p = dynamics.make_params(crane.reduce())

    def printed(t, x):
        th1, th2, w1, w2 = x
        c, sn = math.cos(th2 - th1), math.sin(th2 - th1)
        om2 = omega * omega * eta
        r2 = -eta * w1 * w1 * sn - om2 * math.sin(th2) + d * omega * w1
        r1 = -om2 * math.sin(th1) + mu * w2 * w2 * sn + d * omega * w2
        a = np.linalg.solve([[eta * c, 1.0], [eta, mu * c]], [r2, r1])
        return (w1, w2, a[0], a[1])

    from scipy.integrate import solve_ivp
    x0 = (0.2, 0.1, 0.0, 0.0)
    t_end = 20.0 * 2.0 * math.pi / omega
    end_printed = solve_ivp(printed, (0, t_end), x0, rtol=1e-10, atol=1e-12).y[:, -1]
    end_ours = integrate.integrate_reference(p, x0, [0.0, t_end])[-1]
    e0 = ref.energy(x0)
    assert ref.energy(end_ours) < e0
    assert ref.energy(end_printed) > e0


# --------------------------------------------------------------------------------------------
# The paper's linear closed forms against the linearised model


def test_case1_frf_is_paper_eq13():
    """Eq 13 (undamped): A1 absorber, B1 payload, for F2 = lam M2 L sin(omega t)."""
    for mu, eta, n in ((0.95, 1.0, 0.8), (0.75, 3.5, 1.0), (0.5, 0.4, 1.3)):
        crane, force = model.case1_from_groups(mu, eta, lam=0.01, n=n)
        omega_ref = math.sqrt(G / crane.reduce().payload_distance)
        w, lam = n * omega_ref, 0.01 * omega_ref ** 2
        den = w ** 4 * eta * (1 - mu) + (1 + eta) ** 2 * omega_ref ** 2 * (omega_ref ** 2 - w ** 2)
        a1 = -lam * mu * omega_ref ** 2 * (1 + eta) ** 2 / den
        b1 = -lam * (1 + eta) * (omega_ref ** 2 * (1 + eta) - eta * (1 - mu) * w ** 2) / den
        lin = linear.linearize_crane(crane, force)
        assert abs(lin.payload_frf(w)[0]) * force.amplitude == pytest.approx(abs(b1), rel=1e-6)
        assert abs(lin.absorber_frf(w)[0]) * force.amplitude == pytest.approx(abs(a1), rel=1e-6)


def test_case2_frf_is_paper_eq17():
    """Eq 17 (undamped): C1 payload, D1 absorber, for F1 = lam M2 L sin(omega t)."""
    for mu, eta, n in ((0.05, 1.0, 0.9), (0.25, 1.5, 1.0), (0.1, 0.7, 1.2)):
        crane, force = model.case2_from_groups(mu, eta, lam=0.01, n=n)
        omega_ref = math.sqrt(G / crane.payload.cable_length)
        o2, w2, lam = omega_ref ** 2, (n * omega_ref) ** 2, 0.01 * omega_ref ** 2
        den = (o2 * eta - w2) * (o2 - w2) - mu * w2 * w2
        c1 = -lam * mu * (o2 * eta - w2) / den
        d1 = -lam * eta * mu * w2 / den
        lin = linear.linearize_crane(crane, force)
        w = n * omega_ref
        assert abs(lin.payload_frf(w)[0]) * force.amplitude == pytest.approx(abs(c1), rel=1e-6)
        assert abs(lin.absorber_frf(w)[0]) * force.amplitude == pytest.approx(abs(d1), rel=1e-6)


def test_case3_linearisation_is_corrected_eq22_and_frf_is_eq24_to_26():
    """Erratum 7: the absorber row of Eq 22 stiffens th2, not th1; Eqs 24-26 then hold."""
    mu, gamma, eta, d1, d2, f1 = 0.05, 1.39, 10.0, 0.05, 0.08, 0.002
    crane, force = model.case3_from_groups(mu, gamma, eta, f1=f1, d1=d1, d2=d2)
    omega1 = math.sqrt(G / crane.payload.cable_length)
    lin = linear.linearize_crane(crane, force)
    a = mu * (gamma - 1) / eta
    b = eta * (gamma - 1) / (gamma ** 2 + 2)
    rows = np.diag(1.0 / np.diag(lin.mass))       # Eq 22 is Eq 19 divided row by row
    np.testing.assert_allclose(rows @ lin.mass, [[1, a], [b, 1]], rtol=1e-12)
    np.testing.assert_allclose(rows @ lin.stiffness / omega1 ** 2, [[1, 0], [0, b]],
                               rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(rows @ lin.damping / omega1, [[d1, 0], [0, d2]],
                               rtol=1e-6, atol=1e-9)
    for n in (0.8, 0.97, 1.0, 1.05, 1.3):
        dd = ((1 - n * n + 1j * n * d1) * (-n * n + b + 1j * n * d2)
              - n ** 4 * mu * (gamma - 1) ** 2 / (gamma ** 2 + 2))
        amp1 = abs((-n * n + b + 1j * n * d2) / dd) * f1
        amp2 = abs(n * n * eta * (gamma - 1) / (dd * (gamma ** 2 + 2))) * f1
        w = n * omega1
        assert abs(lin.payload_frf(w)[0]) * force.amplitude == pytest.approx(amp1, rel=1e-6)
        assert abs(lin.absorber_frf(w)[0]) * force.amplitude == pytest.approx(amp2, rel=1e-6)


def test_baseline_peak_is_f1_over_d1_not_eleven_degrees():
    """Erratum 9: with f1 = 0.002 and d1 = 0.05 the bare payload peaks at about 2.3 deg."""
    f1, d1 = 0.002, 0.05
    crane, force = model.baseline_from_groups(d1=d1, f1=f1, cable_length=20.0)
    omega = math.sqrt(G / 20.0)
    lin = linear.linearize_crane(crane, force)
    n = np.linspace(0.9, 1.1, 20001)
    peak = np.max(np.abs(lin.payload_frf(n * omega))) * force.amplitude
    # |f1 / (1 - n^2 + i n d1)| peaks at f1 / (d1 sqrt(1 - d1^2 / 4)).
    assert peak == pytest.approx(f1 / (d1 * math.sqrt(1.0 - d1 * d1 / 4.0)), rel=1e-6)
    assert 2.2 < math.degrees(peak) < 2.4
