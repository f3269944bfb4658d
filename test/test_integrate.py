"""
Tests of the fixed-step integrators and the batch steady-state amplitudes.

Oracles: scipy's DOP853 at tight tolerances (integrate_reference), RK4's fourth order, the
stepper itself for the batch (same scheme), the linear FRF in the small-forcing limit, and
the independence of the steady state from its start.
"""

import math
import random

from crane_absorber import amplitude, dynamics, integrate, linear, model
from crane_absorber.studies import steady
import numpy as np
import pytest


def _case3(n=1.0, f1=0.002, **kw):
    groups = {'mu': 0.05, 'gamma': 1.39, 'eta': 10.0, 'f1': f1, 'n': n, 'd1': 0.05, 'd2': 0.04}
    groups.update(kw)
    return model.case3_from_groups(**groups)


# The systems of docs/integration_accuracy.md (bench/accuracy_study.py), with the same start.
SYSTEMS = {
    'case3': _case3(),
    'case2': model.case2_from_groups(0.05, 1.0, lam=0.04, d1=0.05, d2=0.1),
    'case1': model.case1_from_groups(0.95, 2.0, lam=0.0021, d1=0.05, d2=0.05),
    'baseline': model.baseline_from_groups(0.05, 0.002, 1.0),
    'case2_stiff': model.case2_from_groups(0.05, 20.0, lam=0.04, d1=0.05, d2=0.1),
}
X0 = (0.02, 0.05, 0.0, 0.0)


def _params(name):
    crane, force = SYSTEMS[name]
    return dynamics.make_params(crane.reduce(), force)


def _start(name):
    return X0 if SYSTEMS[name][0].reduce().has_body2 else (0.02, 0.0, 0.0, 0.0)


def _stepper_samples(params, x0, step, duration, sample=0.5):
    assert abs(sample / step - round(sample / step)) < 1e-9, 'samples must be whole steps'
    stepper = integrate.Stepper(params, x0, step=step)
    out = [stepper.state]
    for _ in range(int(round(duration / sample))):
        stepper.advance(sample)
        out.append(stepper.state)
    return np.array(out)


def _max_error(name, step, duration=40.0, sample=0.5):
    params, x0 = _params(name), _start(name)
    times = np.arange(int(round(duration / sample)) + 1) * sample
    ref = integrate.integrate_reference(params, x0, times, rtol=1e-11, atol=1e-13)
    got = _stepper_samples(params, x0, step, duration, sample)
    return float(np.max(np.abs(got[:, :2] - ref[:, :2])))


# ------------------------------------------------------------------------------------------
# Stepper against the reference


@pytest.mark.parametrize('name', sorted(SYSTEMS))
def test_stepper_matches_reference_at_default_step(name):
    # The study finds at most 7e-10 rad over 200 s for these systems at 0.005 s.
    assert _max_error(name, integrate.DEFAULT_STEP) < 1e-8


def test_stepper_error_is_fourth_order():
    # A step 2.5 times smaller divides RK4's error by about 2.5^4 = 39 (study: 39).
    coarse = _max_error('case2_stiff', 0.05, duration=30.0)
    fine = _max_error('case2_stiff', 0.02, duration=30.0)
    assert 1e-9 < fine < coarse
    assert 25.0 < coarse / fine < 60.0


def test_coarse_step_is_visibly_less_accurate():
    # The bound of the default-step test is not vacuous: 0.05 s breaks it on Case I.
    assert _max_error('case1', 0.05) > 1e-7


# ------------------------------------------------------------------------------------------
# Batch = stepper, determinism


def test_batch_equals_stepper():
    names = sorted(SYSTEMS)
    batch = dynamics.stack_params([_params(n) for n in names])
    x0 = np.array([_start(n) for n in names])
    _, got = integrate.integrate_batch(batch, x0, 8.0, integrate.DEFAULT_STEP)
    for k, name in enumerate(names):
        stepper = integrate.Stepper(_params(name), _start(name))
        stepper.advance(8.0)
        assert stepper.steps == 1600
        np.testing.assert_allclose(got[-1, k], stepper.state, rtol=0, atol=1e-13)


