"""
The compiled spatial steppers (crane_absorber.spatial.kernels) against their Python steps.

The kernels are generated from the Python functions; here they must give the same states as
those functions (libm's sin/cos in both, the operations in the same order: equal to 1e-13,
bit for bit on this machine) for every absorber kind and the baseline, with hoisting, a
suspension acceleration, extra force and side force at a heading changing between steps; report
a runaway as the Python path does; be compiled when the stepper is made; and step aside when
numba is turned off. The compiled batch equals the numpy batch, whatever the threads, and
names a diverging crane as it does.
"""

import math
import os
import random
import subprocess
import sys

from crane_absorber import kernels
from crane_absorber.errors import DivergenceError, ParameterError
from crane_absorber.live.settings import build_crane, complete_settings
from crane_absorber.spatial import integrate, model as spatial_model, pendulum
from crane_absorber.spatial import kernels as spatial_kernels
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

needs_numba = pytest.mark.skipif(not kernels.available(), reason='numba is not installed')

KINDS = [('none', False), ('cable', False), ('below', False), ('tri_pendulum', False),
         ('tri_pendulum', True)]


def moving(p, rng):
    """Return ``p`` with absorber masses moving along their arms (random rates)."""
    rates = {f: rng.uniform(-0.05, 0.05) * scale for f, scale in (
        ('first_moment_rate', p.first_moment), ('first_moment_accel', p.first_moment),
        ('inertia_rate', p.inertia), ('inertia_accel', p.inertia),
        ('second_moment_rate', p.second_moment), ('second_moment_accel', p.second_moment),
        ('second_inertia_rate', p.second_inertia),
        ('second_inertia_accel', p.second_inertia))}
    return p._replace(moving=1.0, **rates)


def params_of(kind, second_unit, rng, direction='follower'):
    settings = {'absorber.kind': kind, 'force.direction': direction}
    crane, force = build_crane(complete_settings(settings))
    return spatial_model.make_params(
        crane, force, heading=rng.uniform(-1.0, 1.0) if kind == 'tri_pendulum' else 0.0,
        second_unit=second_unit, force_heading=rng.uniform(-3.0, 3.0),
        ext_force=tuple(rng.uniform(-300.0, 300.0) for _ in range(3)),
        suspension_accel=tuple(rng.uniform(-0.5, 0.5) for _ in range(3)),
        length=rng.uniform(12.0, 25.0), length_rate=rng.uniform(-0.5, 0.5),
        length_accel=rng.uniform(-0.1, 0.1), t_ref=0.0)


def run_pair(make, params_list, x0, steps_each):
    """
    Step a compiled and a Python stepper through the parameter sets; worst difference.

    A run that reaches the runaway guard (random inputs can swing a link over the Cardan
    singularity) must stop both at the same step with the same report.
    """
    fast, slow = make(params_list[0], x0, True), make(params_list[0], x0, False)
    worst = 0.0
    for p in params_list:
        fast.params = slow.params = p._replace(t_ref=slow.t)
        for _ in range(steps_each):
            try:
                fast.step_once()
            except DivergenceError as exc:
                with pytest.raises(DivergenceError) as info:
                    slow.step_once()
                assert str(info.value) == str(exc) and fast.steps == slow.steps
                return max(worst, max(abs(a - b) for a, b in zip(fast.state, slow.state))), \
                    slow.state
            slow.step_once()
        worst = max(worst, max(abs(a - b) for a, b in zip(fast.state, slow.state)))
        assert fast.t == slow.t and fast.steps == slow.steps
    return worst, slow.state


@needs_numba
@pytest.mark.parametrize('kind, second_unit, masses',
                         [(k, s, 'still') for k, s in KINDS]
                         + [(k, s, 'moving') for k, s in KINDS if k != 'none'])
@pytest.mark.parametrize('direction', ['horizontal', 'follower'])
def test_compiled_crane_stepper_equals_the_python_stepper(kind, second_unit, direction, masses):
    rng = random.Random(f'{kind} {second_unit} {direction} {masses}')
    params_list = [params_of(kind, second_unit, rng, direction) for _ in range(5)]
    if masses == 'moving':
        params_list = [moving(p, rng) for p in params_list]
    x0 = (0.4, -0.3, 0.6, 0.2, 0.2, -0.1, 0.3, -0.4)
    worst, state = run_pair(lambda p, x, c: integrate.Stepper(p, x, 0.005, compiled=c),
                            params_list, x0, 200)
    assert max(abs(v) for v in state[:4]) > 0.05          # a large swing, not a rest state
    assert worst <= 1e-13, worst


