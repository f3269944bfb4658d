r"""
Parameters and state of the spatial crane, built from the planar crane objects.

Axes and angles::

        x: trolley axis      y: bridge axis      z: down (x, y, z right-handed)

              O  suspension point, acceleration (a_x, a_y, a_up); a_up > 0 is upwards
              |
              |  cable direction e(th, ps) = (sin th, cos th sin ps, cos th cos ps)
              |
              H  hub (m_t): payload, or the absorber in Case I

    e(th, ps) = R_x(-ps) R_y(th) z: a rotation about the trolley axis x by ps (towards +y),
    then about the rotated bridge axis by th (towards +x). Both angles are absolute and
    regular at the vertical (the Jacobian there is the identity); th is the planar model's
    angle, ps the out-of-plane one. The Cardan angles are singular only at |th| = 90 deg.

Generalised coordinates q = (th1, ps1, qa, qb), state x = (q, q'):

- th1, ps1: the cable (hub) direction e1 = e(th1, ps1).
- Case I and Case II (``cable``, ``below``): body 2 is a point mass on a rigid link, a
  spherical pendulum about the hub: direction e2 = e(qa, qb) (qa = th2, qb = ps2).
- Tri-pendulum and general arms (``tri_pendulum``, ``arms``): qa is the angle of the unit's
  first-moment axis in its own vertical plane at ``heading`` (rad from the trolley axis x
  towards y); qb that of an optional second, identical unit at ``heading + 90 deg``.
  Without the second unit qb is a placeholder that stays 0.
- The payload alone: qa and qb are placeholders.

The cage (tri-pendulum) is lumped at the hub for its translation, as in the planar model,
and does not yaw: the multi-fall reeving of a crane hook resists twist about the cable, so
the unit's bearing axis n = (-sin heading, cos heading, 0) keeps its heading and stays
horizontal (its moments about the other axes are carried by the cage and do no work). That is
why one unit protects only its own plane. The relative damper of a unit reacts against the
cage, which turns with the cable about the bearing axis: its rate is qa' - n . (e1 x e1').
"""

import math
from typing import NamedTuple

from crane_absorber.errors import check_finite, ParameterError
from crane_absorber.model import Crane
import numpy as np

SPHERICAL_KINDS = ('cable', 'below')
"""Absorber kinds whose body 2 swings in both axes (a point mass on a link)."""

UNIT_KINDS = ('tri_pendulum', 'arms')
"""Absorber kinds that swing in one plane on a bearing in the cage."""

STATE_NAMES = ('th1', 'ps1', 'qa', 'qb', 'th1_rate', 'ps1_rate', 'qa_rate', 'qb_rate')
"""Components of the spatial state, rad and rad/s."""


class SpatialParams(NamedTuple):
    """
    Flat numeric parameters of the spatial model; floats or broadcastable arrays.

    Flags are 0.0 / 1.0 so that one arithmetic expression serves scalars and arrays;
    ``spherical`` must be the same for every crane of a batch.
    """

    hub_mass: float          # m_t, kg: everything that moves with the cable end
    first_moment: float      # S of body 2 (or of unit a), kg m
    inertia: float           # J of body 2 (or of unit a), kg m^2; 1.0 as a placeholder
    second_moment: float     # S of the body of coordinate qb (= S when spherical), kg m
    second_inertia: float    # J of that body, kg m^2; 1.0 as a placeholder
    has_a: float             # 1.0: coordinate qa is a body
    has_b: float             # 1.0: coordinate qb is a body
    spherical: float         # 1.0: body 2 is a spherical pendulum (qa, qb) = (th2, ps2)
    heading: float           # plane of unit a, rad from x towards y
    c1: float                # cable swing damping, N m s/rad
    c2: float                # damping of body 2 / unit a, N m s/rad
    c2_b: float              # damping of unit b, N m s/rad
    relative: float          # 1.0: damping relative to the cable (bearing damper)
    gravity: float           # m/s^2
    payload_lever: float     # payload distance along body 2, m (Case I), else 0
    payload_on_body2: float  # 1.0 in Case I
    force_amplitude: float   # harmonic side force, N
    force_frequency: float   # rad/s
    force_phase: float       # rad
    follower: float          # 1.0: follower force, 0.0: horizontal
    force_heading: float     # heading of the side force, rad from x towards y
    ext_fx: float            # additional force on the payload, N, +x
    ext_fy: float            # +y
    ext_fz: float            # +z (down)
    accel_x: float           # suspension point acceleration, m/s^2, +x
    accel_y: float           # +y
    accel_up: float          # upwards
    length: float            # cable length at t_ref, m
    length_rate: float       # m/s at t_ref
    length_accel: float      # m/s^2
    t_ref: float             # s
    # Moving absorber masses (retuning): the rates at t_ref, 0.0 while the masses are still.
    first_moment_rate: float = 0.0     # S' of body 2 / unit a, kg m/s
    first_moment_accel: float = 0.0    # S'', kg m/s^2, constant over the step
    inertia_rate: float = 0.0          # J', kg m^2/s
    inertia_accel: float = 0.0         # J'', kg m^2/s^2
    second_moment_rate: float = 0.0    # the same for the body of qb (= body 2's when spherical)
    second_moment_accel: float = 0.0
    second_inertia_rate: float = 0.0
    second_inertia_accel: float = 0.0
    moving: float = 0.0                # 1.0: some rate above is not 0 (the terms are evaluated)


