"""
The compiled kernels (crane_absorber.kernels) against the Python and numpy paths.

The live stepper's kernel against the inlined Python RK4 (same states to 1e-12 while the
inputs change between steps), the batch kernel against the numpy batch (same amplitudes to
1e-12, the same divergence report), a result that does not depend on the number of threads,
and the fallback to numpy when numba is missing or turned off.
"""

import math
import os
import subprocess
import sys

from crane_absorber import dynamics, errors, integrate, kernels, model, rhs
from crane_absorber.studies import steady
import numpy as np
import pytest
from test_dynamics import si_cranes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

needs_numba = pytest.mark.skipif(not kernels.available(), reason='numba is not installed')


def _mixed_batch():
    """Cases I-III, the baseline and an arms absorber, on and off resonance (flat batch)."""
    cranes = [model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=n, d1=0.05, d2=0.04)
              for n in (0.9, 1.0, 1.1)]
    cranes += [model.case2_from_groups(0.05, 1.0, lam=0.04, d1=0.05, d2=0.1),
               model.case1_from_groups(0.95, 2.0, lam=0.0021, d1=0.05, d2=0.05),
               model.baseline_from_groups(0.05, 0.002, 1.0),
               model.case3_from_groups(0.1, 1.3, 12.0, f1=0.004, n=1.0, d1=0.05, d2=0.1,
                                       damping_mode='relative', direction='horizontal')]
    return dynamics.stack_params([dynamics.make_params(c.reduce(), f) for c, f in cranes])


@pytest.mark.slow
@needs_numba
def test_compiled_stepper_equals_python_stepper_while_inputs_change():
    rng = np.random.default_rng(3)
    for case, crane in si_cranes(damping=200.0).items():
        force = model.SideForce(800.0, 0.7, 0.3, 'follower')
        two_body = crane.reduce()
        x0 = (0.3, -0.2, 0.1, 0.0) if two_body.has_body2 else (0.3, 0.0, 0.1, 0.0)
        steppers = [integrate.Stepper(dynamics.make_params(two_body, force), x0, step=0.01,
                                      compiled=c) for c in (True, False)]
        assert steppers[0].compiled and not steppers[1].compiled
        for block in range(12):
            # A new set of inputs every block: hoisting, extra force, lock on and off.
            p = dynamics.make_params(
                two_body, force, ext_force=tuple(rng.uniform(-300, 300, 2)) if block % 3 else
                (0.0, 0.0), suspension_accel=(rng.uniform(-1, 1), 0.0),
                length=crane.payload.cable_length + 0.1 * block, length_rate=0.2 * (block % 2),
                length_accel=0.01, t_ref=steppers[0].t, locked=block % 4 == 3)
            for stepper in steppers:
                stepper.params = p
                stepper.advance(0.2)
                stepper.step_once()
            assert steppers[0].steps == steppers[1].steps
            assert steppers[0].state == pytest.approx(steppers[1].state, rel=1e-12,
                                                      abs=1e-12), case


@needs_numba
def test_compiled_stepper_reports_divergence_as_the_python_one():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    p = dynamics.make_params(crane.reduce(), force)._replace(force_amplitude=1e9)
    out = []
    for compiled in (True, False):
        stepper = integrate.Stepper(p, (0.02, 0.05, 0.0, 0.0), compiled=compiled)
        with pytest.raises(integrate.DivergenceError, match='angular rate') as info:
            stepper.advance(10.0)
        out.append((stepper.steps, stepper.state, info.value.t))
    assert out[0][0] == out[1][0]
    assert out[0][1] == pytest.approx(out[1][1], rel=1e-12)
    assert out[0][2] == out[1][2]
    stepper = integrate.Stepper(p._replace(force_amplitude=1.0, c1=math.inf),
                                (0.02, 0.05, 0.0, 0.0), compiled=True)
    with pytest.raises(integrate.DivergenceError, match='non-finite'):
        stepper.step_once()
    assert stepper.steps == 0


