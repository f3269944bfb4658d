"""
Closed-form oracles for the linear model (crane_absorber.linear).

The general linear model, linearised numerically from the nonlinear dynamics of the physical
cranes that ``model.case*_from_groups`` build, is compared with the paper's closed forms.

Sign convention: the paper drives its equations with -F (right-hand sides -f0, -f1, -lambda);
the software's side force is +F. So the software's complex amplitude is minus the paper's, and
the tests compare complex values with that sign (magnitudes would hide a wrong phase).
Time and rates are in units of the reference frequency Omega (n = omega / Omega).
"""

import math

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
import numpy as np
import pytest

N_VALUES = (0.3, 0.8, 0.97, 1.05, 1.4, 2.5)
RTOL = 1e-6


def _per_unit_force(crane, force, n):
    """Software FRF (payload, absorber) at omega = n Omega per unit of the force group."""
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    frf = lm.frf(n * omega)[0]
    return lm, frf, omega


# --------------------------------------------------------------------------------------------
# Payload alone


@pytest.mark.parametrize('d1', [0.0, 0.02, 0.3])
@pytest.mark.parametrize('length', [5.0, 20.0, 80.0])
def test_payload_alone_is_a_damped_pendulum(d1, length):
    # m l^2 th'' + c1 th' + m g l th = F l, c1 = d1 Omega m l^2:
    # H = 1 / (m l (Omega^2 - omega^2 + i omega d1 Omega)), same sign as the software's +F.
    crane, force = model.baseline_from_groups(d1=d1, f1=0.002, cable_length=length, mass=700.0)
    lm = linear.linearize_crane(crane, force)
    omega0 = math.sqrt(model.GRAVITY / length)
    w = np.array(N_VALUES) * omega0
    expected = 1.0 / (700.0 * length * (omega0 ** 2 - w ** 2 + 1j * w * d1 * omega0))
    np.testing.assert_allclose(lm.payload_frf(w), expected, rtol=RTOL)
    assert np.all(lm.absorber_frf(w) == 0)
    assert lm.dof == 1
    np.testing.assert_allclose(lm.modes()[0], [omega0], rtol=1e-9)


# --------------------------------------------------------------------------------------------
# Case I: absorber on the cable, payload below it (paper section 3)

CASE1_SETS = [(0.95, 1.0), (0.75, 3.5), (0.5, 0.5), (0.95, 10.0), (0.2, 2.0)]


def _case1_closed_form(mu, eta, n):
    """Eq 13 per unit lambda, Omega = 1 (undamped; erratum 2: Eq 13 drops the i c omega)."""
    delta = n ** 4 * eta * (1 - mu) + (1 + eta) ** 2 * (1 - n ** 2)
    a1 = -mu * (1 + eta) ** 2 / delta
    b1 = -(1 + eta) * ((1 + eta) - eta * (1 - mu) * n ** 2) / delta
    return a1, b1


@pytest.mark.parametrize('mu, eta', CASE1_SETS)
def test_case1_eq13_undamped(mu, eta):
    lam = 0.01
    crane, force = model.case1_from_groups(mu, eta, lam=lam)
    for n in N_VALUES:
        lm, frf, omega = _per_unit_force(crane, force, n)
        a1, b1 = _case1_closed_form(mu, eta, n)
        # The paper's A1, B1 are angles for F2 = lambda M2 L (lambda in units of Omega^2).
        payload = lm.payload_frf(n * omega)[0] * force.amplitude
        absorber = lm.absorber_frf(n * omega)[0] * force.amplitude
        np.testing.assert_allclose(payload, -b1 * lam, rtol=RTOL)
        np.testing.assert_allclose(absorber, -a1 * lam, rtol=RTOL)
        # Case I: the absorber is the hub (th1) and the payload body 2 (th2).
        assert frf[1] * force.amplitude == pytest.approx(payload)