@needs_numba
@pytest.mark.parametrize('direction', ['horizontal', 'follower'])
def test_compiled_baseline_stepper_equals_the_python_stepper(direction):
    rng = random.Random(11)
    params_list = [params_of('none', False, rng, direction) for _ in range(5)]
    x0 = (0.5, -0.4, 0.0, 0.0, 0.3, 0.2, 0.0, 0.0)
    worst, state = run_pair(
        lambda p, x, c: pendulum.PendulumStepper(p, x, 0.005, compiled=c), params_list, x0,
        200)
    assert max(abs(v) for v in state[:2]) > 0.05
    assert worst <= 1e-13, worst


@needs_numba
def test_advance_in_one_call_equals_step_by_step():
    rng = random.Random(5)
    p = params_of('tri_pendulum', True, rng)
    x0 = (0.2, 0.1, -0.3, 0.2, 0.0, 0.1, 0.2, 0.0)
    whole = integrate.Stepper(p, x0, 0.005, compiled=True)
    assert whole.advance(1.0) == 200
    single = integrate.Stepper(p, x0, 0.005, compiled=False)
    for _ in range(200):
        single.step_once()
    assert whole.state == pytest.approx(single.state, abs=1e-13)
    assert whole.t == single.t


@needs_numba
@pytest.mark.parametrize('make', [integrate.Stepper, pendulum.PendulumStepper])
def test_a_runaway_is_reported_as_by_the_python_path(make):
    rng = random.Random(3)
    p = params_of('below' if make is integrate.Stepper else 'none', False, rng)
    # A state that runs away within a few steps: a huge rate close to the limit.
    x0 = (0.1, 0.0, 0.1, 0.0, 49.0, 0.0, 49.9, 0.0) if make is integrate.Stepper else \
        (0.1, 0.0, 0.0, 0.0, 49.99, 0.0, 0.0, 0.0)
    errors = []
    steppers = []
    for compiled in (True, False):
        stepper = make(p, x0, 0.005, compiled=compiled)
        with pytest.raises(DivergenceError) as info:
            for _ in range(400):
                stepper.step_once()
        errors.append(info.value)
        steppers.append(stepper)
    fast, slow = steppers
    assert fast.steps == slow.steps and fast.state == pytest.approx(slow.state, abs=1e-12)
    assert str(errors[0]) == str(errors[1])


@needs_numba
def test_the_kernels_are_compiled_when_the_steppers_are_made():
    """No compilation on the first tick: a new stepper finds its kernel compiled already."""
    rng = random.Random(2)
    p = params_of('tri_pendulum', False, rng)
    crane = integrate.Stepper(p, (0.1,) + (0.0,) * 7, 0.005)
    base = pendulum.PendulumStepper(p, (0.1,) + (0.0,) * 7, 0.005)
    kernel = kernels.load(spatial_kernels.crane_source(), 'spatial').advance
    pend = kernels.load(spatial_kernels.pendulum_source(), 'pendulum').advance
    before = (list(kernel.signatures), list(pend.signatures))
    assert [len(s) for s in before] == [1, 1]
    crane.step_once()
    base.step_once()
    # New inputs, an int among them: still the same compiled variant.
    crane.params = base.params = p._replace(length_rate=1, c1=0)
    crane.advance(0.05)
    base.step_once()
    assert (list(kernel.signatures), list(pend.signatures)) == before


def test_the_generated_kernels_are_the_model_functions_rewritten():
    """Every function the live steps call is in the kernel, its parameters read by index."""
    source = spatial_kernels.crane_source()
    for name in ('def system(', 'def solve_symmetric(', 'def accelerations_components(',
                 'def rk4_floats(', 'def advance('):
        assert name in source
    assert 'p.' not in source and 'math.' not in source
    fields = spatial_model.SpatialParams._fields
    assert f'p[{fields.index("force_heading")}]' in source
    compile(source, '<spatial kernel>', 'exec')
    baseline = spatial_kernels.pendulum_source()
    assert 'def payload_accelerations(' in baseline and 'def payload_rk4_floats(' in baseline
    assert 'def rk4_floats(' not in baseline
    assert 'def system(' not in baseline
    compile(baseline, '<baseline kernel>', 'exec')


