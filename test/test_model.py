"""Oracles for the physical model: validation, the paper's groups, the two-body reduction."""

import math

from crane_absorber import cases, model
from crane_absorber.model import (Arm, ArmAbsorber, CableAbsorber, Crane, HangingAbsorber,
                                  NoAbsorber, ParameterError, Payload, SideForce, TriPendulum)
import pytest

G = model.GRAVITY
PAYLOAD = Payload(1000.0, 20.0)
NAN, INF = float('nan'), float('inf')


# --------------------------------------------------------------------------------------------
# Validation: typed errors that name the parameter, the value and the allowed range

BAD = [
    # (label, constructor, parameter name, fragments the message must contain)
    ('negative payload mass', lambda: Payload(-5.0, 20.0), 'payload.mass', ['-5.0', '> 0']),
    ('zero payload mass', lambda: Payload(0.0, 20.0), 'payload.mass', ['> 0']),
    ('NaN cable length', lambda: Payload(1000.0, NAN), 'payload.cable_length',
     ['nan', 'finite']),
    ('infinite cable length', lambda: Payload(1000.0, INF), 'payload.cable_length',
     ['inf', 'finite']),
    ('text mass', lambda: Payload('heavy', 20.0), 'payload.mass', ['heavy', 'finite number > 0']),
    ('negative suspension damping', lambda: Payload(1000.0, 20.0, -1.0), 'payload.damping',
     ['-1.0', '>= 0']),
    ('zero absorber mass', lambda: CableAbsorber(0.0, 5.0), 'absorber.mass', ['> 0']),
    ('negative absorber length', lambda: HangingAbsorber(50.0, -2.0), 'absorber.length',
     ['-2.0', '> 0']),
    ('negative absorber damping', lambda: HangingAbsorber(50.0, 2.0, -3.0), 'absorber.damping',
     ['>= 0']),
    ('unknown damping mode', lambda: HangingAbsorber(50.0, 2.0, 1.0, 'viscous'),
     'absorber.damping_mode', ['viscous', "'relative'", "'absolute'"]),
    ('tri-pendulum gamma = 1', lambda: TriPendulum(10.0, 1.0, 1.0), 'absorber.arm_length',
     ['gamma', '> side_arm_length']),
    ('tri-pendulum gamma < 1', lambda: TriPendulum(10.0, 0.8, 1.0), 'absorber.arm_length',
     ['0.8', 'gamma']),
    ('negative arm distance', lambda: Arm(1.0, -1.0), 'arm.distance', ['>= 0']),
    ('NaN arm angle', lambda: Arm(1.0, 1.0, NAN), 'arm.angle', ['finite']),
    ('no arms', lambda: ArmAbsorber(()), 'absorber.arms', ['at least one']),
    ('not an arm', lambda: ArmAbsorber(((1.0, 1.0, 0.0),)), 'absorber.arms', ['Arm(']),
    ('balanced rotor', lambda: ArmAbsorber(tuple(Arm(2.0, 0.5, k * 2.0 * math.pi / 3.0)
                                                 for k in range(3))),
     'absorber.arms', ['first moment']),
    ('unknown absorber', lambda: Crane(PAYLOAD, 'cable'), 'absorber',
     ['cable', 'tri_pendulum', 'arms', 'one of']),
    ('not a payload', lambda: Crane(1000.0), 'payload', ['Payload']),
    ('zero gravity', lambda: Crane(PAYLOAD, gravity=0.0), 'gravity', ['> 0']),
    ('unknown kind', lambda: cases.absorber_of('hook_block', mass=1.0),
     'absorber.kind', ['hook_block', "'none'", "'below'"]),
    ('unknown force direction', lambda: SideForce(100.0, 1.0, 0.0, 'vertical'),
     'force.direction', ['vertical', "'horizontal'", "'follower'"]),
    ('negative force amplitude', lambda: SideForce(-100.0), 'force.amplitude', ['>= 0']),
    ('NaN force frequency', lambda: SideForce(100.0, NAN), 'force.frequency', ['finite']),
    ('Case I mu = 0', lambda: model.case1_from_groups(0.0, 1.0), 'mu', ['(0.0, 1.0)']),
    ('Case I mu = 1', lambda: model.case1_from_groups(1.0, 1.0), 'mu', ['(0.0, 1.0)']),
    ('Case II mu > 1', lambda: model.case2_from_groups(1.5, 1.0), 'mu', ['1.5', '(0.0, 1.0)']),
    ('Case II mu < 0', lambda: model.case2_from_groups(-0.1, 1.0), 'mu', ['-0.1']),
    ('Case III mu = 1/3', lambda: model.case3_from_groups(1.0 / 3.0, 1.4, 10.0), 'mu',
     ['(0.0, 0.333']),
    ('Case III mu > 1/3', lambda: model.case3_from_groups(0.4, 1.4, 10.0), 'mu',
     ['0.4', '(0.0, 0.333']),
    ('Case III gamma = 1', lambda: model.case3_from_groups(0.05, 1.0, 10.0), 'gamma',
     ['(1.0, inf)']),
    ('Case III gamma < 1', lambda: model.case3_from_groups(0.05, 0.7, 10.0), 'gamma',
     ['0.7', '(1.0, inf)']),
    ('Case III eta = 0', lambda: model.case3_from_groups(0.05, 1.4, 0.0), 'eta', ['> 0']),
    ('Case I NaN eta', lambda: model.case1_from_groups(0.5, NAN), 'eta', ['finite']),
    ('negative d2', lambda: model.case2_from_groups(0.05, 1.0, d2=-0.1), 'd2', ['>= 0']),
    ('negative f1', lambda: model.case3_from_groups(0.05, 1.4, 10.0, f1=-0.1), 'f1', ['>= 0']),
    ('baseline negative d1', lambda: model.baseline_from_groups(d1=-1.0), 'd1', ['>= 0']),
    ('baseline zero length', lambda: model.baseline_from_groups(cable_length=0.0),
     'cable_length', ['> 0']),
    ('Case III bad damping mode', lambda: model.case3_from_groups(
        0.05, 1.4, 10.0, damping_mode='both'), 'absorber.damping_mode', ['both']),
    ('Case I bad direction', lambda: model.case1_from_groups(0.5, 1.0, direction='up'),
     'force.direction', ['up']),
    ('invalid change', lambda: Crane(PAYLOAD, TriPendulum(10.0, 2.0, 1.0)).with_absorber(
        arm_length=0.5), 'absorber.arm_length', ['0.5']),
]


