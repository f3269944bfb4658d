r"""
Equations of motion M(q) q'' = f of the spatial crane (derivation: docs/model.md).

Axes x (trolley), y (bridge), z (down); coordinates q = (th1, ps1, qa, qb) as in
:mod:`crane_absorber.spatial.model`::

    e(th, ps) = (sin th, cos th sin ps, cos th cos ps)        cable / link direction
    E = [de/dth, de/dps],  e' = E q',  e'' = E q'' + k(q, q')  (k: the velocity terms)

    r_H = r_O + l e1                                         the hub
    body 2: first moment S d, inertia J, d = e(qa, qb) (spherical: Cases I and II) or
            d = sin qa u + cos qa z, u = (cos heading, sin heading, 0) (a tri-pendulum unit)

Lagrange's equations of the point masses (sum of m (dr/dq)^T r'' = sum of (dr/dq)^T F) in the
frame of the suspension point, whose acceleration a_O enters as the effective gravity
g_e = g z - a_O on every mass::

    hub rows:  l E1^T [m_t r_H'' + sum S d''] = l E1^T [m_t g_e + F] - dR/dq1'
    body rows: D^T [S r_H'' + J d'']          = D^T [S g_e + lever F]  - dR/dq2'

    r_H'' = l E1 q1'' + l'' e1 + 2 l' e1' + l k1

R = 1/2 c1 |e1'|^2 + 1/2 c2 |w2 - rel w1|^2 (spherical body 2, w = e x e') or
1/2 c2 (qa' - rel n . w1)^2 (a unit on its bearing with axis n); F is the force on the payload
(at the hub, or at ``lever`` along body 2 in Case I). With ps1 = qb = 0 and no out-of-plane
input every out-of-plane term is an exact zero and the in-plane rows are the planar equations.

One implementation, :func:`accelerations_components`, serves one state (Python floats and the
``math`` module, for the live stepper) and batches (numpy arrays broadcast over parameter sets),
as in the planar :mod:`crane_absorber.dynamics`; the 4x4 system is solved by symmetric Gaussian
elimination written out on the components (:func:`solve_symmetric`), which serves both;
:func:`system` is written component by component with the Cardan identities, so that the live
stepper does no vector bookkeeping (:func:`energy` keeps the vector form of T and V).
"""

from crane_absorber.spatial.model import body2_state, hoist_state
import numpy as np


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _lin(*terms):
    """Sum of coefficient * vector over ``terms`` = ((c, v), ...)."""
    c, v = terms[0]
    out = [c * v[0], c * v[1], c * v[2]]
    for c, v in terms[1:]:
        out[0] = out[0] + c * v[0]
        out[1] = out[1] + c * v[1]
        out[2] = out[2] + c * v[2]
    return out


def sphere_frame(th, ps, w, v, sin=np.sin, cos=np.cos):
    """
    Direction, Jacobian columns and velocity terms of e(th, ps) at rates (w, v).

    Returns
    -------
    e, e_th, e_ps, u_ps, kappa : tuples of 3
        e, de/dth, de/dps = cos th u_ps (u_ps the unit vector along it), and
        kappa = e'' - E q'' (the part of e'' quadratic in the rates).

    """
    st, ct, sp, cp = sin(th), cos(th), sin(ps), cos(ps)
    zero = 0.0 * st
    e = (st, ct * sp, ct * cp)
    e_th = (ct, -st * sp, -st * cp)
    u_ps = (zero, cp, -sp)
    e_ps = (zero, ct * cp, -ct * sp)
    down = (zero, sp, cp)
    kappa = _lin((-w * w, e), (-2.0 * st * w * v, u_ps), (-ct * v * v, down))
    return e, e_th, e_ps, u_ps, kappa


def unit_frame(q, w, heading, sin=np.sin, cos=np.cos):
    """Direction, Jacobian column, velocity term and bearing axis of a planar unit."""
    sq, cq = sin(q), cos(q)
    ch, sh = cos(heading), sin(heading)
    zero = 0.0 * sq
    d = (sq * ch, sq * sh, cq)
    d_q = (cq * ch, cq * sh, -sq)
    kappa = (-w * w * d[0], -w * w * d[1], -w * w * d[2])
    axis = (-sh + zero, ch + zero, zero)
    return d, d_q, kappa, axis


