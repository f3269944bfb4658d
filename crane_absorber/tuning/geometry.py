"""
The absorber's tunable geometry and its coupling to the payload.

Tuning moves one absorber length (:data:`crane_absorber.cases.RETUNED_FIELDS`): the arm
length h1 of the tri-pendulum (Case III, the side arm h2 kept) or the length L2 of the
absorber below the payload (Case II). This module names that field, bounds it, converts the
absorber damping c2 to and from the paper's group d2 = c2 / (J Omega) and gives the coupling
(a, b, eps) of the linearised crane that every rule is written in (see
:mod:`crane_absorber.tuning.rules`).
"""

import math

from crane_absorber import cases
from crane_absorber.errors import check_choice, TuningError

TUNABLE_KINDS = ('tri_pendulum', 'below')
"""Absorber kinds with a tunable geometry: Case III (arm_length h1), Case II (length L2)."""

HOLDS = ('c2', 'd2')
"""What a geometry change keeps: the damper's c2 (N m s/rad) or the group d2 = c2/(J Omega)."""

GAMMA_BRANCH_END = 1.0 + math.sqrt(3.0)
"""
End of the compact branch of gamma = h1 / h2.

b(gamma) = eta (gamma - 1) / (gamma^2 + 2) is largest at gamma = 1 + sqrt 3: the compact
branch 1 < gamma <= 1 + sqrt 3 reaches every absorber frequency the arms can give.
"""

CASE2_SPAN = 100.0
"""The Case II absorber length is searched within [l / span, l span]."""

DAMPING_SPAN = (1e-4, 1e2)
"""The absorber damping c2 is searched within these multiples of Omega J."""


def coupling(crane):
    """
    Return (a, b, eps) of a crane whose absorber hangs from the payload's hub.

    a = S / (m_t l), b = S l / J, eps = a b = S^2 / (m_t J) (dimensionless).

    Raises
    ------
    TuningError
        The payload is not the hub (Case I) or there is no absorber.

    """
    r = crane.reduce()
    if not r.has_body2 or r.payload_on_body2:
        raise TuningError('absorber.kind', crane.kind,
                          'an absorber hanging from the payload (below, tri_pendulum, arms)')
    return (r.first_moment / (r.hub_mass * r.cable_length),
            r.first_moment * r.cable_length / r.inertia,
            r.first_moment ** 2 / (r.hub_mass * r.inertia))


def tuned_field(crane):
    """
    Return (name, value in m) of the absorber field that tuning moves.

    Raises
    ------
    TuningError
        The absorber is not of a :data:`TUNABLE_KINDS` kind.

    """
    if crane.kind not in TUNABLE_KINDS:
        raise TuningError('absorber.kind', crane.kind,
                          "'tri_pendulum' (Case III) or 'below' (Case II): only they have a "
                          'geometry to tune')
    name = cases.RETUNED_FIELDS[crane.kind]
    return name, getattr(crane.absorber, name)


def reference_frequency(crane):
    """Return Omega = sqrt(g / payload distance), rad/s: the unit of the paper's rates."""
    return math.sqrt(crane.gravity / crane.reduce().payload_distance)


def damping_unit(crane):
    """Return Omega J: c2 = d2 Omega J, N m s/rad per unit d2."""
    return reference_frequency(crane) * crane.reduce().inertia


def geometry_bounds(crane):
    """
    Return (low, high), m, of the tuned field that the searches may reach.

    Case III: h1 over the compact branch h2 < h1 <= h2 (1 + sqrt 3); Case II: L2 within
    :data:`CASE2_SPAN` of the cable length either way.
    """
    name, _ = tuned_field(crane)
    if name == 'arm_length':
        h2 = crane.absorber.side_arm_length
        return h2 * (1.0 + 1e-6), h2 * GAMMA_BRANCH_END
    length = crane.payload.cable_length
    return length / CASE2_SPAN, length * CASE2_SPAN


def to_search(name, value):
    """Return the search coordinate of a tuned field's value: h1 as it is, log L2."""
    return value if name == 'arm_length' else math.log(value)


def from_search(name, u):
    """Return the tuned field's value, m, of a search coordinate (:func:`to_search`)."""
    return u if name == 'arm_length' else math.exp(u)


def mover(crane, hold):
    """
    Return a function value -> the crane with its tuned field moved to ``value``.

    The absorber damping is held per ``hold`` (:data:`HOLDS`): the damper's c2 as it is, or
    the group d2 = c2 / (J Omega) of ``crane`` (c2 then follows J).
    """
    check_choice('hold', hold, HOLDS)
    name, _ = tuned_field(crane)
    d2 = crane.absorber.damping / damping_unit(crane)

    def moved(value):
        tuned = crane.with_absorber(**{name: value})
        if hold == 'd2':
            tuned = tuned.with_absorber(damping=d2 * damping_unit(tuned))
        return tuned
    return moved
