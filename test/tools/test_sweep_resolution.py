"""
Tests of what the study figures and texts resolve and flag.

The sweep command's default grid resolves the zone between the two resonance peaks and the
hysteresis band (>= 15 frequencies each, read from its CSV and JSON, the peaks found here
from the linear model itself); the refined sweep is the plain continuation over the refined
grid (every point continued from its neighbour, up and down); linear curves are drawn on
>= 1000 frequencies; the linear and nonlinear panels of a map share one colour scale and
label their contours; linear results beyond the small-angle model are flagged in descent's
and tune --curves' text and JSON.
"""

import csv
import io
import json
import math

from crane_absorber import dynamics, linear, model, plotting
from crane_absorber.studies import continuation
from crane_absorber.tools import descent as descent_tool
from crane_absorber.tools import map as map_tool
from crane_absorber.tools import sweep as sweep_tool
from crane_absorber.tools import tune as tune_tool
import numpy as np
import pytest

ZONE = continuation.DEFAULT_ZONE_POINTS


def _run(module, **kwargs):
    out, err = io.StringIO(), io.StringIO()
    code = module.command(out=out, err=err, **kwargs)
    return code, out.getvalue(), err.getvalue()


def _rows(path):
    with open(path, newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


@pytest.fixture
def figures(monkeypatch):
    """Keep every figure the package saves (drawn, then closed as usual) for inspection."""
    kept = []
    original = plotting.save

    def keep(figure, path, **kwargs):
        figure.canvas.draw()
        kept.append((figure, path))
        return original(figure, path, **kwargs)

    monkeypatch.setattr(plotting, 'save', keep)
    return kept


def _linear_peaks(doc):
    """Return n of the two largest peaks of the sweep crane's payload FRF, from linear.py."""
    g = doc['groups']
    crane, _ = model.case3_from_groups(g['mu'], g['gamma'], g['eta'], d1=g['d1'], d2=g['d2'],
                                       f1=g['f1'], damping_mode='absolute')
    n = np.linspace(0.5, 1.5, 20001)
    amp = np.abs(linear.linearize_crane(crane).payload_frf(n * g['omega']))
    inner = np.flatnonzero((amp[1:-1] > amp[:-2]) & (amp[1:-1] >= amp[2:])) + 1
    two = sorted(inner[np.argsort(-amp[inner])][:2])
    return n[two[0]], n[two[1]]


@pytest.mark.slow
def test_the_default_sweep_resolves_the_two_peak_zone(tmp_path, figures):
    code, out, err = _run(sweep_tool, out_dir=tmp_path, json_output=True)
    assert code == 0, err
    doc = json.loads(out)
    low, high = _linear_peaks(doc)
    assert 0.0 < high - low < 0.2                        # two peaks close to n = 1
    n = np.array([float(r['n']) for r in _rows(tmp_path / 'sweep.csv')])
    inside = np.sum((n >= low - 1e-4) & (n <= high + 1e-4))
    assert inside >= ZONE
    # Without the refinement the same even grid holds only a few there (the issue's ~3).
    even = np.linspace(0.5, 1.5, 51)
    assert np.sum((even >= low) & (even <= high)) < 5
    zone, = [z for z in doc['curves'][0]['zones'] if z['kind'] == 'peaks']
    assert zone['n_low'] == pytest.approx(low, abs=1e-3)
    assert zone['n_high'] == pytest.approx(high, abs=1e-3)
    assert zone['points'] >= ZONE
    # The figure: every linear curve on >= 1000 frequencies, the sweep on its own grid.
    (figure, _), = figures
    sizes = sorted(len(line.get_xdata()) for ax in figure.axes for line in ax.get_lines())
    assert sizes[-1] >= 1000 and n.size in sizes


@pytest.mark.slow
def test_the_default_sweep_resolves_the_hysteresis_band(tmp_path):
    code, out, err = _run(sweep_tool, out_dir=tmp_path, json_output=True, plot=False,
                          case='none', d1=0.05, f1=0.06)
    assert code == 0, err
    doc = json.loads(out)
    rows = _rows(tmp_path / 'sweep.csv')
    n = np.array([float(r['n']) for r in rows])
    flagged = np.array([int(r['hysteresis']) for r in rows])
    assert flagged.sum() >= ZONE
    jumps = {j['direction']: j for j in doc['curves'][0]['jumps']}
    assert set(jumps) == {'up', 'down'}
    # Between the down sweep's jump (low end) and the up sweep's jump (high end).
    low, high = jumps['down']['n_from'], jumps['up']['n_from']
    assert high > low and np.sum((n >= low) & (n <= high)) >= ZONE
    assert doc['passes'] >= 2 and doc['frequencies'] == n.size
    assert doc['curves'][0]['linear_beyond_small_angle_model']       # its FRF peaks near 69


def test_a_refined_sweep_is_the_plain_continuation_over_its_grid():
    crane, force = model.case3_from_groups(0.05, 1.3934, 10.0, d1=0.05, d2=0.04, f1=0.002)
    params = dynamics.make_params(crane.reduce(), force)
    omega = crane.groups()['omega']
    options = {'periods_settle': 4, 'periods_measure': 1, 'steps_per_period': 24,
               'max_extra': 0, 'backend': 'scalar'}
    refined = continuation.refined_continuation(params, np.linspace(0.8, 1.2, 9), [omega],
                                                zone_points=8, **options)
    assert refined.frequency.shape[1] > 9
    plain = continuation.continuation(params, refined.frequency, **options)
    for name in ('up_payload', 'down_payload', 'up_absorber', 'down_absorber', 'band'):
        np.testing.assert_array_equal(getattr(refined, name), getattr(plain, name))
    assert refined.zones == plain.zones
    # The fine linear FRF: >= 1000 frequencies over the sweep's span, the linear model's.
    fine = refined.fine_frequency[0]
    assert fine.size >= 1000 and fine[0] == refined.frequency[0, 0] \
        and fine[-1] == refined.frequency[0, -1]
    frf = np.abs(linear.linearize_crane(crane).payload_frf(fine)) * force.amplitude
    np.testing.assert_allclose(refined.fine_payload[0], frf, rtol=1e-6)


def test_map_panels_share_one_scale_and_label_their_contours(tmp_path, figures):
    code, out, err = _run(map_tool, out_dir=tmp_path, method='both', json_output=True,
                          x=('eta', '6', '14', '5'), y=('n', '0.9', '1.1', '5'),
                          settle=6, measure=1, steps_per_period=24)
    assert code == 0, err
    (figure, _), = figures
    panels = {ax.get_title(): ax for ax in figure.axes if ax.get_title()}
    for body in ('payload', 'absorber'):
        scales = [(mesh.norm.vmin, mesh.norm.vmax) for title in
                  (f'{body}, linear', f'{body}, nonlinear') for mesh in
                  panels[title].collections if mesh.__class__.__name__ == 'QuadMesh']
        assert len(scales) == 2 and scales[0] == scales[1]
        labels = [t.get_text() for t in panels[f'{body}, linear'].texts]
        assert labels and all(float(v) > 0.0 for v in labels)      # contour values drawn


@pytest.mark.slow
def test_descent_flags_a_linear_state_beyond_the_small_angle_model(tmp_path):
    common = {'out_dir': tmp_path, 'plot': False, 'to_length': 200.0, 'speed': 2.0}
    code, out, err = _run(descent_tool, json_output=True, **common)
    assert code == 0, err
    state = json.loads(out)['linear_steady_state']
    assert state['cable_length'] == 200.0
    beyond = [k for k, v in state['payload_rad'].items() if v > math.radians(30.0)]
    assert beyond and state['beyond_small_angle_model'] == beyond
    code, out, err = _run(descent_tool, force=True, **common)
    assert code == 0, err
    line, = [t for t in out.splitlines() if t.startswith('linear steady state')]
    assert line.count(linear.BEYOND_SMALL_ANGLE) == len(beyond)


@pytest.mark.slow
def test_tune_curves_flag_absorber_peaks_beyond_the_small_angle_model(tmp_path, figures):
    common = {'out_dir': tmp_path, 'curves': True, 'mus': [0.01, 0.1], 'eta_range': (6.0, 30.0),
              'points': 5, 'optimal': False}
    code, out, err = _run(tune_tool, json_output=True, **common)
    assert code == 0, err
    doc = json.loads(out)
    flags = doc['absorber_peak_beyond_small_angle_model']
    for rule, peaks in doc['absorber_peak'].items():
        expected = [[p is not None and p > math.radians(30.0) for p in row] for row in peaks]
        assert flags[rule] == expected
    assert any(any(row) for row in flags['corrected'])
    (figure, _), = figures
    right = figure.axes[2]
    assert plotting.BEYOND_LABEL in right.get_title()
    assert right.get_ylim()[1] <= 3.0 * plotting.SMALL_ANGLE_DEG + 1e-9
    code, out, err = _run(tune_tool, force=True, **common)
    assert code == 0, err
    assert 'mu = 0.01: linear absorber peak' in out and linear.BEYOND_SMALL_ANGLE in out
