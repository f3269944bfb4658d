"""
One step of a frequency sweep: settle every branch, then measure its per-period peaks.

Two backends take the same steps (see :mod:`crane_absorber.studies.continuation`): many
branches together as arrays (:func:`_period_peaks_batch`), or one by one on Python floats
(:func:`_period_peaks_scalar`). :func:`_measure_step` measures again a branch that is not
steady yet. Re-exported by :mod:`crane_absorber.studies.continuation`. No matplotlib, no rclpy.
"""

import math

from crane_absorber import amplitude, dynamics, integrate, rhs
import numpy as np


def poincare_residual(before, after, omega, scale):
    """
    Return the relative change of the state over one forcing period (Poincare residual).

    Angles as they are, rates divided by the forcing frequency, over the amplitude scale:
    0 on a periodic steady state. Unlike the spread of the amplitude it also sees a
    transient in quadrature with the steady swing (a phase drift), which changes the
    amplitude only to second order.
    """
    before, after = np.asarray(before, dtype=float), np.asarray(after, dtype=float)
    delta = np.abs(after - before)
    omega = np.asarray(omega, dtype=float)
    worst = np.maximum(np.maximum(delta[..., 0], delta[..., 1]),
                       np.maximum(delta[..., 2], delta[..., 3]) / omega)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(scale > 0.0, worst / scale, 0.0)


def _period_peaks_batch(params, x0, freq, spp, periods_settle, periods_measure,
                        specialised=True):
    """
    Batch backend: every branch with its own step, an exact number of steps per period.

    One RK4 body (:func:`crane_absorber.integrate.rk4_components`, the batch integrator's) on
    arrays, with a step array h_b = T_b / spp, so that all branches take the same number of steps
    and every period boundary falls on a step; the right-hand side specialised to ``params``
    (or the general one). Returns the per-period peaks (2, periods, branches), the end state,
    the end time of each branch and the Poincare residual of the last period.
    """
    period = 2.0 * math.pi / freq
    h = period / spp
    settle_steps = int(round(periods_settle * spp))
    count = int(math.ceil(periods_measure - 1e-9))
    p = integrate.compact_params(params)
    on_body2 = np.broadcast_to(np.asarray(params.payload_on_body2, dtype=float) != 0.0,
                               freq.shape)
    comps = tuple(np.array(x0[..., i], dtype=float) for i in range(4))
    acc = rhs.specialise(rhs.spec_of(p)) if specialised else dynamics.accelerations

    def rk4(t, th1, th2, w1, w2, h, p, sin, cos):
        return integrate.rk4_components(t, th1, th2, w1, w2, h, p, sin, cos, acc)

    with np.errstate(over='ignore', invalid='ignore'):
        for i in range(settle_steps):
            comps = rk4(i * h, *comps, h, p, np.sin, np.cos)
            if (i + 1) % integrate.BATCH_CHECK_EVERY == 0:
                _check_batch((i + 1) * h, comps)
        _check_batch(settle_steps * h, comps)
        peaks = np.zeros((2, count) + freq.shape)
        index = (np.where(on_body2, 1, 0), np.where(on_body2, 0, 1))
        rows = np.arange(freq.size)
        state = np.stack(comps, axis=-1)
        before = state
        for k in range(count):
            before = state
            for j in range(spp):
                i = settle_steps + k * spp + j
                new = rk4(i * h, *comps, h, p, np.sin, np.cos)
                new_state = np.stack(new, axis=-1)
                for body in (0, 1):
                    col = index[body]
                    theta_a, rate_a = state[rows, col], state[rows, 2 + col]
                    theta_b, rate_b = new_state[rows, col], new_state[rows, 2 + col]
                    value = np.abs(theta_b)
                    turn = rate_a * rate_b <= 0.0
                    if np.any(turn):
                        value[turn] = np.maximum(value[turn], amplitude.hermite_peak(
                            theta_a[turn], rate_a[turn], theta_b[turn], rate_b[turn],
                            h[turn]))
                    np.maximum(peaks[body, k], value, out=peaks[body, k])
                comps, state = new, new_state
            _check_batch((settle_steps + (k + 1) * spp) * h, comps)
    scale = np.maximum(peaks[0, -1], peaks[1, -1])
    residual = poincare_residual(before, state, freq, scale)
    return peaks, state, (settle_steps + count * spp) * h, residual


def _check_batch(t, comps):
    """Raise :class:`~crane_absorber.integrate.DivergenceError` for a runaway branch."""
    state = np.stack(comps, axis=-1)
    bad = ~np.isfinite(state).all(axis=-1) | (np.abs(state[..., 2]) > integrate.MAX_ANGLE_RATE) \
        | (np.abs(state[..., 3]) > integrate.MAX_ANGLE_RATE)
    if np.any(bad):
        b = int(np.flatnonzero(bad)[0])
        when = float(np.broadcast_to(t, bad.shape)[b])
        raise integrate.DivergenceError(when, state[b], f'branch {b} ran away '
                                        f'({int(bad.sum())} of {bad.size})')


