"""
Steady-state swing amplitudes of batches of spatial cranes (the spatial steady engine).

The spatial twin of :mod:`crane_absorber.studies.steady`: every crane of a batch is started on
the steady harmonic response of its linearised model (:func:`linear_steady_state`) and run
through :func:`crane_absorber.spatial.integrate.integrate_batch`; the amplitudes are measured
on the fly over the last forcing periods, with no stored history.

A swing in two axes has no single Cardan angle: the amplitude of a cable or link is its largest
*swing angle* from the vertical (:func:`swing_angle`: independent of the heading; about
sqrt(th^2 + ps^2) for small swings, |th| in the plane), and of a tri-pendulum unit its largest
|angle| in its plane. A cable's or link's swing is tracked by its *swing key*
(:func:`swing_key`: sin^2 of the swing angle, a monotone function of it that needs only the
sin and cos the equations of motion evaluate anyway) and its rate; between two steps, where a
tracked rate turns, the crest of the cubic Hermite interpolant of value and rate is taken, as
the planar engine does with the angles (error of order (2 pi / steps per period)^4 / 384 of
the peak); :func:`key_angle` turns the largest key back into an angle. The compiled path
(:mod:`crane_absorber.spatial.vector`) measures the same from the same function.
"""

from dataclasses import dataclass
import math

from crane_absorber import amplitude
# The batch conventions shared with the planar engine (one definition of each).
from crane_absorber.batch import (  # noqa: F401 - re-exported
    batch_shape, DEFAULT_PERIODS_MEASURE, DEFAULT_PERIODS_SETTLE, DEFAULT_STEPS_PER_PERIOD,
    JACOBIAN_STEP)
