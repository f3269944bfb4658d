"""
The online sway estimator (live/estimator.py) and the retune from a measured cable length.

Synthetic records with known modes (noise-driven, free decay, forced), bad samples, and the
engine retuned from a measured length (``tuning.source: measured``).
"""

import math

from crane_absorber.errors import ParameterError
from crane_absorber.live import estimator
from crane_absorber.live import settings as table
from crane_absorber.live.engine import LiveSim
from crane_absorber.live.estimator import imu_angle, SwayEstimator
from crane_absorber.tuning import retune
import numpy as np
import pytest

G = 9.81


def decay(omega0, zeta, t, amplitude=0.01, noise=0.0, seed=0):
    """Return a free decay of one mode sampled at ``t``, with white noise."""
    wd = omega0 * math.sqrt(1.0 - zeta ** 2)
    rng = np.random.default_rng(seed)
    return amplitude * np.exp(-zeta * omega0 * t) * np.cos(wd * t) + rng.normal(0, noise, t.size)


def resonator(omega0, zeta, n, h, seed=0, noise=0.0):
    """Return a mode driven by white noise (an exact discretisation), sampled every ``h``."""
    rng = np.random.default_rng(seed)
    r = math.exp(-zeta * omega0 * h)
    wd = omega0 * math.sqrt(1.0 - zeta ** 2)
    a1, a2 = 2.0 * r * math.cos(wd * h), -r * r
    y = np.zeros(n)
    e = rng.normal(0.0, 1e-4, n)
    for k in range(2, n):
        y[k] = a1 * y[k - 1] + a2 * y[k - 2] + e[k]
    return y + rng.normal(0.0, noise, n)


def feed(est, t, y):
    for ti, yi in zip(t, y):
        assert est.add(float(ti), float(yi)) == ''
    return est.estimate()


def test_a_noise_driven_mode_is_tracked_with_honest_variances():
    omega0, zeta, h = 0.7, 0.02, 0.05
    t = np.arange(120000) * h                   # 6000 s at 20 Hz
    errors = []
    for seed in range(6):
        y = resonator(omega0, zeta, t.size, h, seed=seed, noise=2e-5)
        e = feed(SwayEstimator(sample_period=0.5, window=1500.0), t, y)
        assert not e.forced and e.samples > 10000
        f_true = omega0 / (2 * math.pi)     # the amplitude correction: below 1e-5 here
        errors.append(((e.frequency - f_true) / math.sqrt(e.frequency_var),
                       (e.damping_ratio - zeta) / math.sqrt(e.damping_var)))
        assert e.frequency == pytest.approx(f_true, rel=0.01)
        assert e.damping_ratio == pytest.approx(zeta, rel=0.5)
        assert e.cable_length == pytest.approx(G / (2 * math.pi * e.frequency) ** 2)
    z = np.array(errors)
    # The stated standard deviations are of the size of the errors (not 10 times too small
    # or too large): the RMS of the normalised errors over six records.
    assert 0.2 < math.sqrt(np.mean(z[:, 0] ** 2)) < 3.0
    assert 0.2 < math.sqrt(np.mean(z[:, 1] ** 2)) < 3.0


def test_a_free_decay_gives_frequency_damping_and_the_finite_amplitude_length():
    omega0, zeta = 0.7, 0.01
    t = np.arange(0.0, 400.0, 0.01)           # the swing decays to 6 % of its start
    e = feed(SwayEstimator(sample_period=0.25, window=300.0), t,
             decay(omega0, zeta, t, noise=1e-5))
    assert e.frequency == pytest.approx(omega0 / (2 * math.pi), rel=2e-3)
    assert e.damping_ratio == pytest.approx(zeta, rel=0.1)
    # A large swing: the fit sees omega_a = omega0 (1 - theta0^2 / 16); the length is g / omega0^2.
    theta0 = 0.4
    wa = omega0 * (1.0 - theta0 ** 2 / 16.0)
    t = np.arange(0.0, 600.0, 0.01)
    e = feed(SwayEstimator(sample_period=0.25, window=3000.0), t, theta0 * np.cos(wa * t))
    assert e.amplitude == pytest.approx(theta0, rel=0.02)
    assert e.frequency == pytest.approx(omega0 / (2 * math.pi), rel=1e-3)
    assert e.cable_length == pytest.approx(G / omega0 ** 2, rel=2e-3)