@pytest.mark.parametrize('mu, eta', CASE1_SETS)
def test_case1_eq14_and_eq15(mu, eta):
    # Eq 14: |B1 Omega^2 / lambda| = |(1+eta)(1+eta-eta(1-mu)n^2) /
    #        (n^4 eta (1-mu) + (1+eta)^2 (1-n^2))|; at n = 1 (Eq 15) (1+eta mu)(1+eta)/(eta(1-mu)).
    lam = 0.02
    crane, force = model.case1_from_groups(mu, eta, lam=lam)
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    for n in N_VALUES + (1.0,):
        eq14 = abs((1 + eta) * (1 + eta - eta * (1 - mu) * n ** 2)
                   / (n ** 4 * eta * (1 - mu) + (1 + eta) ** 2 * (1 - n ** 2)))
        measured = abs(lm.payload_frf(n * omega)[0]) * force.amplitude / lam
        assert measured == pytest.approx(eq14, rel=RTOL)
    eq15 = (1 + eta * mu) * (1 + eta) / (eta * (1 - mu))
    assert abs(lm.payload_frf(omega)[0]) * force.amplitude / lam == pytest.approx(eq15, rel=RTOL)


@pytest.mark.parametrize('mu, eta', [(0.95, 1.0), (0.5, 3.0)])
@pytest.mark.parametrize('d1', [0.05, 0.4])
def test_case1_eq12_with_damping(mu, eta, d1):
    # Eq 12 keeps the damping i c omega on the th1 (absorber) row, which Eq 13 drops
    # (erratum 2). With Omega = 1: c = c1 / (m_t L1 L2) = d1 eta (d1 = c1 / (m_t L1^2)).
    lam = 0.01
    crane, force = model.case1_from_groups(mu, eta, lam=lam, d1=d1)
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    c = d1 * eta
    for n in N_VALUES:
        matrix = np.array([[-n ** 2 * eta + (1 + eta) + 1j * c * n, -n ** 2 * mu],
                           [-n ** 2 * eta, -n ** 2 + (1 + eta)]])
        a1, b1 = np.linalg.solve(matrix, [-mu * lam * (1 + eta), -lam * (1 + eta)])
        frf = lm.frf(n * omega)[0] * force.amplitude
        np.testing.assert_allclose(frf, [-a1, -b1], rtol=RTOL)


# --------------------------------------------------------------------------------------------
# Case II: absorber below the payload (paper section 4)

CASE2_SETS = [(0.05, 1.0), (0.05, 0.7), (0.2, 1.5), (0.5, 3.0)]


@pytest.mark.parametrize('mu, eta', CASE2_SETS)
def test_case2_eq17_undamped(mu, eta):
    # Eq 17, Omega = 1, F1 = lambda M2 L (normalised by the absorber mass):
    # C1 = -lambda mu (eta - n^2) / Delta, D1 = -lambda eta mu n^2 / Delta,
    # Delta = (eta - n^2)(1 - n^2) - mu n^4.
    lam = 0.03
    crane, force = model.case2_from_groups(mu, eta, lam=lam)
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    for n in N_VALUES:
        delta = (eta - n ** 2) * (1 - n ** 2) - mu * n ** 4
        c1 = -lam * mu * (eta - n ** 2) / delta
        d1 = -lam * eta * mu * n ** 2 / delta
        payload = lm.payload_frf(n * omega)[0] * force.amplitude
        absorber = lm.absorber_frf(n * omega)[0] * force.amplitude
        np.testing.assert_allclose([payload, absorber], [-c1, -d1], rtol=RTOL)


def test_case2_payload_zero_at_eta_n_squared():
    # Eq 17: the payload stands still where eta = n^2 (the text's eta = 1 at resonance).
    crane, force = model.case2_from_groups(0.05, 1.0, lam=0.01)
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    near = abs(lm.payload_frf(omega * 1.0)[0])
    away = abs(lm.payload_frf(omega * 0.9)[0])
    assert near < 1e-6 * away


# --------------------------------------------------------------------------------------------
# Case III: tri-pendulum on the cage (paper section 5)

