"""
The wind-heading study against the planar model: along a unit's plane, across it, and isotropy.

The reference is planar: with the two horizontal axes decoupled at rest, the payload's response
to a force at heading alpha off a unit's plane has the amplitude
sqrt(cos^2 alpha |H_along|^2 + sin^2 alpha |H_across|^2), where H_along is the planar crane's
payload receptance and H_across that of a bare pendulum carrying the hub mass.
"""

import math

from crane_absorber import linear, model
from crane_absorber.errors import ParameterError
from crane_absorber.spatial import model as smod
from crane_absorber.studies import directional
import numpy as np
import pytest

G = model.GRAVITY
LENGTH = 20.0
OMEGA = math.sqrt(G / LENGTH)
BAND = (0.6 * OMEGA, 1.4 * OMEGA)
HEADINGS = np.radians([0.0, 20.0, 45.0, 70.0, 90.0, 135.0, 200.0])


def design_crane():
    crane, _ = model.case3_from_groups(0.05, 1.3934, 10.0, d1=0.05, d2=0.08, length=LENGTH,
                                       damping_mode='relative')
    return crane


def planar_peak_along_heading(crane, alpha, omega, length):
    """Peak of the payload amplitude for a unit at heading 0 and a force at ``alpha``."""
    along = np.abs(linear.linearize_crane(crane, length=length).payload_frf(omega))
    tb = crane.reduce()
    bare = model.Crane(model.Payload(tb.hub_mass, tb.cable_length, tb.suspension_damping))
    across = np.abs(linear.linearize_crane(bare, length=length).payload_frf(omega))
    return np.max(np.sqrt((math.cos(alpha) * along) ** 2 + (math.sin(alpha) * across) ** 2))


def test_one_unit_is_the_planar_absorber_along_its_plane_and_a_bare_pendulum_across():
    crane = design_crane()
    configurations, baseline = directional.design_configurations(crane)
    lengths = [14.0, LENGTH, 27.0]
    result = directional.directional_reduction(configurations, baseline, HEADINGS, BAND,
                                               lengths=lengths)
    for i, length in enumerate(lengths):
        bare = np.max(np.abs(linear.linearize_crane(crane.baseline(), length=length)
                             .payload_frf(result.omega)))
        assert result.baseline_peak[i] == pytest.approx(bare, rel=1e-9)
        for j, alpha in enumerate(HEADINGS):
            want = planar_peak_along_heading(crane, alpha, result.omega, length) / bare
            assert result.reduction['one unit'][i, j] == pytest.approx(want, rel=1e-7)
    # The unit helps along its plane and not across it, most at the design length.
    one = result.reduction['one unit']
    assert one[1, 0] < 0.75 and one[1, 4] > 0.99
    assert one[1, 0] < one[0, 0] and one[1, 0] < one[2, 0]


def test_the_study_turns_with_the_unit():
    crane = design_crane()
    turned = 0.6
    plain, baseline = directional.design_configurations(crane)
    rotated, _ = directional.design_configurations(crane, heading=turned)
    a = directional.directional_reduction(plain, baseline, HEADINGS, BAND)
    b = directional.directional_reduction(rotated, baseline, HEADINGS + turned, BAND)
    for name in plain:
        assert b.reduction[name] == pytest.approx(a.reduction[name], rel=1e-9)


def test_two_orthogonal_units_and_the_spherical_absorber_do_not_depend_on_the_wind():
    configurations, baseline = directional.design_configurations(design_crane())
    result = directional.directional_reduction(configurations, baseline, HEADINGS, BAND,
                                               lengths=[15.0, LENGTH])
    for name in ('two units', 'spherical'):
        value = result.reduction[name]
        assert np.all(np.ptp(value, axis=1) < 1e-9 * value[:, 0])
    # Two units of half the mass: at the design length better than one unit across its plane,
    # worse than one unit along it.
    assert (result.reduction['one unit'][1, 0] < result.reduction['two units'][1, 0]
            < result.reduction['one unit'][1, 4])
    assert result.worst('two units')[1] < result.worst('one unit')[1]


def test_hanging_absorber_is_den_hartog_tuned():
    """Undamped payload swing: Den Hartog's tuning gives two nearly equal FRF peaks."""
    crane = design_crane().with_payload(damping=0.0)
    tuned = directional.hanging_absorber_den_hartog(crane, crane.absorber.mass)
    assert tuned.absorber.mass == crane.absorber.mass
    omega = np.linspace(*BAND, 20001)
    h = np.abs(linear.linearize_crane(tuned).payload_frf(omega))
    inner = h[1:-1]
    peaks = inner[(inner > h[:-2]) & (inner > h[2:])]
    assert len(peaks) == 2
    assert peaks[0] == pytest.approx(peaks[1], rel=0.05)


def test_bad_inputs_are_named():
    crane = design_crane()
    configurations, baseline = directional.design_configurations(crane)
    with pytest.raises(ParameterError, match='crane'):
        directional.design_configurations(crane.baseline())
    with pytest.raises(ParameterError, match='band'):
        directional.directional_reduction(configurations, baseline, HEADINGS, (1.0, 0.5))
    with pytest.raises(ParameterError, match='headings'):
        directional.directional_reduction(configurations, baseline, [0.0, math.nan], BAND)
    with pytest.raises(ParameterError, match='lengths'):
        directional.directional_reduction(configurations, baseline, HEADINGS, BAND,
                                          lengths=[10.0, -1.0])
    with pytest.raises(ParameterError, match='configurations'):
        directional.directional_reduction({}, baseline, HEADINGS, BAND)
    assert isinstance(baseline, smod.SpatialParams)
