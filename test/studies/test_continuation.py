"""
Tests of crane_absorber.studies.continuation: quasi-static up/down sweeps, jumps, hysteresis.

Oracles: the harmonic balance of the forced pendulum (independent of the integrator) for the
softening jump band and both coexisting amplitudes; the linear FRF (crane_absorber.linear)
in the small-forcing limit; the two backends against each other.
"""

import functools
import math

from crane_absorber import dynamics, linear, model, rhs
from crane_absorber.studies import continuation
import numpy as np
import pytest
from scipy.special import j1

# The payload alone with a follower force is exactly th'' + d th' + sin th = f sin(n t)
# (time in 1/Omega): strong enough forcing for a jump band near n = 0.89 .. 0.93.
D1, F1 = 0.05, 0.06
N_GRID = np.round(np.arange(0.80, 1.0501, 0.01), 4)
FAST = {'periods_settle': 15, 'steps_per_period': 32, 'settle_tol': 5e-3}


_A = np.linspace(1e-3, 2.8, 28001)


def harmonic_balance(n, d=D1, f=F1):
    """
    All amplitudes A of th = A sin(n t + phi) with sin th ~ 2 J1(A) sin(n t + phi).

    Single-harmonic balance: ((2 J1(A)/A - n^2)^2 + (d n)^2) A^2 = f^2, solved by sign
    changes on a fine grid of A (to 1e-4 rad).
    """
    k = 2.0 * j1(_A) / _A
    g = ((k - n * n) ** 2 + (d * n) ** 2) * _A * _A - f * f
    return _A[np.flatnonzero(np.diff(np.sign(g)))]


@functools.lru_cache(maxsize=None)
def jump_band():
    """(low, high) n of the harmonic-balance band with three solutions."""
    fine = np.arange(0.80, 1.05, 0.001)
    multi = [n for n in fine if len(harmonic_balance(n)) >= 3]
    return min(multi), max(multi)


@pytest.fixture(scope='module')
def pendulum_sweep():
    crane, force = model.baseline_from_groups(d1=D1, f1=F1, n=1.0, direction='follower')
    return continuation.sweep([(crane, force)], N_GRID, backend='scalar', **FAST)


def test_softening_sweeps_differ_only_inside_the_jump_band(pendulum_sweep):
    r = pendulum_sweep
    low, high = jump_band()
    assert 0.87 < low < high < 0.95          # the oracle's band lies inside the grid
    up, down = r.up_payload[0], r.down_payload[0]
    outside = (N_GRID < low - 0.015) | (N_GRID > high + 0.015)
    inside = (N_GRID > low + 0.008) & (N_GRID < high - 0.008)
    assert outside.sum() >= 15 and inside.sum() >= 3
    rel = np.abs(up - down) / np.maximum(up, down)
    assert np.all(rel[outside] < 0.02), rel[outside]
    # Inside the band the down sweep stays on the resonant branch, the up sweep below it.
    assert np.all(down[inside] > 1.8 * up[inside])
    # Every grid point the continuation calls hysteretic is near the oracle's band.
    band_n = N_GRID[r.band[0]]
    assert band_n.size >= 3
    assert np.all((band_n > low - 0.015) & (band_n < high + 0.015))


def test_softening_branches_are_the_harmonic_balance_solutions(pendulum_sweep):
    r = pendulum_sweep
    for i, n in enumerate(N_GRID):
        solutions = harmonic_balance(n)
        if len(solutions) == 3:
            # up: the small solution; down: the large one (the middle one is unstable).
            assert r.up_payload[0, i] == pytest.approx(solutions[0], rel=0.02)
            assert r.down_payload[0, i] == pytest.approx(solutions[2], rel=0.02)
        elif len(solutions) == 1 and abs(n - 0.91) > 0.04:
            assert r.up_payload[0, i] == pytest.approx(solutions[0], rel=0.02)
            assert r.down_payload[0, i] == pytest.approx(solutions[0], rel=0.02)


def test_softening_jumps_up_at_the_top_and_down_at_the_bottom(pendulum_sweep):
    r = pendulum_sweep
    low, high = jump_band()
    omega = r.reference_frequency[0]
    ups = [j for j in r.jumps if j.direction == 'up']
    downs = [j for j in r.jumps if j.direction == 'down']
    assert len(ups) == 1 and len(downs) == 1
    up, down = ups[0], downs[0]
    assert up.frequency_to > up.frequency_from and up.payload_to > 1.5 * up.payload_from
    assert down.frequency_to < down.frequency_from and down.payload_to < 0.5 * down.payload_from
    assert abs(up.frequency_from / omega - high) <= 0.011
    assert abs(down.frequency_from / omega - low) <= 0.011
    (band_low, band_high), = r.bands()
    assert band_low / omega == pytest.approx(down.frequency_from / omega)
    assert band_high / omega == pytest.approx(up.frequency_from / omega)


