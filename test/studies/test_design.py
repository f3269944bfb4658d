"""
Tests of crane_absorber.studies.design: design-chart data and the damping-convention comparison.

Oracles: the damping ratio read from the linear model's complex eigenvalues; the corrected
Den Hartog roots of :mod:`crane_absorber.tuning` for the side-arm sizing; the retune rule
itself where no size limit binds; the payload FRF sampled densely (independent of the exact
polynomial peak finder behind the reported reductions); and an optimum that must not lose to
any point of a sweep over the same variables.
"""

import json

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.studies import broadband
from crane_absorber.studies import design
import numpy as np
import pytest

LENGTHS = np.array([12.0, 20.0, 30.0, 45.0])


def _sampled_peak(crane, band, points=40001):
    w = np.linspace(band[0], band[1], points)
    return float(np.max(np.abs(linear.linearize_crane(crane).payload_frf(w))))


def test_payload_damping_is_a_damping_ratio_of_the_payload_alone():
    for length in (8.0, 35.0):
        c1 = design.payload_damping(4000.0, length, 0.03)
        crane = model.Crane(model.Payload(4000.0, length, c1))
        lam = linear.linearize_crane(crane).damped_modes()[0]
        assert -lam.real / abs(lam) == pytest.approx(0.03, rel=1e-6)


def test_side_arm_is_the_largest_that_fits_the_size_at_the_shortest_length():
    payload, arm, size, shortest = 5000.0, 300.0, 2.5, 12.0
    h2 = design.side_arm_for_size(payload, arm, size, shortest)
    mu = arm / (payload + 3.0 * arm)
    gamma = tuning.gamma_roots('corrected', mu, shortest / h2)[0]
    assert gamma * h2 == pytest.approx(size, rel=1e-9)
    bigger = tuning.gamma_roots('corrected', mu, shortest / (1.01 * h2))
    assert not bigger or bigger[0] * 1.01 * h2 > size
    # At longer cables the same absorber needs a shorter arm: it fits everywhere above.
    for length in (20.0, 60.0):
        assert tuning.gamma_roots('corrected', mu, length / h2)[0] * h2 < size


def test_tuned_within_size_never_exceeds_the_size():
    # h2 = 2 m on a 20 m cable: the corrected rule wants h1 = 2.79 m.
    crane = design.absorber_crane('tri_pendulum', 5000.0, 20.0, 900.0, 3.0,
                                  side_arm_length=2.0)
    free, limited = design.tuned_within_size(crane, 3.0)
    assert not limited
    assert free == tuning.retune(crane, 'den_hartog')
    assert free.absorber.arm_length == pytest.approx(2.79, abs=0.01)
    tight, limited = design.tuned_within_size(crane, 2.5)
    assert limited
    assert tight.absorber.arm_length == pytest.approx(2.5)
    eps = tuning.coupling(tight)[2]
    unit = broadband.reference_frequency(tight) * tight.reduce().inertia
    assert tight.absorber.damping == pytest.approx(tuning.den_hartog_d2(eps) * unit)


@pytest.fixture(scope='module')
def point():
    return design.design_point(5000.0, LENGTHS, 900.0, 3.0)


def test_retuned_curve_is_the_retune_rule_at_every_length(point):
    assert not point.retuned.size_limited.any()
    assert np.all(point.retuned.geometry <= 3.0 * (1 + 1e-12))
    assert point.retuned.geometry[0] == pytest.approx(3.0, rel=1e-9)   # sized at the shortest
    for length, h1 in zip(LENGTHS, point.retuned.geometry):
        crane = design.absorber_crane('tri_pendulum', 5000.0, length, 900.0, 3.0,
                                      side_arm_length=point.side_arm_length)
        assert tuning.retune(crane, 'den_hartog').absorber.arm_length == pytest.approx(h1)


def test_reductions_agree_with_the_sampled_frf(point):
    for curve in (point.retuned, point.frozen):
        h2 = point.side_arm_length
        for i, length in enumerate(LENGTHS):
            crane = design.absorber_crane('tri_pendulum', 5000.0, length, 900.0, 3.0,
                                          side_arm_length=h2)
            crane = crane.with_absorber(arm_length=curve.geometry[i],
                                        damping=curve.damping[i])
            band = design.design_band(crane)
            sampled = _sampled_peak(crane.baseline(), band) / _sampled_peak(crane, band)
            assert curve.peak_reduction[i] == pytest.approx(sampled, rel=1e-4)
            assert curve.baseline_peak[i] / curve.payload_peak[i] == pytest.approx(
                curve.peak_reduction[i])
            assert curve.baseline_rms[i] / curve.payload_rms[i] == pytest.approx(
                curve.rms_reduction[i])


