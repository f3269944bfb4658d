"""
The swing of a spatial cable (or link) at its Cardan angles: its angle and its swing key.

The angle is measured from the vertical; the key is what the steady engines track.

Both steady engines measure from here: the numpy tracker of :mod:`.steady` calls these
functions, and the vectorised kernel (:mod:`.vector`) is generated from the source of
:func:`swing_key` (and of :func:`axis_measure`, the per-axis measures of a spatial map).
``steady`` re-exports the names.
"""

import numpy as np


def swing_angle(th, ps):
    """
    Angle between a cable (or link) at Cardan angles (th, ps) and the vertical, rad.

    atan2(|horizontal part of e|, e_z): independent of the chart and of the heading,
    |th| in the plane, sqrt(th^2 + ps^2) for small swings.
    """
    st, ct = np.sin(th), np.cos(th)
    horizontal = np.sqrt(st * st + (ct * np.sin(ps)) ** 2)
    return np.arctan2(horizontal, ct * np.cos(ps))


def swing_key(th, ps, w, v, sin, cos):
    """
    Swing key of a cable (or link) at Cardan angles (th, ps) and rates (w, v), and its rate.

    The key is sin^2 of the swing angle while the cable points below the suspension, 2 minus
    that above it: monotone in the swing angle (:func:`key_angle` inverts it), accurate to
    rounding for small swings, and made of the sin and cos of the two angles alone. Its rate
    is -2 |e_z| e_z' (e_z = cos th cos ps). Floats with ``math`` or arrays with numpy; the
    spatial steady kernel is generated from this source.
    """
    st, ct, sp, cp = sin(th), cos(th), sin(ps), cos(ps)
    side = ct * sp
    hor = st * st + side * side
    ez = ct * cp
    key = hor + (ez < 0.0) * (2.0 - 2.0 * hor)
    ez_rate = -(st * cp * w) - side * v
    return key, -2.0 * abs(ez) * ez_rate


def axis_measure(th, ps, w, v, sin, cos):
    """
    Return the measures along x and along y of a cable (or link) at (th, ps), rates (w, v).

    Returns ``(x, x_rate, y, y_rate)``: along x the angle th itself (the asin of the cable
    direction's x component: the planar model's angle), along y the direction's y component
    cos th sin ps (its asin is the angle of the horizontal excursion along y over the cable
    length). Neither is above the swing angle. Floats with ``math`` or arrays with numpy; the
    spatial steady kernel is generated from this source.
    """
    st, ct, sp, cp = sin(th), cos(th), sin(ps), cos(ps)
    return th, w, ct * sp, ct * cp * v - st * sp * w


def key_angle(key):
    """Return the swing angle, rad, of a swing key (:func:`swing_key`), arrays or floats."""
    key = np.asarray(key, dtype=float)
    low = np.arcsin(np.sqrt(np.clip(key, 0.0, 1.0)))
    high = np.pi - np.arcsin(np.sqrt(np.clip(2.0 - key, 0.0, 1.0)))
    return np.where(key <= 1.0, low, high)
