"""
Tests of crane_absorber.steady.maps: linear and nonlinear steady-amplitude maps over two groups.

Oracles: the FRF of crane_absorber.linear for every case; the nonlinear map in the
small-forcing limit; per-point adaptive DOP853 (integrate_reference) for the nonlinear map.
"""

import math

from crane_absorber import cases, dynamics, integrate, linear, model, tuning
from crane_absorber.studies import maps, steady
import numpy as np
import pytest


@pytest.mark.parametrize('case, x, y, fixed', [
    ('tri_pendulum', ('eta', [6.0, 12.0, 25.0]), ('mu', [0.02, 0.1]),
     {'gamma': 1.35, 'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002}),
    ('below', ('eta', [0.5, 1.0, 2.0]), ('n', [0.8, 1.0, 1.2]),
     {'mu': 0.05, 'd1': 0.02, 'd2': 0.1, 'lam': 0.04}),
    ('cable', ('mu', [0.3, 0.75]), ('d2', [0.01, 0.2]),
     {'eta': 2.0, 'n': 0.95, 'd1': 0.05, 'f1': 0.002}),
    ('none', ('n', [0.5, 0.9, 1.3]), ('d1', [0.02, 0.1]), {'f1': 0.002}),
])
def test_linear_map_is_the_linear_frf(case, x, y, fixed):
    result = maps.steady_map(case, x, y, fixed, method='linear')
    assert result.case == case
    assert result.payload is None and result.linear_payload.shape == (len(y[1]), len(x[1]))
    build = cases.groups_builder(case)
    for i, yv in enumerate(y[1]):
        for j, xv in enumerate(x[1]):
            crane, force = build(**dict(fixed, **{x[0]: xv, y[0]: yv}))
            lm = linear.linearize_crane(crane, force)
            w = force.frequency
            assert result.linear_payload[i, j] == pytest.approx(
                abs(lm.payload_frf(w)[0]) * force.amplitude, rel=1e-6)
            assert result.linear_absorber[i, j] == pytest.approx(
                abs(lm.absorber_frf(w)[0]) * force.amplitude, rel=1e-6, abs=1e-15)
            base = linear.linearize_crane(crane.baseline(), force)
            assert result.baseline[i, j] == pytest.approx(
                abs(base.payload_frf(w)[0]) * force.amplitude, rel=1e-6)
            assert result.frequency[i, j] == pytest.approx(w)
    assert np.all(result.valid) and np.all(result.settled)


def test_small_forcing_nonlinear_map_meets_the_linear_map():
    result = maps.steady_map('3', ('eta', [8.0, 15.0, 25.0]), ('n', [0.8, 1.0, 1.2]),
                             {'mu': 0.05, 'gamma': 1.3, 'd1': 0.05, 'd2': 0.1, 'f1': 1e-6},
                             periods_settle=20)
    np.testing.assert_allclose(result.payload, result.linear_payload, rtol=2e-3)
    np.testing.assert_allclose(result.absorber, result.linear_absorber, rtol=2e-3)


def test_design_force_nonlinear_map_departs_from_the_linear_one():
    """At f1 = 0.002 the absorber swings tens of degrees: its amplitude is visibly nonlinear."""
    result = maps.steady_map('3', ('eta', [10.0, 20.0]), ('mu', [0.05]),
                             {'gamma': maps.gamma_rule('corrected'), 'n': 1.0, 'd1': 0.05,
                              'd2': 0.04, 'f1': 0.002}, periods_settle=20)
    ratio = result.absorber / result.linear_absorber
    assert np.all(np.abs(ratio - 1.0) > 0.05)


def test_nonlinear_map_matches_per_point_reference():
    fixed = {'mu': 0.05, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002, 'n': 1.0}
    x, y = ('eta', [10.0, 20.0]), ('gamma', [1.25, 1.4])
    result = maps.steady_map('3', x, y, fixed, method='nonlinear', periods_settle=10,
                             periods_measure=2)
    params = steady.grid_params(cases.groups_builder('tri_pendulum'), x, y, fixed).params
    x0 = steady.linear_steady_state(params)
    period = 2.0 * math.pi / float(params.force_frequency[0, 0])
    t_end = 12.0 * period
    t = np.linspace(t_end - 2.0 * period, t_end, 4001)
    for i, j in ((0, 1), (1, 0)):
        p = dynamics.Params(*(float(np.broadcast_to(v, (2, 2))[i, j]) for v in params))
        ref = integrate.integrate_reference(p, x0[i, j], np.concatenate([[0.0], t]),
                                            rtol=1e-9, atol=1e-12)[1:]
        assert result.payload[i, j] == pytest.approx(np.max(np.abs(ref[:, 0])), rel=5e-3)
        assert result.absorber[i, j] == pytest.approx(np.max(np.abs(ref[:, 1])), rel=5e-3)
    assert result.t_end == pytest.approx(t_end)


def test_gamma_rule_points_without_a_root_are_rejected_not_guessed():
    result = maps.steady_map('3', ('eta', [3.0, 4.0, 10.0]), ('mu', [0.05, 0.1]),
                             {'gamma': maps.gamma_rule('paper'), 'n': 1.0, 'd1': 0.05,
                              'd2': 0.04, 'f1': 0.002}, method='linear')
    for i, mu in enumerate((0.05, 0.1)):
        for j, eta in enumerate((3.0, 4.0, 10.0)):
            has_root = eta >= tuning.eta_limit(mu)
            assert result.valid[i, j] == has_root
            assert math.isfinite(result.linear_payload[i, j]) == has_root
    assert sum(result.reasons.values()) == int(np.sum(~result.valid))


def test_with_fixed_passes_held_groups_to_a_rule():
    """Hold mu, vary eta: the rule must see both (gamma = corrected root at each eta)."""
    fixed = maps.with_fixed({'mu': 0.05, 'gamma': maps.gamma_rule('corrected'), 'n': 1.0,
                             'd1': 0.05, 'f1': 0.002})
    etas, d2s = [10.0, 15.0], [0.02, 0.04]
    result = maps.steady_map('3', ('eta', etas), ('d2', d2s), fixed, method='linear')
    for i, d2 in enumerate(d2s):
        for j, eta in enumerate(etas):
            gamma = tuning.gamma_roots('corrected', 0.05, eta)[0]
            crane, force = model.case3_from_groups(0.05, gamma, eta, f1=0.002, n=1.0, d1=0.05,
                                                   d2=d2)
            lm = linear.linearize_crane(crane, force)
            assert result.linear_payload[i, j] == pytest.approx(
                abs(lm.payload_frf(force.frequency)[0]) * force.amplitude, rel=1e-6)
    assert result.fixed['gamma'] == 'corrected Den Hartog rule'


def test_f1_and_lam_give_the_same_force_in_cases_1_and_2():
    for case in ('cable', 'below'):
        build = cases.groups_builder(case)
        a_crane, a_force = build(mu=0.2, eta=1.5, f1=0.004, n=0.9, d1=0.05, d2=0.05)
        b_crane, b_force = build(mu=0.2, eta=1.5, lam=0.02, n=0.9, d1=0.05, d2=0.05)
        assert a_crane == b_crane
        assert a_force.amplitude == pytest.approx(b_force.amplitude)
        assert a_force.amplitude == pytest.approx(0.004 * 1000.0 * model.GRAVITY)
        with pytest.raises(model.ParameterError):
            build(mu=0.2, eta=1.5, f1=0.004, lam=0.02)


def test_a_diverging_point_is_isolated(monkeypatch):
    """A divergence in a chunk costs only the diverging point (found by bisection)."""
    real = steady.steady_amplitudes

    def flaky(params, **kw):
        if np.any(np.asarray(params.c2) == 123.0):
            raise integrate.DivergenceError(1.0, (0.0, 0.0, 99.0, 0.0), 'test')
        return real(params, **kw)

    monkeypatch.setattr(steady, 'steady_amplitudes', flaky)
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    sets = [dynamics.make_params(crane.reduce(), force) for _ in range(5)]
    sets[3] = sets[3]._replace(c2=123.0)
    params = dynamics.stack_params(sets)
    payload, absorber, settled, _, _ = maps.nonlinear_amplitudes(params, periods_settle=2,
                                                                 periods_measure=1)
    np.testing.assert_array_equal(settled, [True, True, True, False, True])
    assert np.isnan(payload[3]) and np.all(np.isfinite(np.delete(payload, 3)))
    np.testing.assert_allclose(np.delete(payload, 3), payload[0])


def test_chunking_does_not_change_the_result():
    params = steady.grid_params(cases.groups_builder('below'), ('eta', [0.8, 1.0, 1.3]),
                                ('n', [0.9, 1.1]), {'mu': 0.05, 'd2': 0.1, 'lam': 0.04,
                                                    'd1': 0.02}).params
    calls = []
    whole = maps.nonlinear_amplitudes(params, periods_settle=5, periods_measure=1)
    parts = maps.nonlinear_amplitudes(params, periods_settle=5, periods_measure=1, chunk=2,
                                      progress=lambda d, t: calls.append((d, t)))
    for got, want in zip(parts, whole):
        np.testing.assert_array_equal(got, want)     # bit for bit, the step and t_end too
    assert calls == [(2, 6), (4, 6), (6, 6)]


def test_result_helpers():
    result = maps.steady_map('2', ('eta', [0.5, 1.0, 2.0]), ('mu', [0.02, 0.1]),
                             {'n': 1.0, 'd1': 0.02, 'd2': 0.1, 'f1': 0.002}, method='linear')
    cols = result.columns()
    assert len(cols['eta']) == 6 and cols['eta'][:3].tolist() == [0.5, 1.0, 2.0]
    assert cols['mu'].tolist() == [0.02] * 3 + [0.1] * 3
    assert 'nonlinear_payload_rad' not in cols
    bx, by, amp = result.best()
    assert amp == pytest.approx(np.nanmin(result.linear_payload)) and bx == 1.0
    np.testing.assert_allclose(result.reduction(), result.baseline / result.linear_payload)
    with pytest.raises(ValueError):
        result.reduction(nonlinear=True)


def test_bad_grids_are_rejected():
    with pytest.raises(model.ParameterError):
        maps.steady_map('3', ('eta', [10.0]), ('eta', [12.0]))
    with pytest.raises(model.ParameterError):
        maps.steady_map('3', ('eta', []), ('mu', [0.05]))
    with pytest.raises(model.ParameterError):
        maps.steady_map('3', ('gamma', [0.5, 0.9]), ('mu', [0.05]),
                        {'eta': 10.0, 'n': 1.0, 'f1': 0.002})
    with pytest.raises(model.ParameterError):
        maps.steady_map('4', ('eta', [10.0]), ('mu', [0.05]))
    with pytest.raises(model.ParameterError):
        maps.steady_map('tri_pendulum', ('eta', [np.nan]), ('mu', [0.05]))
    with pytest.raises(model.ParameterError):
        maps.steady_map('3', ('eta', [10.0]), ('mu', [0.05]), method='exact')


def test_a_paper_case_number_names_its_kind():
    """The paper's case numbers are input aliases: the result carries the kind."""
    fixed = {'gamma': 1.35, 'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002}
    by_number = maps.steady_map('3', ('eta', [8.0, 12.0]), ('mu', [0.05]), fixed,
                                method='linear')
    by_kind = maps.steady_map('tri_pendulum', ('eta', [8.0, 12.0]), ('mu', [0.05]), fixed,
                              method='linear')
    assert by_number.case == by_kind.case == 'tri_pendulum'
    np.testing.assert_array_equal(by_number.linear_payload, by_kind.linear_payload)


# --------------------------------------------------------------------------------------------
# Maps whose chunks build their own points, streamed


def whole_grid_map(builder, x, y, fixed, periods_settle, periods_measure):
    """Return the map as it was computed before the chunks built their points (all at once)."""
    grid = steady.grid_params(cases.groups_builder(builder), x, y, fixed, baseline=True,
                              skip_invalid=True)
    lp, la = maps.linear_amplitudes(grid.params)
    payload, absorber, ok, step, t_end = maps.nonlinear_amplitudes(
        grid.params, periods_settle, periods_measure, chunk=grid.valid.size)

    def masked(values):
        return np.where(grid.valid, values, np.nan)

    return {'linear_payload': masked(lp), 'linear_absorber': masked(la),
            'payload': masked(payload), 'absorber': masked(absorber),
            'baseline': masked(maps.linear_amplitudes(grid.baseline)[0]),
            'frequency': masked(grid.params.force_frequency), 'valid': grid.valid,
            'settled': grid.valid & ok, 'step': step, 't_end': t_end, 'reasons': grid.reasons}


RULE_MAP = ('tri_pendulum', ('eta', [3.0, 4.0, 8.0, 12.0]), ('mu', [0.05, 0.1, 0.2]),
            maps.with_fixed({'gamma': maps.gamma_rule('paper'), 'n': 1.1, 'd1': 0.05,
                             'd2': 0.04, 'f1': 0.002}))
ZERO_MAP = ('below', ('d1', [0.0, 0.02, 0.05]), ('n', [0.9, 1.0, 1.1, 1.25]),
            {'mu': 0.05, 'eta': 1.0, 'd2': 0.1, 'lam': 0.04})


@pytest.mark.parametrize('inputs', [RULE_MAP, ZERO_MAP], ids=['rejected points', 'zero d1'])
def test_chunks_that_build_their_own_points_give_the_whole_grid_map(inputs):
    """Bit for bit the map of the whole grid built at once, whatever the chunk size."""
    builder, x, y, fixed = inputs
    want = whole_grid_map(builder, x, y, fixed, 4, 1)
    if builder == 'tri_pendulum':
        assert 0 < np.count_nonzero(~want['valid']) < want['valid'].size
    for chunk in (1, 4, 5, 1000):
        got = maps.steady_map(builder, x, y, fixed, periods_settle=4, periods_measure=1,
                              chunk=chunk)
        for name, value in want.items():
            if name == 'reasons':
                assert got.reasons == value
            elif name in ('step', 't_end'):
                assert getattr(got, name) == value, name
            else:
                np.testing.assert_array_equal(getattr(got, name), value, err_msg=name)


def test_a_map_without_any_valid_point_is_refused_for_every_method():
    for method in maps.METHODS:
        with pytest.raises(model.ParameterError, match='every point was rejected'):
            maps.steady_map('3', ('gamma', [0.5, 0.9]), ('mu', [0.05]),
                            {'eta': 10.0, 'n': 1.0, 'f1': 0.002}, method=method, chunk=1)


def test_the_parts_come_in_order_and_the_stats_are_those_of_the_whole_map():
    builder, x, y, fixed = RULE_MAP
    whole = maps.steady_map(builder, x, y, fixed, periods_settle=4, periods_measure=1)
    starts, stats = [], maps.MapStats(x, y)
    preview = maps.MapPreview(x, y, cells=2)

    def on_part(part):
        starts.append(part.start)
        stats(part)
        preview(part)

    info = maps.stream_map(builder, x, y, fixed, on_part=on_part, periods_settle=4,
                           periods_measure=1, chunk=5)
    assert starts == list(range(0, 12, 5))
    assert (info.points, info.valid_points) == (12, int(np.sum(whole.valid)))
    assert stats.invalid == int(np.sum(~whole.valid)) and stats.diverged == 0
    for name in maps.MapPart.FIELDS:
        values = getattr(whole, name)
        assert stats.ranges[name] == [np.nanmin(values), np.nanmax(values)]
    assert stats.best == {False: whole.best(False), True: whole.best(True)}
    with np.errstate(invalid='ignore'):
        ratio = whole.payload / whole.linear_payload
    assert stats.ratio == [np.nanmin(ratio), np.nanmax(ratio)]
    shown = preview.result(info, stats.best)         # every 2nd column and row
    assert (preview.kx, preview.ky) == (2, 2) and not preview.whole
    np.testing.assert_array_equal(shown.x, [3.0, 8.0])
    np.testing.assert_array_equal(shown.payload, whole.payload[::2, ::2])
    assert shown.best(True) == whole.best(True)


def test_the_streamed_csv_is_the_csv_of_the_whole_map(tmp_path):
    from crane_absorber.tools import _common, map as map_tool

    builder, x, y, fixed = RULE_MAP
    whole = maps.steady_map(builder, x, y, fixed, periods_settle=4, periods_measure=1)
    _common.write_csv(tmp_path / 'whole.csv', whole.columns())
    spec = _common.build_case({'case': '3', 'n': 1.1, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002})
    x_axis, y_axis = ('eta', np.array(x[1])), ('mu', np.array(y[1]))
    map_tool.stream(spec, x_axis, y_axis, tmp_path / 'map.csv', gamma_rule='paper',
                    settle=4, measure=1, chunk=5, preview=False)
    assert (tmp_path / 'map.csv').read_bytes() == (tmp_path / 'whole.csv').read_bytes()
    assert not (tmp_path / 'map.csv.part').exists()


def _held_by_the_study(rows, sink=None):
    """Return the tracemalloc peak, bytes, of a nonlinear map of 20 x ``rows``, chunk 200."""
    import tracemalloc

    x, y = ('eta', np.linspace(0.7, 1.4, 20)), ('n', np.linspace(0.9, 1.1, rows))
    fixed = {'mu': 0.05, 'd2': 0.1, 'lam': 0.04, 'd1': 0.02}
    run = {'periods_settle': 1, 'periods_measure': 1, 'chunk': 200, 'steps_per_period': 10}
    maps.stream_map('below', x, ('n', [1.0]), fixed, on_part=lambda part: None, **run)
    tracemalloc.start()
    try:
        if sink is None:
            maps.stream_map('below', x, y, fixed, on_part=lambda part: None, **run)
        else:
            maps.steady_map('below', x, y, fixed, **run)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.slow
def test_the_memory_a_streamed_map_holds_does_not_grow_with_its_points():
    """
    Eight times the points, the same chunk: less growth than one float for each new point.

    Were the map (or any one of its float fields) held, the peak would grow by at least 8
    bytes a point. The control, the same map filled into its arrays (:func:`maps.steady_map`,
    eight fields), shows that the measure sees them.
    """
    added = 20 * (320 - 40)
    small, large = _held_by_the_study(40), _held_by_the_study(320)
    assert large - small < 8 * added, (small, large)
    arrays_small, arrays_large = _held_by_the_study(40, 'arrays'), _held_by_the_study(
        320, 'arrays')
    assert arrays_large - arrays_small > 5 * 8 * added, (arrays_small, arrays_large)
