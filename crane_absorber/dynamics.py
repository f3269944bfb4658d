"""
Equations of motion M(q) q'' = f of the two-body crane model.

Coordinates and signs (see :mod:`crane_absorber.model` for the sketch)::

    q = (th1, th2): absolute angles of the cable and of body 2 from the downward vertical,
    positive towards +x; y points down; c = cos(th1 - th2), s = sin(th1 - th2).

    T = 1/2 m_t (l'^2 + l^2 th1'^2) + S th2' (l' s + l th1' c) + 1/2 J th2'^2
    V = -m_t g l cos th1 - S g cos th2

    m_t l^2 th1'' + S l c th2'' = -S l s th2'^2 - 2 m_t l l' th1' - m_t (g + a_up) l sin th1
                                  - m_t a_x l cos th1 - dR/dth1' + Q1
                                  - 2 S' l c th2' + S'' l s
    S l c th1'' + J th2''       =  S l s th1'^2 - 2 S l' c th1' - S l'' s - S (g + a_up) sin th2
                                  - S a_x cos th2 - dR/dth2' + Q2 - J' th2'

l(t) is the hoisted cable length; S(t), J(t) change while absorber masses move along their arms
(retuning; T then has the term S' (l' c - l th1' s), docs/model.md *Moving absorber masses*),
with S', S'', J' from :func:`body2_state` (all zero while the masses are still); (a_x, a_up)
the suspension point's horizontal and upward acceleration. Damping by a Rayleigh function,
absolute (c1 th1'^2 + c2 th2'^2)/2 or relative (c1 th1'^2 + c2 (th2' - th1')^2)/2. A force
(Fx, Fy) (y down) on the payload at lever r along body 2 does the virtual work
Q1 = l (Fx cos th1 - Fy sin th1), Q2 = r (Fx cos th2 - Fy sin th2).

With the absorber *locked* the relative angle th2 - th1 is frozen and the two equations add up
to one for the rigid body.

One implementation, :func:`accelerations`, serves a single state (Python floats and the
``math`` module, fast for the live loop) and a batch (numpy arrays broadcast over parameter
sets): see :func:`dynamics` and :func:`dynamics_batch`.
"""

import math
from typing import NamedTuple

import numpy as np


class Params(NamedTuple):
    """
    Flat numeric parameters of the two-body model; floats or broadcastable arrays.

    Flags are 0.0 / 1.0 so that one arithmetic expression serves scalars and arrays.
    """

    hub_mass: float
    first_moment: float
    inertia: float          # J; 1.0 stands in when there is no body 2 (th2'' is then 0)
    c1: float
    c2: float
    relative: float         # 1.0: relative absorber damping
    gravity: float
    payload_lever: float
    payload_on_body2: float
    force_amplitude: float  # harmonic side force, N
    force_frequency: float  # rad/s
    force_phase: float      # rad
    follower: float         # 1.0: follower force, 0.0: horizontal
    ext_fx: float           # additional force on the payload, +x, N
    ext_fy: float           # additional force on the payload, +y (down), N
    accel_x: float          # suspension point acceleration, +x, m/s^2
    accel_up: float         # suspension point acceleration, up, m/s^2
    length: float           # cable length at t_ref, m
    length_rate: float      # m/s at t_ref
    length_accel: float     # m/s^2, constant over the step
    t_ref: float            # s
    locked: float           # 1.0: absorber locked rigid to the cable
    first_moment_rate: float = 0.0   # S' at t_ref, kg m/s (masses moving along their arms)
    first_moment_accel: float = 0.0  # S'', kg m/s^2, constant over the step
    inertia_rate: float = 0.0        # J' at t_ref, kg m^2/s
    inertia_accel: float = 0.0       # J'' at t_ref, kg m^2/s^2


MOTION_FIELDS = ('first_moment_rate', 'first_moment_accel', 'inertia_rate', 'inertia_accel')
"""The :class:`Params` fields of moving absorber masses: all 0.0 while the masses are still."""


def masses_move(p):
    """Return True when the (scalar) parameters ``p`` have moving absorber masses."""
    return bool(p.first_moment_rate or p.first_moment_accel or p.inertia_rate
                or p.inertia_accel)