def system(t, th1, ps1, qa, qb, w1, v1, wa, wb, p, sin, cos):
    """
    Upper triangle of M and the right-hand side f of M(q) q'' = f, on the components.

    Floats with ``math.sin``/``math.cos`` or arrays with ``np.sin``/``np.cos``. Written out
    component by component with the identities of the Cardan direction (docs/model.md):
    E^T E = diag(1, cos^2 th), e x de/dth = u_ps, e x de/dps = -cos th de/dth.

    Returns
    -------
    mass : tuple of 10
        (M00, M01, M02, M03, M11, M12, M13, M22, M23, M33).
    rhs : tuple of 4

    """
    tau = t - p.t_ref
    l = p.length + p.length_rate * tau + 0.5 * p.length_accel * tau * tau  # noqa: E741
    dl = p.length_rate + p.length_accel * tau
    ddl = p.length_accel
    m, S, J, Sb, Jb = p.hub_mass, p.first_moment, p.inertia, p.second_moment, p.second_inertia
    moving = p.moving
    if moving:      # absorber masses moving along their arms: S, J of time, and their rates
        S, dS, ddS, J, dJ, Sb, dSb, ddSb, Jb, dJb = body2_state(t, p)
    rel = p.relative
    # The cable: e1, a1 = de1/dth1, b1 = de1/dps1 = c1 u1, its rate and velocity terms.
    st, ct, sp, cp = sin(th1), cos(th1), sin(ps1), cos(ps1)
    e1x, e1y, e1z = st, ct * sp, ct * cp
    a1x, a1y, a1z = ct, -st * sp, -st * cp
    u1y, u1z = cp, -sp                                  # u1x = 0
    b1y, b1z = ct * cp, -ct * sp                        # b1x = 0
    de1x, de1y, de1z = w1 * a1x, w1 * a1y + v1 * b1y, w1 * a1z + v1 * b1z
    ww, wv2, vv = w1 * w1, 2.0 * st * w1 * v1, ct * v1 * v1
    k1x = -ww * e1x
    k1y = -ww * e1y - wv2 * u1y - vv * sp
    k1z = -ww * e1z - wv2 * u1z - vv * cp
    om1x, om1y, om1z = -v1 * ct * a1x, w1 * u1y - v1 * ct * a1y, w1 * u1z - v1 * ct * a1z
    if p.spherical:
        s2, c2, sq, cq = sin(qa), cos(qa), sin(qb), cos(qb)
        dx, dy, dz = s2, c2 * sq, c2 * cq
        dax, day, daz = c2, -s2 * sq, -s2 * cq
        uby, ubz = cq, -sq
        dbx, dby, dbz = 0.0 * s2, c2 * cq, -c2 * sq
        ww, wv2, vv = wa * wa, 2.0 * s2 * wa * wb, c2 * wb * wb
        kax = kbx = -ww * dx
        kay = kby = -ww * dy - wv2 * uby - vv * sq
        kaz = kbz = -ww * dz - wv2 * ubz - vv * cq
        sx, sy, sz = S * kax, S * kay, S * kaz
        # w2 = d x d' = wa ub - wb c2 da; rho = w2 - rel w1
        rx = -wb * c2 * dax - rel * om1x
        ry = wa * uby - wb * c2 * day - rel * om1y
        rz = wa * ubz - wb * c2 * daz - rel * om1z
        damp_a = p.c2 * (uby * ry + ubz * rz)                     # (d x da) . rho
        damp_b = -p.c2_b * c2 * (dax * rx + day * ry + daz * rz)  # (d x db) . rho
        bx, by, bz = p.c2 * rx, p.c2 * ry, p.c2 * rz
        m22, m23, m33 = J, 0.0, Jb * c2 * c2
        fol_ax, fol_ay, fol_az, fol_uy, fol_uz = dax, day, daz, uby, ubz
        if moving:
            # S'' d + 2 S' d' on the hub rows; J' D^T d' = (J' qa', J' cos^2 qa qb') on body 2's.
            d1x, d1y, d1z = wa * dax + wb * dbx, wa * day + wb * dby, wa * daz + wb * dbz
            sx = sx + ddS * dx + 2.0 * dS * d1x
            sy = sy + ddS * dy + 2.0 * dS * d1y
            sz = sz + ddS * dz + 2.0 * dS * d1z
            damp_a = damp_a + dJ * wa
            damp_b = damp_b + dJb * c2 * c2 * wb
    else:
        ch, sh = cos(p.heading), sin(p.heading)
        sa, ca, sb, cb = sin(qa), cos(qa), sin(qb), cos(qb)
        # unit a in the plane (ch, sh, 0), unit b in (-sh, ch, 0); bearing axes na, nb.
        dax, day, daz = ca * ch, ca * sh, -sa
        dbx, dby, dbz = -cb * sh, cb * ch, -sb
        kax, kay, kaz = -wa * wa * sa * ch, -wa * wa * sa * sh, -wa * wa * ca
        kbx, kby, kbz = wb * wb * sb * sh, -wb * wb * sb * ch, -wb * wb * cb
        sx, sy, sz = S * kax + Sb * kbx, S * kay + Sb * kby, S * kaz + Sb * kbz
        rho_a = wa - rel * (-sh * om1x + ch * om1y)
        rho_b = wb - rel * (-ch * om1x - sh * om1y)
        damp_a = p.c2 * rho_a
        damp_b = p.c2_b * rho_b
        ga, gb = p.c2 * rho_a, p.c2_b * rho_b
        bx, by, bz = -sh * ga - ch * gb, ch * ga - sh * gb, 0.0 * ga
        m22, m23, m33 = J, 0.0, Jb
        fol_ax = fol_ay = fol_az = fol_uy = fol_uz = 0.0
        if moving:
            # S'' d + 2 S' d' of both units on the hub rows; J' qa' (J' qb') on their own.
            sx = sx + ddS * sa * ch + 2.0 * dS * wa * dax - ddSb * sb * sh + 2.0 * dSb * wb * dbx
            sy = sy + ddS * sa * sh + 2.0 * dS * wa * day + ddSb * sb * ch + 2.0 * dSb * wb * dby
            sz = sz + ddS * ca + 2.0 * dS * wa * daz + ddSb * cb + 2.0 * dSb * wb * dbz
            damp_a = damp_a + dJ * wa
            damp_b = damp_b + dJb * wb
    # The force on the payload: horizontal, or the heading fixed in the payload cable's frame.
    f = p.force_amplitude * sin(p.force_frequency * t + p.force_phase)
    fch, fsh = cos(p.force_heading), sin(p.force_heading)
    fol, on2 = p.follower, p.payload_on_body2
    tx = a1x + on2 * (fol_ax - a1x)
    ty = a1y + on2 * (fol_ay - a1y)
    tz = a1z + on2 * (fol_az - a1z)
    vy = u1y + on2 * (fol_uy - u1y)
    vz = u1z + on2 * (fol_uz - u1z)
    hor = 1.0 - fol
    fx = p.ext_fx + f * (fol * fch * tx + hor * fch)
    fy = p.ext_fy + f * (fol * (fch * ty + fsh * vy) + hor * fsh)
    fz = p.ext_fz + f * fol * (fch * tz + fsh * vz)
    gx, gy, gz = -p.accel_x, -p.accel_y, p.gravity + p.accel_up
    # r_H'' - l E1 q1''
    rx_, ry_, rz_ = (ddl * e1x + 2.0 * dl * de1x + l * k1x, ddl * e1y + 2.0 * dl * de1y
                     + l * k1y, ddl * e1z + 2.0 * dl * de1z + l * k1z)
    hx, hy, hz = m * (gx - rx_) - sx + fx, m * (gy - ry_) - sy + fy, m * (gz - rz_) - sz + fz
    f_th = (l * (a1x * hx + a1y * hy + a1z * hz) - p.c1 * w1
            + rel * (u1y * by + u1z * bz))
    f_ps = (l * ct * (u1y * hy + u1z * hz) - p.c1 * ct * ct * v1
            - rel * ct * (a1x * bx + a1y * by + a1z * bz))
    lever = p.payload_lever
    gx_, gy_, gz_ = gx - rx_, gy - ry_, gz - rz_
    f_a = p.has_a * (dax * (S * gx_ - J * kax + lever * fx) + day * (S * gy_ - J * kay
                     + lever * fy) + daz * (S * gz_ - J * kaz + lever * fz) - damp_a)
    f_b = p.has_b * (dbx * (Sb * gx_ - Jb * kbx + lever * fx) + dby * (Sb * gy_ - Jb * kby
                     + lever * fy) + dbz * (Sb * gz_ - Jb * kbz + lever * fz) - damp_b)
    ml2 = m * l * l
    lS, lSb = l * S, l * Sb
    mass = (ml2, 0.0 * st, lS * (a1x * dax + a1y * day + a1z * daz),
            lSb * (a1x * dbx + a1y * dby + a1z * dbz), ml2 * ct * ct,
            lS * (b1y * day + b1z * daz), lSb * (b1y * dby + b1z * dbz), m22, m23, m33)
    return mass, (f_th, f_ps, f_a, f_b)


