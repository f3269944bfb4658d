"""
The specialised right-hand sides (crane_absorber.rhs) against the general model and the oracles.

Every specialised path -- the accelerations on floats and on arrays, the inlined Python RK4
step, the compiled kernels -- is checked against the general
:func:`~crane_absorber.dynamics.accelerations` to 1e-12 on random states, against the
independent point-mass Lagrangian of ``test_dynamics``, and for energy conservation.
"""

import itertools
import math
import zlib

from crane_absorber import dynamics, integrate, model, rhs
import numpy as np
import pytest
from test_dynamics import params_for, si_cranes, swing_energy_scale

CASES = ('baseline', 'case1', 'case2', 'case3', 'arms')

# Inputs that are present or absent (zero) in a configuration.
INPUTS = ('force', 'ext', 'suspension', 'hoisting', 'lock')
MASKS = [dict(zip(INPUTS, bits)) for bits in itertools.product((False, True), repeat=5)]


def configuration(rng, case, mode, direction, present):
    """Return (crane, force, make_params inputs) with only the ``present`` inputs non-zero."""
    crane = si_cranes(damping=rng.uniform(50.0, 500.0), mode=mode)[case]
    force = None
    if present['force']:
        force = model.SideForce(rng.uniform(100.0, 3000.0), rng.uniform(0.2, 2.0),
                                rng.uniform(-3.0, 3.0), direction)
    inputs = {}
    if present['ext']:
        inputs['ext_force'] = tuple(rng.uniform(-800.0, 800.0, 2))
    if present['suspension']:
        inputs['suspension_accel'] = tuple(rng.uniform(-2.0, 2.0, 2))
    if present['hoisting']:
        inputs.update(length=crane.payload.cable_length * rng.uniform(0.6, 1.2),
                      length_rate=rng.uniform(-1.0, 1.0), length_accel=rng.uniform(-0.3, 0.3),
                      t_ref=rng.uniform(-2.0, 2.0))
    return crane, force, inputs


def random_state(rng, has_body2=True):
    x = (rng.uniform(-1.3, 1.3), rng.uniform(-1.3, 1.3), rng.uniform(-1.0, 1.0),
         rng.uniform(-1.5, 1.5))
    return x if has_body2 else (x[0], 0.0, x[2], 0.0)


def mask_id(mask):
    return '+'.join(k for k, v in mask.items() if v) or 'none'


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('mode', model.DAMPING_MODES)
@pytest.mark.parametrize('direction', model.FORCE_DIRECTIONS)
def test_every_specialised_path_equals_the_general_one(case, mode, direction):
    rng = np.random.default_rng(zlib.crc32(f'{case}{mode}{direction}'.encode()))
    for present in MASKS:
        crane, force, inputs = configuration(rng, case, mode, direction, present)
        p = dynamics.make_params(crane.reduce(), force, locked=present['lock'], **inputs)
        spec = rhs.spec_of(p)
        acc = rhs.specialise(spec)
        step = rhs.rk4_step(spec)
        for _ in range(4):
            x, t = random_state(rng), rng.uniform(0.0, 5.0)
            want = dynamics.accelerations(t, *x, p, math.sin, math.cos)
            got = acc(t, *x, p, math.sin, math.cos)
            scale = max(1.0, *map(abs, want))
            assert got == pytest.approx(want, rel=1e-12, abs=1e-12 * scale), mask_id(present)
            want = integrate.rk4_step(t, x, 0.01, p)
            got = step(t, *x, 0.01, p)
            assert got == pytest.approx(want, rel=1e-12, abs=1e-12), mask_id(present)
        # On arrays (the batch path), with numpy's sin/cos.
        xs = np.array([random_state(rng) for _ in range(8)])
        want = dynamics.accelerations(1.3, *xs.T, p, np.sin, np.cos)
        got = acc(1.3, *xs.T, p, np.sin, np.cos)
        np.testing.assert_allclose(np.broadcast_arrays(*got)[0], want[0], rtol=1e-12,
                                   atol=1e-12 * np.max(np.abs(want[0])))
        np.testing.assert_allclose(np.broadcast_arrays(*got)[1], want[1], rtol=1e-12,
                                   atol=1e-12 * max(1.0, np.max(np.abs(want[1]))))


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('mode', model.DAMPING_MODES)
def test_specialised_accelerations_match_point_mass_lagrangian(case, mode):
    """The oracle of test_dynamics, on the specialised path of each input combination."""
    rng = np.random.default_rng(zlib.crc32(f'oracle{case}{mode}'.encode()))
    for present in MASKS:
        if present['lock']:
            continue            # the point-mass reference has no lock
        direction = model.FORCE_DIRECTIONS[int(rng.integers(2))]
        crane, force, inputs = configuration(rng, case, mode, direction, present)
        velocity = tuple(rng.uniform(-1.0, 1.0, 2))
        p, ref = params_for(crane, force, suspension_velocity=velocity, **inputs)
        acc = rhs.specialise(rhs.spec_of(p))
        x, t = random_state(rng), rng.uniform(0.0, 3.0)
        got = np.array(acc(t, *x, p, math.sin, math.cos))
        want = ref.accelerations(x, t)
        assert got == pytest.approx(want, rel=1e-7, abs=1e-7 * np.max(np.abs(want))), \
            mask_id(present)


