"""
The vectorised spatial steady kernel (crane_absorber.spatial.vector) against the numpy path.

The kernel is generated from the spatial model's functions; its accelerations must be the
model's (to rounding) on random states, and the steady engine with it must give the numpy
tracker's peaks to 1e-12 for random cranes and headings of Case I, II and III with one and two
units, whatever the threads. In the plane it is the planar engine: the unit's peak equal to
the planar kernel's to rounding, the payload's to the difference of the two interpolants.
"""

import math

from crane_absorber import dynamics, kernels, model
from crane_absorber.spatial import dynamics as sdyn
from crane_absorber.spatial import model as smod
from crane_absorber.spatial import steady as ssteady
from crane_absorber.spatial import vector
from crane_absorber.studies import steady
import numpy as np
import pytest

needs_numba = pytest.mark.skipif(not kernels.available(), reason='numba is not installed')


def random_cranes(kind, count, seed, second_unit=False):
    """``count`` random cranes of a case (mu, tuning, damping, length, forcing, headings)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        mu, n, d1, d2 = (rng.uniform(0.02, 0.2), rng.uniform(0.8, 1.2), rng.uniform(0.0, 0.05),
                         rng.uniform(0.02, 0.1))
        length = rng.uniform(10.0, 30.0)
        direction = 'follower' if rng.uniform() < 0.5 else 'horizontal'
        if kind == 'case3':
            crane, force = model.case3_from_groups(mu, rng.uniform(1.2, 1.6), 10.0, f1=0.002,
                                                   n=n, d1=d1, d2=d2, length=length,
                                                   direction=direction)
        elif kind == 'case2':
            crane, force = model.case2_from_groups(mu, rng.uniform(0.9, 1.1), lam=0.002, n=n,
                                                   d1=d1, d2=d2, length=length,
                                                   direction=direction)
        else:
            crane, force = model.case1_from_groups(mu, rng.uniform(0.9, 1.1), lam=0.002, n=n,
                                                   d1=d1, d2=d2, length=length,
                                                   direction=direction)
        out.append(smod.make_params(
            crane, force, heading=rng.uniform(-math.pi, math.pi) if kind == 'case3' else 0.0,
            second_unit=second_unit, force_heading=rng.uniform(-math.pi, math.pi)))
    return smod.stack_params(out)


CASES = [('case1', False), ('case2', False), ('case3', False), ('case3', True)]


@pytest.mark.parametrize('kind, second_unit', CASES)
@pytest.mark.parametrize('masses', ('still', 'moving'))
def test_the_generated_accelerations_are_the_models(kind, second_unit, masses):
    params = random_cranes(kind, 8, 1, second_unit)
    if masses == 'moving':              # absorber masses moving along their arms
        rng = np.random.default_rng(11)
        params = params._replace(moving=1.0, t_ref=0.4, **{
            f: rng.uniform(-0.05, 0.05, 8) * getattr(params, base) for f, base in (
                ('first_moment_rate', 'first_moment'), ('first_moment_accel', 'first_moment'),
                ('inertia_rate', 'inertia'), ('inertia_accel', 'inertia'),
                ('second_moment_rate', 'second_moment'),
                ('second_inertia_rate', 'second_inertia'))})
    spec = vector.spec_of(params)
    namespace = {}
    exec(vector.acceleration_source(spec), namespace)
    rng = np.random.default_rng(2)
    x = rng.uniform(-0.6, 0.6, (8, 8))
    got = namespace['accelerations'](1.3, *x.T, params, np.sin, np.cos)
    want = sdyn.accelerations_components(1.3, *x.T, params, np.sin, np.cos)
    for a, b in zip(got, want):
        b = np.broadcast_to(b, (8,))
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, np.max(np.abs(b)))


def test_the_spec_bakes_in_the_uniform_zeros_and_flags():
    params = random_cranes('case3', 4, 3)
    spec = vector.spec_of(params)
    known = dict(spec.constants)
    assert known['spherical'] == 0.0 and known['has_b'] == 0.0 and known['moving'] == 0.0
    assert 'heading' in spec.variables and 'force_heading' in spec.variables
    assert 'follower' in spec.variables                       # mixed directions
    code = vector.generated(spec)
    # One step: the sin and cos of the cable's and the unit's angles at four stages, the
    # forcing's at the first only (the later by the addition theorem), the headings' never.
    text = '\n'.join(vector.kernels._phase_rotations(list(code.step))[0])
    assert text.count('vsin(') == text.count('vcos(') == 4 * 3 + 1
    assert not {'p_heading', 'p_force_heading'} & vector._used(code.step)


@needs_numba
@pytest.mark.parametrize('kind, second_unit', CASES)
def test_the_vectorised_kernel_gives_the_numpy_peaks(kind, second_unit):
    params = random_cranes(kind, 10, 5, second_unit)
    want = ssteady.steady_amplitudes(params, periods_settle=3, periods_measure=2,
                                     compiled=False)
    got = ssteady.steady_amplitudes(params, periods_settle=3, periods_measure=2,
                                    compiled=True, threads=2)
    for name in ('payload', 'absorber', 'second_absorber'):
        a, b = getattr(got, name), getattr(want, name)
        assert np.all(np.abs(a - b) <= 1e-12 * np.abs(b)), (name, a, b)
    assert (got.step, got.t_end) == (want.step, want.t_end)
    assert np.min(want.payload) > 1e-5 and np.min(want.absorber) > 1e-4     # swinging
    assert np.all((want.second_absorber > 1e-4) == second_unit)


@needs_numba
def test_the_threads_do_not_change_the_result():
    params = random_cranes('case3', 300, 7, True)          # two tiles
    runs = [ssteady.steady_amplitudes(params, periods_settle=1, periods_measure=1,
                                      compiled=True, threads=k) for k in (1, 2, 3)]
    for other in runs[1:]:
        for name in ('payload', 'absorber', 'second_absorber'):
            assert np.array_equal(getattr(other, name), getattr(runs[0], name))


@needs_numba
def test_in_the_plane_it_is_the_planar_kernel():
    """A unit at heading 0 under a force along x: the planar Case III."""
    items = [model.case3_from_groups(mu, 1.39, 10.0, f1=0.002, n=n, d1=0.05, d2=0.04,
                                     length=20.0) for mu in (0.03, 0.1) for n in (0.9, 1.1)]
    planar = steady.steady_amplitudes(dynamics.stack_params(
        [dynamics.make_params(c.reduce(), f) for c, f in items]), periods_settle=4,
        periods_measure=2, compiled=True)
    spatial = ssteady.steady_amplitudes(smod.stack_params(
        [smod.make_params(c, f) for c, f in items]), periods_settle=4, periods_measure=2,
        compiled=True)
    assert spatial.absorber == pytest.approx(planar.absorber, rel=1e-10)
    # The payload's key interpolated instead of its angle: both crests within ~(2 pi/40)^4/384.
    assert spatial.payload == pytest.approx(planar.payload, rel=1e-5)
    assert np.all(spatial.second_absorber == 0.0)


def test_the_swing_key_is_the_swing_angle_and_its_rate():
    rng = np.random.default_rng(9)
    th, ps = rng.uniform(-1.5, 1.5, 50), rng.uniform(-3.0, 3.0, 50)
    w, v = rng.uniform(-1.0, 1.0, 50), rng.uniform(-1.0, 1.0, 50)
    key, rate = ssteady.swing_key(th, ps, w, v, np.sin, np.cos)
    assert ssteady.key_angle(key) == pytest.approx(ssteady.swing_angle(th, ps), abs=1e-12)
    dt = 1e-6
    later = ssteady.swing_key(th + dt * w, ps + dt * v, w, v, np.sin, np.cos)[0]
    sooner = ssteady.swing_key(th - dt * w, ps - dt * v, w, v, np.sin, np.cos)[0]
    assert rate == pytest.approx((later - sooner) / (2 * dt), abs=1e-7)