def solve_symmetric(mass, rhs):
    """
    Solve M q'' = f for a symmetric positive definite 4x4 M given by its upper triangle.

    Gaussian elimination without pivoting (M is a kinetic-energy matrix), written on the
    components so that it serves floats and arrays alike.
    """
    m00, m01, m02, m03, m11, m12, m13, m22, m23, m33 = mass
    f0, f1, f2, f3 = rhs
    r1, r2, r3 = m01 / m00, m02 / m00, m03 / m00
    m11, m12, m13 = m11 - r1 * m01, m12 - r1 * m02, m13 - r1 * m03
    m22, m23, m33 = m22 - r2 * m02, m23 - r2 * m03, m33 - r3 * m03
    f1, f2, f3 = f1 - r1 * f0, f2 - r2 * f0, f3 - r3 * f0
    r2, r3 = m12 / m11, m13 / m11
    m22, m23, m33 = m22 - r2 * m12, m23 - r2 * m13, m33 - r3 * m13
    f2, f3 = f2 - r2 * f1, f3 - r3 * f1
    r3 = m23 / m22
    m33 = m33 - r3 * m23
    f3 = f3 - r3 * f2
    x3 = f3 / m33
    x2 = (f2 - m23 * x3) / m22
    x1 = (f1 - m12 * x2 - m13 * x3) / m11
    x0 = (f0 - m01 * x1 - m02 * x2 - m03 * x3) / m00
    return x0, x1, x2, x3


