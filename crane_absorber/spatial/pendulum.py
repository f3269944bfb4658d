r"""
The payload alone in space (a spherical pendulum on the hoist), integrated cheaply.

The live engine steps a baseline (the payload without absorber) beside every crane. In the
spatial model that baseline is the general 4-coordinate system with two placeholders; this
module integrates its two active coordinates (th1, ps1) with their closed-form rows (the
"payload alone" rows of docs/model.md, Spatial model)::

    th'' = (m g_e + F) . (cos th, -sin th sin ps, -sin th cos ps) / (m l)
           - sin th cos th ps'^2 - 2 (l'/l) th' - c1 th' / (m l^2)
    ps'' = (m g_e + F) . (0, cos ps, -sin ps) / (m l cos th)
           + 2 tan th th' ps' - 2 (l'/l) ps' - c1 ps' / (m l^2)

with g_e = (-a_x, -a_y, g + a_up) and F the side force (horizontal, or follower at its heading
in the frame of the cable) plus the extra force, from the same
:class:`~crane_absorber.spatial.model.SpatialParams` as the general model. The RK4 is the
spatial stepper's scheme on the same stages. It agrees with the general model to rounding
(``test/spatial/test_spatial_pendulum.py``), at about a quarter of its cost.
"""

import math

from crane_absorber.spatial.integrate import Stepper


def accelerations(t, th, ps, w, v, p):
    """Return (th'', ps'') of the payload alone at time ``t`` (floats)."""
    tau = t - p.t_ref
    length = p.length + p.length_rate * tau + 0.5 * p.length_accel * tau * tau
    rate = p.length_rate + p.length_accel * tau
    m = p.hub_mass
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ps), math.cos(ps)
    side = p.force_amplitude * math.sin(p.force_frequency * t + p.force_phase)
    ch, sh = math.cos(p.force_heading), math.sin(p.force_heading)
    fx, fy, fz = p.ext_fx, p.ext_fy, p.ext_fz
    if p.follower:     # heading fixed in the cable's frame: cos h de/dth + sin h (0, cp, -sp)
        fx += side * ch * ct
        fy += side * (-ch * st * sp + sh * cp)
        fz += side * (-ch * st * cp - sh * sp)
    else:
        fx += side * ch
        fy += side * sh
    ax = fx - m * p.accel_x
    ay = fy - m * p.accel_y
    az = fz + m * (p.gravity + p.accel_up)
    ml = m * length
    damp = p.c1 / (ml * length)
    hoist = 2.0 * rate / length
    th_acc = ((ax * ct - (ay * sp + az * cp) * st) / ml - st * ct * v * v
              - hoist * w - damp * w)
    ps_acc = ((ay * cp - az * sp) / (ml * ct) + 2.0 * (st / ct) * w * v
              - hoist * v - damp * v)
    return th_acc, ps_acc


def rk4_floats(t, x, h, p):
    """One RK4 step of the payload alone from the eight-component state ``x`` (floats)."""
    th, ps, w, v = x[0], x[1], x[4], x[5]
    hh = 0.5 * h
    k1w, k1v = accelerations(t, th, ps, w, v, p)
    u1w, u1v = w + hh * k1w, v + hh * k1v
    k2w, k2v = accelerations(t + hh, th + hh * w, ps + hh * v, u1w, u1v, p)
    u2w, u2v = w + hh * k2w, v + hh * k2v
    k3w, k3v = accelerations(t + hh, th + hh * u1w, ps + hh * u1v, u2w, u2v, p)
    u3w, u3v = w + h * k3w, v + h * k3v
    k4w, k4v = accelerations(t + h, th + h * u2w, ps + h * u2v, u3w, u3v, p)
    sixth = h / 6.0
    return (th + sixth * (w + 2.0 * (u1w + u2w) + u3w),
            ps + sixth * (v + 2.0 * (u1v + u2v) + u3v), x[2], x[3],
            w + sixth * (k1w + 2.0 * (k2w + k3w) + k4w),
            v + sixth * (k1v + 2.0 * (k2v + k3v) + k4v), 0.0, 0.0)


class PendulumStepper(Stepper):
    """
    Fixed-step RK4 of the payload alone: the spatial ``Stepper`` with this module's step.

    The state has the spatial model's eight components; qa and qb (placeholders) are carried
    as they are, with zero rates. Compiled: :func:`crane_absorber.spatial.kernels.
    pendulum_stepper`, generated from :func:`rk4_floats`.
    """

    KERNEL = 'pendulum_stepper'
    rk4 = staticmethod(rk4_floats)