def _tiny_forcing_cranes():
    tri, f3 = model.case3_from_groups(0.05, 1.3934, 10.0, f1=1e-5, d1=0.1, d2=0.1)
    below, f2 = model.case2_from_groups(0.05, 1.0, lam=2e-4, d1=0.1, d2=0.1)
    cable, f1 = model.case1_from_groups(0.5, 1.0, lam=2e-5, d1=0.1, d2=0.1)
    return [(tri, f3), (below, f2), (cable, f1)]


@pytest.mark.parametrize('backend', ['batch', 'scalar'])
def test_small_forcing_meets_the_linear_frf(backend):
    cranes = _tiny_forcing_cranes()
    n = np.linspace(0.6, 1.4, 5)
    r = continuation.sweep(cranes, n, backend=backend, periods_settle=20, steps_per_period=24,
                           labels=['III', 'II', 'I'])
    assert r.backend == backend
    assert r.jumps == () and not r.band.any()
    for c, (crane, force) in enumerate(cranes):
        lm = linear.linearize_crane(crane, force)
        w = n * crane.groups()['omega']
        np.testing.assert_allclose(r.frequency[c], w)
        payload = np.abs(lm.payload_frf(w)) * force.amplitude
        absorber = np.abs(lm.absorber_frf(w)) * force.amplitude
        np.testing.assert_allclose(r.linear_payload[c], payload, rtol=1e-6)
        for branch in (r.up_payload[c], r.down_payload[c]):
            np.testing.assert_allclose(branch, payload, rtol=0.01)
        for branch in (r.up_absorber[c], r.down_absorber[c]):
            np.testing.assert_allclose(branch, absorber, rtol=0.01)


def test_linear_limit_is_independent_of_the_amplitude_only_when_small():
    """Doubling a tiny force doubles the swing; doubling a large one does not (nonlinear)."""
    n = np.array([0.9, 1.0, 1.1])
    amps = {}
    for f1 in (1e-5, 2e-5, 0.03, 0.06):
        crane, force = model.baseline_from_groups(d1=0.1, f1=f1)
        r = continuation.sweep([(crane, force)], n, backend='scalar', periods_settle=20,
                               steps_per_period=24)
        amps[f1] = r.up_payload[0]
    np.testing.assert_allclose(amps[2e-5] / amps[1e-5], 2.0, rtol=2e-3)
    assert np.max(np.abs(amps[0.06] / amps[0.03] - 2.0)) > 0.05


def test_backends_agree_on_a_family_of_curves():
    cranes = [model.case3_from_groups(0.05, g, 10.0, f1=0.002, d1=0.2, d2=0.15)
              for g in (1.35, 1.45)] + [model.case1_from_groups(0.5, 1.0, lam=0.004, d1=0.1)]
    n = np.linspace(0.7, 1.3, 4)
    a = continuation.sweep(cranes, n, backend='scalar', periods_settle=15, steps_per_period=24)
    b = continuation.sweep(cranes, n, backend='batch', periods_settle=15, steps_per_period=24)
    # Same steps, same arithmetic (math vs numpy trigonometry aside).
    for name in ('up_payload', 'down_payload', 'up_absorber', 'down_absorber', 'up_spread'):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('backend', ['batch', 'scalar'])