def _energy_drift(case, run):
    crane = si_cranes()[case]
    p, ref = params_for(crane)
    x0 = (0.9, -1.1, 0.25, -0.6) if crane.reduce().has_body2 else (0.9, 0.0, 0.25, 0.0)
    states = run(p, x0)
    energies = np.array([ref.energy(x) for x in states])
    return np.max(np.abs(energies - energies[0])) / swing_energy_scale(p), states


def _stepper_run(compiled):
    def run(p, x0):
        stepper = integrate.Stepper(p, x0, step=0.002, compiled=compiled)
        out = [stepper.state]
        for _ in range(100):
            stepper.advance(0.2)
            out.append(stepper.state)
        return np.array(out)
    return run


def _batch_run(p, x0):
    # The numpy batch: the specialised right-hand side on arrays (two copies of the crane).
    batch = dynamics.stack_params([p, p])
    _, x = integrate.integrate_batch(batch, np.array([x0, x0]), 8.0, 0.004, record_every=50)
    return x[:, 0]


PATHS = {'python': _stepper_run(False), 'batch': _batch_run}
try:
    import numba  # noqa: F401
    PATHS['compiled'] = _stepper_run(True)
except ImportError:
    pass


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('path', sorted(PATHS))
def test_energy_conserved_on_every_specialised_path(case, path):
    drift, states = _energy_drift(case, PATHS[path])
    assert drift < 1e-8
    assert np.max(np.abs(states[:, 0])) > 0.5       # large angles, not the linear regime


def test_absent_inputs_are_not_evaluated_and_each_angle_has_one_sin_and_cos():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04, length=20.0)
    p = dynamics.make_params(crane.reduce(), force)
    spec = rhs.spec_of(p)
    lines, results, used = rhs.acceleration_lines(spec)
    text = '\n'.join(lines + results)
    for field in ('length_rate', 'length_accel', 't_ref', 'locked', 'ext_fx', 'ext_fy',
                  'accel_x', 'accel_up', 'follower', 'relative', 'payload_on_body2'):
        assert field not in used and f'p_{field}' not in text
    # sin/cos of th1 and th2 once each, and the forcing's sin: 5, where the general has 7.
    assert rhs.count_trig(spec) == 5
    assert rhs.count_trig(rhs.GENERAL) == 7
    assert text.count('sin(th1)') == 1 and text.count('cos(th1)') == 1
    # The general spec keeps every field.
    assert rhs.acceleration_lines(rhs.GENERAL)[2] == dynamics.Params._fields


def test_spec_of_knows_zeros_and_flags_only():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    p = dynamics.make_params(crane.reduce(), force, locked=True)
    known = dict(rhs.spec_of(p).constants)
    assert known['locked'] == 1.0 and known['length_rate'] == 0.0
    assert 'hub_mass' not in known and 'gravity' not in known
    # An array field is never baked in, even when it holds zeros.
    arrays = p._replace(ext_fx=np.zeros(3))
    assert 'ext_fx' not in dict(rhs.spec_of(arrays).constants)
    assert rhs.spec_label(rhs.GENERAL) == 'general'