def test_a_harmonic_forcing_is_reported_as_a_forced_line_not_a_mode():
    t = np.arange(0.0, 1200.0, 0.01)
    rng = np.random.default_rng(3)
    e = feed(SwayEstimator(sample_period=0.5, window=600.0), t,
             0.02 * np.sin(0.9 * t) + rng.normal(0.0, 1e-4, t.size))
    assert e.forced and not e.usable
    assert e.frequency == pytest.approx(0.9 / (2 * math.pi), rel=1e-3)   # the line, flagged


def test_bad_samples_are_refused_and_a_gap_restarts_the_history():
    est = SwayEstimator(sample_period=0.5, window=60.0)
    assert est.add(0.0, 0.0) == ''
    assert est.add(1.0, math.nan) == 'not finite'
    assert est.add(math.inf, 0.0) == 'not finite'
    assert est.add(0.5, 0.0) == ''
    assert est.add(0.5, 0.0) == 'out of order'
    assert est.add(0.2, 0.0) == 'out of order'
    assert est.add(100.0, 0.0) == '' and est.gaps == 1
    assert not est.estimate().usable          # too few bins yet
    with pytest.raises(ParameterError, match='window'):
        SwayEstimator(sample_period=1.0, window=10.0)
    with pytest.raises(ParameterError, match='sample_period'):
        SwayEstimator(sample_period=0.0)


def test_imu_angle_is_the_rotation_about_y():
    for angle in (-0.3, 0.0, 0.05, 1.0):
        q = (0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2))
        assert imu_angle(*q) == pytest.approx(angle)


def test_a_measured_source_needs_the_estimator():
    with pytest.raises(ParameterError, match='estimator.enabled'):
        table.check_consistency(table.complete_settings({'tuning.source': 'measured'}))
    with pytest.raises(ParameterError, match='estimator.window'):
        table.check_consistency(table.complete_settings({'estimator.window': 5.0}))


MODEL = {'payload.mass': 5000.0, 'payload.cable_length': 20.0, 'tuning.mode': 'den_hartog',
         'tuning.source': 'measured', 'estimator.enabled': True}


def test_a_measured_length_retunes_the_absorber_and_outlives_a_reset():
    node = LiveSim(MODEL)
    crane, _ = table.build_crane(table.complete_settings(MODEL))
    at = {length: retune(crane, 'den_hartog', length).absorber.arm_length
          for length in (20.0, 22.0)}
    assert node.target_geometry['arm_length'] == pytest.approx(at[20.0])   # commanded
    node.set_measured_length(22.0)
    node.run(1)
    assert node.measured_length == 22.0
    assert node.target_geometry['arm_length'] == pytest.approx(at[22.0])
    node.reset()
    node.run(1)
    assert node.target_geometry['arm_length'] == pytest.approx(at[22.0])
    node.submit({'tuning.source': 'commanded'})
    node.run(1)
    assert node.target_geometry['arm_length'] == pytest.approx(at[20.0])
    with pytest.raises(ParameterError, match='measured length'):
        node.set_measured_length(math.nan)


def test_a_length_retunes_only_from_a_record_of_enough_periods():
    # 22 m: 0.1063 Hz; 0.5 s bins. Tight variance, but 32 bins (16 s, 1.7 periods) is too
    # short to trust; 200 bins (100 s, 10.6 periods) is enough.
    f = math.sqrt(9.81 / 22.0) / (2.0 * math.pi)
    short = estimator.Estimate(f, 1e-10, 0.01, 1e-6, 22.0, 0.01, False, 32, 0.02)
    assert estimator.usable_length(short, 0.5) is None
    long = estimator.Estimate(f, 1e-10, 0.01, 1e-6, 22.0, 0.01, False, 200, 0.02)
    assert estimator.usable_length(long, 0.5) == 22.0
    loose = estimator.Estimate(f, 1e-10, 0.01, 1e-6, 22.0, 1.0, False, 200, 0.02)
    assert estimator.usable_length(loose, 0.5) is None                 # sigma 1 m > 1 %
    forced = estimator.Estimate(f, 1e-10, 0.01, 1e-6, 22.0, 0.01, True, 200, 0.02)
    assert estimator.usable_length(forced, 0.5) is None