FALLBACK = """
import math
from crane_absorber.spatial import integrate, model, pendulum
from crane_absorber.live.settings import build_crane, complete_settings
crane, force = build_crane(complete_settings({'absorber.kind': 'below'}))
p = model.make_params(crane, force, force_heading=0.8)
a = integrate.Stepper(p, (0.2, 0.1, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0))
b = pendulum.PendulumStepper(p, (0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
a.advance(1.0)
for _ in range(200):
    b.step_once()
print(a._advance is None, b._advance is None, repr(a.state[0]), repr(b.state[0]))
"""


def test_with_the_kernels_turned_off_the_python_steps_run():
    env = dict(os.environ, PYTHONPATH=ROOT, **{kernels.ENV_JIT: '0'})
    out = subprocess.run([sys.executable, '-c', FALLBACK], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    a_python, b_python, a0, b0 = out.stdout.split()
    assert (a_python, b_python) == ('True', 'True')
    crane, force = build_crane(complete_settings({'absorber.kind': 'below'}))
    p = spatial_model.make_params(crane, force, force_heading=0.8)
    a = integrate.Stepper(p, (0.2, 0.1, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0), compiled=False)
    a.advance(1.0)
    assert float(a0) == a.state[0]
    assert math.isfinite(float(b0))


def _batch_params(kind, second_unit, count, seed):
    rng = random.Random(seed)
    return spatial_model.stack_params([params_of(kind, second_unit, rng) for _ in range(count)])


@needs_numba
@pytest.mark.parametrize('kind, second_unit', KINDS)
@pytest.mark.parametrize('record_every', [None, 7])
def test_compiled_batch_equals_the_numpy_batch(kind, second_unit, record_every):
    params = _batch_params(kind, second_unit, 6, f'{kind} {second_unit}')
    params = params._replace(**{f: np.reshape(getattr(params, f), (2, 3))
                                for f in params._fields if np.ndim(getattr(params, f))})
    rng = np.random.default_rng(4)
    x0 = rng.uniform(-0.5, 0.5, (2, 3, 8))
    fast = integrate.integrate_batch(params, x0, 3.0, 0.01, t0=0.5, record_every=record_every,
                                     compiled=True, threads=2)
    slow = integrate.integrate_batch(params, x0, 3.0, 0.01, t0=0.5, record_every=record_every,
                                     compiled=False)
    assert fast[1].shape == slow[1].shape
    assert np.array_equal(fast[0], slow[0])
    assert np.max(np.abs(slow[1][-1] - x0)) > 0.01                 # it moved
    assert np.max(np.abs(fast[1] - slow[1])) <= 1e-13


@needs_numba
def test_the_compiled_batch_does_not_depend_on_the_threads():
    params = _batch_params('tri_pendulum', True, 9, 'threads')
    x0 = np.full((9, 8), 0.2)
    runs = [integrate.integrate_batch(params, x0, 2.0, 0.01, compiled=True, threads=k)[1]
            for k in (1, 2, 4)]
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])


@needs_numba
def test_the_compiled_batch_names_the_diverging_crane_as_numpy_does():
    params = _batch_params('below', False, 5, 'diverge')
    x0 = np.zeros((5, 8))
    x0[3, 4] = 49.9                  # crane 3 spins up past the runaway rate
    x0[1, 6] = 49.95
    messages = []
    for compiled in (True, False):
        with pytest.raises(DivergenceError) as info:
            integrate.integrate_batch(params, x0, 5.0, 0.01, compiled=compiled)
        messages.append((str(info.value), info.value.t))
    assert messages[0] == messages[1]
    assert 'in the batch diverged' in messages[0][0]


def test_a_callback_needs_the_numpy_batch():
    params = _batch_params('none', False, 2, 'callback')
    with pytest.raises(ParameterError, match='compiled'):
        integrate.integrate_batch(params, np.zeros((2, 8)), 1.0, 0.01, compiled=True,
                                  callback=lambda t, comps: None)