@needs_numba
def test_batch_kernel_equals_numpy_batch():
    batch = _mixed_batch()
    kw = {'periods_settle': 4, 'periods_measure': 2}
    want = steady.steady_amplitudes(batch, compiled=False, **kw)
    got = steady.steady_amplitudes(batch, compiled=True, **kw)
    np.testing.assert_allclose(got.payload, want.payload, rtol=1e-12)
    np.testing.assert_allclose(got.absorber, want.absorber, rtol=1e-12)
    assert got.step == want.step and got.t_end == want.t_end
    assert got.absorber[5] == 0.0           # the baseline has no absorber
    # A grid (2-D batch shape) too, with one start state for all.
    grid, _, _ = steady.case3_grid(('eta', [8.0, 20.0, 30.0]), ('mu', [0.02, 0.2]),
                                   gamma=1.39, f1=0.002, d1=0.05, d2=0.04)
    want = steady.steady_amplitudes(grid, x0=np.zeros(4), compiled=False, **kw)
    got = steady.steady_amplitudes(grid, x0=np.zeros(4), compiled=True, **kw)
    assert got.payload.shape == (2, 3)
    np.testing.assert_allclose(got.payload, want.payload, rtol=1e-12)
    np.testing.assert_allclose(got.absorber, want.absorber, rtol=1e-12)


@needs_numba
def test_forcing_phase_by_rotation_equals_numpy_batch():
    """The sin of the forcing phase at t + h/2 and t + h from the one at t (kernel only)."""
    batch = _mixed_batch()
    phases = np.linspace(-2.5, 3.0, batch.hub_mass.size)
    batch = batch._replace(force_phase=phases)
    spec = rhs.spec_of(integrate.compact_params(batch))
    assert 'force_phase' in spec.variables
    source = kernels.steady_source(spec)
    assert 'rot0_c_hh' in source and 'rot0_s_h ' in source     # the rotation is in use
    lines, rotations = kernels._phase_rotations(kernels._vector_lines(spec))
    assert len(rotations) == 1
    # One sin of the time a step (stage 1, with its cos), none at the later stages.
    assert sum('vsin(p_force_frequency' in line for line in lines) == 1
    kw = {'periods_settle': 4, 'periods_measure': 2}
    want = steady.steady_amplitudes(batch, compiled=False, **kw)
    got = steady.steady_amplitudes(batch, compiled=True, **kw)
    np.testing.assert_allclose(got.payload, want.payload, rtol=1e-12)
    np.testing.assert_allclose(got.absorber, want.absorber, rtol=1e-12)


@needs_numba
def test_batch_result_does_not_depend_on_the_thread_count():
    # More cranes than two tiles and a part tile, so that the threads share the work.
    grid, _, _ = steady.case3_grid(('eta', np.linspace(6.0, 30.0, 23)),
                                   ('mu', np.linspace(0.01, 0.3, 25)), gamma=1.39, f1=0.002,
                                   d1=0.05, d2=0.04)
    assert grid.hub_mass.size > 2 * kernels.TILE and grid.hub_mass.size % kernels.TILE
    runs = [steady.steady_amplitudes(grid, periods_settle=3, periods_measure=1, threads=n)
            for n in (1, 2, 3, 64)]
    for run in runs[1:]:
        assert np.array_equal(run.payload, runs[0].payload)
        assert np.array_equal(run.absorber, runs[0].absorber)


@needs_numba
def test_batch_kernel_in_tiles_equals_numpy_batch_at_every_crane():
    """Cranes in the vectorised body of a tile and in its scalar remainder alike."""
    grid, _, _ = steady.case3_grid(('eta', np.linspace(6.0, 30.0, 19)),
                                   ('mu', np.linspace(0.01, 0.3, 15)), gamma=1.39, f1=0.002,
                                   d1=0.05, d2=0.04)
    assert grid.hub_mass.size > kernels.TILE
    kw = {'periods_settle': 2, 'periods_measure': 1}
    want = steady.steady_amplitudes(grid, compiled=False, **kw)
    got = steady.steady_amplitudes(grid, compiled=True, threads=2, **kw)
    np.testing.assert_allclose(got.payload, want.payload, rtol=1e-12)
    np.testing.assert_allclose(got.absorber, want.absorber, rtol=1e-12)


