"""
Free-decay fit: a sum of exponentially decaying sinusoids, after a stop or a push.

Model, with tau = t - t0::

    y(t) = c + sum_k A_k exp(-zeta_k omega_k tau) cos(omega_k sqrt(1 - zeta_k^2) tau + phi_k)

Initial poles come from ESPRIT on the data (the signal subspace of a Hankel matrix of the
samples, its shift invariance giving the poles; amplitudes by linear least squares), the
``max_modes`` largest physical ones kept; all parameters are then refined together by
``scipy.optimize.least_squares`` with the analytic Jacobian J. Intervals: covariance
s^2 (J^T J)^-1 with s^2 the residual variance, inflated by (1 + rho) / (1 - rho) for a
lag-one correlation rho > 0 of the residuals (AR(1) noise), times the 0.975 quantile of
Student's t with n - p degrees of freedom.
"""

import math

from crane_absorber.identification.results import Mode
import numpy as np
import scipy.optimize
import scipy.stats

HANKEL_ROWS = 200
"""Most rows of ESPRIT's Hankel matrix (its cost grows with rows^2 x samples)."""

EXTRA_ORDER = 8
"""Poles ESPRIT takes beyond two per mode (noise and offset go to them)."""


def esprit(y, rate, order, rows=None):
    """
    Poles and complex amplitudes of ``y`` by ESPRIT.

    Returns
    -------
    poles : ndarray, complex
        Continuous-time poles lambda (1/s), ``order`` of them.
    amplitudes : ndarray, complex
        ``y[j] ~ sum amplitudes * exp(poles * j / rate)``.

    """
    n = len(y)
    rows = rows or min(HANKEL_ROWS, n // 3)
    order = min(order, rows - 1)
    hankel = np.lib.stride_tricks.sliding_window_view(y, n - rows + 1)
    gram = hankel @ hankel.T
    _, vectors = np.linalg.eigh(gram)
    signal = vectors[:, ::-1][:, :order]
    shift = np.linalg.lstsq(signal[:-1], signal[1:], rcond=None)[0]
    z = np.linalg.eigvals(shift)
    z = z[np.abs(z) > 1e-12]
    vander = z[None, :] ** np.arange(n)[:, None]
    # Columns scaled to unit norm: a growing noise pole must not drown the others.
    norms = np.linalg.norm(vander, axis=0)
    amplitudes = np.linalg.lstsq(vander / norms, y.astype(complex), rcond=None)[0] / norms
    return np.log(z) * rate, amplitudes


def initial_modes(y, rate, max_modes):
    """``[(amplitude, phase, frequency, damping_ratio)]`` of the largest physical poles."""
    poles, amplitudes = esprit(y - y.mean(), rate, 2 * max_modes + EXTRA_ORDER)
    out = []
    steps = np.arange(len(y))
    for lam, amp in zip(poles, amplitudes):
        freq = abs(lam) / (2.0 * math.pi)
        if lam.imag <= 0 or not 0 < freq < 0.45 * rate:
            continue
        zeta = -lam.real / abs(lam)
        if -0.05 < zeta < 0.5:
            # Ranked by the energy of the pole's part of the record, not by its starting
            # amplitude: a spurious, quickly decaying pole may start large.
            energy = abs(amp) ** 2 * float(np.sum(np.exp(2.0 * lam.real * steps / rate)))
            out.append((energy, 2.0 * abs(amp), float(np.angle(amp)), freq, max(zeta, 1e-4)))
    out.sort(key=lambda m: -m[0])
    if not out:
        return out
    biggest = out[0][0]
    return [m[1:] for m in out if m[0] > 1e-3 * biggest][:max_modes]


def _model(p, tau):
    """Return ``(model, jacobian)`` of the parameter vector ``p`` at times ``tau``."""
    value = np.full_like(tau, p[0])
    jac = np.empty((len(tau), len(p)))
    jac[:, 0] = 1.0
    for k in range(1, len(p), 4):
        a, phi, f, zeta = p[k:k + 4]
        w = 2.0 * math.pi * f
        root = math.sqrt(max(1.0 - zeta * zeta, 1e-12))
        e = np.exp(-zeta * w * tau)
        arg = w * root * tau + phi
        c, s = np.cos(arg), np.sin(arg)
        value += a * e * c
        jac[:, k] = e * c
        jac[:, k + 1] = -a * e * s
        jac[:, k + 2] = 2.0 * math.pi * a * e * tau * (-zeta * c - root * s)
        jac[:, k + 3] = a * e * tau * w * (-c + s * zeta / root)
    return value, jac


def fit(t, y, rate, max_modes=2):
    """
    Fit decaying sinusoids to a free decay.

    Parameters
    ----------
    t, y : ndarray
        The span of the free decay (uniform samples); ``t[0]`` is t0.
    rate : float
        Sampling rate, Hz.
    max_modes : int
        Most modes fitted.

    Returns
    -------
    modes : list of Mode
        By decreasing amplitude (empty when ESPRIT finds no physical pole).
    fitted : ndarray
        The model at ``t``.

    """
    guesses = initial_modes(y, rate, max_modes)
    if not guesses:
        return [], np.zeros_like(y)
    tau = t - t[0]
    p0 = [float(y.mean())]
    low, high = [-np.inf], [np.inf]
    for a, phi, f, zeta in guesses:
        p0 += [a, phi, f, zeta]
        low += [0.0, -np.inf, 0.2 * f, -0.2]
        high += [np.inf, np.inf, min(5.0 * f, 0.5 * rate), 0.95]
    p0 = np.array(p0)
    p0 = np.clip(p0, np.array(low) + 1e-12, np.array(high) - 1e-12)
    result = scipy.optimize.least_squares(
        lambda p: _model(p, tau)[0] - y, p0, jac=lambda p: _model(p, tau)[1],
        bounds=(low, high), x_scale='jac', method='trf')
    p = result.x
    fitted, jac = _model(p, tau)
    residual = y - fitted
    dof = max(len(y) - len(p), 1)
    variance = float(residual @ residual) / dof
    rho = float(np.corrcoef(residual[:-1], residual[1:])[0, 1]) if len(y) > 3 else 0.0
    if math.isfinite(rho) and rho > 0:
        variance *= (1.0 + rho) / (1.0 - min(rho, 0.99))
    try:
        cov = variance * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        cov = np.full((len(p), len(p)), np.inf)
    half = scipy.stats.t.ppf(0.975, dof) * np.sqrt(np.abs(np.diag(cov)))
    modes = []
    for k in range(1, len(p), 4):
        a, _, f, zeta = p[k:k + 4]
        modes.append(Mode(float(f), float(zeta), float(a),
                          (float(f - half[k + 2]), float(f + half[k + 2])),
                          (float(zeta - half[k + 3]), float(zeta + half[k + 3])),
                          'free_decay'))
    modes.sort(key=lambda m: -m.amplitude)
    return modes, fitted