from crane_absorber.errors import check_non_negative, check_positive, ParameterError
from crane_absorber.spatial import dynamics
from crane_absorber.spatial import integrate
from crane_absorber.spatial.swing import axis_measure, key_angle  # noqa: F401
from crane_absorber.spatial.swing import swing_angle, swing_key  # noqa: F401
import numpy as np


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
    payload_x, payload_y : ndarray or None
        With ``axes``: the payload's largest swing along x (its largest |th|, the planar
        model's angle) and along y (the asin of its direction's largest |y component|),
        rad, each at most ``payload`` (to the crest interpolation's error); else None.

    """

    payload: np.ndarray
    absorber: np.ndarray
    second_absorber: np.ndarray
    period: np.ndarray
    step: float
    t_end: float
    payload_x: object = None
    payload_y: object = None


def measures(comps, spherical, on2, axes=False):
    """
    Return the tracked (value, rate) pairs of the eight state components ``comps`` (arrays).

    Payload and absorber (swing keys of the cable and of the spherical body 2, ``on2`` the
    crane's payload on body 2), or payload key, unit a's angle and unit b's angle; with
    ``axes`` then the payload's measures along x and along y (:func:`axis_measure` of the
    cable, or of body 2 where the payload is on it).
    """
    q, w = comps[:4], comps[4:]
    cable = swing_key(q[0], q[1], w[0], w[1], np.sin, np.cos)
    extra = []
    if axes:
        along = axis_measure(q[0], q[1], w[0], w[1], np.sin, np.cos)
        if spherical:
            link = axis_measure(q[2], q[3], w[2], w[3], np.sin, np.cos)
            along = [np.where(on2, b, c) for b, c in zip(link, along)]
        extra = [tuple(along[:2]), tuple(along[2:])]
    if spherical:
        body = swing_key(q[2], q[3], w[2], w[3], np.sin, np.cos)
        return [[np.where(on2, b, c) for b, c in zip(body, cable)],
                [np.where(on2, c, b) for b, c in zip(body, cable)]] + extra
    return [cable, (q[2], w[2]), (q[3], w[3])] + extra


def _axis_angles(peak_x, peak_y):
    """Return the per-axis amplitudes, rad, of the peaks of :func:`axis_measure`."""
    return peak_x, np.arcsin(np.clip(peak_y, 0.0, 1.0))


class _PeakTracker:
    """
    Running max over the measurement of the tracked values per crane (:func:`measures`).

    Each crane is measured from its own start time on; between two steps the crest of the
    cubic Hermite interpolant is taken wherever a tracked rate turns (the planar tracker's).
    """

    def __init__(self, params, start, shape, h, axes=False):
        self.start = start
        self.h = h
        self.axes = axes
        self.on2 = np.broadcast_to(np.asarray(params.payload_on_body2) > 0.5, shape)
        self.spherical = bool(params.spherical)
        self.peaks = [np.zeros(shape)
                      for _ in range((2 if self.spherical else 3) + (2 if axes else 0))]
        self.prev = None

    def __call__(self, t, comps):
        active = t >= self.start - 1e-9 * max(1.0, abs(t))
        values = [np.broadcast_arrays(value, rate)
                  for value, rate in measures(comps, self.spherical, self.on2, self.axes)]
        for m, (value, rate) in enumerate(values):
            peak = self.peaks[m]
            np.maximum(peak, np.where(active, np.abs(value), 0.0), out=peak)
            if self.prev is not None:
                (value_a, rate_a), active_a = self.prev[0][m], self.prev[1]
                turn = active_a & (rate_a * rate <= 0.0)
                if np.any(turn):
                    inner = amplitude.hermite_peak(value_a[turn], rate_a[turn], value[turn],
                                                   rate[turn], self.h)
                    peak[turn] = np.maximum(peak[turn], inner)
        self.prev = values, np.broadcast_to(active, self.peaks[0].shape)

    def angles(self):
        """(payload, absorber, second absorber) peaks, rad: keys turned into angles."""
        axes = _axis_angles(*self.peaks[-2:]) if self.axes else ()
        if self.spherical:
            return (key_angle(self.peaks[0]), key_angle(self.peaks[1]),
                    np.zeros_like(self.peaks[0])) + axes
        return (key_angle(self.peaks[0]), self.peaks[1], self.peaks[2]) + axes


def _compiled_peaks(params, x0, start, shape, first, n, h, threads, axes=False):
    """
    Return the three peaks (rad) by the vectorised kernel, or None if a crane diverged.

    The kernel runs from t = 0 through all ``n`` steps (the settling too), tracking from the
    sample after step ``first`` on, as the numpy path does.
    """
    from crane_absorber.spatial import vector

    spec = vector.spec_of(params)
    size = int(np.prod(shape, dtype=int))
    fields = np.empty((len(spec.variables), size))
    for row, name in enumerate(spec.variables):
        fields[row] = np.broadcast_to(np.asarray(getattr(params, name), dtype=float),
                                      shape).reshape(size)
    x = np.broadcast_to(x0, shape + (8,)).reshape(size, 8)
    starts = np.broadcast_to(start, shape).reshape(size)
    peak, _, bad = vector.steady_batch(spec, x, fields, starts, first, n, h,
                                       integrate.BATCH_CHECK_EVERY,
                                       integrate.MAX_ANGLE_RATE, threads, axes)
    if np.any(bad >= 0):
        return None
    peaks = [peak[:, k].reshape(shape) for k in range(peak.shape[1])]
    extra = _axis_angles(*peaks[-2:]) if axes else ()
    if params.spherical:
        return (key_angle(peaks[0]), key_angle(peaks[1]), np.zeros(shape)) + extra
    return (key_angle(peaks[0]), peaks[1], peaks[2]) + extra


def steady_amplitudes(params_batch, x0=None, periods_settle=DEFAULT_PERIODS_SETTLE,
                      periods_measure=DEFAULT_PERIODS_MEASURE, step=None, compiled=None,
                      threads=None, axes=False):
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
        Run the vectorised kernel (:mod:`crane_absorber.spatial.vector`: the settling and
        the measurement, the cranes in SIMD lanes, on every thread): the default when numba
        is there. The numpy tracker's numbers to rounding (tested to 1e-12); a divergence
        is reported by the numpy path.
    threads : int, optional
        Threads of the compiled kernels; default
        :func:`crane_absorber.kernels.default_threads`.
    axes : bool
        Also measure the payload's swing along x and along y (``payload_x``, ``payload_y``).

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
    peaks = None
    if compiled:
        peaks = _compiled_peaks(params_batch, x0, start, shape, first, n, h, threads, axes)
    if peaks is None:       # numpy, or a divergence reported by the numpy path
        x = np.broadcast_to(x0, shape + (8,))
        if first > 0:
            x = integrate.integrate_batch(params_batch, x, first * h, h, compiled=False)[1][-1]
        tracker = _PeakTracker(params_batch, start, shape, h, axes)
        integrate.integrate_batch(params_batch, x, t_end, h, t0=first * h, callback=tracker)
        peaks = tracker.angles()
    has_a = np.broadcast_to(np.asarray(params_batch.has_a) > 0.5, shape)
    second = np.broadcast_to((np.asarray(params_batch.has_b) > 0.5)
                             & (not params_batch.spherical), shape)
    payload, absorber, absorber_b = peaks[:3]
    along = {'payload_x': peaks[3], 'payload_y': peaks[4]} if axes else {}
    return SpatialSteadyAmplitudes(payload=payload, absorber=np.where(has_a, absorber, 0.0),
                                   second_absorber=np.where(second, absorber_b, 0.0),
                                   period=np.array(period), step=h, t_end=t_end, **along)