def make_params(two_body, force=None, *, ext_force=(0.0, 0.0), suspension_accel=(0.0, 0.0),
                length=None, length_rate=0.0, length_accel=0.0, t_ref=0.0, locked=False,
                motion=None):
    """
    Flat :class:`Params` from a :class:`~crane_absorber.model.TwoBody` and its inputs.

    Parameters
    ----------
    two_body : TwoBody
        The reduced model of the crane.
    force : SideForce, optional
        The harmonic side force (none when omitted).
    ext_force : (float, float)
        Extra force on the payload (Fx, Fy), N, y pointing down.
    suspension_accel : (float, float)
        (a_x, a_up) of the suspension point, m/s^2.
    length, length_rate, length_accel : float
        Hoist state at ``t_ref``; ``length`` defaults to the model's cable length.
    t_ref : float
        Time of the hoist state, s.
    locked : bool
        Absorber locked rigid to the cable.
    motion : Body2Motion, optional
        Body 2's S, J and their rates at ``t_ref`` while its masses move along their arms
        (:func:`crane_absorber.model.body2_motion`); default: the two-body model's S and J,
        still.

    """
    tb = two_body
    amp, freq, phase, follower = 0.0, 0.0, 0.0, 0.0
    if force is not None:
        amp, freq, phase = force.amplitude, force.frequency, force.phase
        follower = 1.0 if force.direction == 'follower' else 0.0
    p = Params(
        hub_mass=tb.hub_mass, first_moment=tb.first_moment,
        inertia=tb.inertia if tb.has_body2 else 1.0, c1=tb.suspension_damping,
        c2=tb.joint_damping if tb.has_body2 else 0.0,
        relative=1.0 if tb.relative_damping else 0.0, gravity=tb.gravity,
        payload_lever=tb.payload_lever, payload_on_body2=1.0 if tb.payload_on_body2 else 0.0,
        force_amplitude=amp, force_frequency=freq, force_phase=phase, follower=follower,
        ext_fx=float(ext_force[0]), ext_fy=float(ext_force[1]),
        accel_x=float(suspension_accel[0]), accel_up=float(suspension_accel[1]),
        length=tb.cable_length if length is None else float(length),
        length_rate=float(length_rate), length_accel=float(length_accel), t_ref=float(t_ref),
        locked=1.0 if (locked and tb.has_body2) else 0.0)
    if motion is not None and tb.has_body2:
        p = with_motion(p, motion)
    return p


def with_motion(p, motion):
    """Return ``p`` with body 2's S, J and rates of ``motion`` (a Body2Motion)."""
    return p._replace(first_moment=motion.first_moment, inertia=motion.inertia,
                      first_moment_rate=motion.first_moment_rate,
                      first_moment_accel=motion.first_moment_accel,
                      inertia_rate=motion.inertia_rate, inertia_accel=motion.inertia_accel)


def stack_params(params_list):
    """Stack several :class:`Params` into one whose fields are 1-D arrays (a batch)."""
    return Params(*(np.array([getattr(p, f) for p in params_list], dtype=float)
                    for f in Params._fields))


def hoist_state(t, p):
    """Cable length, rate and acceleration (m, m/s, m/s^2) at time ``t``."""
    tau = t - p.t_ref
    return (p.length + p.length_rate * tau + 0.5 * p.length_accel * tau * tau,
            p.length_rate + p.length_accel * tau, p.length_accel)


def body2_state(t, p):
    """
    Body 2's (S, S', S'', J, J') at time ``t`` while its masses move along their arms.

    S is quadratic in the time from ``t_ref`` (S'' constant over the step), J its second-order
    Taylor polynomial about ``t_ref``; both are S and J exactly when the rates are zero.
    """
    tau = t - p.t_ref
    return (p.first_moment + p.first_moment_rate * tau + 0.5 * p.first_moment_accel * tau * tau,
            p.first_moment_rate + p.first_moment_accel * tau, p.first_moment_accel,
            p.inertia + p.inertia_rate * tau + 0.5 * p.inertia_accel * tau * tau,
            p.inertia_rate + p.inertia_accel * tau)


def side_force(t, th1, th2, p, sin, cos):
    """Total force (Fx, Fy) on the payload, N, y down."""
    f = p.force_amplitude * sin(p.force_frequency * t + p.force_phase)
    link = th1 + p.payload_on_body2 * (th2 - th1)
    fol = p.follower
    fx = p.ext_fx + f * (fol * cos(link) + (1.0 - fol))
    fy = p.ext_fy - f * fol * sin(link)
    return fx, fy


