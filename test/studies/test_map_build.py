"""
Tests of the maps' build of many points at once (cases.batch_from_groups, the rules' batch).

Oracle: the per-point builder, ``dynamics.make_params(crane.reduce(), force)`` of each point
and of its baseline: the batch must give the same numbers bit for bit, accept no point the
builder rejects, and leave the error text of a rejected point to the builder.
"""

from crane_absorber import cases, dynamics
from crane_absorber.studies import maps
import numpy as np
import pytest


def _per_point(kind, inputs, size):
    """Return (params, baseline, accepted) of each point by the per-point builder."""
    build = cases.groups_builder(kind)
    sets, bases, accepted = [], [], []
    for i in range(size):
        point = {k: (float(v[i]) if isinstance(v, np.ndarray) else v) for k, v in inputs.items()}
        try:
            crane, force = build(**point)
        except maps.REJECTED:
            sets.append(None)
            bases.append(None)
            accepted.append(False)
            continue
        sets.append(dynamics.make_params(crane.reduce(), force))
        bases.append(dynamics.make_params(crane.baseline().reduce(), force))
        accepted.append(True)
    return sets, bases, np.array(accepted)


RNG = np.random.default_rng(7)
SIZE = 400


def _spread(low, high):
    return RNG.uniform(low, high, SIZE)


CASES = [
    ('tri_pendulum', {'mu': _spread(-0.02, 0.35), 'gamma': _spread(0.9, 2.5),
                      'eta': _spread(-1.0, 30.0), 'n': 1.0, 'd1': 0.05, 'd2': _spread(-0.01, 0.1),
                      'f1': 0.002}),
    ('tri_pendulum', {'mu': 0.05, 'gamma': _spread(1.0, 1.6), 'eta': 12, 'n': _spread(0.5, 1.5),
                      'd1': 0, 'd2': 0.04, 'f1': 0.002, 'length': 15, 'total_mass': 700,
                      'damping_mode': 'relative', 'direction': 'horizontal', 'lam': 3.0}),
    ('below', {'mu': _spread(-0.1, 1.1), 'eta': _spread(0.2, 3.0), 'n': _spread(0.7, 1.3),
               'd1': 0.02, 'd2': 0.1, 'lam': 0.05}),
    ('below', {'mu': _spread(0.01, 0.3), 'eta': _spread(0.2, 3.0), 'n': 1, 'd1': 0.02,
               'd2': _spread(-0.05, 0.2), 'f1': _spread(-0.001, 0.004), 'gamma': 2.0,
               'damping_mode': 'relative'}),
    ('cable', {'mu': _spread(-0.1, 1.1), 'eta': _spread(0.5, 4.0), 'n': 0.95, 'd1': 0.05,
               'd2': 0.04, 'f1': 0.002, 'length': 30.0, 'gravity': 9.8}),
    ('cable', {'mu': 0.5, 'eta': _spread(-0.5, 4.0), 'n': _spread(0.0, 1.3), 'lam': 0.01}),
    ('none', {'n': _spread(-0.1, 1.5), 'd1': _spread(0.0, 0.1), 'f1': 0.002, 'length': 12,
              'mu': 0.2, 'eta': 3.0, 'whatever': 'ignored'}),
]


@pytest.mark.parametrize('kind, inputs', CASES)
def test_batch_gives_the_per_point_numbers_and_rejects_what_the_builder_rejects(kind, inputs):
    params, base, ok = cases.batch_from_groups(kind, inputs, SIZE)
    sets, bases, accepted = _per_point(kind, inputs, SIZE)
    assert np.all(accepted[ok])                 # never accepts a point the builder rejects
    assert np.mean(ok == accepted) > 0.99       # and gives up on (almost) none it accepts
    assert np.any(ok)
    for i in np.flatnonzero(ok):
        for field, value in zip(dynamics.Params._fields, params):
            assert value[i] == getattr(sets[i], field), (kind, i, field)
        for field, value in zip(dynamics.Params._fields, base):
            assert value[i] == getattr(bases[i], field), (kind, i, field)


@pytest.mark.parametrize('inputs', [
    {'mu': np.full(3, 0.1), 'gamma': np.full(3, 1.3), 'eta': 10.0, 'foo': 1.0},  # TypeError
    {'mu': np.full(3, 0.1), 'gamma': np.full(3, 1.3)},                           # eta missing
    {'mu': np.full(3, 0.1), 'gamma': np.full(3, 1.3), 'eta': True},              # a bool
    {'mu': np.full(3, 0.1), 'gamma': np.full(3, 1.3), 'eta': np.float32(10.0)},
    {'mu': np.full(3, 0.1), 'gamma': np.full(3, 1.3), 'eta': 10.0, 'direction': 'sideways'},
])
def test_batch_leaves_inputs_it_does_not_take_to_the_builder(inputs):
    assert cases.batch_from_groups('tri_pendulum', inputs, 3) is None