def accelerations_components(t, th1, ps1, qa, qb, w1, v1, wa, wb, p, sin, cos):
    """
    Generalised accelerations (th1'', ps1'', qa'', qb''): the one equation of motion.

    Floats with ``math.sin``/``math.cos`` (the live stepper) or arrays with
    ``np.sin``/``np.cos`` (the batch): the same expression.
    """
    return solve_symmetric(*system(t, th1, ps1, qa, qb, w1, v1, wa, wb, p, sin, cos))


def equations(t, x, p):
    """
    Mass matrix and right-hand side of M(q) q'' = f at states ``x``.

    Parameters
    ----------
    t : float
        Time, s.
    x : array_like, shape (..., 8)
        States (q, q'), rad and rad/s.
    p : SpatialParams
        Parameters (see :func:`crane_absorber.spatial.model.make_params`).

    Returns
    -------
    mass : ndarray, shape (..., 4, 4)
    rhs : ndarray, shape (..., 4)

    """
    x = np.asarray(x, dtype=float)
    upper, rhs = system(t, *(x[..., i] for i in range(8)), p, np.sin, np.cos)
    index = ((0, 1, 2, 3), (1, 4, 5, 6), (2, 5, 7, 8), (3, 6, 8, 9))
    flat = np.broadcast_arrays(*(upper[k] for row in index for k in row), *rhs)
    shape = flat[0].shape
    mass = np.stack(flat[:16], axis=-1).reshape(shape + (4, 4))
    return mass, np.stack(flat[16:], axis=-1)