def accelerations(t, th1, th2, w1, w2, p, sin, cos):
    """
    Angular accelerations ``(th1'', th2'')`` of the crane: the one equation of motion.

    Floats with ``math.sin``/``math.cos`` or arrays with ``np.sin``/``np.cos``: the same
    expression serves the live stepper, the batch integrator and the linearisation.
    """
    l, dl, ddl = hoist_state(t, p)
    S, dS, ddS, J, dJ = body2_state(t, p)
    m = p.hub_mass
    sin1, cos1, sin2, cos2 = sin(th1), cos(th1), sin(th2), cos(th2)
    c = cos1 * cos2 + sin1 * sin2    # cos(th1 - th2)
    s = sin1 * cos2 - cos1 * sin2    # sin(th1 - th2)
    ge = p.gravity + p.accel_up
    ax = p.accel_x
    fx, fy = side_force(t, th1, th2, p, sin, cos)
    rel = p.relative
    damp1 = p.c1 * w1 - rel * p.c2 * (w2 - w1)
    damp2 = p.c2 * (w2 - rel * w1)
    f1 = (-S * l * s * w2 * w2 - 2.0 * m * l * dl * w1 - m * l * (ge * sin1 + ax * cos1)
          - damp1 + l * (fx * cos1 - fy * sin1) + l * (ddS * s - 2.0 * dS * c * w2))
    f2 = (S * l * s * w1 * w1 - 2.0 * S * dl * c * w1 - S * ddl * s - S * (ge * sin2 + ax * cos2)
          - damp2 + p.payload_lever * (fx * cos2 - fy * sin2) - dJ * w2)
    m11 = m * l * l
    m12 = S * l * c
    det = m11 * J - m12 * m12
    a1 = (J * f1 - m12 * f2) / det
    a2 = (m11 * f2 - m12 * f1) / det
    lock = p.locked
    a_rigid = (f1 + f2) / (m11 + 2.0 * m12 + J)
    return a1 + lock * (a_rigid - a1), a2 + lock * (a_rigid - a2)


def dynamics(t, x, p):
    """
    State derivative of one crane, dx/dt for x = (th1, th2, th1', th2').

    Parameters
    ----------
    t : float
        Time, s.
    x : sequence of 4 floats
        rad, rad, rad/s, rad/s.
    p : Params
        Scalar parameters (see :func:`make_params`).

    Returns
    -------
    tuple of 4 floats

    """
    th1, th2, w1, w2 = x
    a1, a2 = accelerations(t, th1, th2, w1, w2, p, math.sin, math.cos)
    return (w1, w2, a1, a2)


def dynamics_batch(t, x, p):
    """
    State derivative of many cranes at once.

    Parameters
    ----------
    t : float or ndarray
        Time, s.
    x : ndarray, shape (..., 4)
        States (th1, th2, th1', th2').
    p : Params
        Fields broadcastable against ``x[..., 0]`` (see :func:`stack_params`).

    Returns
    -------
    ndarray, shape (..., 4)

    """
    x = np.asarray(x, dtype=float)
    a1, a2 = accelerations(t, x[..., 0], x[..., 1], x[..., 2], x[..., 3], p, np.sin, np.cos)
    return np.stack(np.broadcast_arrays(x[..., 2], x[..., 3], a1, a2), axis=-1)


def mass_matrix(x, p, t=0.0):
    """M(q), 2x2 ndarray, for a scalar state."""
    l = hoist_state(t, p)[0]  # noqa: E741 (the paper's cable length l)
    c = math.cos(x[0] - x[1])
    return np.array([[p.hub_mass * l * l, p.first_moment * l * c],
                     [p.first_moment * l * c, p.inertia]])


def energy(x, p, t=0.0):
    """
    Kinetic plus potential energy, J, at fixed cable length and a still suspension.

    With moving absorber masses S, S', J are taken at ``t`` and T has the term
    - S' l th1' sin(th1 - th2); the masses' own 1/2 m h'^2 along their arms (a function of
    time alone) is not in. Works for a scalar state or a batch (``x`` of shape (..., 4)).
    """
    x = np.asarray(x, dtype=float)
    th1, th2, w1, w2 = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
    l = hoist_state(t, p)[0]  # noqa: E741 (the paper's cable length l)
    S, dS, _, J, _ = body2_state(t, p)
    inertia = np.where(np.asarray(p.first_moment) > 0, J, 0.0)
    kinetic = (0.5 * p.hub_mass * l * l * w1 * w1 + S * l * np.cos(th1 - th2)
               * w1 * w2 + 0.5 * inertia * w2 * w2 - dS * l * np.sin(th1 - th2) * w1)
    potential = (-p.hub_mass * p.gravity * l * np.cos(th1)
                 - S * p.gravity * np.cos(th2))
    return kinetic + potential


def payload_position(x, two_body, length=None):
    """Payload (x, y) relative to the suspension point, m, y down."""
    l = two_body.cable_length if length is None else length  # noqa: E741
    th1, th2 = x[0], x[1]
    px, py = l * math.sin(th1), l * math.cos(th1)
    if two_body.payload_on_body2:
        px += two_body.payload_lever * math.sin(th2)
        py += two_body.payload_lever * math.cos(th2)
    return px, py


def payload_angle(x, two_body):
    """Angle of the payload's own cable from the vertical, rad."""
    return x[1] if two_body.payload_on_body2 else x[0]


def absorber_angle(x, two_body):
    """Swing angle of the absorber, rad: the cable angle in Case I, body 2 otherwise."""
    if not two_body.has_body2:
        return 0.0
    return x[0] if two_body.payload_on_body2 else x[1]
