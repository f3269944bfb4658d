r"""
Physical description of a crane payload and its pendulum absorber.

Every system of the paper (payload alone, absorber on the cable, absorber below the payload,
tri-pendulum on the cage) and any rigid set of absorber arms reduces to one planar two-body
model::

        O  suspension point (boom tip / trolley), moves with (a_x, a_up)
        |\\
        | \\  cable, length l(t) (hoist)
        |th1\\
        |    \\
        |     H  hub: every mass that moves with the cable end, lumped, m_t
        |     |\\
        |     |th2\\  body 2 pivots at H: first moment S along its axis, inertia J about H
        |     |    \\
        y down       * (Case I: the payload; Case II: the absorber; Case III: the arms)

Both angles are *absolute*, measured from the downward vertical, positive towards +x.
Units are SI throughout: kg, m, s, rad, N, N m s/rad.

=======================  ================  ===============  =======  ===========  ============
system                   hub               body 2           m_t      S            J
=======================  ================  ===============  =======  ===========  ============
payload alone            payload m         none             m        0            0
Case I  (on the cable)   absorber M1       payload M2       M1+M2    M2 L2        M2 L2^2
Case II (below)          payload M1        absorber M2      M1+M2    M2 L2        M2 L2^2
Case III (tri-pendulum)  cage+payload m    three arms M     m+3M     M(h1-h2)     M(h1^2+2h2^2)
=======================  ================  ===============  =======  ===========  ============

The paper's nondimensional groups are first-class: see :func:`case1_from_groups`,
:func:`case2_from_groups`, :func:`case3_from_groups` and :meth:`Crane.groups`. In those groups
every rate is measured in units of the reference frequency Omega (Omega^2 = g / L for Cases I
and II, Omega1^2 = g / l1 for Case III), so the paper's figures with Omega = 1 map directly.
"""

from dataclasses import dataclass, field, replace
import math
from typing import NamedTuple

from crane_absorber.errors import (  # noqa: F401 (ModelError re-exported; validators: errors)

    check_choice, check_finite, check_non_negative, check_positive, check_range, ModelError,
    ParameterError,
)

GRAVITY = 9.81
"""Standard gravity used by default, m/s^2."""

DAMPING_MODES = ('relative', 'absolute')
"""Absorber damping conventions: in the hub bearing (relative) or on the absolute angle."""

FORCE_DIRECTIONS = ('horizontal', 'follower')
"""Side force directions: horizontal (wind) or perpendicular to the payload's cable."""


# --------------------------------------------------------------------------------------------
# Bodies


@dataclass(frozen=True)
class Payload:
    """
    The suspended payload with its hook (and cage, for the tri-pendulum).

    Parameters
    ----------
    mass : float
        Payload mass without the absorber, kg.
    cable_length : float
        Cable length from the suspension point to the hub, m: to the payload itself when the
        absorber is below it or on its cage, to the absorber when the absorber rides on the
        cable above the payload (Case I).
    damping : float
        Viscous damping of the swing at the suspension point, N m s/rad (c1).

    """

    mass: float
    cable_length: float
    damping: float = 0.0

    def __post_init__(self):
        check_positive('payload.mass', self.mass)
        check_positive('payload.cable_length', self.cable_length)
        check_non_negative('payload.damping', self.damping)


@dataclass(frozen=True)
class Arm:
    """
    One point mass of a rigid absorber, at ``distance`` from the hub bearing.

    ``angle`` is measured from the absorber's reference axis (rad), positive towards +x when
    the reference axis points down.
    """

    mass: float
    distance: float
    angle: float = 0.0

    def __post_init__(self):
        check_positive('arm.mass', self.mass)
        check_non_negative('arm.distance', self.distance)
        check_finite('arm.angle', self.angle)


def _check_damping(absorber):
    check_non_negative('absorber.damping', absorber.damping)
    check_choice('absorber.damping_mode', absorber.damping_mode, DAMPING_MODES)


@dataclass(frozen=True)
class NoAbsorber:
    """The baseline: the payload alone on its cable."""

    kind = 'none'
    damping: float = 0.0
    damping_mode: str = 'relative'

    def __post_init__(self):
        _check_damping(self)

    @property
    def mass(self):
        return 0.0


