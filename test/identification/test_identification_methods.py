"""
Identification on records generated here, with known modes.

A free decay of two modes with noise, an hour of a wind-excited payload with a hanging
absorber (the package's linear Case II model driven by band-limited white noise, output
only), a finite-amplitude free decay of a 20 m pendulum from the nonlinear model, a forced
harmonic beside a mode, and the two-mode inversion on the linear model's exact frequencies.
"""

import json
import math

from crane_absorber import dynamics, integrate, linear, model
from crane_absorber.errors import IdentificationError
from crane_absorber.identification import identify, Mode, Record
from crane_absorber.identification import pendulum
import numpy as np
import pytest
import scipy.signal


def decaying(t, amplitude, frequency, zeta, phase):
    """Return a free mode: amplitude exp(-zeta w t) cos(w sqrt(1 - zeta^2) t + phase)."""
    w = 2 * math.pi * frequency
    return amplitude * np.exp(-zeta * w * t) * np.cos(w * math.sqrt(1 - zeta ** 2) * t + phase)


def true_modes(lin):
    """(frequency Hz, damping ratio) of the linear model's modes, ascending."""
    lam = lin.damped_modes()
    return np.abs(lam) / (2 * math.pi), -lam.real / np.abs(lam)


def wind_record(lin, rate, hours, seed, noise=0.05):
    """Payload angle of ``lin`` driven by white side force (zero-order hold at ``rate``)."""
    m, c, k, b = lin.mass, lin.damping, lin.stiffness, lin.force_input
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -minv @ c]])
    bc = np.concatenate([np.zeros(2), minv @ b])[:, None]
    out = np.zeros((1, 4))
    out[0, 1 if lin.payload_on_body2 else 0] = 1.0
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, bc, out, np.zeros((1, 1))), 1 / rate)
    rng = np.random.default_rng(seed)
    n = int(hours * 3600 * rate)
    _, y, _ = scipy.signal.dlsim((ad, bd, cd, dd, 1 / rate), 100.0 * rng.standard_normal(n))
    y = y[:, 0]
    return np.arange(n) / rate, y + noise * y.std() * rng.standard_normal(n)


def case2():
    """Return a hanging absorber of 10 % of the mass, 20 m cable, L1 / L2 = 0.8."""
    return linear.linearize(model.case2_from_groups(0.1, 0.8, d1=0.004, d2=0.05, length=20.0))


def test_free_decay_of_two_modes_with_noise():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 400.0, 0.05)
    y = (decaying(t, 0.08, 0.091, 0.018, 0.3) + decaying(t, 0.04, 0.129, 0.014, 1.0)
         + 0.004 * rng.standard_normal(len(t)))
    result = identify(Record(t, y, 'payload_swing'))
    assert result.method == 'free_decay', result.reason
    assert result.reason.startswith('auto: ')
    found = sorted(result.modes, key=lambda m: m.frequency)
    assert len(found) == 2
    for mode, f, zeta in zip(found, (0.091, 0.129), (0.018, 0.014)):
        assert abs(mode.frequency / f - 1) < 0.02, mode
        assert abs(mode.damping_ratio / zeta - 1) < 0.25, mode
        assert mode.frequency_ci[0] < f < mode.frequency_ci[1], mode
        assert mode.damping_ci[0] < zeta < mode.damping_ci[1], mode
    assert result.stabilisation is None and len(result.fit['model']) == len(result.fit['time'])
    data = json.loads(json.dumps(result.to_dict()))
    assert set(data['modes'][0]) >= {'frequency', 'damping_ratio', 'amplitude', 'frequency_ci',
                                     'damping_ci'}
    assert data['cable_length'] == pytest.approx(result.cable_length.length)
    assert any(n.startswith('decimated by') for n in result.notes)


def test_free_decay_after_a_steady_forcing_is_fitted_from_the_stop():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 500.0, 0.1)
    stop = 150.0
    forced = 0.05 * np.sin(2 * math.pi * 0.1 * t)
    after = t >= stop
    y = np.where(after, 0.0, forced)
    y[after] = decaying(t[after] - stop, 0.05, 0.12, 0.02, -math.pi / 2 + 2 * math.pi * 0.1 * stop)
    y += 0.002 * rng.standard_normal(len(t))
    result = identify(Record(t, y))
    assert result.method == 'free_decay', result.reason
    assert result.fit['time'][0] >= stop - 1e-9
    assert abs(result.modes[0].frequency / 0.12 - 1) < 0.02
    assert abs(result.modes[0].damping_ratio / 0.02 - 1) < 0.25