CASE3_SETS = [
    # mu, gamma, eta, d1, d2
    (0.05, 1.3934, 10.0, 0.05, 0.054),
    (0.05, 1.2, 20.0, 0.05, 0.04),
    (0.1, 1.6, 8.0, 0.0, 0.1),
    (0.02, 2.0, 15.0, 0.2, 0.0),
    (0.3, 3.0, 6.0, 0.01, 0.5),
]


def _case3_closed_form(mu, gamma, eta, d1, d2, n):
    """Eqs 24-26 with Omega1 = 1 per unit F1, as complex X1, X2 (Eq 23's matrix)."""
    b = eta * (gamma - 1) / (gamma ** 2 + 2)
    den = ((1 - n ** 2 + 1j * n * d1) * (-n ** 2 + b + 1j * n * d2)
           - n ** 4 * mu * (gamma - 1) ** 2 / (gamma ** 2 + 2))           # Eq 26
    x1 = -(-n ** 2 + b + 1j * n * d2) / den                                 # Eq 24, -F1
    x2 = -(n ** 2 * eta * (gamma - 1) / (gamma ** 2 + 2)) / den             # Eq 25, -F1
    return x1, x2


@pytest.mark.parametrize('mu, gamma, eta, d1, d2', CASE3_SETS)
def test_case3_eqs24_to_26_with_damping(mu, gamma, eta, d1, d2):
    # Eqs 24-26 (absolute damping d2 th2', d2 = c2/J: erratum 6). Eq 23 is written for
    # e^{-i omega t} with +i omega d (erratum 7): as printed it is the e^{+i omega t} solution,
    # which is the software's convention. A1 = |X1| F1, A2 = |X2| F1.
    f1 = 0.002
    crane, force = model.case3_from_groups(mu, gamma, eta, f1=f1, d1=d1, d2=d2)
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    for n in N_VALUES:
        x1, x2 = _case3_closed_form(mu, gamma, eta, d1, d2, n)
        # The software's F is +F1 (m+3M) l1 Omega1^2; the paper's right-hand side is -f1.
        payload = lm.payload_frf(n * omega)[0] * force.amplitude
        absorber = lm.absorber_frf(n * omega)[0] * force.amplitude
        np.testing.assert_allclose([payload, absorber], [-x1 * f1, -x2 * f1], rtol=RTOL)
        assert abs(payload) == pytest.approx(abs(x1) * f1, rel=RTOL)      # A1, Eq 24
        assert abs(absorber) == pytest.approx(abs(x2) * f1, rel=RTOL)     # A2, Eq 25


@pytest.mark.parametrize('mu, gamma, eta, d1, d2', CASE3_SETS[:3])
def test_case3_relative_damping_closed_form(mu, gamma, eta, d1, d2):
    # Not in the paper (our derivation): a damper in the bearing, R = c2 (th2' - th1')^2 / 2.
    # Divided by J and (m+3M) l1^2 it adds d2 (th2' - th1') to row 2 and -(a/b) d2 (th2' - th1')
    # to row 1 (a/b = J / ((m+3M) l1^2)).
    crane, force = model.case3_from_groups(mu, gamma, eta, f1=0.002, d1=d1, d2=d2,
                                           damping_mode='relative')
    lm = linear.linearize_crane(crane, force)
    omega = crane.groups()['omega']
    a, b, _ = tuning.case3_coupling(mu, gamma, eta)
    for n in N_VALUES:
        iw = 1j * n
        matrix = np.array([[1 - n ** 2 + iw * (d1 + a / b * d2), -n ** 2 * a - iw * a / b * d2],
                           [-n ** 2 * b - iw * d2, b - n ** 2 + iw * d2]])
        x = np.linalg.solve(matrix, [1.0, 0.0])
        frf = lm.frf(n * omega)[0] * force.amplitude / 0.002
        np.testing.assert_allclose(frf, x, rtol=RTOL)
    if d2 > 0:
        absolute, _ = model.case3_from_groups(mu, gamma, eta, f1=0.002, d1=d1, d2=d2)
        other = linear.linearize_crane(absolute).payload_frf(omega)[0]
        assert abs(other - lm.payload_frf(omega)[0]) > 1e-3 * abs(other)


