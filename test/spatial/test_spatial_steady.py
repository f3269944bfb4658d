"""
The spatial steady engine against the planar one, the rotation symmetry and the linear limit.

In the plane it must give the planar engine's amplitudes; an isotropic crane must not care
about the heading of the force; at tiny forcing the swing amplitude is the semi-major axis of
the linear response's elliptic orbit, sqrt((|z|^2 + |z . z|) / 2) for a complex 2-vector z.
"""

import math

from crane_absorber import dynamics, errors, model
from crane_absorber.errors import ParameterError
from crane_absorber.spatial import linear as slin
from crane_absorber.spatial import model as smod
from crane_absorber.spatial import steady as ssteady
from crane_absorber.studies import steady
import numpy as np
import pytest
from spatial_oracles import si_cranes

G = model.GRAVITY


def forced(crane, n, fraction=0.02):
    """Return a horizontal force of ``fraction`` of the weight at n times the frequency."""
    tb = crane.reduce()
    omega = n * math.sqrt(G / tb.payload_distance)
    return model.SideForce(fraction * tb.hub_mass * G, omega, 0.3, 'horizontal')


def test_in_the_plane_the_spatial_engine_gives_the_planar_amplitudes():
    cranes = si_cranes(400.0)
    for names in (('baseline', 'case3', 'arms'), ('case1', 'case2')):
        items = [(cranes[n], forced(cranes[n], n_)) for n in names for n_ in (0.9, 1.05)]
        planar = steady.steady_amplitudes(dynamics.stack_params(
            [dynamics.make_params(c.reduce(), f) for c, f in items]), periods_settle=10)
        spatial = ssteady.steady_amplitudes(smod.stack_params(
            [smod.make_params(c, f) for c, f in items]), periods_settle=10)
        # (the planar engine interpolates the angle, the spatial one the swing key)
        assert spatial.payload == pytest.approx(planar.payload, rel=2e-4)
        assert spatial.absorber == pytest.approx(planar.absorber, rel=2e-4, abs=1e-12)
        assert np.all(spatial.second_absorber == 0.0)
        assert np.max(planar.payload) > 0.05           # nonlinear swings, not the linear limit


def test_an_isotropic_crane_does_not_care_about_the_heading_of_the_force():
    """Damped enough that the start (chart-dependent at second order) has rung down."""
    crane = si_cranes(30000.0)['case2']
    force = forced(crane, 0.9, fraction=0.05)
    headings = (0.0, 0.8, 2.0, -1.2)
    batch = smod.stack_params([smod.make_params(crane, force, force_heading=a)
                               for a in headings])
    out = ssteady.steady_amplitudes(batch, periods_settle=30)
    assert out.payload == pytest.approx(np.full(4, out.payload[0]), rel=3e-6)
    assert out.absorber == pytest.approx(np.full(4, out.absorber[0]), rel=3e-6)
    assert out.payload[0] > 0.3                          # a large, nonlinear swing


def largest_magnitude(z):
    """Largest |Im(z e^{i phi})| over phi of a complex 2-vector: the orbit's semi-major axis."""
    return math.sqrt(0.5 * (np.sum(np.abs(z) ** 2) + abs(np.sum(z * z))))


@pytest.mark.parametrize('second_unit', (False, True))
def test_tiny_forcing_gives_the_semi_major_axis_of_the_linear_orbit(second_unit):
    crane = si_cranes(400.0)['case3']
    omega = math.sqrt(G / crane.payload.cable_length)        # the orbit is an ellipse here
    lin = slin.linearize(smod.make_params(crane, heading=0.7, second_unit=second_unit))
    amplitude = 1e-3 / np.max(np.abs(lin.frf(omega, 0.3)))
    force = model.SideForce(amplitude, omega, 0.0, 'horizontal')
    p = smod.make_params(crane, force, heading=0.7, second_unit=second_unit,
                         force_heading=0.3)
    z = lin.frf(omega, 0.3)[0] * amplitude
    out = ssteady.steady_amplitudes(p, periods_settle=3)
    assert float(out.payload) == pytest.approx(largest_magnitude(z[list(lin.payload_rows)]),
                                               rel=1e-3)
    assert float(out.absorber) == pytest.approx(abs(z[2]), rel=1e-3)
    if second_unit:
        assert float(out.second_absorber) == pytest.approx(abs(z[3]), rel=1e-3)
    else:
        # One unit: the orbit is an ellipse, not a line (two units are isotropic: a line).
        assert largest_magnitude(z[:2]) < 0.99 * np.linalg.norm(z[:2])


def test_steady_inputs_are_checked():
    crane = si_cranes(400.0)['case2']
    unforced = smod.make_params(crane)
    with pytest.raises(ParameterError, match='force_frequency'):
        ssteady.steady_amplitudes(unforced)
    hoisting = smod.make_params(crane, forced(crane, 1.0), length_rate=0.1)
    with pytest.raises(ParameterError, match='length_rate'):
        ssteady.steady_amplitudes(hoisting)
    with pytest.raises(ParameterError, match='x0'):
        ssteady.steady_amplitudes(smod.make_params(crane, forced(crane, 1.0)), x0=np.zeros(4))


def mixed_batch():
    """Batches of planar units (12 cranes) and spherical absorbers (6), winds and frequencies."""
    cranes = si_cranes(400.0)
    winds = ((0.85, 0.0), (1.02, 0.9), (1.3, 2.2))

    def batch(variants, fraction):
        return smod.stack_params([
            smod.make_params(cranes[name], forced(cranes[name], n, fraction), heading=heading,
                             second_unit=second, force_heading=wind)
            for name, heading, second in variants for n, wind in winds])

    return (batch((('case3', 0.0, False), ('case3', 0.6, True), ('arms', 0.0, False),
                   ('baseline', 0.0, False)), 0.05),
            batch((('case1', 0.0, False), ('case2', 0.0, False)), 0.01))


@pytest.mark.slow
@pytest.mark.parametrize('threads', (1, 2))
def test_the_compiled_steady_engine_gives_the_numpy_peaks(threads):
    """Planar units (one and two, a heading) and spherical absorbers (Case I: on2)."""
    pytest.importorskip('numba')
    for batch in mixed_batch():
        want = ssteady.steady_amplitudes(batch, periods_settle=4, periods_measure=2,
                                         compiled=False)
        got = ssteady.steady_amplitudes(batch, periods_settle=4, periods_measure=2,
                                        compiled=True, threads=threads)
        for name in ('payload', 'absorber', 'second_absorber'):
            assert getattr(got, name) == pytest.approx(getattr(want, name), rel=1e-12,
                                                       abs=0.0), name
        assert np.array_equal(got.period, want.period)
        assert (got.step, got.t_end) == (want.step, want.t_end)
        assert np.max(want.payload) > 0.01                     # swinging, not at rest


def test_the_compiled_steady_engine_reports_a_divergence_as_the_numpy_one():
    pytest.importorskip('numba')
    planar, _ = mixed_batch()
    wild = planar._replace(force_amplitude=np.where(np.arange(12) == 7, 1e9,
                                                    planar.force_amplitude))
    reports = []
    for compiled in (False, True):
        with pytest.raises(errors.DivergenceError) as caught:
            ssteady.steady_amplitudes(wild, x0=np.zeros((12, 8)), periods_settle=0,
                                      periods_measure=2, compiled=compiled)
        reports.append((caught.value.t, np.array(caught.value.state), str(caught.value)))
    (t, state, text), (t_, state_, text_) = reports
    assert (t, text) == (t_, text_)
    assert np.array_equal(state, state_, equal_nan=True)
    assert 'crane (7,)' in text