def test_batch_leaves_f1_with_lam_to_the_builder():
    assert cases.batch_from_groups('below', {'mu': 0.1, 'eta': np.ones(2), 'f1': 0.01,
                                             'lam': 0.1}, 2) is None


@pytest.mark.parametrize('rule', ['paper', 'corrected'])
def test_gamma_rule_batch_gives_the_rule_value(rule):
    gamma = maps.gamma_rule(rule)
    mu, eta = _spread(-0.05, 0.4), _spread(-1.0, 15.0)
    values, ok = gamma.batch({'mu': mu, 'eta': eta}, SIZE)
    assert 0 < np.count_nonzero(ok) < SIZE
    for i in range(SIZE):
        try:
            expected = gamma({'mu': float(mu[i]), 'eta': float(eta[i])})
        except maps.REJECTED:
            assert not ok[i]
            continue
        assert ok[i] and values[i] == expected
    held = maps.with_fixed({'mu': 0.05, 'gamma': gamma})['gamma']
    values, ok = held.batch({'eta': eta}, SIZE)
    assert 0 < np.count_nonzero(ok) < SIZE
    for i in range(SIZE):
        try:
            expected = held({'eta': float(eta[i])})
        except maps.REJECTED:
            assert not ok[i]
            continue
        assert ok[i] and values[i] == expected


def _one_by_one(kind):
    """Return the builder of ``kind`` without its batch (the general path)."""
    build = cases.groups_builder(kind)

    def single(**groups):
        return build(**groups)
    single.case = kind
    return single


@pytest.mark.parametrize('kind, x, y, fixed', [
    ('tri_pendulum', ('eta', np.linspace(2.0, 12.0, 9)), ('mu', np.linspace(0.0, 0.34, 7)),
     {'gamma': maps.gamma_rule('paper'), 'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002}),
    ('below', ('eta', np.linspace(0.5, 2.0, 5)), ('mu', np.linspace(-0.05, 0.3, 6)),
     {'n': 1.0, 'd2': 0.1, 'lam': 0.05}),
    ('cable', ('mu', np.linspace(0.1, 1.0, 4)), ('d2', np.linspace(-0.01, 0.2, 4)),
     {'eta': 2.0, 'n': 0.95, 'd1': 0.05, 'f1': 0.002}),
])
def test_map_with_the_batch_is_the_map_built_point_by_point(kind, x, y, fixed):
    grid = maps.map_grid(kind, x, y, fixed)
    assert maps._batch(grid, 0, grid.size) is not None
    a = maps.steady_map(kind, x, y, fixed, periods_settle=3, periods_measure=1, chunk=7)
    b = maps.steady_map(_one_by_one(kind), x, y, fixed, periods_settle=3, periods_measure=1,
                        chunk=7)
    for name in ('valid', 'settled', 'frequency') + maps.MapPart.FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert list(a.reasons.items()) == list(b.reasons.items()) and a.reasons
    assert (a.step, a.t_end) == (b.step, b.t_end)


@pytest.mark.parametrize('options, x, y, rule', [
    ({'case': '3', 'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002},
     ('eta', np.linspace(3.0, 12.0, 6)), ('mu', np.linspace(0.01, 0.3, 5)), 'paper'),
    ({'case': '2', 'mu': 0.05, 'n': 1.0, 'd2': 0.1, 'f1': 0.002, 'eta': 1.0},
     ('length', np.linspace(5.0, 30.0, 4)), ('d1', np.linspace(-0.01, 0.05, 4)), None),
])
def test_the_map_command_builder_batch_is_its_per_point_builder(options, x, y, rule):
    from crane_absorber.tools import _common, map as map_tool

    spec = _common.build_case(options)
    _, builder, fixed = map_tool._inputs(spec, x, y, rule)
    grid = maps.map_grid(builder, x, y, fixed)
    assert maps._batch(grid, 0, grid.size) is not None      # the batch takes these inputs

    def single(**changes):
        return builder(**changes)
    a = maps.steady_map(builder, x, y, fixed, periods_settle=3, periods_measure=1, chunk=5)
    b = maps.steady_map(single, x, y, fixed, periods_settle=3, periods_measure=1, chunk=5)
    for name in ('valid', 'settled', 'frequency') + maps.MapPart.FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert list(a.reasons.items()) == list(b.reasons.items())
    assert (a.step, a.t_end) == (b.step, b.t_end)