@pytest.mark.parametrize('mu, gamma, eta, d1, d2', CASE3_SETS)
def test_case3_modes_are_roots_of_undamped_d(mu, gamma, eta, d1, d2):
    # Undamped Eq 26: D(n) = (1 - n^2)(b - n^2) - eps n^4 = 0, i.e.
    # (1 - eps) n^4 - (1 + b) n^2 + b = 0. The damping does not enter modes().
    crane, _ = model.case3_from_groups(mu, gamma, eta, d1=d1, d2=d2)
    lm = linear.linearize_crane(crane)
    omega = crane.groups()['omega']
    _, b, eps = tuning.case3_coupling(mu, gamma, eta)
    x = np.sort(np.roots([1 - eps, -(1 + b), b]).real)
    freqs, shapes = lm.modes()
    np.testing.assert_allclose(freqs / omega, np.sqrt(x), rtol=1e-7)
    for k, nk in enumerate(np.sqrt(x)):
        # Mode shapes solve row 2 of Eq 23 undamped: -n^2 b X1 + (b - n^2) X2 = 0.
        x1, x2 = shapes[:, k]
        assert (b - nk ** 2) * x2 == pytest.approx(nk ** 2 * b * x1, rel=1e-6, abs=1e-9)


def test_case3_damped_modes_approach_undamped():
    crane, _ = model.case3_from_groups(0.05, 1.3934, 10.0, d1=1e-4, d2=1e-4)
    lm = linear.linearize_crane(crane)
    damped = lm.damped_modes()
    np.testing.assert_allclose(np.abs(damped.imag), lm.modes()[0], rtol=1e-6)
    assert np.all(damped.real < 0)


# --------------------------------------------------------------------------------------------
# Eq 27 and eta_lim (through crane_absorber.tuning)


@pytest.mark.parametrize('mu', [0.01, 0.05, 0.1, 0.25])
@pytest.mark.parametrize('eta', [6.0, 10.0, 20.0])
def test_eq27_roots_give_the_papers_frequency_ratio(mu, eta):
    # Eq 27 is Den Hartog's omega_a / Omega1 = 1 / (1 + mu) with the raw mu: the linear
    # model's absorber frequency with the cage held, sqrt(K22 / M22), must be Omega1/(1+mu).
    roots = tuning.gamma_roots('paper', mu, eta)
    assert len(roots) == 2
    for gamma in roots:
        residual = gamma ** 2 - eta * (1 + mu) ** 2 * gamma + eta * (1 + mu) ** 2 + 2
        assert residual == pytest.approx(0.0, abs=1e-9 * eta * gamma)
        crane, _ = model.case3_from_groups(mu, gamma, eta)
        lm = linear.linearize_crane(crane)
        ratio = math.sqrt(lm.stiffness[1, 1] / lm.mass[1, 1]) / crane.groups()['omega']
        assert ratio == pytest.approx(1.0 / (1.0 + mu), rel=1e-8)


@pytest.mark.parametrize('mu', [0.01, 0.05, 0.2])
def test_eta_limit_is_the_double_root(mu):
    # eta_lim = 2 (1 + sqrt 3) / (1 + mu)^2: a double root gamma = 1 + sqrt 3 (where the
    # absorber frequency b(gamma) peaks), two roots above, none below.
    limit = tuning.eta_limit(mu)
    assert limit == pytest.approx(2 * (1 + math.sqrt(3)) / (1 + mu) ** 2)
    assert tuning.gamma_roots('paper', mu, limit * (1 - 1e-9)) == ()
    low, high = tuning.gamma_roots('paper', mu, limit * (1 + 1e-12))
    assert low == pytest.approx(1 + math.sqrt(3), rel=1e-5)
    assert high == pytest.approx(1 + math.sqrt(3), rel=1e-5)
    wide = tuning.gamma_roots('paper', mu, 1.5 * limit)
    assert wide[0] < 1 + math.sqrt(3) < wide[1]