def test_batch_records_and_calls_back():
    params = _params('case3')
    seen = []
    t, x = integrate.integrate_batch(params, X0, 1.0, 0.1, record_every=2,
                                     callback=lambda t, x: seen.append((t, x)))
    np.testing.assert_allclose(t, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], atol=1e-12)
    assert x.shape == (6, 4)
    np.testing.assert_array_equal(x[0], X0)
    assert len(seen) == 10
    np.testing.assert_array_equal(seen[-1][1], x[-1])
    # Each callback got its own array: the first one still holds the first step's state.
    stepper = integrate.Stepper(params, X0, step=0.1)
    stepper.step_once()
    np.testing.assert_allclose(seen[0][1], stepper.state, atol=1e-15)


def test_batch_broadcasts_one_start_over_the_parameter_sets():
    batch = dynamics.stack_params([_params('case3'), _params('case2')])
    _, one = integrate.integrate_batch(batch, X0, 2.0, 0.01)
    _, many = integrate.integrate_batch(batch, np.array([X0, X0]), 2.0, 0.01)
    assert one.shape == (1, 2, 4)
    np.testing.assert_array_equal(one, many)


def test_same_inputs_give_identical_states():
    params = _params('case3')
    first, second = (integrate.Stepper(params, X0) for _ in range(2))
    first.advance(4.0)
    second.advance(4.0)
    assert first.state == second.state
    batch = dynamics.stack_params([params, _params('case1')])
    _, a = integrate.integrate_batch(batch, X0, 4.0, 0.01)
    _, b = integrate.integrate_batch(batch, X0, 4.0, 0.01)
    np.testing.assert_array_equal(a, b)
    # A crane's result does not depend on the batch around it.
    _, alone = integrate.integrate_batch(params, X0, 4.0, 0.01)
    np.testing.assert_array_equal(alone[-1], a[-1, 0])


def test_step_once_equals_advance_of_one_step():
    params = _params('case1')
    a, b = integrate.Stepper(params, X0), integrate.Stepper(params, X0)
    for _ in range(50):
        a.step_once()
    assert b.advance(50 * integrate.DEFAULT_STEP) == 50
    assert a.state == b.state and a.t == b.t


# ------------------------------------------------------------------------------------------
# Divergence


def _absurd(params):
    return params._replace(force_amplitude=1e9)


def test_stepper_raises_on_runaway_and_keeps_last_good_state():
    stepper = integrate.Stepper(_absurd(_params('case3')), X0)
    with pytest.raises(integrate.DivergenceError) as info:
        stepper.advance(10.0)
    assert 'angular rate' in str(info.value)
    assert all(math.isfinite(v) for v in stepper.state)
    assert max(abs(stepper.state[2]), abs(stepper.state[3])) <= integrate.MAX_ANGLE_RATE
    assert 0 < stepper.steps < 2000
    assert info.value.t == pytest.approx(stepper.t + stepper.step)


def test_stepper_raises_on_non_finite_state():
    with pytest.raises(integrate.DivergenceError, match='non-finite'):
        integrate.Stepper(_params('case3'), (math.nan, 0.0, 0.0, 0.0))
    stepper = integrate.Stepper(_params('case3')._replace(c1=math.inf), X0)
    with pytest.raises(integrate.DivergenceError, match='non-finite'):
        stepper.step_once()


def test_batch_raises_and_names_the_diverging_crane():
    good = _params('case3')
    batch = dynamics.stack_params([good, _absurd(good), good])
    with pytest.raises(integrate.DivergenceError, match=r'crane \(1,\).*1 of 3'):
        integrate.integrate_batch(batch, X0, 10.0, 0.01)
    nan_batch = dynamics.stack_params([good, good._replace(c2=math.nan)])
    with pytest.raises(integrate.DivergenceError, match='non-finite'):
        integrate.integrate_batch(nan_batch, X0, 0.05, 0.01)


# ------------------------------------------------------------------------------------------
# Validation and step counting


@pytest.mark.parametrize('step', [0.0, -0.01, math.nan, math.inf, 'fast', None])
def test_invalid_step_is_rejected(step):
    with pytest.raises(ValueError, match='step'):
        integrate.Stepper(_params('case3'), step=step)
    with pytest.raises(ValueError, match='step'):
        integrate.integrate_batch(_params('case3'), X0, 1.0, step)


def test_invalid_batch_inputs_are_rejected():
    params = _params('case3')
    with pytest.raises(ValueError, match='t_end'):
        integrate.integrate_batch(params, X0, -1.0, 0.01)
    with pytest.raises(ValueError, match='x0'):
        integrate.integrate_batch(params, (0.0, 0.0, 0.0), 1.0, 0.01)
    with pytest.raises(ValueError, match='record_every'):
        integrate.integrate_batch(params, X0, 1.0, 0.01, record_every=0)
    with pytest.raises(ValueError, match='state'):
        integrate.Stepper(params, (0.0, 0.0))


