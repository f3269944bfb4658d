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


def test_the_study_through_the_spatial_map_is_the_direct_computation():
    """The map's batch path and its point-by-point path, and both against the receptances."""
    from crane_absorber.studies import spatial_maps

    configurations, baseline = directional.design_configurations(design_crane())
    omega = np.linspace(*BAND, 41)
    result = directional.directional_reduction(configurations, baseline, HEADINGS, BAND,
                                               lengths=[15.0, LENGTH], points=41)
    for i, length in enumerate((15.0, LENGTH)):
        base = directional.payload_peaks(baseline._replace(length=length), [0.0], omega)[0]
        assert result.baseline_peak[i] == pytest.approx(base, rel=1e-9)
        for name, params in configurations.items():
            direct = directional.payload_peaks(params._replace(length=length), HEADINGS, omega)
            np.testing.assert_allclose(result.peaks[name][i], direct, rtol=1e-9, atol=0.0)
    # The builder's batch gives the points one by one would, bit for bit.
    builder = directional.UnitForcePoints(configurations['two units'])
    grid = spatial_maps.spatial_grid(builder, ('wind_heading_deg', np.degrees(HEADINGS)),
                                     ('force_frequency', omega[:5]), baseline=False)
    one_by_one = spatial_maps.spatial_grid(lambda force_frequency: builder(force_frequency),
                                           (grid.x_name, grid.x), (grid.y_name, grid.y),
                                           baseline=False)
    batch = spatial_maps.build_spatial_points(grid, 3, grid.size - 2)
    single = spatial_maps.build_spatial_points(one_by_one, 3, grid.size - 2)
    assert np.array_equal(batch[0], single[0]) and batch[1] == single[1] == {}
    for field, a, b in zip(batch[2]._fields, batch[2], single[2]):
        assert np.array_equal(a, b), field
    a, b = (spatial_maps.linear_spatial_amplitudes(p) for p in (batch[2], single[2]))
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_a_builder_of_spatial_cranes_has_no_baseline_nor_unit_inputs():
    from crane_absorber.errors import CraneAbsorberError
    from crane_absorber.studies import spatial_maps

    configurations, _ = directional.design_configurations(design_crane())
    builder = directional.UnitForcePoints(configurations['one unit'])
    with pytest.raises(CraneAbsorberError, match='baseline = True is not allowed'):
        spatial_maps.spatial_map(builder, ('wind_heading_deg', [0.0]),
                                 ('force_frequency', [0.7]), method='linear')
    with pytest.raises(CraneAbsorberError, match='second_unit = 1.0 is not allowed'):
        spatial_maps.spatial_map(builder, ('wind_heading_deg', [0.0]),
                                 ('force_frequency', [0.7]), {'second_unit': 1.0},
                                 method='linear', baseline=False)


@pytest.mark.cluster
@pytest.mark.slow
def test_the_study_is_the_same_on_two_local_workers():
    pytest.importorskip('distributed')
    from crane_absorber import execution

    configurations, baseline = directional.design_configurations(design_crane())
    serial = directional.directional_reduction(configurations, baseline, HEADINGS, BAND,
                                               lengths=[15.0, LENGTH], points=41)
    runner = execution.DaskExecutor.local(2)
    try:
        spread = directional.directional_reduction(configurations, baseline, HEADINGS, BAND,
                                                   lengths=[15.0, LENGTH], points=41,
                                                   executor=runner)
    finally:
        runner.close()
    assert np.array_equal(spread.baseline_peak, serial.baseline_peak)
    for name in configurations:
        assert np.array_equal(spread.peaks[name], serial.peaks[name]), name