def _period_peaks_scalar(p, x, period, spp, periods_settle, periods_measure, specialised=True):
    """
    Scalar backend: one branch on Python floats, an exact number of steps per period.

    The RK4 step is :func:`crane_absorber.rhs.rk4_step` specialised to ``p`` (or the general
    :func:`crane_absorber.integrate.rk4_step`).
    """
    h = float(period / spp)   # a Python float: numpy scalars would warn, not raise
    settle_steps = int(round(periods_settle * spp))
    count = int(math.ceil(periods_measure - 1e-9))
    if specialised:
        inlined = rhs.rk4_step(rhs.spec_of(p))

        def step(t, x, h, p):
            return inlined(t, x[0], x[1], x[2], x[3], h, p)
    else:
        step = integrate.rk4_step
    t = 0.0
    x = tuple(float(v) for v in x)     # Python floats: a runaway raises, numpy's would warn
    for i in range(settle_steps):
        x = step(i * h, x, h, p)
    if not all(math.isfinite(v) for v in x) or max(abs(x[2]), abs(x[3])) > \
            integrate.MAX_ANGLE_RATE:
        raise integrate.DivergenceError(settle_steps * h, x, 'during settling')
    payload_i = 1 if p.payload_on_body2 else 0
    absorber_i = 1 - payload_i
    with_absorber = p.first_moment > 0.0
    peaks = [[0.0] * count, [0.0] * count]
    base = settle_steps
    prev = x
    before = x
    for k in range(count):
        before = prev
        top_p = top_a = 0.0
        for j in range(spp):
            i = base + k * spp + j
            t = i * h
            x = step(t, prev, h, p)
            vp, va = abs(x[payload_i]), abs(x[absorber_i])
            rp_a, rp_b = prev[2 + payload_i], x[2 + payload_i]
            if rp_a * rp_b <= 0.0:
                vp = max(vp, amplitude.hermite_peak_float(prev[payload_i], rp_a,
                                                          x[payload_i], rp_b, h))
            ra_a, ra_b = prev[2 + absorber_i], x[2 + absorber_i]
            if with_absorber and ra_a * ra_b <= 0.0:
                va = max(va, amplitude.hermite_peak_float(prev[absorber_i], ra_a,
                                                          x[absorber_i], ra_b, h))
            if vp > top_p:
                top_p = vp
            if va > top_a:
                top_a = va
            prev = x
        peaks[0][k], peaks[1][k] = top_p, top_a
        if not all(math.isfinite(v) for v in x) or max(abs(x[2]), abs(x[3])) > \
                integrate.MAX_ANGLE_RATE:
            raise integrate.DivergenceError(t + h, x, 'during the measurement')
    t_end = (settle_steps + count * spp) * h
    scale = max(peaks[0][-1], peaks[1][-1])
    residual = float(poincare_residual(before, x, 2.0 * math.pi / period, scale))
    return peaks, x, t_end, residual


def peak_spread(peaks):
    """Return the relative spread (max - min) / max of per-period peaks along axis 0 (or 0)."""
    top = np.max(peaks, axis=0)
    low = np.min(peaks, axis=0)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(top > 0.0, (top - low) / top, 0.0)


def _measure_step(p, x, phase, f, opts):
    """
    Settle and measure every branch at one frequency step; update ``x`` and ``phase``.

    A branch that is not steady after a measurement is measured again (without settling) up
    to ``max_extra`` times. Returns the per-branch peaks over the measured periods,
    (2, branches), and the unsteadiness of the last measurement, (branches,).
    """
    branches = f.size
    spp, count = opts['steps_per_period'], opts['periods_measure']
    peaks = np.zeros((2, count, branches))
    residual = np.zeros(branches)
    todo = np.arange(branches)          # branches still to be measured at this step
    settle = opts['periods_settle']
    specialised = opts.get('specialised', True)
    for _ in range(opts['max_extra'] + 1):
        sub = dynamics.Params(*(v[todo] for v in p._replace(force_phase=phase)))
        if opts['backend'] == 'batch':
            pk, x_sub, t_end, res = _period_peaks_batch(sub, x[todo], f[todo], spp, settle,
                                                        count, specialised)
            x[todo] = x_sub
            phase[todo] = np.mod(phase[todo] + f[todo] * t_end, 2.0 * math.pi)
            peaks[:, :, todo] = pk
            residual[todo] = res
        else:
            for j, b in enumerate(todo):
                pb = dynamics.Params(*(float(v[j]) for v in sub))
                try:
                    pk, xb, t_end, res = _period_peaks_scalar(
                        pb, x[b], 2.0 * math.pi / f[b], spp, settle, count, specialised)
                except integrate.DivergenceError as exc:
                    raise integrate.DivergenceError(
                        exc.t, exc.state, f'branch {b} at {f[b]:.6g} rad/s, {exc.reason}'
                    ) from None
                peaks[:, :, b] = pk
                x[b] = xb
                residual[b] = res
                phase[b] = math.fmod(phase[b] + f[b] * t_end, 2.0 * math.pi)
        s = np.maximum(np.maximum(peak_spread(peaks[0]), peak_spread(peaks[1])), residual)
        todo = np.flatnonzero(s > opts['settle_tol'])
        if todo.size == 0:
            break
        settle = 0.0
    return np.max(peaks, axis=1), s