def test_batch_with_no_time_returns_the_start():
    t, x = integrate.integrate_batch(_params('case3'), X0, 2.0, 0.01, t0=2.0)
    np.testing.assert_array_equal(t, [2.0])
    np.testing.assert_array_equal(x[-1], X0)


def test_advance_takes_whole_steps_and_leaves_the_remainder():
    stepper = integrate.Stepper(_params('case3'), X0, step=0.005, t0=1.0)
    assert stepper.advance(0.0123) == 2
    assert stepper.t == 1.0 + 2 * 0.005
    # The remainder is not carried by the stepper: twice 0.0075 s is one step each time.
    assert stepper.advance(0.0075) == 1
    assert stepper.advance(0.0075) == 1
    assert stepper.steps == 4
    assert stepper.advance(0.0) == 0
    assert stepper.advance(0.0049) == 0
    # A sum of sub-steps that rounds below a whole number still counts as whole.
    assert stepper.advance(sum([0.005] * 10)) == 10
    assert stepper.steps == 14
    with pytest.raises(ValueError, match='duration'):
        stepper.advance(-0.01)
    with pytest.raises(ValueError, match='duration'):
        stepper.advance(math.nan)


def test_steps_in_is_exact_for_long_durations():
    stepper = integrate.Stepper(_params('case3'), X0, step=0.002)
    rng = random.Random(3)
    for _ in range(20000):
        k = rng.randint(1, 10 ** 8)
        assert stepper.steps_in(k * 0.002) == k
        assert stepper.steps_in((k + 0.5) * 0.002) == k


def test_reset_restarts_the_count_at_the_current_time():
    stepper = integrate.Stepper(_params('case3'), X0, step=0.01)
    stepper.advance(0.1)
    stepper.reset((0.0, 0.0, 0.0, 0.0))
    assert stepper.steps == 0 and stepper.t == pytest.approx(0.1)
    assert stepper.state == (0.0, 0.0, 0.0, 0.0)


# ------------------------------------------------------------------------------------------
# Steady-state amplitudes


def _reference_steady(params, x0, result, index=()):
    """Run the same job with DOP853: same start and span, max |angle| sampled finely."""
    period = float(result.period[index])
    window = np.linspace(result.t_end - steady.DEFAULT_PERIODS_MEASURE * period,
                         result.t_end, 3001)
    times = np.concatenate(([0.0], window))
    states = integrate.integrate_reference(params, x0, times, rtol=1e-10, atol=1e-12)[1:]
    return np.max(np.abs(states[:, :2]), axis=0)


def test_steady_amplitudes_match_per_point_reference():
    batch, etas, mus = steady.case3_grid(('eta', [8.0, 20.0]), ('mu', [0.02, 0.2]),
                                         gamma=1.39, f1=0.002, d1=0.05, d2=0.04)
    result = steady.steady_amplitudes(batch, periods_settle=8)
    assert result.payload.shape == (2, 2)
    x0 = steady.linear_steady_state(batch)
    for index in np.ndindex(2, 2):
        p = dynamics.Params(*(float(v[index]) for v in batch))
        payload, absorber = _reference_steady(p, x0[index], result, index)
        assert result.payload[index] == pytest.approx(payload, rel=1e-3)
        assert result.absorber[index] == pytest.approx(absorber, rel=1e-3)


def _small_forcing_batch():
    cranes = [_case3(f1=1e-6), _case3(n=0.9, f1=1e-6),
              model.case2_from_groups(0.05, 1.0, lam=2e-5, n=1.1, d1=0.05, d2=0.1),
              model.case1_from_groups(0.95, 2.0, lam=1e-6, d1=0.05, d2=0.05),
              model.baseline_from_groups(0.05, 1e-6, 1.0)]
    return cranes, dynamics.stack_params([dynamics.make_params(c.reduce(), f)
                                          for c, f in cranes])


def test_small_forcing_amplitudes_are_the_linear_frf():
    cranes, batch = _small_forcing_batch()
    result = steady.steady_amplitudes(batch, periods_settle=2)
    for k, (crane, force) in enumerate(cranes):
        lm = linear.linearize_crane(crane, force)
        payload = abs(lm.payload_frf(force.frequency)[0]) * force.amplitude
        absorber = abs(lm.absorber_frf(force.frequency)[0]) * force.amplitude
        assert result.payload[k] == pytest.approx(payload, rel=1e-2), crane.kind
        assert result.absorber[k] == pytest.approx(absorber, rel=1e-2, abs=1e-15), crane.kind
    assert result.absorber[-1] == 0.0


