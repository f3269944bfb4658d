"""
Tests of crane_absorber.studies.broadband: spectra, realisations, linear spectral RMS, Monte Carlo.

Oracles: Davenport's closed-form gust variance 6 kappa U10^2; the Pierson-Moskowitz closed
form and 4 sqrt(m0) = Hs; the direct harmonic sum behind the FFT; scipy's adaptive quad for
the spectral integral; the damped pendulum's closed-form white-noise variance
pi S0 B^2 / (2 k c); the generalised forces of a suspension acceleration from the physics
notes; and, the main one, Monte Carlo on the nonlinear batch integrator against the linear
spectral prediction at small forcing, within the ensemble's own standard error.
"""

import math

from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.studies import broadband
import numpy as np
import pytest
import scipy.integrate


@pytest.fixture(scope='module')
def tuned():
    """Return the paper's Case III design point, corrected Den Hartog tuning (mu 0.05, eta 10)."""
    return tuning.corrected_den_hartog(0.05, 10.0).crane


def _quad_log(f, low, high):
    """Integral of f over [low, high] by quad in log(omega)."""
    value, _ = scipy.integrate.quad(lambda u: f(math.exp(u)) * math.exp(u), math.log(low),
                                    math.log(high), limit=400, epsabs=0.0, epsrel=1e-10)
    return value


# --------------------------------------------------------------------------------------------
# Spectra


@pytest.mark.parametrize('speed, kappa', [(10.0, 0.005), (25.0, 0.015)])
def test_davenport_gust_variance_is_six_kappa_u_squared(speed, kappa):
    gust = broadband.DavenportGust(speed, 10.0, surface_drag=kappa)
    total = _quad_log(lambda w: float(gust.velocity_density(w)), 1e-9, 1e12)
    assert total == pytest.approx(6.0 * kappa * speed ** 2, rel=1e-4)
    assert gust.gust_std == pytest.approx(math.sqrt(total), rel=1e-4)
    # The force spectrum is the linearised drag gain squared times the velocity spectrum.
    w = np.array([0.1, 0.7, 3.0])
    gain = broadband.AIR_DENSITY * 10.0 * speed
    assert np.allclose(gust.density(w), gain ** 2 * gust.velocity_density(w), rtol=1e-12)


def test_pierson_moskowitz_closed_form():
    sea = broadband.JonswapSea(3.0, 10.0, peak_enhancement=1.0)
    wp = 2.0 * math.pi / 10.0
    w = np.array([0.4, 0.6, wp, 0.9, 1.5])
    closed = 5.0 / 16.0 * 9.0 * wp ** 4 * w ** -5 * np.exp(-1.25 * (wp / w) ** 4)
    assert np.allclose(sea.elevation_density(w), closed, rtol=1e-9)


@pytest.mark.parametrize('enhancement', [1.0, 3.3, 7.0])
def test_jonswap_significant_height(enhancement):
    sea = broadband.JonswapSea(2.5, 8.0, peak_enhancement=enhancement, motion_gain=0.3)
    m0 = _quad_log(lambda w: float(sea.elevation_density(w)), 0.05, 100.0)
    assert 4.0 * math.sqrt(m0) == pytest.approx(2.5, rel=1e-6)
    w = np.array([0.5, 0.8, 1.2])
    assert np.allclose(sea.density(w), 0.09 * w ** 4 * sea.elevation_density(w), rtol=1e-12)


def test_spectrum_parameters_are_checked():
    with pytest.raises(model.ParameterError, match='mean_wind_speed'):
        broadband.DavenportGust(0.0, 1.0)
    with pytest.raises(model.ParameterError, match='peak_enhancement'):
        broadband.JonswapSea(2.0, 8.0, peak_enhancement=0.5)
    with pytest.raises(model.ParameterError, match='high'):
        broadband.WhiteNoise(1.0, low=2.0, high=1.0)
    with pytest.raises(model.ParameterError, match='input'):
        broadband.WhiteNoise(1.0, input='heave')


# --------------------------------------------------------------------------------------------
# Realisations