def _triple(name, value):
    try:
        values = tuple(value)
    except TypeError:
        raise ParameterError(name, value, 'three finite numbers (x, y, z)') from None
    if len(values) != 3:
        raise ParameterError(name, value, 'three finite numbers (x, y, z)')
    return tuple(check_finite(name, v, 'three finite numbers (x, y, z)') for v in values)


def make_params(crane, force=None, *, heading=0.0, second_unit=False, force_heading=0.0,
                ext_force=(0.0, 0.0, 0.0), suspension_accel=(0.0, 0.0, 0.0), length=None,
                length_rate=0.0, length_accel=0.0, t_ref=0.0, motion=None):
    """
    Flat :class:`SpatialParams` of a planar :class:`~crane_absorber.model.Crane` in space.

    Parameters
    ----------
    crane : Crane
        The crane; its absorber kind decides body 2 (see the module docstring).
    force : SideForce, optional
        The harmonic side force on the payload; its ``direction`` is kept (horizontal or
        follower), its heading is ``force_heading``.
    heading : float
        Heading of the tri-pendulum's plane, rad from the trolley axis x towards y (only for
        ``tri_pendulum`` and ``arms``; the other kinds are isotropic).
    second_unit : bool
        Add a second unit identical to the crane's absorber at ``heading + pi/2`` (its mass
        adds to the hub mass). Only for ``tri_pendulum`` and ``arms``.
    force_heading : float
        Heading of the side force, rad from x towards y: the wind's direction for a horizontal
        force, the swing direction the follower force pushes towards.
    ext_force : (float, float, float)
        Extra constant force on the payload (Fx, Fy, Fz), N, z pointing down.
    suspension_accel : (float, float, float)
        (a_x, a_y, a_up) of the suspension point, m/s^2; a_up is upwards.
    length, length_rate, length_accel, t_ref : float
        Hoist state at ``t_ref`` (as the planar :func:`crane_absorber.dynamics.make_params`).
    motion : Body2Motion, optional
        S, J and their rates at ``t_ref`` of body 2 (and of the second unit, which moves
        with the first) while the absorber masses move along their arms
        (:func:`crane_absorber.model.body2_motion`); default: still.

    Returns
    -------
    SpatialParams

    """
    if not isinstance(crane, Crane):
        raise ParameterError('crane', crane, 'a crane_absorber.model.Crane')
    heading = check_finite('heading', heading, 'a finite angle, rad')
    force_heading = check_finite('force_heading', force_heading, 'a finite angle, rad')
    if not isinstance(second_unit, bool):
        raise ParameterError('second_unit', second_unit, 'True or False')
    kind = crane.kind
    if second_unit and kind not in UNIT_KINDS:
        raise ParameterError('second_unit', second_unit,
                             'False for absorber kind ' + repr(kind) + ' (a second unit needs '
                             'one of ' + ', '.join(UNIT_KINDS) + ')')
    ext = _triple('ext_force', ext_force)
    acc = _triple('suspension_accel', suspension_accel)
    tb = crane.reduce()
    spherical = kind in SPHERICAL_KINDS
    has_a = tb.has_body2
    has_b = spherical or second_unit
    amp, freq, phase, follower = 0.0, 0.0, 0.0, 0.0
    if force is not None:
        amp, freq, phase = force.amplitude, force.frequency, force.phase
        follower = 1.0 if force.direction == 'follower' else 0.0
    if length is None:
        length = tb.cable_length
    p = SpatialParams(
        hub_mass=tb.hub_mass + (tb.absorber_mass if second_unit else 0.0),
        first_moment=tb.first_moment, inertia=tb.inertia if has_a else 1.0,
        second_moment=tb.first_moment if has_b else 0.0,
        second_inertia=tb.inertia if has_b else 1.0,
        has_a=1.0 if has_a else 0.0, has_b=1.0 if has_b else 0.0,
        spherical=1.0 if spherical else 0.0, heading=heading if kind in UNIT_KINDS else 0.0,
        c1=tb.suspension_damping, c2=tb.joint_damping if has_a else 0.0,
        c2_b=tb.joint_damping if has_b else 0.0,
        relative=1.0 if tb.relative_damping else 0.0, gravity=tb.gravity,
        payload_lever=tb.payload_lever, payload_on_body2=1.0 if tb.payload_on_body2 else 0.0,
        force_amplitude=amp, force_frequency=freq, force_phase=phase, follower=follower,
        force_heading=force_heading, ext_fx=ext[0], ext_fy=ext[1], ext_fz=ext[2],
        accel_x=acc[0], accel_y=acc[1], accel_up=acc[2],
        length=check_finite('length', length),
        length_rate=check_finite('length_rate', length_rate),
        length_accel=check_finite('length_accel', length_accel),
        t_ref=check_finite('t_ref', t_ref))
    if motion is not None and has_a:
        p = with_motion(p, motion)
    return p