def test_frozen_absorber_matches_retuned_at_its_design_length_and_detunes_away(point):
    frozen, retuned = point.frozen, point.retuned
    i = int(np.flatnonzero(LENGTHS == frozen.design_length)[0])
    assert frozen.peak_reduction[i] == pytest.approx(retuned.peak_reduction[i], rel=1e-9)
    assert np.all(frozen.geometry == frozen.geometry[0])
    far = int(np.argmax(np.abs(np.log(LENGTHS / frozen.design_length))))
    assert frozen.peak_reduction[far] < retuned.peak_reduction[far]
    assert frozen.worst() == pytest.approx(frozen.peak_reduction.min())


def test_design_chart_grid_and_json():
    chart = design.design_chart(5000.0, LENGTHS[:3], [450.0, 900.0], [2.0, 3.0])
    worst = chart.worst('retuned')
    assert worst.shape == (2, 2)
    # More mass or more size never hurts the retuned absorber.
    assert worst[1, 0] > worst[0, 0] and worst[0, 1] > worst[0, 0]
    assert chart.points[1][1].retuned.worst('rms') == pytest.approx(
        chart.worst('retuned', 'rms')[1, 1])
    json.dumps(chart.to_dict())


def test_below_absorber_is_limited_by_its_length():
    point = design.design_point(5000.0, [10.0, 30.0], 500.0, 15.0, kind='below')
    # Corrected Den Hartog wants L2 = l / (1 - mu): 11 m fits, 33 m does not.
    assert point.retuned.size_limited.tolist() == [False, True]
    mu = 500.0 / 5500.0
    assert point.retuned.geometry[0] == pytest.approx(10.0 / (1.0 - mu))
    assert point.retuned.geometry[1] == pytest.approx(15.0)


def test_design_inputs_are_checked():
    with pytest.raises(model.ParameterError, match='lengths'):
        design.design_point(5000.0, [20.0, 10.0], 900.0, 3.0)
    with pytest.raises(model.ParameterError, match='kind'):
        design.design_point(5000.0, LENGTHS, 900.0, 3.0, kind='cable')
    with pytest.raises(model.ParameterError, match='side_arm_length'):
        design.absorber_crane('tri_pendulum', 5000.0, 20.0, 900.0, 2.0, side_arm_length=2.5)
    with pytest.raises(model.ParameterError, match='damping_mode'):
        design.design_point(5000.0, LENGTHS, 900.0, 3.0, damping_mode='skyhook')


@pytest.mark.parametrize('crane', [
    tuning.corrected_den_hartog(0.05, 10.0).crane,
    model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1)[0]], ids=['case3', 'case2'])
def test_damping_conventions(crane):
    d2 = np.geomspace(0.01, 1.0, 15)
    result = design.damping_conventions(crane, d2_values=d2)
    assert set(result.results) == set(model.DAMPING_MODES)
    for mode, r in result.results.items():
        assert r.optimal.crane.absorber.damping_mode == mode
        # The H-infinity optimum is free in geometry and damping: no sweep point beats it.
        assert r.optimal.performance.payload_peak <= r.payload_peak.min() * (1 + 1e-9)
        assert r.optimal.performance.baseline_peak == pytest.approx(result.baseline_peak)
        assert r.payload_peak.shape == d2.shape == r.stroke_peak.shape
        assert r.rms_optimal.payload_rms < result.baseline_rms
    rel, ab = result.results['relative'], result.results['absolute']
    # Den Hartog's damping is exact for the absolute convention: there it sits at the sweep's
    # minimum within the sweep's resolution; the conventions really differ.
    assert ab.den_hartog.performance.payload_peak <= ab.payload_peak.min() * 1.05
    assert rel.critical_d2 != pytest.approx(ab.critical_d2, rel=1e-3)
    if crane.kind == 'below':
        # Case II: eps = mu, the absorber swings about as much as the payload, and the
        # conventions give tunings that differ by far more than a few per cent.
        assert abs(rel.den_hartog.performance.payload_peak
                   / ab.den_hartog.performance.payload_peak - 1.0) > 0.1