@dataclass(frozen=True)
class CableAbsorber:
    """
    Case I: an absorber mass clamped on the cable, ``payload_drop`` above the payload.

    Parameters
    ----------
    mass : float
        Absorber mass M1, kg.
    payload_drop : float
        Cable length from the absorber down to the payload L2, m.
    damping : float
        Damping in the joint at the absorber between the two cable segments, N m s/rad.
    damping_mode : {'relative', 'absolute'}

    """

    kind = 'cable'
    mass: float = 0.0
    payload_drop: float = 0.0
    damping: float = 0.0
    damping_mode: str = 'relative'

    def __post_init__(self):
        check_positive('absorber.mass', self.mass)
        check_positive('absorber.payload_drop', self.payload_drop)
        _check_damping(self)


@dataclass(frozen=True)
class HangingAbsorber:
    """Case II: a pendulum absorber of ``mass`` hung ``length`` below the payload."""

    kind = 'below'
    mass: float = 0.0
    length: float = 0.0
    damping: float = 0.0
    damping_mode: str = 'relative'

    def __post_init__(self):
        check_positive('absorber.mass', self.mass)
        check_positive('absorber.length', self.length)
        _check_damping(self)


@dataclass(frozen=True)
class TriPendulum:
    """
    Case III: three equal masses on rigid arms 120 deg apart, pivoting on the cage.

    Parameters
    ----------
    arm_mass : float
        Mass on each arm M, kg (the absorber weighs 3 M).
    arm_length : float
        Distance h1 of the lower (downward) mass from the bearing, m.
    side_arm_length : float
        Distance h2 of the two upper masses from the bearing, m. Must be < ``arm_length``
        (gamma = h1/h2 > 1) for the absorber to hang stably.

    """

    kind = 'tri_pendulum'
    arm_mass: float = 0.0
    arm_length: float = 0.0
    side_arm_length: float = 0.0
    damping: float = 0.0
    damping_mode: str = 'relative'

    def __post_init__(self):
        check_positive('absorber.arm_mass', self.arm_mass)
        check_positive('absorber.side_arm_length', self.side_arm_length)
        check_positive('absorber.arm_length', self.arm_length)
        if self.arm_length <= self.side_arm_length:
            raise ParameterError(
                'absorber.arm_length', self.arm_length,
                f'> side_arm_length = {self.side_arm_length} (gamma = h1/h2 > 1, else the '
                'tri-pendulum does not hang stably)')
        _check_damping(self)

    @property
    def mass(self):
        return 3.0 * self.arm_mass

    @property
    def gamma(self):
        """Arm ratio h1 / h2."""
        return self.arm_length / self.side_arm_length

    def arms(self):
        """Return the three arms as :class:`Arm` objects (arm 1 along the reference axis)."""
        third = 2.0 * math.pi / 3.0
        return (Arm(self.arm_mass, self.arm_length, 0.0),
                Arm(self.arm_mass, self.side_arm_length, third),
                Arm(self.arm_mass, self.side_arm_length, -third))


@dataclass(frozen=True)
class ArmAbsorber:
    """A general rigid absorber: any set of point masses on arms about the hub bearing."""

    kind = 'arms'
    arms: tuple = ()
    damping: float = 0.0
    damping_mode: str = 'relative'

    def __post_init__(self):
        if len(self.arms) == 0:
            raise ParameterError('absorber.arms', self.arms, 'at least one Arm')
        for arm in self.arms:
            if not isinstance(arm, Arm):
                raise ParameterError('absorber.arms', arm, 'Arm(mass, distance, angle)')
        _check_damping(self)
        if reduce_arms(self.arms)[0] <= 1e-12 * self.mass * max(a.distance for a in self.arms):
            raise ParameterError('absorber.arms', self.arms,
                                 'arms whose first moment is > 0 (a balanced rotor has no '
                                 'restoring moment and cannot absorb)')

    @property
    def mass(self):
        return added(arm.mass for arm in self.arms)