def accelerations(t, x, p):
    """
    Generalised accelerations q'' = (th1'', ps1'', qa'', qb''), shape (..., 4).

    ``x`` of shape (..., 8), ``p`` a :class:`~crane_absorber.spatial.model.SpatialParams`
    with scalar fields or fields broadcastable against ``x[..., 0]``.
    """
    x = np.asarray(x, dtype=float)
    acc = accelerations_components(t, *(x[..., i] for i in range(8)), p, np.sin, np.cos)
    return np.stack(np.broadcast_arrays(*acc), axis=-1)


def dynamics(t, x, p):
    """
    State derivative dx/dt of the spatial crane, shape like ``x`` (..., 8).

    Parameters
    ----------
    t : float
        Time, s.
    x : array_like, shape (..., 8)
        States (th1, ps1, qa, qb, th1', ps1', qa', qb'), rad and rad/s.
    p : SpatialParams
        Scalar parameters, or fields broadcastable against ``x[..., 0]`` (a batch).

    """
    x = np.asarray(x, dtype=float)
    acc = accelerations(t, x, p)
    rates = np.broadcast_to(x[..., 4:], acc.shape)
    return np.concatenate([rates, acc], axis=-1)


def energy(x, p, t=0.0):
    """
    Kinetic plus potential energy, J, at a still suspension point and fixed cable length.

    T = 1/2 m_t l^2 |e1'|^2 + l e1' . sum (S d' + S' d) + 1/2 sum J |d'|^2,
    V = -g (m_t l e1_z + sum S d_z), with S, S', J at ``t`` (moving masses); the masses' own
    1/2 m h'^2 along their arms, a function of time alone, is not in. Works for one state or
    a batch.
    """
    x = np.asarray(x, dtype=float)
    th1, ps1, qa, qb, w1, v1, wa, wb = (x[..., i] for i in range(8))
    l = hoist_state(t, p)[0]  # noqa: E741 (the cable length l)
    S, dS, _, J, _, Sb, dSb, _, Jb, _ = body2_state(t, p)
    e1, a1, b1, _, _ = sphere_frame(th1, ps1, w1, v1)
    de1 = _lin((w1, a1), (v1, b1))
    if p.spherical:
        d2, da, db, _, _ = sphere_frame(qa, qb, wa, wb)
        dd2 = _lin((wa, da), (wb, db))
        moment_rate = _lin((S, dd2), (dS, d2))
        spin = 0.5 * J * _dot(dd2, dd2)
        moment_z = S * d2[2]
    else:
        dA, da, _, _ = unit_frame(qa, wa, p.heading)
        dB, db, _, _ = unit_frame(qb, wb, p.heading + 0.5 * np.pi)
        moment_rate = _lin((S * wa, da), (Sb * wb, db), (dS, dA), (dSb, dB))
        spin = 0.5 * (p.has_a * J * wa * wa + p.has_b * Jb * wb * wb)
        moment_z = S * dA[2] + Sb * dB[2]
    kinetic = 0.5 * p.hub_mass * l * l * _dot(de1, de1) + l * _dot(de1, moment_rate) + spin
    potential = -p.gravity * (p.hub_mass * l * e1[2] + moment_z)
    return kinetic + potential


def payload_position(x, p, t=0.0):
    """Payload position (x, y, z) relative to the suspension point, m, z down."""
    x = np.asarray(x, dtype=float)
    l = hoist_state(t, p)[0]  # noqa: E741 (the cable length l)
    e1 = sphere_frame(x[..., 0], x[..., 1], 0.0, 0.0)[0]
    if p.spherical:
        d2 = sphere_frame(x[..., 2], x[..., 3], 0.0, 0.0)[0]
    else:
        d2 = (0.0, 0.0, 0.0)
    lever = p.payload_lever
    return tuple(l * a + lever * b for a, b in zip(e1, d2))


def payload_angles(x, p):
    """
    Return the payload's two sway angles (trolley direction, bridge direction), rad.

    The Cardan angles of the payload's own cable: (th1, ps1), or (th2, ps2) in Case I.
    """
    x = np.asarray(x, dtype=float)
    if p.payload_on_body2:
        return x[..., 2], x[..., 3]
    return x[..., 0], x[..., 1]
