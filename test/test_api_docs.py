"""
The package's Python API: the names it exports, its light import, the examples of docs/api.md.

``crane_absorber`` resolves its names on first use (PEP 562); every one of them must resolve
to the very object of its home module, ``dir()`` must list them, and a bare ``import
crane_absorber`` must pull in none of the heavy or optional packages. The examples of
``docs/api.md`` run as doctests from the source tree's root (where ``bags/sample`` is).
"""

import doctest
import importlib
import json
import os
import pathlib
import subprocess
import sys

import crane_absorber
from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.errors import CraneAbsorberError, ParameterError
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
API_DOC = ROOT / 'docs' / 'api.md'
HEAVY = ('rclpy', 'matplotlib', 'numba', 'dask', 'distributed', 'numpy', 'scipy')
"""What a bare ``import crane_absorber`` must not load."""

PROBE = """
import json, sys
import crane_absorber
names = sorted(crane_absorber.__all__)
print(json.dumps({'modules': sorted({m.split('.')[0] for m in sys.modules}),
                  'package': sorted(m for m in sys.modules if m.startswith('crane_absorber')),
                  'listed': [n for n in names if n not in dir(crane_absorber)]}))
"""


def _fresh_import():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                         env=env, check=True, timeout=60)
    return json.loads(out.stdout)


def test_import_crane_absorber_loads_nothing_heavy():
    found = _fresh_import()
    assert not set(HEAVY) & set(found['modules'])
    assert found['package'] == ['crane_absorber']
    assert found['listed'] == []


def test_every_exported_name_resolves_to_its_home_object():
    assert crane_absorber.__all__ == sorted(crane_absorber.HOMES)
    for name in crane_absorber.__all__:
        home = importlib.import_module('crane_absorber.' + crane_absorber.HOMES[name])
        assert getattr(crane_absorber, name) is getattr(home, name), name
    assert set(crane_absorber.__all__) <= set(dir(crane_absorber))


def test_an_unknown_name_is_an_attribute_error_and_submodules_still_import():
    with pytest.raises(AttributeError, match='no_such_entry'):
        crane_absorber.no_such_entry  # noqa: B018 (the attribute access is the test)
    from crane_absorber import cases
    assert cases.from_groups is crane_absorber.from_groups


def _case2():
    return model.case2_from_groups(mu=0.05, eta=1.2, d1=0.01, d2=0.1, lam=0.02)


def test_linearize_takes_a_crane_a_pair_and_the_reduced_model_alike():
    crane, force = _case2()
    want = linear.linearize(crane.reduce(), force.direction)
    for given in (crane, (crane, force), crane.reduce()):
        got = linear.linearize(given)
        for name in ('mass', 'damping', 'stiffness', 'force_input'):
            assert np.array_equal(getattr(got, name), getattr(want, name)), (given, name)
    assert linear.linearize_crane(crane, force).dof == 2


@pytest.mark.parametrize('given, words', [
    ((1.0, 2.0), 'not a tuple of 2 items'),
    (3.5, 'not a float'),
    ('below', 'not a str'),
    ([None], 'not a list'),
])
def test_linearize_refuses_what_is_no_crane_naming_its_type(given, words):
    with pytest.raises(ParameterError) as caught:
        linear.linearize(given)
    text = str(caught.value)
    assert text.startswith('crane = ') and words in text
    assert 'a Crane, a (Crane, SideForce) pair' in text and 'TwoBody' in text


def test_a_from_physical_triple_is_refused_with_the_cure():
    triple = tuning.from_physical('below', {'payload_mass': 950.0, 'cable_length': 20.0,
                                            'absorber_mass': 50.0})
    with pytest.raises(CraneAbsorberError, match='pass its first two'):
        linear.linearize(triple)
    with pytest.raises(CraneAbsorberError, match='pass its first two'):
        tuning.performance(triple)
    assert linear.linearize(triple[:2]).dof == 2


def test_linearize_refuses_a_force_that_is_neither_a_side_force_nor_a_direction():
    crane, _ = _case2()
    with pytest.raises(ParameterError, match="force = 'up' .*'horizontal' or 'follower'"):
        linear.linearize(crane, 'up')
    follower = linear.linearize(crane, 'follower')
    assert np.array_equal(follower.stiffness, linear.linearize(crane).stiffness)


def test_the_tunings_take_the_pair_and_use_its_force_as_the_design_force():
    crane, force = _case2()
    pair = (crane, force)
    assert tuning.performance(pair) == tuning.performance(crane, force=force)
    assert tuning.performance(pair).force == pytest.approx(force.amplitude)
    assert tuning.den_hartog_tuning(pair) == tuning.den_hartog_tuning(crane, force=force)
    assert tuning.evaluate(pair) == tuning.evaluate(crane, force=force)
    assert tuning.retune(pair, 'den_hartog', 25.0) == tuning.retune(crane, 'den_hartog', 25.0)
    assert (tuning.critical_damping(pair).crane
            == tuning.critical_damping(crane, force=force).crane)
    explicit = tuning.performance(pair, force=1.0)
    assert explicit.force == 1.0


def test_a_pair_without_force_leaves_the_default_design_force():
    crane, force = model.case2_from_groups(mu=0.05, eta=1.2, d1=0.01, d2=0.1)
    assert force.amplitude == 0.0
    assert tuning.performance((crane, force)) == tuning.performance(crane)
    with pytest.raises(ParameterError, match='not a float'):
        tuning.hinf_optimum(2.0)


def test_the_examples_of_docs_api_md_run(monkeypatch):
    monkeypatch.chdir(ROOT)
    failed, attempted = doctest.testfile(
        str(API_DOC), module_relative=False, verbose=False, report=True,
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert attempted > 20
    assert failed == 0, f'{failed} of the {attempted} examples of docs/api.md failed'
