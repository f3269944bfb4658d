"""
Tests of crane_absorber.tuning.spectrum: exact FRF peaks and the performance of a crane.

Oracles: the damped single pendulum's closed-form peak and the densely sampled FRF.
"""

import math

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.tuning import spectrum

import numpy as np
import pytest

from tuning_oracles import omega_of, sampled_maxima


def test_baseline_peak_is_the_damped_pendulum_peak():
    # Payload alone: |H| = 1 / (m l |Omega^2 - omega^2 + i omega c|), c = c1 / (m l^2);
    # its maximum is 1 / (m l c sqrt(Omega^2 - c^2 / 4)).
    result = tuning.corrected_den_hartog(0.05, 10.0)
    crane, perf = result.crane, result.performance
    m, length = crane.payload.mass, crane.payload.cable_length
    c = crane.payload.damping / (m * length ** 2)
    omega = omega_of(crane)
    expected = perf.force / (m * length * c * math.sqrt(omega ** 2 - c ** 2 / 4))
    assert perf.baseline_peak == pytest.approx(expected, rel=1e-9)
    assert perf.reduction == pytest.approx(perf.baseline_peak / perf.payload_peak)


def test_performance_reports_the_absorber_stroke():
    result = tuning.corrected_den_hartog(0.05, 10.0)
    perf = result.performance
    absorber = sampled_maxima(result.crane, which='absorber')
    assert perf.absorber_peak / perf.force == pytest.approx(max(a for _, a in absorber),
                                                            rel=1e-8)
    assert perf.stroke_ratio == pytest.approx(perf.absorber_peak / perf.payload_peak)
    # The absorber swings an order of magnitude more than the payload (physics notes).
    assert perf.stroke_ratio > 5
    assert perf.relative_peak > 0.9 * perf.absorber_peak
    assert perf.force == pytest.approx(tuning.DESIGN_FORCE_FRACTION * 1000.0 * model.GRAVITY)
    scaled = tuning.performance(result.crane, force=2 * perf.force)
    assert scaled.payload_peak == pytest.approx(2 * perf.payload_peak, rel=1e-12)
    assert scaled.stroke_ratio == pytest.approx(perf.stroke_ratio, rel=1e-12)


def test_spectrum_is_the_linear_frf_and_its_peaks_are_exact():
    # |H|^2 of every output against the linear model's FRF, and the exact stationary points
    # against the densely sampled FRF.
    crane = tuning.corrected_den_hartog(0.05, 10.0, damping_mode='relative').crane
    spec, w0 = spectrum.spectrum_of(crane)
    assert w0 == pytest.approx(omega_of(crane), rel=1e-12)
    lm = linear.linearize_crane(crane)
    n = np.linspace(0.6, 1.4, 9)
    payload = np.abs(lm.payload_frf(n * w0)) ** 2
    absorber = np.abs(lm.absorber_frf(n * w0)) ** 2
    np.testing.assert_allclose(spec.value(0, n ** 2), payload, rtol=1e-9)
    np.testing.assert_allclose(spec.value(1, n ** 2), absorber, rtol=1e-9)
    assert [spec.value_at(0, x) for x in n ** 2] == pytest.approx(list(payload), rel=1e-9)
    maxima = spec.maxima(0, 0.25, 2.25)
    sampled = sampled_maxima(crane)
    assert len(maxima) == len(sampled) == 2
    for x, (w, _) in zip(maxima, sampled):
        assert w0 * math.sqrt(x) == pytest.approx(w, rel=1e-6)
        assert spec.refine(0, x * (1 + 1e-6), 0.25, 2.25) == pytest.approx(x, rel=1e-8)
    stationary = spec.stationary(0, 0.25, 2.25)
    assert sum(top for _, top in stationary) == 2 and len(stationary) == 3
    x_peak, value, count = spec.peak(0, 0.25, 2.25)
    assert count == 2 and value == pytest.approx(max(a for _, a in sampled) ** 2, rel=1e-8)
    assert spectrum.payload_peak(crane, (0.5 * w0, 1.5 * w0)) == (math.sqrt(value), 2)
    # One frequency is a band too; the payload alone has no absorber output.
    assert spec.peak(0, 1.0, 1.0) == (1.0, float(spec.value(0, 1.0)), 0)
    base, _ = spectrum.spectrum_of(crane.baseline())
    assert base.peak(1, 0.25, 2.25) == (0.25, 0.0, 0)


def test_design_band_and_force():
    crane = tuning.corrected_den_hartog(0.05, 10.0).crane
    omega = omega_of(crane)
    assert spectrum.design_band(crane, None) == pytest.approx((0.5 * omega, 1.5 * omega))
    assert spectrum.design_band(crane, (0.0, 2)) == (0.0, 2.0)
    assert spectrum.design_band(crane, (1.0, 1.0)) == (1.0, 1.0)
    for band in ((2.0, 1.0), (0.0, 0.0), (1.0, math.inf), 'ab', (1.0,)):
        with pytest.raises(model.ParameterError) as info:
            spectrum.design_band(crane, band)
        assert info.value.name == 'band'
    weight = crane.reduce().hub_mass * crane.gravity
    assert spectrum.design_force(crane, None) == tuning.DESIGN_FORCE_FRACTION * weight
    assert spectrum.design_force(crane, model.SideForce(3.0, 1.0)) == 3.0
    with pytest.raises(model.ParameterError):
        spectrum.design_force(crane, -1.0)
    assert spectrum.payload_output(crane) == 0
