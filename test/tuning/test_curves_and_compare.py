"""Tests of crane_absorber.tuning.curves and .compare: the libraries of the tune command."""

import math

from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.tools import tune
from crane_absorber.tuning import compare
from crane_absorber.tuning import curves

import numpy as np
import pytest


def test_gamma_curves_hold_the_rules_and_their_limits():
    found = curves.gamma_curves([0.05], [4.0, 10.0], rules=('paper', 'corrected'))
    assert found.gamma['paper'][0, 1] == tuning.gamma_roots('paper', 0.05, 10.0)[0]
    assert found.gamma_upper['corrected'][0, 1] == tuning.gamma_roots('corrected', 0.05,
                                                                      10.0)[1]
    assert math.isnan(found.gamma['paper'][0, 0])          # eta 4 < eta_lim 4.96
    assert found.eta_limit['corrected'][0] == tuning.corrected_eta_limit(0.05)
    cols = found.columns()
    assert len(cols['mu']) == 2 and 'absorber_peak_corrected_rad' in cols
    assert set(found.gamma) == {'paper', 'corrected'}
    with pytest.raises(model.ParameterError):
        curves.gamma_curves([0.05], [10.0], rules=('fastest',))
    # The tool keeps exporting the library for its callers.
    assert tune.gamma_curves is curves.gamma_curves and tune.CURVE_RULES == curves.CURVE_RULES


def test_curve_point_starts_the_optima_at_the_corrected_geometry():
    results, upper = curves.curve_point(0.05, 4.0, ('paper', 'numerical'), 0.05, 0.04, 0.002,
                                        tuning.DEFAULT_BAND, 'absolute')
    assert set(results) == {'numerical'} and upper == {}
    assert results['numerical'].groups['d2'] == pytest.approx(0.04, rel=1e-9)


def test_compare_tunings_in_table_order():
    crane, _ = model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1)
    omega = crane.groups()['omega']
    band = (0.5 * omega, 1.5 * omega)
    rows = compare.compare_tunings(crane, True, band, omega, 20.0, 'd2')
    assert [name for name, _ in rows] == ['given', 'paper', 'corrected', 'numerical',
                                          'optimal', 'critical']
    assert all(isinstance(r, tuning.Tuning) for _, r in rows)
    assert rows[2][1] == tuning.den_hartog_tuning(crane, 'corrected', band=band, force=20.0)
    n, responses = compare.frequency_responses(rows + [('broken', 'no solution')], crane,
                                               band, 20.0, points=11)
    assert n == pytest.approx(np.linspace(0.5, 1.5, 11))
    assert set(responses) == {'baseline'} | {name for name, _ in rows}
    assert responses['baseline'][1] is None
    peak = max(responses['optimal'][0])
    assert peak <= rows[4][1].performance.payload_peak * (1 + 1e-9)
    # No solution is a row with the reason.
    short = tuning.corrected_den_hartog(0.05, 10.0).crane.with_payload(cable_length=8.0)
    rows = compare.compare_tunings(short, False, band, omega, 20.0, 'd2')
    reasons = dict(rows)
    assert isinstance(reasons['corrected'], str) and 'critical' not in reasons