@needs_numba
def test_batch_kernel_names_the_diverging_crane_as_numpy_does():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    good = dynamics.make_params(crane.reduce(), force)
    batch = dynamics.stack_params([good, good._replace(force_amplitude=1e9), good])
    messages = []
    for compiled in (True, False):
        with pytest.raises(integrate.DivergenceError, match=r'crane \(1,\).*1 of 3') as info:
            steady.steady_amplitudes(batch, periods_settle=2, periods_measure=1,
                                     compiled=compiled)
        messages.append(str(info.value))
    assert messages[0] == messages[1]


def test_thread_count_from_the_environment_is_checked(monkeypatch):
    monkeypatch.setenv(kernels.ENV_THREADS, '3')
    assert kernels.default_threads() == 3
    monkeypatch.setenv(kernels.ENV_THREADS, 'many')
    with pytest.raises(errors.ParameterError, match=r'CRANE_ABSORBER_THREADS.*many'):
        kernels.default_threads()
    monkeypatch.delenv(kernels.ENV_THREADS)
    assert kernels.default_threads() >= 1


FALLBACK = """
import sys
if sys.argv[1] == 'blocked':
    sys.modules['numba'] = None          # import numba now raises ImportError
from crane_absorber import dynamics, integrate, kernels, model
from crane_absorber.studies import steady
import numpy as np
assert not kernels.available()
crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05, d2=0.04)
p = dynamics.make_params(crane.reduce(), force)
stepper = integrate.Stepper(p, (0.02, 0.05, 0.0, 0.0))
assert not stepper.compiled
stepper.advance(1.0)
res = steady.steady_amplitudes(dynamics.stack_params([p, p]), periods_settle=2,
                               periods_measure=1)
print(repr(stepper.state[0]), repr(float(res.payload[0])))
"""


@pytest.mark.parametrize('how', ['blocked', 'turned_off'])
def test_without_numba_the_numpy_path_runs(how):
    env = dict(os.environ, PYTHONPATH=ROOT)
    if how == 'turned_off':
        env[kernels.ENV_JIT] = '0'
    out = subprocess.run([sys.executable, '-c', FALLBACK, how], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    theta, payload = (float(v) for v in out.stdout.split())
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    p = dynamics.make_params(crane.reduce(), force)
    stepper = integrate.Stepper(p, (0.02, 0.05, 0.0, 0.0), compiled=False)
    stepper.advance(1.0)
    assert theta == stepper.state[0]
    want = steady.steady_amplitudes(dynamics.stack_params([p, p]), periods_settle=2,
                                    periods_measure=1, compiled=False)
    assert payload == float(want.payload[0])


@needs_numba
def test_the_stepper_kernel_is_compiled_when_the_stepper_is_made():
    """No compilation on the first step: a new Stepper finds the kernel compiled already."""
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    stepper = integrate.Stepper(dynamics.make_params(crane.reduce(), force), (0.02, 0, 0, 0))
    kernel = kernels.stepper()
    compiled = list(kernel.signatures)
    assert len(compiled) == 1
    stepper.step_once()
    # New inputs, an int and a numpy scalar among them: still the same compiled variant.
    stepper.params = stepper.params._replace(length_rate=0.3, locked=1.0, c1=0,
                                             gravity=np.float64(9.81))
    stepper.advance(0.1)
    assert list(kernel.signatures) == compiled     # nothing compiled after the first tick


@needs_numba
def test_the_batch_kernels_sin_and_cos_are_within_an_ulp_of_libm():
    vsin, vcos = kernels.batch_trig()
    rng = np.random.default_rng(5)
    # Swing angles, and forcing phases omega t of long runs.
    for x in np.concatenate([rng.uniform(-4.0, 4.0, 3000), rng.uniform(-2000.0, 2000.0, 3000),
                             [0.0, -0.0, math.pi / 4, math.pi / 2, math.pi, 1e-300]]):
        x = float(x)
        assert abs(vsin(x) - math.sin(x)) <= 2.0 * np.spacing(max(abs(math.sin(x)), 0.5)), x
        assert abs(vcos(x) - math.cos(x)) <= 2.0 * np.spacing(max(abs(math.cos(x)), 0.5)), x
