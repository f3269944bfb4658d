"""
Steady-state swing amplitudes of batches of spatial cranes (the spatial steady engine).

The spatial twin of :mod:`crane_absorber.studies.steady`: every crane of a batch is started on
the steady harmonic response of its linearised model (:func:`linear_steady_state`) and run
through :func:`crane_absorber.spatial.integrate.integrate_batch`; the amplitudes are measured
on the fly over the last forcing periods, with no stored history.

A swing in two axes has no single Cardan angle: the amplitude of a cable or link is its largest
*swing angle* from the vertical (:func:`swing_angle`: independent of the heading; about
sqrt(th^2 + ps^2) for small swings, |th| in the plane), and of a tri-pendulum unit its largest
|angle| in its plane. Between two steps the
magnitude is taken on the cubic Hermite interpolant of angles and rates at
:data:`SUB_SAMPLES` inner points, so the peak is found to about (pi / (8 steps per period))^2 / 2
of itself (5e-5 at 40 steps per period).
"""

from dataclasses import dataclass
import math

# The batch conventions shared with the planar engine (one definition of each).
from crane_absorber.batch import (  # noqa: F401 - re-exported
    batch_shape, DEFAULT_PERIODS_MEASURE, DEFAULT_PERIODS_SETTLE, DEFAULT_STEPS_PER_PERIOD,
    JACOBIAN_STEP)
from crane_absorber.errors import check_non_negative, check_positive, ParameterError
from crane_absorber.spatial import dynamics
from crane_absorber.spatial import integrate
import numpy as np

SUB_SAMPLES = 7
"""Inner points of each step at which the Hermite interpolant is evaluated."""


def linearized_batch(params):
    """
    Linearise every crane of a batch at the hanging rest: M, C, K and B.

    Placeholder coordinates keep their unit mass and no stiffness, so that for any forcing
    frequency > 0 the full 4x4 system can be solved (their response is 0).

    Returns
    -------
    mass, damping, stiffness : ndarray, shape (..., 4, 4)
    force_input : ndarray, shape (..., 4, 2)
        Columns: unit forces along x and y on the payload.

    """
    base = params._replace(force_amplitude=0.0, ext_fx=0.0, ext_fy=0.0, ext_fz=0.0,
                           accel_x=0.0, accel_y=0.0, accel_up=0.0, length_rate=0.0,
                           length_accel=0.0, t_ref=0.0)
    shape = batch_shape(base)
    zero = np.zeros(shape + (8,))
    mass, f0 = dynamics.equations(0.0, zero, base)
    jac = np.empty(shape + (4, 8))
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = JACOBIAN_STEP
        plus = dynamics.equations(0.0, zero + dx, base)[1]
        minus = dynamics.equations(0.0, zero - dx, base)[1]
        jac[..., j] = (plus - minus) / (2.0 * JACOBIAN_STEP)
    b = np.stack([dynamics.equations(0.0, zero, base._replace(ext_fx=1.0))[1] - f0,
                  dynamics.equations(0.0, zero, base._replace(ext_fy=1.0))[1] - f0], axis=-1)
    return mass, -jac[..., 4:], -jac[..., :4], b


def linear_steady_state(params, t=0.0):
    """
    Return the steady harmonic state of the linearised model at time ``t``, shape (..., 8).

    The harmonic side force F sin(omega t + phase) at ``force_heading`` (horizontal and
    follower forces have the same linear input) drives q(t) = Im(Z e^{i omega t}) with
    Z = (K - omega^2 M + i omega C)^-1 B (cos heading, sin heading) F e^{i phase}. Constant
    forces and the suspension motion are not part of it (they only shift the rest).
    """
    shape = batch_shape(params)
    freq = _forcing_frequency(params, shape)
    mass, damping, stiffness, b = linearized_batch(params)
    heading = np.broadcast_to(np.asarray(params.force_heading, dtype=float), shape)
    load = (b[..., 0] * np.cos(heading)[..., None] + b[..., 1] * np.sin(heading)[..., None])
    w = freq[..., None, None]
    dyn = stiffness - w * w * mass + 1j * w * damping
    amplitude = np.asarray(params.force_amplitude * np.exp(1j * np.asarray(
        params.force_phase, dtype=float)))
    z = np.linalg.solve(dyn, load[..., None])[..., 0] * amplitude[..., None]
    z = z * np.exp(1j * freq * t)[..., None]
    return np.concatenate([z.imag, freq[..., None] * z.real], axis=-1)


def _forcing_frequency(params, shape):
    freq = np.broadcast_to(np.asarray(params.force_frequency, dtype=float), shape)
    if np.any(~(freq > 0.0)) or not np.all(np.isfinite(freq)):
        raise ParameterError('force_frequency', params.force_frequency,
                             'harmonic forcing (a finite frequency > 0 rad/s) on every crane')
    return freq