ABSORBER_KINDS = {cls.kind: cls for cls in
                  (NoAbsorber, CableAbsorber, HangingAbsorber, TriPendulum, ArmAbsorber)}
"""Absorber classes by their ``kind`` name."""


def reduce_arms(arms):
    """
    Reduce point masses on rigid arms to (first moment S, inertia J, offset).

    Parameters
    ----------
    arms : sequence of Arm
        The point masses on their arms.

    Returns
    -------
    first_moment : float
        |sum m r e(angle)|, kg m.
    inertia : float
        sum m r^2 about the bearing, kg m^2.
    offset : float
        Angle of the first-moment axis from the reference axis, rad. At rest the
        first-moment axis hangs vertically.

    """
    sx = added(a.mass * a.distance * math.sin(a.angle) for a in arms)
    sy = added(a.mass * a.distance * math.cos(a.angle) for a in arms)
    inertia = added(a.mass * a.distance ** 2 for a in arms)
    return math.hypot(sx, sy), inertia, math.atan2(sx, sy)


def added(values):
    """
    Return the sum of ``values``, added one after another from 0 (as ``sum()`` before 3.12).

    Python 3.12's ``sum()`` compensates float additions, so the last bit of a crane's S and J
    would depend on the Python version (3.11 here, 3.12 on Ubuntu 24.04); this does not.
    """
    total = 0
    for value in values:
        total = total + value
    return total


# --------------------------------------------------------------------------------------------
# Masses that move along their arms (retuning)


class Body2Motion(NamedTuple):
    """
    Body 2's first moment and inertia about the hub, with their time derivatives.

    While absorber masses move along their arms S and J change with time; the equations of
    motion then need S', S'' and J' (docs/model.md, *Moving absorber masses*).
    """

    first_moment: float          # S, kg m
    first_moment_rate: float     # S', kg m/s
    first_moment_accel: float    # S'', kg m/s^2
    inertia: float               # J, kg m^2
    inertia_rate: float          # J', kg m^2/s
    inertia_accel: float         # J'', kg m^2/s^2


def moving_masses(crane):
    """
    Return the masses of body 2 that a geometry change moves along their own arms.

    Returns
    -------
    tuple of (field, mass, projection)
        The absorber field (m) that sets the masses' distance from the hub, their total mass
        (kg) and the cosine of their arms' angle from body 2's first-moment axis: Case I the
        payload at ``payload_drop``, Case II the absorber at ``length``, the tri-pendulum its
        lower mass at ``arm_length`` and its two upper masses (at +-120 deg, cosine -1/2) at
        ``side_arm_length``. Empty for the payload alone and for general arms.

    """
    a = crane.absorber
    if a.kind == 'cable':
        return (('payload_drop', crane.payload.mass, 1.0),)
    if a.kind == 'below':
        return (('length', a.mass, 1.0),)
    if a.kind == 'tri_pendulum':
        return (('arm_length', a.arm_mass, 1.0), ('side_arm_length', 2.0 * a.arm_mass, -0.5))
    return ()


def body2_motion(masses, distance, rate=None, accel=None):
    """
    Return body 2's :class:`Body2Motion` from its moving masses and their distances.

    Each mass m at distance h (rate h', acceleration h'') along an arm at cosine c from the
    first-moment axis adds m c h to S and m h^2 to J, so S' = sum m c h', S'' = sum m c h'',
    J' = 2 sum m h h', J'' = 2 sum m (h'^2 + h h''). The arms' directions are fixed in body 2
    and keep the first moment on its axis (the tri-pendulum's upper pair moves together).

    Parameters
    ----------
    masses : tuple
        :func:`moving_masses` of the crane.
    distance, rate, accel : dict
        h (m), h' (m/s), h'' (m/s^2) by field; missing rates and accelerations are 0.

    """
    rate = rate or {}
    accel = accel or {}
    s = ds = dds = j = dj = ddj = 0.0
    for name, mass, cosine in masses:
        h, v, a = distance[name], rate.get(name, 0.0), accel.get(name, 0.0)
        s += mass * cosine * h
        ds += mass * cosine * v
        dds += mass * cosine * a
        j += mass * h * h
        dj += 2.0 * mass * h * v
        ddj += 2.0 * mass * (v * v + h * a)
    return Body2Motion(s, ds, dds, j, dj, ddj)