def test_specialised_right_hand_side_equals_the_general_one(backend, monkeypatch):
    """The sweep integrates rhs's specialised RK4; the general model gives the same branches."""
    cranes = [model.case3_from_groups(0.05, 1.4, 10.0, f1=0.002, d1=0.2, d2=0.15),
              model.case2_from_groups(0.05, 1.0, lam=0.04, d1=0.05, d2=0.1),
              model.case1_from_groups(0.5, 1.0, lam=0.004, d1=0.1)]
    n = np.linspace(0.8, 1.2, 3)
    kw = {'backend': backend, 'periods_settle': 10, 'steps_per_period': 24}
    general = continuation.sweep(cranes, n, specialised=False, **kw)
    made = []

    def spy(name):
        real = getattr(rhs, name)

        def make(spec):
            made.append((name, spec))
            return real(spec)
        return make

    for name in ('specialise', 'rk4_step'):
        monkeypatch.setattr(rhs, name, spy(name))
    fast = continuation.sweep(cranes, n, **kw)
    want = 'specialise' if backend == 'batch' else 'rk4_step'
    assert made and {name for name, _ in made} == {want}
    # Specialised: the zero inputs (hoisting, lock, trolley) are constants.
    assert all(dict(spec.constants).get('length_rate') == 0.0 for _, spec in made)
    for name in ('up_payload', 'down_payload', 'up_absorber', 'down_absorber', 'up_spread',
                 'down_spread'):
        np.testing.assert_allclose(getattr(fast, name), getattr(general, name), rtol=1e-12,
                                   atol=1e-15)


def test_jump_detection_on_synthetic_branches():
    freq = np.linspace(1.0, 2.0, 9)[None, :]
    up = np.array([[1.0, 1.1, 1.2, 1.3, 1.4, 3.0, 2.5, 2.0, 1.5]])
    down = np.array([[1.0, 1.1, 3.6, 3.3, 3.1, 3.0, 2.5, 2.0, 1.5]])
    band, jumps = continuation.jumps_and_band(freq, up, down, up * 0, down * 0, 0.05)
    np.testing.assert_array_equal(band[0], [0, 0, 1, 1, 1, 0, 0, 0, 0])
    kinds = {j.direction: j for j in jumps}
    assert set(kinds) == {'up', 'down'}
    assert (kinds['up'].frequency_from, kinds['up'].frequency_to) == (freq[0, 4], freq[0, 5])
    assert (kinds['down'].frequency_from, kinds['down'].frequency_to) == (freq[0, 2],
                                                                          freq[0, 1])
    # The same curves without hysteresis: no band, no jump.
    band, jumps = continuation.jumps_and_band(freq, up, up.copy(), up, up, 0.05)
    assert not band.any() and jumps == ()


def test_invalid_inputs_are_rejected():
    crane, force = model.baseline_from_groups(d1=0.05, f1=0.002)
    p = dynamics.make_params(crane.reduce(), force)
    with pytest.raises(model.ParameterError) as info:
        continuation.continuation(p, [0.7, 0.6, 0.8])
    assert info.value.name == 'frequencies'
    with pytest.raises(model.ParameterError):
        continuation.continuation(p, [0.7])
    with pytest.raises(model.ParameterError):
        continuation.continuation(p, [-0.1, 0.7])
    with pytest.raises(model.ParameterError) as info:
        continuation.continuation(p._replace(length_rate=0.1), [0.6, 0.7])
    assert info.value.name == 'length_rate'
    with pytest.raises(model.ParameterError):
        continuation.continuation(p, [0.6, 0.7], backend='gpu')
    with pytest.raises(model.ParameterError):
        continuation.continuation(p, [0.6, 0.7], labels=['a', 'b'])
    with pytest.raises(model.ParameterError):
        continuation.continuation(p, [0.6, 0.7], periods_measure=0)


def test_unsteady_steps_are_counted():
    """A too short settling at a lightly damped resonance leaves steps flagged, not hidden."""
    crane, force = model.baseline_from_groups(d1=0.01, f1=0.001)
    r = continuation.sweep([(crane, force)], np.array([0.97, 1.0, 1.03]), backend='scalar',
                           periods_settle=1, steps_per_period=24, settle_tol=1e-4, max_extra=0)
    assert r.unsteady() > 0
    assert np.all(np.isfinite(r.up_spread)) and math.isfinite(r.elapsed)


def test_residual_sees_a_phase_drift_that_the_amplitude_spread_misses():
    """A swing whose phase drifts by 0.01 rad per period keeps its amplitude exactly."""
    amplitude, omega, drift = 0.2, 0.7, 0.01

    def state(phase):
        return np.array([amplitude * math.sin(phase), 0.0,
                         amplitude * omega * math.cos(phase), 0.0])

    peaks = np.full((3, 1), amplitude)
    assert continuation.peak_spread(peaks)[0] == 0.0
    residual = continuation.poincare_residual(state(0.3), state(0.3 + drift), omega, amplitude)
    assert residual == pytest.approx(drift, rel=0.05)
    assert continuation.poincare_residual(state(0.3), state(0.3 + 2 * math.pi), omega,
                                          amplitude) < 1e-12