@pytest.mark.parametrize('build, name, fragments', [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_invalid_parameters_raise_named_errors(build, name, fragments):
    with pytest.raises(ParameterError) as info:
        build()
    err = info.value
    assert isinstance(err, ValueError)
    assert err.name == name
    message = str(err)
    assert message.startswith(name + ' = ')
    for fragment in fragments:
        assert fragment in message


def test_no_absorber_validates_its_fields_too():
    """The baseline must not silently accept what every other absorber rejects."""
    with pytest.raises(ParameterError):
        NoAbsorber(damping_mode='viscous')
    with pytest.raises(ParameterError):
        NoAbsorber(damping=-1.0)


def test_valid_edges_are_accepted():
    Payload(1e-3, 1e-3, 0.0)
    Arm(1.0, 0.0)
    model.case1_from_groups(1e-6, 1e-3)
    model.case3_from_groups(0.333, 1.0 + 1e-9, 1e-3)
    SideForce(0.0, 0.0, -7.0, 'follower')


# --------------------------------------------------------------------------------------------
# The paper's groups: constructors in SI and the inverse view


def test_case1_from_groups_builds_the_paper_system():
    mu, eta, lam, n, d1, d2, length, mass = 0.75, 2.5, 0.01, 1.1, 0.05, 0.2, 30.0, 2000.0
    crane, force = model.case1_from_groups(mu, eta, lam, n, d1, d2, length, mass)
    omega = math.sqrt(G / length)
    l2 = length / (1.0 + eta)
    assert crane.kind == 'cable'
    assert crane.payload.mass == pytest.approx(mu * mass)                 # M2, the payload
    assert crane.absorber.mass == pytest.approx((1.0 - mu) * mass)        # M1, on the cable
    assert crane.absorber.payload_drop == pytest.approx(l2)
    assert crane.payload.cable_length == pytest.approx(eta * l2)
    assert crane.payload.damping == pytest.approx(d1 * omega * mass * (eta * l2) ** 2)
    assert crane.absorber.damping == pytest.approx(d2 * omega * mu * mass * l2 ** 2)
    assert force.amplitude == pytest.approx(lam * omega ** 2 * mu * mass * length)
    assert force.frequency == pytest.approx(n * omega)
    assert crane.absorber.damping_mode == 'absolute' and force.direction == 'follower'


def test_case2_from_groups_builds_the_paper_system():
    mu, eta, lam, n, d1, d2, length, mass = 0.05, 1.2, 0.02, 0.9, 0.01, 0.1, 25.0, 1500.0
    crane, force = model.case2_from_groups(mu, eta, lam, n, d1, d2, length, mass)
    omega = math.sqrt(G / length)
    assert crane.kind == 'below'
    assert crane.payload.mass == pytest.approx((1.0 - mu) * mass)
    assert crane.absorber.mass == pytest.approx(mu * mass)
    assert crane.payload.cable_length == pytest.approx(length)
    assert crane.absorber.length == pytest.approx(length / eta)
    assert crane.payload.damping == pytest.approx(d1 * omega * mass * length ** 2)
    assert crane.absorber.damping == pytest.approx(d2 * omega * mu * mass * (length / eta) ** 2)
    # Normalised by the *absorber* mass, as in the paper.
    assert force.amplitude == pytest.approx(lam * omega ** 2 * mu * mass * length)
    assert force.frequency == pytest.approx(n * omega)


def test_case3_from_groups_builds_the_paper_system():
    mu, gamma, eta, f1, n, d1, d2, length, mass = 0.05, 1.39, 10.0, 0.002, 1.0, 0.05, 0.08, \
        20.0, 1200.0
    crane, force = model.case3_from_groups(mu, gamma, eta, f1, n, d1, d2, length, mass)
    omega1 = math.sqrt(G / length)
    h2 = length / eta
    h1 = gamma * h2
    arm = mu * mass
    assert crane.kind == 'tri_pendulum'
    assert crane.payload.mass == pytest.approx(mass - 3.0 * arm)
    assert crane.absorber.arm_mass == pytest.approx(arm)
    assert crane.absorber.arm_length == pytest.approx(h1)
    assert crane.absorber.side_arm_length == pytest.approx(h2)
    assert crane.payload.damping == pytest.approx(d1 * omega1 * mass * length ** 2)
    # d2 = c2 / J (Eq 21), not c2 / ((m + 3M) l1^2) (Eq 20): erratum 6.
    assert crane.absorber.damping == pytest.approx(d2 * omega1 * arm * (h1 ** 2 + 2 * h2 ** 2))
    # f1 = F1 / ((m + 3M) l1) in units of Omega1^2: the force per suspended weight.
    assert force.amplitude / (mass * G) == pytest.approx(f1)
    assert force.frequency == pytest.approx(n * omega1)


def test_baseline_from_groups_builds_the_payload_alone():
    crane, force = model.baseline_from_groups(d1=0.05, f1=0.002, n=1.2, cable_length=15.0,
                                              mass=800.0)
    omega = math.sqrt(G / 15.0)
    assert crane.kind == 'none'
    assert crane.payload.damping == pytest.approx(0.05 * omega * 800.0 * 15.0 ** 2)
    assert force.amplitude == pytest.approx(0.002 * 800.0 * G)
    assert force.frequency == pytest.approx(1.2 * omega)


GROUPS = [
    ('case1', model.case1_from_groups,
     {'mu': 0.75, 'eta': 3.5, 'd1': 0.02, 'd2': 0.3, 'length': 24.0, 'total_mass': 3000.0},
     ('mu', 'eta')),
    ('case2', model.case2_from_groups,
     {'mu': 0.05, 'eta': 1.1, 'd1': 0.01, 'd2': 0.1, 'length': 18.0, 'total_mass': 900.0},
     ('mu', 'eta')),
    ('case3', model.case3_from_groups,
     {'mu': 0.05, 'gamma': 1.39, 'eta': 15.0, 'd1': 0.05, 'd2': 0.04, 'length': 30.0,
      'total_mass': 2500.0},
     ('mu', 'gamma', 'eta')),
    ('baseline', model.baseline_from_groups,
     {'d1': 0.07, 'cable_length': 12.0, 'mass': 700.0}, ()),
]


@pytest.mark.parametrize('build, groups, names', [g[1:] for g in GROUPS],
                         ids=[g[0] for g in GROUPS])
def test_groups_round_trip(build, groups, names):
    crane, _ = build(**groups)
    back = crane.groups()
    length = groups.get('length', groups.get('cable_length'))
    for name in names + ('d1',):
        assert back[name] == pytest.approx(groups[name], rel=1e-12)
    assert back['d2'] == pytest.approx(groups.get('d2', 0.0), rel=1e-12)
    assert back['length'] == pytest.approx(length, rel=1e-12)
    assert back['omega'] == pytest.approx(math.sqrt(G / length), rel=1e-12)
    # And back again: the groups rebuild the same crane.
    if names:
        again, _ = build(**dict(groups, **{k: back[k] for k in names + ('d1', 'd2')}))
        for field in ('hub_mass', 'first_moment', 'inertia', 'cable_length',
                      'suspension_damping', 'joint_damping'):
            assert getattr(again.reduce(), field) == pytest.approx(
                getattr(crane.reduce(), field), rel=1e-12)


# --------------------------------------------------------------------------------------------
# The two-body reduction


def test_reduce_arms_of_the_tri_pendulum():
    arm_mass, h1, h2 = 12.0, 2.4, 1.5
    first, inertia, offset = model.reduce_arms(TriPendulum(arm_mass, h1, h2).arms())
    assert first == pytest.approx(arm_mass * (h1 - h2), rel=1e-12)
    assert inertia == pytest.approx(arm_mass * (h1 ** 2 + 2 * h2 ** 2), rel=1e-12)
    assert offset == pytest.approx(0.0, abs=1e-12)


def test_reduce_arms_offset_follows_a_rotation_and_a_mirror():
    arms = (Arm(3.0, 1.2, 0.4), Arm(5.0, 0.7, 2.5), Arm(2.0, 1.9, -1.7))
    first, inertia, offset = model.reduce_arms(arms)
    sx = sum(a.mass * a.distance * math.sin(a.angle) for a in arms)
    sy = sum(a.mass * a.distance * math.cos(a.angle) for a in arms)
    assert first == pytest.approx(math.hypot(sx, sy), rel=1e-12)
    # The first-moment axis: every arm rotated by -offset has no sideways moment.
    side = sum(a.mass * a.distance * math.sin(a.angle - offset) for a in arms)
    down = sum(a.mass * a.distance * math.cos(a.angle - offset) for a in arms)
    assert side == pytest.approx(0.0, abs=1e-12) and down == pytest.approx(first, rel=1e-12)
    turned = tuple(Arm(a.mass, a.distance, a.angle + 0.3) for a in arms)
    assert model.reduce_arms(turned) == pytest.approx((first, inertia, offset + 0.3), rel=1e-12)
    mirrored = tuple(Arm(a.mass, a.distance, -a.angle) for a in arms)
    assert model.reduce_arms(mirrored) == pytest.approx((first, inertia, -offset), rel=1e-12)


def test_reduce_matches_the_table():
    p = Payload(1000.0, 20.0, 30.0)
    cases = {
        'none': (NoAbsorber(), 1000.0, 0.0, 0.0),
        'cable': (CableAbsorber(200.0, 6.0, 5.0), 1200.0, 1000.0 * 6.0, 1000.0 * 36.0),
        'below': (HangingAbsorber(50.0, 4.0, 5.0), 1050.0, 50.0 * 4.0, 50.0 * 16.0),
        'tri_pendulum': (TriPendulum(10.0, 2.0, 1.5, 5.0), 1030.0, 10.0 * 0.5,
                         10.0 * (4.0 + 2 * 2.25)),
    }
    for kind, (absorber, m_t, s, j) in cases.items():
        tb = Crane(p, absorber).reduce()
        assert (tb.hub_mass, tb.first_moment, tb.inertia) == pytest.approx((m_t, s, j)), kind
        assert tb.cable_length == 20.0 and tb.suspension_damping == 30.0
        assert tb.joint_damping == (0.0 if kind == 'none' else 5.0)
        assert tb.has_body2 == (kind != 'none')
        assert tb.payload_on_body2 == (kind == 'cable')
        assert tb.payload_mass == 1000.0


def test_reduce_of_general_arms_keeps_the_offset():
    arms = (Arm(3.0, 1.2, 0.4), Arm(5.0, 0.7, 2.5), Arm(2.0, 1.9, -1.7))
    tb = Crane(PAYLOAD, ArmAbsorber(arms)).reduce()
    first, inertia, offset = model.reduce_arms(arms)
    assert (tb.first_moment, tb.inertia, tb.offset) == (first, inertia, offset)
    assert tb.hub_mass == pytest.approx(1000.0 + 10.0)


@pytest.mark.parametrize('absorber, distance', [
    (NoAbsorber(), 20.0),
    (CableAbsorber(200.0, 6.0), 26.0),             # L = L1 + L2
    (HangingAbsorber(50.0, 4.0), 20.0),            # L = L1
    (TriPendulum(10.0, 2.0, 1.5), 20.0),           # on the cage: l1
    (ArmAbsorber((Arm(4.0, 1.0, 0.2),)), 20.0),
], ids=['none', 'cable', 'below', 'tri_pendulum', 'arms'])
def test_baseline_is_the_payload_alone_at_the_same_distance(absorber, distance):
    crane = Crane(Payload(1000.0, 20.0, 40.0), absorber)
    base = crane.baseline()
    assert base.kind == 'none'
    assert base.payload == Payload(1000.0, distance, 40.0)
    assert crane.reduce().payload_distance == pytest.approx(distance)
    assert base.gravity == crane.gravity


def test_a_crane_s_sums_do_not_depend_on_the_python_version():
    """Added one after another from 0 (Python 3.12's sum() compensates, 3.11's does not)."""
    assert model.added([0.1] * 10) == 0.9999999999999999      # sum() on 3.12 gives 1.0
    arms = [model.Arm(0.1, 1.0, 0.0)] * 10
    first_moment, inertia, _ = model.reduce_arms(arms)
    assert (first_moment, inertia) == (0.9999999999999999, 0.9999999999999999)