@pytest.mark.parametrize('amplitudes', broadband.AMPLITUDES)
def test_realisations_are_the_harmonic_sum_at_the_step_midpoints(amplitudes):
    gust = broadband.DavenportGust(12.0, 5.0)
    r = broadband.realise(gust, (0.1, 3.0), 120.0, 0.1, 3, seed=7, amplitudes=amplitudes)
    midpoints = (np.arange(r.steps) + 0.5) * r.step
    assert np.allclose(r.values, r.at(midpoints), rtol=0.0, atol=1e-9 * np.abs(r.values).max())
    # One period of uniform samples: the sample variance is exactly sum |c_k|^2 / 2.
    assert np.allclose(np.mean(r.values ** 2, axis=1), r.variance(), rtol=1e-10)
    assert np.all((r.omega >= 0.1) & (r.omega <= 3.0))
    assert np.allclose(np.diff(r.omega), 2.0 * math.pi / 120.0)


def test_deterministic_amplitudes_carry_the_band_variance_exactly():
    gust = broadband.DavenportGust(12.0, 5.0)
    r = broadband.realise(gust, (0.1, 3.0), 600.0, 0.1, 4, seed=1)
    d_omega = 2.0 * math.pi / 600.0
    riemann = np.sum(gust.density(r.omega)) * d_omega
    assert np.allclose(r.variance(), riemann, rtol=1e-12)
    exact = _quad_log(lambda w: float(gust.density(w)), 0.1, 3.0)
    assert riemann == pytest.approx(exact, rel=0.01)


def test_rayleigh_amplitudes_have_the_band_variance_on_average():
    gust = broadband.DavenportGust(12.0, 5.0)
    r = broadband.realise(gust, (0.1, 3.0), 300.0, 0.1, 400, seed=11, amplitudes='rayleigh')
    v = r.variance()
    target = np.sum(gust.density(r.omega)) * 2.0 * math.pi / 300.0
    assert abs(v.mean() - target) < 4.0 * v.std(ddof=1) / math.sqrt(v.size)
    assert v.std() > 0.05 * target     # they do scatter


def test_realise_rejects_a_band_above_nyquist_and_an_empty_band():
    noise = broadband.WhiteNoise(1.0)
    with pytest.raises(model.ParameterError, match='step'):
        broadband.realise(noise, (0.1, 40.0), 100.0, 0.1, 1)
    with pytest.raises(model.ParameterError, match='duration'):
        broadband.realise(noise, (0.1, 0.105), 10.0, 0.1, 1)
    with pytest.raises(model.ParameterError, match='amplitudes'):
        broadband.realise(noise, (0.1, 1.0), 100.0, 0.1, 1, amplitudes='gaussian')
    with pytest.raises(model.ParameterError, match='count'):
        broadband.realise(noise, (0.1, 1.0), 100.0, 0.1, 0)


# --------------------------------------------------------------------------------------------
# Linear spectral response