# --------------------------------------------------------------------------------------------
# Excitation


@dataclass(frozen=True)
class SideForce:
    """
    Harmonic side force on the payload, F(t) = amplitude sin(frequency t + phase).

    Parameters
    ----------
    amplitude : float
        N. Positive pushes the payload towards +x (horizontal) or towards increasing cable
        angle (follower). The paper writes -F: only the phase differs.
    frequency : float
        Angular frequency omega, rad/s.
    phase : float
        rad.
    direction : {'horizontal', 'follower'}
        'horizontal' is wind-like; 'follower' stays perpendicular to the payload's cable, as
        in the paper. The two agree in the linear limit.

    """

    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    direction: str = 'horizontal'

    def __post_init__(self):
        check_non_negative('force.amplitude', self.amplitude)
        check_non_negative('force.frequency', self.frequency)
        check_finite('force.phase', self.phase)
        check_choice('force.direction', self.direction, FORCE_DIRECTIONS)


# --------------------------------------------------------------------------------------------
# The reduced two-body model


@dataclass(frozen=True)
class TwoBody:
    """
    The reduced planar two-body model that the dynamics integrates.

    Attributes
    ----------
    hub_mass : float
        m_t, every mass moving with the cable end (body 2 included), kg.
    first_moment : float
        S of body 2 about the hub, kg m.
    inertia : float
        J of body 2 about the hub, kg m^2 (0 without body 2).
    cable_length : float
        l, suspension point to hub, m.
    suspension_damping, joint_damping : float
        c1 on the cable angle and c2 in the hub bearing, N m s/rad.
    relative_damping : bool
        True: R = c1 th1'^2/2 + c2 (th2' - th1')^2/2; False: c2 th2'^2/2.
    gravity : float
        m/s^2.
    payload_on_body2 : bool
        True when body 2 is the payload (Case I), else the payload is the hub.
    payload_lever : float
        Distance of the payload from the hub along body 2, m (0 when the payload is the hub).
    payload_mass, absorber_mass : float
        kg, for reporting and for the baseline.
    has_body2 : bool
        False for the payload alone.
    offset : float
        Angle of the first-moment axis from the absorber's reference arm, rad.

    """

    hub_mass: float
    first_moment: float
    inertia: float
    cable_length: float
    suspension_damping: float
    joint_damping: float
    relative_damping: bool
    gravity: float
    payload_on_body2: bool
    payload_lever: float
    payload_mass: float
    absorber_mass: float
    has_body2: bool
    offset: float = 0.0

    @property
    def payload_distance(self):
        """Return the static distance from the suspension point to the payload, m."""
        return self.cable_length + (self.payload_lever if self.payload_on_body2 else 0.0)