@dataclass(frozen=True)
class SpatialSteadyAmplitudes:
    """
    Steady-state swing amplitudes of a batch of spatial cranes, rad.

    Attributes
    ----------
    payload : ndarray
        Largest swing angle of the payload's cable from the vertical.
    absorber : ndarray
        Of the absorber: its largest swing angle (spherical), the largest |angle| of the
        (first) unit; 0 without an absorber.
    second_absorber : ndarray
        |angle| of the second unit; 0 without one.
    period : ndarray
        Forcing period of each crane, s.
    step : float
        Integration step used, s.
    t_end : float
        Simulated time at the end, s.

    """

    payload: np.ndarray
    absorber: np.ndarray
    second_absorber: np.ndarray
    period: np.ndarray
    step: float
    t_end: float


def swing_angle(th, ps):
    """
    Angle between a cable (or link) at Cardan angles (th, ps) and the vertical, rad.

    atan2(|horizontal part of e|, e_z): independent of the chart and of the heading,
    |th| in the plane, sqrt(th^2 + ps^2) for small swings.
    """
    st, ct = np.sin(th), np.cos(th)
    horizontal = np.sqrt(st * st + (ct * np.sin(ps)) ** 2)
    return np.arctan2(horizontal, ct * np.cos(ps))


def _hermite_basis(s):
    """Cubic Hermite basis at ``s``: value = h00 y0 + h10 h v0 + h01 y1 + h11 h v1."""
    return (2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s,
            -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2)


class _PeakTracker:
    """Running max over the measurement of three swing magnitudes per crane."""

    def __init__(self, params, start, shape, h):
        self.start = start
        self.h = h
        self.on2 = np.broadcast_to(np.asarray(params.payload_on_body2) > 0.5, shape)
        self.spherical = bool(params.spherical)
        self.peaks = [np.zeros(shape) for _ in range(3)]
        self.prev = None
        self.basis = _hermite_basis(np.arange(1, SUB_SAMPLES + 1) / (SUB_SAMPLES + 1.0))

    def _magnitudes(self, q):
        """(payload, absorber, second absorber) swing angles of the angles q (4 arrays)."""
        hub = swing_angle(q[0], q[1])
        if self.spherical:
            body = swing_angle(q[2], q[3])
            return (np.where(self.on2, body, hub), np.where(self.on2, hub, body),
                    np.zeros_like(hub))
        return hub, np.abs(q[2]), np.abs(q[3])

    def __call__(self, t, comps):
        active = t >= self.start - 1e-9 * max(1.0, abs(t))
        q, w = comps[:4], comps[4:]
        candidates = [self._magnitudes(q)]
        if self.prev is not None:
            q0, w0 = self.prev
            h00, h10, h01, h11 = self.basis
            for k in range(SUB_SAMPLES):
                inner = [h00[k] * a + h10[k] * self.h * b + h01[k] * c + h11[k] * self.h * d
                         for a, b, c, d in zip(q0, w0, q, w)]
                candidates.append(self._magnitudes(inner))
        for values in candidates:
            for peak, value in zip(self.peaks, values):
                np.maximum(peak, np.where(active, value, 0.0), out=peak)
        self.prev = q, w


