"""
The spatial model's float steps: what the Python steppers run and the compiled ones are made of.

One RK4 step on a state of eight Python floats, for the crane (:func:`rk4_floats`, on
:func:`crane_absorber.spatial.dynamics.accelerations_components`) and for the payload alone
(:func:`payload_rk4_floats`, on its closed-form rows :func:`payload_accelerations`, see
:mod:`crane_absorber.spatial.pendulum`). :mod:`crane_absorber.spatial.kernels` reads their
source and compiles it; :class:`crane_absorber.spatial.integrate.Stepper` and
:class:`crane_absorber.spatial.pendulum.PendulumStepper` run them where numba is not there.
Here, below both, so that neither the steppers nor the generator import each other.
"""

import math

from crane_absorber.spatial import dynamics


def rk4_floats(t, x, h, p):
    """
    One RK4 step on a state of eight Python floats: the spatial ``rk4_components`` written out.

    :func:`crane_absorber.spatial.integrate.rk4_components` (floats or arrays) with the same
    operations in the same order (so bit for bit the same result), without the
    generators and lists of the general form; the live stepper's step.
    """
    acc = dynamics.accelerations_components
    sin, cos = math.sin, math.cos
    hh = 0.5 * h
    q0, q1, q2, q3, w0, w1, w2, w3 = x
    a0, a1, a2, a3 = acc(t, q0, q1, q2, q3, w0, w1, w2, w3, p, sin, cos)
    u0, u1, u2, u3 = w0 + hh * a0, w1 + hh * a1, w2 + hh * a2, w3 + hh * a3
    b0, b1, b2, b3 = acc(t + hh, q0 + hh * w0, q1 + hh * w1, q2 + hh * w2, q3 + hh * w3,
                         u0, u1, u2, u3, p, sin, cos)
    v0, v1, v2, v3 = w0 + hh * b0, w1 + hh * b1, w2 + hh * b2, w3 + hh * b3
    c0, c1, c2, c3 = acc(t + hh, q0 + hh * u0, q1 + hh * u1, q2 + hh * u2, q3 + hh * u3,
                         v0, v1, v2, v3, p, sin, cos)
    z0, z1, z2, z3 = w0 + h * c0, w1 + h * c1, w2 + h * c2, w3 + h * c3
    d0, d1, d2, d3 = acc(t + h, q0 + h * v0, q1 + h * v1, q2 + h * v2, q3 + h * v3,
                         z0, z1, z2, z3, p, sin, cos)
    sixth = h / 6.0
    return (q0 + sixth * (w0 + 2.0 * (u0 + v0) + z0), q1 + sixth * (w1 + 2.0 * (u1 + v1) + z1),
            q2 + sixth * (w2 + 2.0 * (u2 + v2) + z2), q3 + sixth * (w3 + 2.0 * (u3 + v3) + z3),
            w0 + sixth * (a0 + 2.0 * (b0 + c0) + d0), w1 + sixth * (a1 + 2.0 * (b1 + c1) + d1),
            w2 + sixth * (a2 + 2.0 * (b2 + c2) + d2), w3 + sixth * (a3 + 2.0 * (b3 + c3) + d3))


def payload_accelerations(t, th, ps, w, v, p):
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


def payload_rk4_floats(t, x, h, p):
    """One RK4 step of the payload alone from the eight-component state ``x`` (floats)."""
    th, ps, w, v = x[0], x[1], x[4], x[5]
    hh = 0.5 * h
    k1w, k1v = payload_accelerations(t, th, ps, w, v, p)
    u1w, u1v = w + hh * k1w, v + hh * k1v
    k2w, k2v = payload_accelerations(t + hh, th + hh * w, ps + hh * v, u1w, u1v, p)
    u2w, u2v = w + hh * k2w, v + hh * k2v
    k3w, k3v = payload_accelerations(t + hh, th + hh * u1w, ps + hh * u1v, u2w, u2v, p)
    u3w, u3v = w + h * k3w, v + h * k3v
    k4w, k4v = payload_accelerations(t + h, th + h * u2w, ps + h * u2v, u3w, u3v, p)
    sixth = h / 6.0
    return (th + sixth * (w + 2.0 * (u1w + u2w) + u3w),
            ps + sixth * (v + 2.0 * (u1v + u2v) + u3v), x[2], x[3],
            w + sixth * (k1w + 2.0 * (k2w + k3w) + k4w),
            v + sixth * (k1v + 2.0 * (k2v + k3v) + k4v), 0.0, 0.0)