@dataclass(frozen=True)
class Crane:
    """
    A crane payload on its cable with an optional absorber.

    Parameters
    ----------
    payload : Payload
    absorber : NoAbsorber, CableAbsorber, HangingAbsorber, TriPendulum or ArmAbsorber
    gravity : float
        m/s^2.

    """

    payload: Payload
    absorber: object = field(default_factory=NoAbsorber)
    gravity: float = GRAVITY

    def __post_init__(self):
        if not isinstance(self.payload, Payload):
            raise ParameterError('payload', self.payload, 'a Payload')
        if type(self.absorber) not in ABSORBER_KINDS.values():
            raise ParameterError('absorber', self.absorber,
                                 'one of ' + ', '.join(ABSORBER_KINDS))
        check_positive('gravity', self.gravity)

    @property
    def kind(self):
        """Return the absorber kind: 'none', 'cable', 'below', 'tri_pendulum' or 'arms'."""
        return self.absorber.kind

    def with_absorber(self, **changes):
        """Return a copy with some absorber fields changed (validated)."""
        return replace(self, absorber=replace(self.absorber, **changes))

    def with_payload(self, **changes):
        """Return a copy with some payload fields changed (validated)."""
        return replace(self, payload=replace(self.payload, **changes))

    def baseline(self):
        """Return the same payload alone, at the same distance below the suspension point."""
        reduced = self.reduce()
        return Crane(Payload(self.payload.mass, reduced.payload_distance, self.payload.damping),
                     NoAbsorber(), self.gravity)

    def reduce(self):
        """Return the :class:`TwoBody` model of this crane (made once: the crane is frozen)."""
        reduced = self.__dict__.get('_reduced')
        if reduced is None:
            reduced = self._reduce()
            object.__setattr__(self, '_reduced', reduced)
        return reduced

    def _reduce(self):
        p, a = self.payload, self.absorber
        common = dict(cable_length=p.cable_length, suspension_damping=p.damping,  # noqa: C408
                      joint_damping=a.damping, relative_damping=a.damping_mode == 'relative',
                      gravity=self.gravity, payload_mass=p.mass, absorber_mass=a.mass)
        if a.kind == 'none':
            return TwoBody(hub_mass=p.mass, first_moment=0.0, inertia=0.0,
                           payload_on_body2=False, payload_lever=0.0, has_body2=False,
                           **dict(common, joint_damping=0.0))
        if a.kind == 'cable':
            return TwoBody(hub_mass=a.mass + p.mass, first_moment=p.mass * a.payload_drop,
                           inertia=p.mass * a.payload_drop ** 2, payload_on_body2=True,
                           payload_lever=a.payload_drop, has_body2=True, **common)
        if a.kind == 'below':
            return TwoBody(hub_mass=a.mass + p.mass, first_moment=a.mass * a.length,
                           inertia=a.mass * a.length ** 2, payload_on_body2=False,
                           payload_lever=0.0, has_body2=True, **common)
        arms = a.arms() if a.kind == 'tri_pendulum' else a.arms
        first_moment, inertia, offset = reduce_arms(arms)
        return TwoBody(hub_mass=p.mass + a.mass, first_moment=first_moment, inertia=inertia,
                       payload_on_body2=False, payload_lever=0.0, has_body2=True,
                       offset=offset, **common)

    def groups(self):
        """
        Return the paper's nondimensional groups of this crane (the inverse view).

        Returns
        -------
        dict
            Always ``omega`` (reference frequency, rad/s), ``d1`` and ``d2`` (damping rates
            divided by ``omega``: d1 = c1/(m_t l^2)/omega, d2 = c2/J/omega). Case I and II:
            ``mu``, ``eta``; Case III: ``mu``, ``gamma``, ``eta``.

        """
        p, a, r = self.payload, self.absorber, self.reduce()
        out = {'kind': a.kind}
        if a.kind == 'cable':
            total = r.payload_distance
            out.update(mu=p.mass / r.hub_mass, eta=p.cable_length / a.payload_drop,
                       length=total)
        elif a.kind == 'below':
            total = p.cable_length
            out.update(mu=a.mass / r.hub_mass, eta=p.cable_length / a.length, length=total)
        elif a.kind == 'tri_pendulum':
            total = p.cable_length
            out.update(mu=a.arm_mass / r.hub_mass, gamma=a.gamma,
                       eta=p.cable_length / a.side_arm_length, length=total)
        else:
            total = r.payload_distance
            out.update(length=total)
        omega = math.sqrt(self.gravity / total)
        out['omega'] = omega
        out['d1'] = r.suspension_damping / (r.hub_mass * r.cable_length ** 2) / omega
        out['d2'] = r.joint_damping / r.inertia / omega if r.inertia > 0 else 0.0
        return out


CRANE_FORMS = 'a Crane or a (Crane, SideForce) pair (what the *_from_groups constructors return)'
"""What the API's functions of a crane accept, in words (the refusal's text)."""


def described(value):
    """Return the type of ``value`` in words for a refusal: 'a tuple of 3 items', 'a float'."""
    if isinstance(value, tuple):
        return f'a tuple of {len(value)} items'
    return f'a {type(value).__name__}'