def _compiled_peaks(params, x, start, shape, t0, t_end, span, threads):
    """
    Return the tracker's three peaks of the measured phase from the compiled kernel.

    The same steps as ``integrate.integrate_batch(params, x, t_end, span, t0=t0,
    callback=_PeakTracker(...))`` (its step count and step from ``t0`` to ``t_end``, the
    interpolant between steps ``span`` wide) and the same divergence report.
    """
    from crane_absorber import kernels
    from crane_absorber.spatial import kernels as spatial_kernels

    n = int(math.ceil((t_end - t0) / span - 1e-9))
    h = (t_end - t0) / n
    size = int(np.prod(shape, dtype=int))
    x0 = np.ascontiguousarray(np.broadcast_to(x, shape + (8,)).reshape(size, 8))
    fields = np.ascontiguousarray(np.stack(
        [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(size) for v in params],
        axis=-1))
    starts = np.ascontiguousarray(np.broadcast_to(start, shape).reshape(size), dtype=float)
    on2 = np.ascontiguousarray(np.broadcast_to(
        np.asarray(params.payload_on_body2) > 0.5, shape).reshape(size))
    s = np.arange(1, SUB_SAMPLES + 1) / (SUB_SAMPLES + 1.0)
    basis = np.ascontiguousarray(np.array(_hermite_basis(s)))
    peaks = np.zeros((size, 3))
    bad_step = np.full(size, -1, dtype=np.int64)
    bad_state = np.zeros((size, 8))
    args = (x0, fields, starts, on2, bool(params.spherical), float(t0), float(h), n,
            integrate.BATCH_CHECK_EVERY, float(integrate.MAX_ANGLE_RATE), basis, float(span),
            peaks, bad_step, bad_state)
    kernel = spatial_kernels.steady_kernel()
    threads = kernels.default_threads() if threads is None else int(threads)
    kernels.run_tiles(kernel, size, args, threads, tile=max(1, -(-size // (4 * threads))))
    integrate.raise_diverged(bad_step, bad_state, shape, t0, h)
    return [peaks[:, k].reshape(shape) for k in range(3)]


def steady_amplitudes(params_batch, x0=None, periods_settle=DEFAULT_PERIODS_SETTLE,
                      periods_measure=DEFAULT_PERIODS_MEASURE, step=None, compiled=None,
                      threads=None):
    """
    Steady-state swing amplitudes of the payload and the absorbers of a batch of cranes.

    As :func:`crane_absorber.studies.steady.steady_amplitudes`: ``periods_settle +
    periods_measure`` of the longest forcing period of the batch, each crane measured over
    its own last ``periods_measure`` periods.

    Parameters
    ----------
    params_batch : SpatialParams
        Fields of broadcastable shapes (:func:`crane_absorber.spatial.model.stack_params`),
        every crane with harmonic forcing and no hoisting.
    x0 : array_like, shape (..., 8), optional
        Initial states; default :func:`linear_steady_state`.
    periods_settle, periods_measure : float
        Forcing periods before and during the measurement.
    step : float, optional
        Integration step, s; default the shortest period / :data:`DEFAULT_STEPS_PER_PERIOD`.
    compiled : bool, optional
        Measure in the compiled kernel (:func:`crane_absorber.spatial.kernels.steady_kernel`):
        the default when numba is there. The same numbers as the numpy tracker (the same
        operations in the same order: tested).
    threads : int, optional
        Threads of the compiled kernels; default
        :func:`crane_absorber.kernels.default_threads`.

    Returns
    -------
    SpatialSteadyAmplitudes

    """
    periods_settle = check_non_negative('periods_settle', periods_settle)
    periods_measure = check_positive('periods_measure', periods_measure)
    shape = batch_shape(params_batch)
    rate = np.broadcast_to(np.asarray(params_batch.length_rate, dtype=float), shape)
    accel = np.broadcast_to(np.asarray(params_batch.length_accel, dtype=float), shape)
    if np.any(rate != 0.0) or np.any(accel != 0.0):
        raise ParameterError('length_rate', params_batch.length_rate,
                             'no hoisting (0 m/s and 0 m/s^2) for a steady state')
    _forcing_frequency(params_batch, shape)
    if x0 is None:
        x0 = linear_steady_state(params_batch, 0.0)
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim == 0 or x0.shape[-1] != 8:
        raise ParameterError('x0', f'an array of shape {x0.shape}', 'shape (..., 8)')
    shape = np.broadcast_shapes(shape, x0.shape[:-1])
    frequency = np.asarray(params_batch.force_frequency, dtype=float)
    period = np.broadcast_to(2.0 * math.pi / frequency, shape)
    if step is None:
        step = float(np.min(period)) / DEFAULT_STEPS_PER_PERIOD
    step = check_positive('step', step, ' s')
    t_end = (periods_settle + periods_measure) * float(np.max(period))
    n = int(math.ceil(t_end / step - 1e-9))
    h = t_end / n
    start = t_end - periods_measure * period
    first = max(0, int(math.floor(float(np.min(start)) / h)) - 1)
    if compiled is None:
        from crane_absorber import kernels

        compiled = kernels.available()
    x = np.broadcast_to(x0, shape + (8,))
    if first > 0:
        x = integrate.integrate_batch(params_batch, x, first * h, h, compiled=compiled,
                                      threads=threads)[1][-1]
    if compiled:
        peaks = _compiled_peaks(params_batch, x, start, shape, first * h, t_end, h, threads)
    else:
        tracker = _PeakTracker(params_batch, start, shape, h)
        integrate.integrate_batch(params_batch, x, t_end, h, t0=first * h, callback=tracker)
        peaks = tracker.peaks
    has_a = np.broadcast_to(np.asarray(params_batch.has_a) > 0.5, shape)
    second = np.broadcast_to((np.asarray(params_batch.has_b) > 0.5)
                             & (not params_batch.spherical), shape)
    payload, absorber, absorber_b = peaks
    return SpatialSteadyAmplitudes(payload=payload, absorber=np.where(has_a, absorber, 0.0),
                                   second_absorber=np.where(second, absorber_b, 0.0),
                                   period=np.array(period), step=h, t_end=t_end)