def test_linear_steady_state_is_the_linear_frf():
    cranes, batch = _small_forcing_batch()
    state = steady.linear_steady_state(batch, t=1.7)
    for k, (crane, force) in enumerate(cranes):
        lm = linear.linearize_crane(crane, force)
        response = lm.frf(force.frequency)[0] * force.amplitude * np.exp(
            1j * (force.frequency * 1.7 + force.phase))
        expected = np.concatenate([response.imag, (1j * force.frequency * response).imag])
        np.testing.assert_allclose(state[k], expected, rtol=1e-6,
                                   atol=1e-6 * np.max(np.abs(expected)))


def test_linear_start_changes_only_the_settling_time():
    crane, force = _case3(f1=0.0005)           # absorber about 7 deg: weakly nonlinear
    params = dynamics.make_params(crane.reduce(), force)
    settled = steady.steady_amplitudes(params, periods_settle=10)
    from_rest_long = steady.steady_amplitudes(params, x0=np.zeros(4), periods_settle=60)
    from_rest_short = steady.steady_amplitudes(params, x0=np.zeros(4), periods_settle=10)
    # Same steady state from either start ...
    assert settled.payload == pytest.approx(from_rest_long.payload, rel=5e-3)
    assert settled.absorber == pytest.approx(from_rest_long.absorber, rel=5e-3)
    # ... but from rest it takes many more periods to get there.
    assert abs(from_rest_short.payload / from_rest_long.payload - 1.0) > 0.05


def test_steady_amplitudes_reject_unsteady_inputs():
    params = _params('case3')
    with pytest.raises(model.ParameterError, match='force_frequency'):
        steady.steady_amplitudes(params._replace(force_frequency=0.0))
    with pytest.raises(model.ParameterError, match='length_rate'):
        steady.steady_amplitudes(params._replace(length_rate=0.1))
    with pytest.raises(model.ParameterError, match='periods_measure'):
        steady.steady_amplitudes(params, periods_measure=0)
    with pytest.raises(model.ParameterError, match='step'):
        steady.steady_amplitudes(params, step=-1.0)


def test_hermite_peak_finds_the_crest_between_coarse_samples():
    # Ten samples per period, placed so that the crest falls between two of them.
    omega, h = 2.0 * math.pi, 0.1
    ta, tb = 0.25 - 0.5 * h, 0.25 + 0.5 * h
    peak = amplitude.hermite_peak(np.sin(omega * ta), omega * np.cos(omega * ta),
                                  np.sin(omega * tb), omega * np.cos(omega * tb), h)
    assert np.sin(omega * ta) < 0.96
    assert peak == pytest.approx(1.0, abs=2e-3)
    # Exact for a cubic: p(s) = s - s^3 on [0, 1] peaks at s = 1/sqrt(3).
    cubic = amplitude.hermite_peak(np.array(0.0), np.array(1.0), np.array(0.0),
                                   np.array(-2.0), 1.0)
    assert cubic == pytest.approx(2.0 / (3.0 * math.sqrt(3.0)), rel=1e-12)


def test_case3_grid_builds_each_point_from_its_groups():
    rule = (lambda g: 1.3 + 0.01 * g['eta'])
    params, etas, mus = steady.case3_grid(('eta', [6.0, 10.0, 20.0]), ('mu', [0.01, 0.05]),
                                          gamma=rule, f1=0.002, d1=0.05, d2=0.04)
    assert params.hub_mass.shape == (2, 3)
    np.testing.assert_array_equal(etas, [6.0, 10.0, 20.0])
    crane, force = model.case3_from_groups(0.05, 1.5, 20.0, f1=0.002, d1=0.05, d2=0.04)
    expected = dynamics.make_params(crane.reduce(), force)
    for field, value in zip(dynamics.Params._fields, expected):
        assert getattr(params, field)[1, 2] == pytest.approx(value, rel=1e-12), field
    with pytest.raises(ValueError, match='two different'):
        steady.case3_grid(('eta', [6.0]), ('eta', [7.0]))
    with pytest.raises(model.ParameterError, match='mu'):
        steady.case3_grid(('eta', [6.0]), ('mu', [0.5]), gamma=1.39)