def test_suspension_input_vector_is_minus_hub_mass_l_and_first_moment(tuned):
    lm = broadband.input_model(tuned, 'suspension')
    r = tuned.reduce()
    assert np.allclose(lm.force_input, [-r.hub_mass * r.cable_length, -r.first_moment],
                       rtol=1e-6)
    force = broadband.input_model(tuned, 'force')
    assert np.allclose(force.force_input, [r.cable_length, 0.0], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize('source', broadband.INPUTS)
def test_white_noise_on_the_payload_alone_matches_the_closed_form(source):
    crane = model.Crane(model.Payload(2000.0, 15.0, 4000.0))
    omega = broadband.reference_frequency(crane)
    level = 3.0
    noise = broadband.WhiteNoise(level, input=source)
    result = broadband.spectral_response(crane, noise, band=(0.0, 300.0 * omega))
    m, l, c = 2000.0, 15.0, 4000.0
    gain = l if source == 'force' else -m * l
    closed = math.pi * level * gain ** 2 / (2.0 * (m * model.GRAVITY * l) * c)
    assert result.payload_variance == pytest.approx(closed, rel=1e-5)
    assert result.absorber_variance == 0.0


@pytest.mark.parametrize('spectrum', [broadband.DavenportGust(15.0, 4.0),
                                      broadband.JonswapSea(2.0, 9.0)])
def test_spectral_integral_matches_adaptive_quadrature(tuned, spectrum):
    band = broadband.default_band(tuned)
    result = broadband.spectral_response(tuned, spectrum, band)
    lm = broadband.input_model(tuned, spectrum.input)
    modes = sorted(abs(v.imag) for v in lm.damped_modes())
    edges = [band[0]] + [w for w in modes if band[0] < w < band[1]] + [band[1]]
    for index, name in enumerate(broadband.OUTPUTS):
        def integrand(w):
            return float(np.abs(broadband.receptances(lm, [w])[index, 0]) ** 2
                         * spectrum.density(w))
        total = sum(scipy.integrate.quad(integrand, a, b, limit=500, epsabs=0.0,
                                         epsrel=1e-10)[0] for a, b in zip(edges, edges[1:]))
        assert getattr(result, f'{name}_variance') == pytest.approx(total, rel=1e-7)


def test_undamped_crane_has_no_broadband_rms():
    crane = model.Crane(model.Payload(1000.0, 20.0, 0.0))
    with pytest.raises(model.ParameterError, match='damping'):
        broadband.spectral_response(crane, broadband.WhiteNoise(1.0))


# --------------------------------------------------------------------------------------------
# Monte Carlo on the nonlinear batch integrator against the linear spectral prediction


def _small_gust():
    # 5 m/s on a 0.05 m^2 payload of the 1000 kg paper crane: swings of about 1e-4 rad.
    return broadband.DavenportGust(5.0, 0.05)


def test_monte_carlo_rms_matches_linear_spectral_within_the_statistical_error(tuned):
    gust = _small_gust()
    cranes = [tuned.baseline(), tuned]
    mc = broadband.monte_carlo(cranes, gust, duration=250.0, count=24, seed=2024,
                               amplitudes='rayleigh')
    assert mc.payload_mean_square.shape == (2, 24)
    for i, crane in enumerate(cranes):
        linear_result = broadband.spectral_response(crane, gust)
        outputs = ('payload',) if i == 0 else broadband.OUTPUTS
        for name in outputs:
            predicted = getattr(linear_result, f'{name}_variance')
            error = mc.mean_square_error(name)[i]
            assert error > 0.01 * predicted           # a genuine ensemble with scatter
            assert abs(mc.mean_square(name)[i] - predicted) < 4.0 * error, name


def test_monte_carlo_with_fixed_amplitudes_is_the_spectral_sum(tuned):
    # Deterministic amplitudes: every realisation's period average is the spectral sum in the
    # linear limit, so the nonlinear Monte Carlo must match it far inside any sampling error.
    gust = _small_gust()
    band = broadband.default_band(tuned)
    mc = broadband.monte_carlo(tuned, gust, duration=150.0, count=4, seed=5, band=band,
                               scales=[1.0, 2.0])
    r = broadband.realise(gust, band, 150.0, mc.step, 4, seed=5)
    target = broadband.discrete_response(tuned, r)
    continuous = broadband.spectral_response(tuned, gust, band)
    for name in broadband.OUTPUTS:
        ms = getattr(mc, f'{name}_mean_square')
        assert ms.shape == (2, 4)
        assert np.allclose(ms[0], target[name], rtol=2e-3), name
        assert np.allclose(ms[1], 4.0 * target[name], rtol=2e-3), name   # linear in scale^2
        assert math.sqrt(target[name].mean()) == pytest.approx(
            continuous.rms(name), rel=0.02), name


def test_monte_carlo_sea_state_on_the_suspension(tuned):
    sea = broadband.JonswapSea(0.5, 9.0, motion_gain=0.02)
    band = broadband.default_band(tuned)
    mc = broadband.monte_carlo([tuned.baseline(), tuned], sea, duration=150.0, count=3,
                               seed=9, band=band, keep_history=1)
    for i, crane in enumerate((tuned.baseline(), tuned)):
        r = broadband.realise(sea, band, 150.0, mc.step, 3, seed=9)
        target = broadband.discrete_response(crane, r)
        assert np.allclose(mc.payload_mean_square[i], target['payload'], rtol=2e-3)
    # The kept history is the payload angle whose mean square was reported.
    payload = mc.history[1, 0, 0]
    assert np.mean(payload ** 2) == pytest.approx(mc.payload_mean_square[1, 0], rel=1e-12)
    assert mc.history_t.shape == payload.shape


def test_monte_carlo_rejects_mismatched_inputs(tuned):
    gust = _small_gust()
    r = broadband.realise(gust, (0.1, 2.0), 60.0, 0.1, 2, seed=1)
    with pytest.raises(model.ParameterError, match='realisations'):
        broadband.monte_carlo(tuned, broadband.JonswapSea(1.0, 8.0), duration=60.0, count=2,
                              realisations=r)
    with pytest.raises(model.ParameterError, match='cranes'):
        broadband.monte_carlo([], gust, duration=60.0, count=2)