def crane_and_force(value, force=None, name='crane', forms=CRANE_FORMS):
    """
    Return ``(crane, force)`` from a :class:`Crane` or a ``(Crane, SideForce)`` pair.

    The pair's force is returned when ``force`` is None. Anything else is refused with what
    it is and what is allowed (a ``(crane, force, notes)`` triple of
    :func:`crane_absorber.tuning.physical.from_physical` with the cure: unpack it).

    Raises
    ------
    ParameterError
        ``value`` is neither form.

    """
    if isinstance(value, Crane):
        return value, force
    if (isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], Crane)
            and isinstance(value[1], SideForce)):
        return value[0], value[1] if force is None else force
    hint = ''
    if isinstance(value, tuple) and len(value) == 3 and isinstance(value[0], Crane):
        hint = ' (from_physical returns (crane, force, notes): pass its first two)'
    raise ParameterError(name, value, f'{forms}, not {described(value)}{hint}')


# --------------------------------------------------------------------------------------------
# The paper's nondimensional constructors


def _omega(length, gravity):
    return math.sqrt(gravity / length)


def _check_groups(mu, mu_max, eta, length, total_mass, gravity, **non_negative):
    """Validate the groups shared by the case constructors; return them with Omega."""
    mu = check_range('mu', mu, 0.0, mu_max, True, True)
    eta = check_positive('eta', eta)
    for name, value in non_negative.items():
        check_non_negative(name, value)
    length = check_positive('length', length)
    total_mass = check_positive('total_mass', total_mass)
    return mu, eta, length, total_mass, _omega(length, gravity)


def baseline_from_groups(d1=0.0, f1=0.0, n=1.0, cable_length=20.0, mass=1000.0,
                         gravity=GRAVITY, direction='follower'):
    """
    Build the payload alone, with the groups of Case III (f1 = F/(m l), d1 = c1/(m l^2)).

    ``d1`` is in units of Omega, ``f1`` in units of Omega^2, ``n`` = omega/Omega.

    Returns
    -------
    crane : Crane
    force : SideForce

    """
    check_non_negative('d1', d1)
    check_non_negative('f1', f1)
    check_non_negative('n', n)
    omega = _omega(check_positive('cable_length', cable_length), gravity)
    mass = check_positive('mass', mass)
    crane = Crane(Payload(mass, cable_length, d1 * omega * mass * cable_length ** 2),
                  NoAbsorber(), gravity)
    force = SideForce(f1 * omega ** 2 * mass * cable_length, n * omega, 0.0, direction)
    return crane, force


def case1_from_groups(mu, eta, lam=0.0, n=1.0, d1=0.0, d2=0.0, length=20.0,
                      total_mass=1000.0, gravity=GRAVITY, damping_mode='absolute',
                      direction='follower'):
    """
    Case I: absorber M1 on the cable, payload M2 at L2 below it, L = L1 + L2.

    Parameters
    ----------
    mu : float
        M2 / (M1 + M2), the *payload's* share of the total mass, in (0, 1).
    eta : float
        L1 / L2 > 0.
    lam : float
        Force amplitude: F2 = lam M2 L sin(omega t), lam in units of Omega^2 = g/L.
    n : float
        omega / Omega.
    d1, d2 : float
        c1/(m_t L1^2) and c2/J in units of Omega.
    length : float
        L, m.
    total_mass : float
        M1 + M2, kg.
    gravity : float
        g, m/s^2.
    damping_mode : {'absolute', 'relative'}
        Absorber damping on its absolute angle or in the hub bearing.
    direction : {'follower', 'horizontal'}
        Side force perpendicular to the payload's cable or horizontal.

    Returns
    -------
    crane : Crane
    force : SideForce

    """
    mu, eta, length, total_mass, omega = _check_groups(
        mu, 1.0, eta, length, total_mass, gravity, lam=lam, n=n, d1=d1, d2=d2)
    drop = length / (1.0 + eta)
    payload_mass, absorber_mass = mu * total_mass, (1.0 - mu) * total_mass
    upper = eta * drop
    crane = Crane(Payload(payload_mass, upper, d1 * omega * total_mass * upper ** 2),
                  CableAbsorber(absorber_mass, drop, d2 * omega * payload_mass * drop ** 2,
                                damping_mode), gravity)
    force = SideForce(lam * omega ** 2 * payload_mass * length, n * omega, 0.0, direction)
    return crane, force


