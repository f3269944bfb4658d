"""The one case vocabulary and builder (crane_absorber.cases)."""

from crane_absorber import cases, model
from crane_absorber.errors import InputError, ParameterError
from crane_absorber.tuning.physical import from_physical
import pytest


@pytest.mark.parametrize('alias, kind', [
    ('none', 'none'), ('0', 'none'), ('baseline', 'none'), ('1', 'cable'), ('I', 'cable'),
    (2, 'below'), ('ii', 'below'), ('3', 'tri_pendulum'), (' III ', 'tri_pendulum'),
    ('tri_pendulum', 'tri_pendulum'), ('cable', 'cable'), ('below', 'below')])
def test_kind_of_accepts_kinds_and_the_papers_case_numbers(alias, kind):
    assert cases.kind_of(alias) == kind


@pytest.mark.parametrize('bad', ['4', 'tri-pendulum', '', None, True, 'x' * 10000])
def test_kind_of_refuses_with_the_allowed_names(bad):
    with pytest.raises(ParameterError) as info:
        cases.kind_of(bad, 'case')
    assert 'tri_pendulum' in str(info.value) and len(str(info.value)) < 300


def test_every_kind_has_one_entry_in_every_table():
    for table in (cases.PAPER_CASE, cases.TITLES, cases.ABSORBER_FIELDS, cases.GROUPS,
                  cases.PHYSICAL_REQUIRED, cases.PHYSICAL_ALLOWED):
        assert set(table) == set(cases.KINDS)
    assert set(cases.ALIASES.values()) == set(cases.KINDS)
    # model also has 'arms', the library's general rigid arms
    assert set(cases.KINDS) <= set(model.ABSORBER_KINDS)
    assert set(cases.RETUNED_FIELDS) <= set(cases.GEOMETRY_FIELDS) <= set(cases.WITH_ABSORBER)


def test_from_groups_is_the_papers_constructors():
    assert cases.from_groups('3', mu=0.05, gamma=1.4, eta=10.0, f1=0.002) == \
        model.case3_from_groups(0.05, 1.4, 10.0, f1=0.002)
    assert cases.from_groups('below', mu=0.05, eta=1.0, lam=0.04) == \
        model.case2_from_groups(0.05, 1.0, lam=0.04)
    # f1 instead of lam for Cases I and II: lam = f1 / mu
    assert cases.from_groups('cable', mu=0.5, eta=1.0, f1=0.002) == \
        model.case1_from_groups(0.5, 1.0, lam=0.004)
    assert cases.from_groups('none', d1=0.05, f1=0.002, length=10.0) == \
        model.baseline_from_groups(0.05, 0.002, cable_length=10.0)
    with pytest.raises(ParameterError, match='either f1 or lam'):
        cases.from_groups('2', mu=0.05, eta=1.0, lam=0.04, f1=0.002)
    build = cases.groups_builder('2')
    assert build.case == 'below' and build(mu=0.05, eta=1.0) == model.case2_from_groups(0.05, 1.0)


def test_from_fields_builds_each_kind_and_ignores_fields_of_other_kinds():
    crane, force = cases.from_fields('tri_pendulum', 5000.0, 20.0, 10.0, arm_mass=100.0,
                                     arm_length=3.0, side_arm_length=1.0, damping=50.0,
                                     mass=123.0, force_amplitude=80.0, force_frequency=0.7)
    assert crane.absorber == model.TriPendulum(100.0, 3.0, 1.0, 50.0)
    assert crane.payload == model.Payload(5000.0, 20.0, 10.0)
    assert (force.amplitude, force.frequency) == (80.0, 0.7)
    crane, _ = cases.from_fields('none', 5000.0, 20.0, arm_mass=100.0)
    assert isinstance(crane.absorber, model.NoAbsorber)
    with pytest.raises(ParameterError):
        cases.from_fields('below', 5000.0, -20.0, mass=100.0, length=2.0)


def test_from_fields_refuses_a_name_that_is_no_absorber_field():
    with pytest.raises(ParameterError, match="'absorber_mass'.*'below': mass, length"):
        cases.from_fields('below', 5000.0, 20.0, absorber_mass=50.0)


def test_from_physical_fills_the_free_geometry_by_the_corrected_rule():
    values = {'payload_mass': 5000.0, 'cable_length': 20.0, 'arm_mass': 100.0,
              'side_arm_length': 2.0}
    crane, force, notes = from_physical('3', values)
    assert crane.absorber.arm_length > crane.absorber.side_arm_length
    assert any('Den Hartog' in note for note in notes)
    assert force.amplitude == pytest.approx(cases.DESIGN_FORCE_FRACTION * 5300.0 * model.GRAVITY)
    with pytest.raises(InputError, match='--arm-mass'):
        from_physical('tri_pendulum', {'payload_mass': 5000.0, 'cable_length': 20.0})
    with pytest.raises(InputError, match='not both'):
        from_physical('none', {'payload_mass': 1.0, 'cable_length': 1.0, 'n': 1.0,
                               'force_frequency': 1.0})


def test_absorber_of_picks_its_own_fields():
    a = cases.absorber_of('tri_pendulum', arm_mass=10.0, arm_length=2.0,
                          side_arm_length=1.0, mass=99.0, length=3.0)
    assert a == model.TriPendulum(10.0, 2.0, 1.0)
    assert cases.absorber_of('none') == model.NoAbsorber()


def test_from_physical_refuses_an_explicit_zero_geometry():
    base = {'payload_mass': 5000.0, 'cable_length': 20.0, 'absorber_mass': 100.0}
    with pytest.raises(ParameterError, match='absorber.length'):
        from_physical('below', dict(base, absorber_length=0.0))
    base = {'payload_mass': 5000.0, 'cable_length': 20.0, 'arm_mass': 100.0,
            'side_arm_length': 1.0}
    with pytest.raises(ParameterError, match='arm_length'):
        from_physical('tri_pendulum', dict(base, arm_length=0.0))