def test_an_hour_of_wind_on_a_payload_with_an_absorber():
    lin = case2()
    freqs, zetas = true_modes(lin)
    t, y = wind_record(lin, 20.0, 1.0, seed=11)
    absorber = math.sqrt(lin.stiffness[1, 1] / lin.mass[1, 1]) / (2 * math.pi)
    result = identify(Record(t, y, 'payload_swing'), absorber_frequency=absorber)
    assert result.method == 'ssi', result.reason
    assert len(result.modes) == 2
    for mode in result.modes:
        k = int(np.argmin(abs(freqs - mode.frequency)))
        assert abs(mode.frequency / freqs[k] - 1) < 0.02, (mode, freqs)
        assert 0.5 < mode.damping_ratio / zetas[k] < 2.0, (mode, zetas)
    assert len(np.unique(result.stabilisation['order'])) >= 5
    assert result.stabilisation['stable'].any()
    pair = result.two_mode
    assert pair is not None
    assert abs(pair.mass_ratio / 0.1 - 1) < 0.3, pair
    assert abs(pair.cable_length / 20.0 - 1) < 0.05, pair
    assert pair.largest_mass_ratio >= pair.mass_ratio - 1e-12


def test_cable_length_of_a_20_m_pendulum_at_30_degrees():
    crane, _ = model.baseline_from_groups(d1=0.01, cable_length=20.0, mass=1000.0)
    params = dynamics.make_params(crane.reduce())
    theta0 = math.radians(30.0)
    t = np.arange(0.0, 400.0, 0.05)
    angle = integrate.integrate_reference(params, (theta0, 0.0, 0.0, 0.0), t, rtol=1e-9,
                                          atol=1e-11)[:, 0]
    result = identify(Record(t, angle, 'payload_swing', 'rad'), max_modes=1)
    assert result.method == 'free_decay', result.reason
    length = result.cable_length
    assert abs(length.length / 20.0 - 1) < 0.03, length
    assert length.ci[0] <= length.length <= length.ci[1]
    # The correction for the swing amplitude brings the length closer to the cable's.
    uncorrected = 9.81 / (2 * math.pi * result.modes[0].frequency) ** 2
    assert abs(length.length - 20.0) < 0.5 * abs(uncorrected - 20.0)
    deg = identify(Record(t, np.degrees(angle), 'payload_swing', 'deg'), max_modes=1)
    assert deg.cable_length.length == pytest.approx(length.length, rel=1e-6)


def test_a_forced_harmonic_beside_a_mode_is_a_harmonic():
    lin = linear.linearize(model.baseline_from_groups(d1=0.02, cable_length=20.0))
    t, y = wind_record(lin, 10.0, 0.5, seed=5)
    y = y + 1.5 * y.std() * np.sin(2 * math.pi * 0.25 * t + 0.4)
    result = identify(Record(t, y), max_modes=2)
    assert len(result.harmonics) == 1
    assert abs(result.harmonics[0].frequency / 0.25 - 1) < 0.002
    assert all(abs(m.frequency / 0.25 - 1) > 0.01 for m in result.modes)
    f0 = math.sqrt(9.81 / 20.0) / (2 * math.pi)
    assert abs(result.modes[0].frequency / f0 - 1) < 0.02
    assert any('harmonic' in n for n in result.notes)


def test_two_mode_inversion_of_the_linear_models_frequencies():
    lin = case2()
    freqs, _ = np.sqrt(np.linalg.eigvals(np.linalg.solve(lin.mass, lin.stiffness))), None
    freqs = np.sort(freqs.real) / (2 * math.pi)
    modes = [Mode(f, 0.01, 1.0, (f * 0.999, f * 1.001), (0.009, 0.011)) for f in freqs]
    omega1 = math.sqrt(9.81 / 20.0) / (2 * math.pi)
    omega2 = math.sqrt(lin.stiffness[1, 1] / lin.mass[1, 1]) / (2 * math.pi)
    for known in ({'absorber_frequency': omega2}, {'payload_frequency': omega1},
                  {'mass_ratio': 0.1}):
        pair = pendulum.two_mode(modes[::-1], 9.81, **known)
        assert pair.mass_ratio == pytest.approx(0.1, rel=1e-6), known
        assert pair.payload_frequency == pytest.approx(omega1, rel=1e-6), known
        assert pair.tuning == pytest.approx(omega2 / omega1, rel=1e-6), known
        assert pair.cable_length == pytest.approx(20.0, rel=1e-6), known
        assert pair.mass_ratio_ci[0] < 0.1 < pair.mass_ratio_ci[1]
    tuned = pendulum.two_mode(modes, 9.81)
    assert tuned.tuning == 1.0 and tuned.mass_ratio > 0.1
    assert 'tuned' in tuned.assumed
    assert pendulum.two_mode(modes, 9.81, absorber_frequency=5.0) is None
    with pytest.raises(IdentificationError, match='both given'):
        pendulum.two_mode(modes, 9.81, mass_ratio=0.1, payload_frequency=omega1)