def case2_from_groups(mu, eta, lam=0.0, n=1.0, d1=0.0, d2=0.0, length=20.0,
                      total_mass=1000.0, gravity=GRAVITY, damping_mode='absolute',
                      direction='follower'):
    """
    Case II: payload M1 on the cable L = L1, absorber M2 hung L2 below it.

    Parameters
    ----------
    mu : float
        M2 / (M1 + M2), the absorber's share, in (0, 1).
    eta : float
        L1 / L2 > 0.
    lam : float
        F1 = lam M2 L sin(omega t) -- normalised by the *absorber* mass, as in the paper; lam
        in units of Omega^2 = g/L.
    n : float
        omega / Omega.
    d1, d2 : float
        c1/(m_t L^2) and c2/J in units of Omega (as :func:`case1_from_groups`).
    length : float
        L, m.
    total_mass : float
        M1 + M2, kg.
    gravity : float
        g, m/s^2.
    damping_mode : {'absolute', 'relative'}
        Absorber damping on its absolute angle or in the hub bearing.
    direction : {'follower', 'horizontal'}
        Side force perpendicular to the payload's cable or horizontal.

    """
    mu, eta, length, total_mass, omega = _check_groups(
        mu, 1.0, eta, length, total_mass, gravity, lam=lam, n=n, d1=d1, d2=d2)
    absorber_mass, payload_mass = mu * total_mass, (1.0 - mu) * total_mass
    drop = length / eta
    crane = Crane(Payload(payload_mass, length, d1 * omega * total_mass * length ** 2),
                  HangingAbsorber(absorber_mass, drop, d2 * omega * absorber_mass * drop ** 2,
                                  damping_mode), gravity)
    force = SideForce(lam * omega ** 2 * absorber_mass * length, n * omega, 0.0, direction)
    return crane, force


def case3_from_groups(mu, gamma, eta, f1=0.0, n=1.0, d1=0.0, d2=0.0, length=20.0,
                      total_mass=1000.0, gravity=GRAVITY, damping_mode='absolute',
                      direction='follower'):
    """
    Case III: tri-pendulum (three masses M at h1, h2, h2) on the payload cage.

    Parameters
    ----------
    mu : float
        M / (m + 3M), in (0, 1/3).
    gamma : float
        h1 / h2 > 1.
    eta : float
        l1 / h2 > 0.
    f1 : float
        F1 / ((m + 3M) l1) in units of Omega1^2 = g / l1: the side force as a fraction of
        the suspended weight.
    n : float
        omega / Omega1.
    d1, d2 : float
        c1 / ((m+3M) l1^2) and c2 / J (Eq 21; not Eq 20, erratum 6), in units of Omega1.
    length : float
        l1, m.
    total_mass : float
        m + 3M, kg.
    gravity : float
        g, m/s^2.
    damping_mode : {'absolute', 'relative'}
        Absorber damping on its absolute angle or in the hub bearing.
    direction : {'follower', 'horizontal'}
        Side force perpendicular to the payload's cable or horizontal.

    """
    gamma = check_range('gamma', gamma, 1.0, math.inf, True, True)
    mu, eta, length, total_mass, omega = _check_groups(
        mu, 1.0 / 3.0, eta, length, total_mass, gravity, f1=f1, n=n, d1=d1, d2=d2)
    arm_mass = mu * total_mass
    h2 = length / eta
    h1 = gamma * h2
    inertia = arm_mass * (h1 ** 2 + 2.0 * h2 ** 2)
    crane = Crane(Payload(total_mass - 3.0 * arm_mass, length,
                          d1 * omega * total_mass * length ** 2),
                  TriPendulum(arm_mass, h1, h2, d2 * omega * inertia, damping_mode), gravity)
    force = SideForce(f1 * omega ** 2 * total_mass * length, n * omega, 0.0, direction)
    return crane, force