def with_motion(p, motion):
    """
    Return ``p`` with S, J and rates of ``motion`` (a Body2Motion) for body 2 and unit b.

    Unit b (a second unit, or the spherical body's second angle) takes the same values where
    it is a body; ``moving`` is set when a rate is not 0.
    """
    b = 1.0 if p.has_b else 0.0
    moving = bool(motion.first_moment_rate or motion.first_moment_accel
                  or motion.inertia_rate or motion.inertia_accel)
    return p._replace(
        first_moment=motion.first_moment, inertia=motion.inertia,
        first_moment_rate=motion.first_moment_rate,
        first_moment_accel=motion.first_moment_accel, inertia_rate=motion.inertia_rate,
        inertia_accel=motion.inertia_accel,
        second_moment=motion.first_moment if p.has_b else p.second_moment,
        second_inertia=motion.inertia if p.has_b else p.second_inertia,
        second_moment_rate=b * motion.first_moment_rate,
        second_moment_accel=b * motion.first_moment_accel,
        second_inertia_rate=b * motion.inertia_rate,
        second_inertia_accel=b * motion.inertia_accel, moving=1.0 if moving else 0.0)


def stack_params(params_list):
    """
    Stack several :class:`SpatialParams` into one whose fields are 1-D arrays (a batch).

    Every crane of a batch must have the same kind of body 2 (spherical or not); ``moving``
    is 1.0 when one crane's masses move.
    """
    params_list = list(params_list)
    if not params_list:
        raise ParameterError('params_list', params_list, 'at least one SpatialParams')
    kinds = {float(p.spherical) for p in params_list}
    if len(kinds) > 1:
        raise ParameterError('params_list', 'a mix of spherical and planar bodies 2',
                             'cranes of one body-2 kind (spherical: cable, below; planar: '
                             'none, tri_pendulum, arms)')
    fields = [np.array([getattr(p, f) for p in params_list], dtype=float)
              for f in SpatialParams._fields]
    fields[SpatialParams._fields.index('spherical')] = kinds.pop()
    moving = SpatialParams._fields.index('moving')
    fields[moving] = 1.0 if np.any(fields[moving]) else 0.0
    return SpatialParams(*fields)


def hoist_state(t, p):
    """Cable length, rate and acceleration (m, m/s, m/s^2) at time ``t``."""
    tau = t - p.t_ref
    return (p.length + p.length_rate * tau + 0.5 * p.length_accel * tau * tau,
            p.length_rate + p.length_accel * tau, p.length_accel)


def body2_state(t, p):
    """
    (S, S', S'', J, J') of body 2 (unit a) and of the body of qb at time ``t``.

    As the planar :func:`crane_absorber.dynamics.body2_state`: S quadratic in t - t_ref, J its
    second-order Taylor polynomial; the values as set when the rates are 0.
    """
    tau = t - p.t_ref
    return (p.first_moment + p.first_moment_rate * tau + 0.5 * p.first_moment_accel * tau * tau,
            p.first_moment_rate + p.first_moment_accel * tau, p.first_moment_accel,
            p.inertia + p.inertia_rate * tau + 0.5 * p.inertia_accel * tau * tau,
            p.inertia_rate + p.inertia_accel * tau,
            p.second_moment + p.second_moment_rate * tau
            + 0.5 * p.second_moment_accel * tau * tau,
            p.second_moment_rate + p.second_moment_accel * tau, p.second_moment_accel,
            p.second_inertia + p.second_inertia_rate * tau
            + 0.5 * p.second_inertia_accel * tau * tau,
            p.second_inertia_rate + p.second_inertia_accel * tau)


def from_planar_state(x):
    """
    Embed a planar state (th1, th2, th1', th2') in the plane x-z: (th1, 0, th2, 0, ...).

    The planar th2 is body 2's in-plane angle, or unit a's angle at heading 0.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != 4:
        raise ParameterError('x', f'an array of shape {x.shape}', 'shape (..., 4)')
    zero = np.zeros_like(x[..., 0])
    return np.stack([x[..., 0], zero, x[..., 1], zero, x[..., 2], zero, x[..., 3], zero],
                    axis=-1)


def to_planar_state(x):
    """Return the in-plane part (th1, qa, th1', qa') of spatial states, shape (..., 4)."""
    x = np.asarray(x, dtype=float)
    return x[..., [0, 2, 4, 6]]


def cable_direction(th, ps):
    """Return the unit vector e(th, ps) = (sin th, cos th sin ps, cos th cos ps)."""
    return (math.sin(th), math.cos(th) * math.sin(ps), math.cos(th) * math.cos(ps))
