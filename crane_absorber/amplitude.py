"""
Swing-amplitude estimators, shared by the live node and the offline analysis.

A swing angle ``angle(t)`` (rad) of the payload or of an absorber is reduced to one slowly
varying number, its amplitude (rad). Three streaming estimators fed one sample at a time
(``update(t, angle, rate)``, amortised O(1) work per sample, bounded memory) and four
functions on whole records are provided:

=================  =============  ========================================================
estimator          lag            on a pure sine ``A sin(2 pi f t)`` sampled at ``fs``
=================  =============  ========================================================
`PeakEnvelope`     up to window   ``A cos(pi f / fs) <= value <= A`` (window >= a period)
`EnergyEnvelope`   none           exact at the stated frequency; pendulum form exact for a
                                  free undamped pendulum at any amplitude below pi
`RmsEnvelope`      one window     exact if the window holds whole periods and whole
                                  samples, else ripple about ``1 / (2 omega window)``
`peak_envelope`    as Peak        same samples, same values as `PeakEnvelope`
`steady_amplitude` (offline)      ``A cos(pi f / fs) <= value <= A``
`hilbert_envelope` none, acausal  exact for whole periods in the record, else end effects
=================  =============  ========================================================

Between two samples of a swing whose rate turns, :func:`hermite_peak` (arrays) and
:func:`hermite_peak_float` (floats) give the crest of the cubic Hermite interpolant: the
one peak finder of the steady-state studies.

Non-finite samples are skipped and counted by the streaming estimators (``skipped``), so a
glitch never poisons a running estimate; the offline functions reject them with a
:class:`crane_absorber.errors.SignalError` (a :class:`crane_absorber.errors.ParameterError`
for a bad argument; both are ``ValueError``) naming the first bad index or the value. Only
numpy is needed.
"""

from collections import deque
import math
import operator

from crane_absorber.errors import check_choice, check_positive, check_positive_int
from crane_absorber.errors import ParameterError, SignalError
import numpy as np

#: Default bound on the samples a windowed estimator keeps (about 110 bytes each).
DEFAULT_MAX_SAMPLES = 100_000

#: Forms of the energy amplitude: the free pendulum and the linear oscillator.
MODELS = ('pendulum', 'linear')

# Ages within this fraction of the window count as equal to it, so that a window of an
# integer number of sample steps holds exactly that many samples despite rounding of t.
_AGE_TOLERANCE = 1e-9


def _model(model):
    return check_choice('model', model, MODELS)


def energy_amplitude(angle, rate, omega0, model='pendulum'):
    """
    Amplitude of a free oscillation with the energy of the state (angle, rate).

    For the free undamped pendulum ``angle'' = -omega0**2 sin(angle)`` the energy
    ``rate**2 / 2 - omega0**2 cos(angle)`` equals ``-omega0**2 cos(A)`` at the turning
    angle ``A``, so ``A = arccos(cos(angle) - rate**2 / (2 omega0**2))``. It is evaluated
    in the equivalent half-angle form ``A = 2 arcsin(sqrt(sin(angle/2)**2 +
    (rate / (2 omega0))**2))``, which keeps full precision at small amplitudes; an energy
    above the inverted position (a looping swing) gives ``pi``. The linear form is
    ``A = hypot(angle, rate / omega0)``.

    Lag: none (a function of the current state). Accuracy: the pendulum form is exact for a
    free undamped pendulum at any amplitude below pi, the linear form exact for a sine of
    angular frequency ``omega0``. A sine of angular frequency ``omega`` gives a ripple
    between ``A`` and ``A * omega / omega0`` at twice its frequency (linear form).

    Parameters
    ----------
    angle : float or array_like
        Swing angle, rad.
    rate : float or array_like
        Swing angular rate, rad/s.
    omega0 : float
        Natural angular frequency of the pendulum, ``sqrt(g / l)``, rad/s (linear form:
        angular frequency of the sine).
    model : {'pendulum', 'linear'}
        Energy of the free pendulum or of the linear oscillator.

    Returns
    -------
    float or numpy.ndarray
        Amplitude, rad, in ``[0, pi]`` for the pendulum form.

    """
    omega0 = check_positive('omega0', omega0)
    linear = _model(model) == 'linear'
    if np.ndim(angle) == 0 and np.ndim(rate) == 0:      # scalar path of the live node
        angle, rate = float(angle), float(rate)
        if linear:
            return math.hypot(angle, rate / omega0)
        return 2.0 * math.asin(min(math.hypot(math.sin(0.5 * angle), rate / (2.0 * omega0)),
                                   1.0))
    angle = np.asarray(angle, dtype=float)
    rate = np.asarray(rate, dtype=float)
    if linear:
        amplitude = np.hypot(angle, rate / omega0)
    else:
        half = np.hypot(np.sin(0.5 * angle), rate / (2.0 * omega0))
        amplitude = 2.0 * np.arcsin(np.minimum(half, 1.0))
    return amplitude


class _Estimator:
    """Common interface: ``update``, ``update_many``, ``value``, ``skipped``, ``reset``."""

    def reset(self):
        """Forget every sample and count: the estimate restarts from nothing."""
        self._value = math.nan
        self._t_first = math.nan
        self._t_last = -math.inf
        self.skipped = 0

    @property
    def value(self):
        """Return the current amplitude estimate, rad (nan before the first valid sample)."""
        return self._value

    def _accept(self, t, angle):
        """Return (t, angle) as floats, or None if not finite (counted in ``skipped``)."""
        t = float(t)
        angle = float(angle)
        if not (math.isfinite(t) and math.isfinite(angle)):
            self.skipped += 1
            return None
        if t < self._t_last:
            raise SignalError(
                f'sample time t = {t!r} s is before the previous sample time '
                f'{self._t_last!r} s; call reset() when the simulation time restarts')
        if self._t_last == -math.inf:
            self._t_first = t
        self._t_last = t
        return t, angle

    def update_many(self, t, angle, rate=None):
        """Feed samples in time order and return the estimate after each one, rad."""
        t, angle = np.broadcast_arrays(np.asarray(t, float), np.asarray(angle, float))
        rate = np.broadcast_to(np.nan if rate is None else np.asarray(rate, float), t.shape)
        samples = zip(t.ravel().tolist(), angle.ravel().tolist(), rate.ravel().tolist())
        return np.array([self.update(*sample) for sample in samples])


class _WindowEstimator(_Estimator):
    """A sliding time window of bounded length over the samples."""

    def __init__(self, window, max_samples=DEFAULT_MAX_SAMPLES):
        self.window = check_positive('window', window)
        try:
            count = operator.index(max_samples)
        except TypeError:
            raise ParameterError('max_samples', max_samples, 'an integer >= 1') from None
        self.max_samples = check_positive_int('max_samples', count)
        self._buffer = deque(maxlen=self.max_samples)
        self.reset()

    def reset(self):
        """Forget every sample and count: the estimate restarts from nothing."""
        super().reset()
        self._buffer.clear()
        self.truncated = 0

    @property
    def ready(self):
        """Tell whether one whole window of samples has been seen since the last reset."""
        return self._t_last - self._t_first >= self.window * (1.0 - _AGE_TOLERANCE)

    def _horizon(self, t):
        """Return the time at or before which samples are older than the window at time t."""
        return t - self.window * (1.0 - _AGE_TOLERANCE)


class PeakEnvelope(_WindowEstimator):
    """
    Sliding-window maximum of ``|angle|``: the peak amplitude of the last window.

    A monotonic deque keeps only the samples that can still become the maximum, with
    decreasing ``|angle|``: each sample is appended once and removed at most once, so the
    work is amortised O(1) per sample and the deque never holds more samples than the
    window, nor more than ``max_samples`` (the oldest candidate is then dropped, which
    shortens the window, and counted in ``truncated``).

    Lag: an amplitude increase shows at the next swing peak (within half a period); a
    decrease shows only when the last larger peak leaves the window, at most ``window``
    later. Accuracy on a pure sine ``A sin(2 pi f t)`` sampled at ``fs``, once the window
    spans at least half a period plus a sample step (one period is the usual choice):
    ``A cos(pi f / fs) <= value <= A`` (the sampled peak is within half a step of the true
    one).

    Parameters
    ----------
    window : float
        Window length, s; samples of age below ``window`` take part.
    max_samples : int
        Bound on the samples kept.

    """

    def update(self, t, angle, rate=None):
        """Add the sample (t s, angle rad; rate unused) and return the estimate, rad."""
        sample = self._accept(t, angle)
        if sample is None:
            return self._value
        t, magnitude = sample[0], abs(sample[1])
        buffer = self._buffer
        horizon = self._horizon(t)
        while buffer and buffer[0][0] <= horizon:
            buffer.popleft()
        while buffer and buffer[-1][1] <= magnitude:
            buffer.pop()
        if len(buffer) == self.max_samples:
            self.truncated += 1
        buffer.append((t, magnitude))
        self._value = buffer[0][1]
        return self._value


class RmsEnvelope(_WindowEstimator):
    """
    Running RMS of the angle over a sliding window, times ``sqrt(2)``.

    A ring buffer keeps the squares of the samples of the window and a running sum; the
    sum is recomputed from the buffer once per buffer length of updates, so rounding cannot
    drift while the work stays amortised O(1) per sample. At most ``max_samples`` samples
    are kept (the oldest is then dropped and counted in ``truncated``). Samples are weighted
    equally, which suits the fixed step of the simulation.

    Lag: a step in amplitude shows fully after one window (mean square blending linearly).
    Accuracy on a pure sine ``A sin(omega t)`` sampled at step ``dt`` with ``N`` samples in
    the window: the mean square is ``A**2 / 2 * (1 + e)`` with
    ``|e| <= |sin(N omega dt)| / (N sin(omega dt))``: zero (exact to rounding) when the
    window is a whole number of periods and of sample steps, at most about ``1 / N`` when
    it is a whole number of periods only, and otherwise up to about ``1 / (omega window)``,
    an amplitude ripple of half that (8 % for a window of one period, 3 % for three).

    Parameters
    ----------
    window : float
        Window length, s; samples of age below ``window`` take part.
    max_samples : int
        Bound on the samples kept.

    """

    def reset(self):
        """Forget every sample and count: the estimate restarts from nothing."""
        super().reset()
        self._sum = 0.0
        self._since_resum = 0

    @property
    def rms(self):
        """Return the current RMS of the angle over the window, rad."""
        return self._value / math.sqrt(2.0)

    def update(self, t, angle, rate=None):
        """Add the sample (t s, angle rad; rate unused) and return the estimate, rad."""
        sample = self._accept(t, angle)
        if sample is None:
            return self._value
        t, square = sample[0], sample[1] * sample[1]
        buffer = self._buffer
        horizon = self._horizon(t)
        while buffer and buffer[0][0] <= horizon:
            self._sum -= buffer.popleft()[1]
        if len(buffer) == self.max_samples:
            self._sum -= buffer[0][1]
            self.truncated += 1
        buffer.append((t, square))
        self._sum += square
        self._since_resum += 1
        if self._since_resum >= len(buffer):
            self._sum = math.fsum(map(operator.itemgetter(1), buffer))
            self._since_resum = 0
        self._value = math.sqrt(2.0 * max(self._sum, 0.0) / len(buffer))
        return self._value


class EnergyEnvelope(_Estimator):
    """
    Instantaneous amplitude from the energy of the swing state (see `energy_amplitude`).

    Lag: none. Accuracy: the pendulum form is exact for a free undamped pendulum at any
    amplitude below pi, the linear form for a sine of angular frequency ``omega0``; a swing
    forced at another frequency ripples (see `energy_amplitude`). When hoisting changes the
    cable length, set ``omega0`` to the new ``sqrt(g / l)``.

    Parameters
    ----------
    omega0 : float
        Natural angular frequency, rad/s.
    model : {'pendulum', 'linear'}
        Energy of the free pendulum or of the linear oscillator.

    """

    def __init__(self, omega0, model='pendulum'):
        self.omega0 = omega0
        self.model = _model(model)
        self.reset()

    @property
    def omega0(self):
        """Natural angular frequency, rad/s."""
        return self._omega0

    @omega0.setter
    def omega0(self, value):
        self._omega0 = check_positive('omega0', value)

    @property
    def ready(self):
        """Tell whether a valid sample has been seen since the last reset."""
        return not math.isnan(self._value)

    def update(self, t, angle, rate):
        """Add the sample (t s, angle rad, rate rad/s) and return the estimate, rad."""
        t, angle, rate = float(t), float(angle), float(rate)
        if math.isfinite(t) and math.isfinite(angle) and math.isfinite(rate):
            self._value = energy_amplitude(angle, rate, self._omega0, self.model)
        else:
            self.skipped += 1
        return self._value

    def update_many(self, t, angle, rate=None):
        """Feed samples and return the estimate after each one, rad (vectorised)."""
        if rate is None:
            raise SignalError('EnergyEnvelope needs the swing rate, got rate=None')
        t, angle, rate = np.broadcast_arrays(*(np.asarray(a, float) for a in (t, angle, rate)))
        t, angle, rate = t.ravel(), angle.ravel(), rate.ravel()
        valid = np.isfinite(t) & np.isfinite(angle) & np.isfinite(rate)
        self.skipped += int(np.count_nonzero(~valid))
        if not valid.any():
            return np.full(t.shape, self._value)
        amplitude = energy_amplitude(np.where(valid, angle, 0.0), np.where(valid, rate, 0.0),
                                     self._omega0, self.model)
        latest = np.maximum.accumulate(np.where(valid, np.arange(t.size), -1))
        out = np.where(latest >= 0, amplitude[np.maximum(latest, 0)], self._value)
        self._value = float(out[-1])
        return out


def _finite(name, values):
    """Raise SignalError naming the first non-finite element of values."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise SignalError(f'{name}[{bad[0]}] = {float(values[bad[0]])!r} is not finite')


def _record(t, x, min_samples=1):
    """Return (t, x) as float arrays after checking shape, finiteness and time order."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise SignalError(f't and x must be 1-D of the same length, got shapes {t.shape} and '
                          f'{x.shape}')
    if t.size < min_samples:
        raise SignalError(f'need at least {min_samples} samples, got {t.size}')
    _finite('t', t)
    _finite('x', x)
    back = np.flatnonzero(np.diff(t) < 0.0)
    if back.size:
        i = back[0] + 1
        raise SignalError(f't must not decrease, got t[{i}] = {float(t[i])!r} s after '
                          f't[{i - 1}] = {float(t[i - 1])!r} s')
    return t, x


def peak_envelope(t, x, window):
    """
    Trailing sliding-window maximum of ``|x|`` at every sample.

    Element ``i`` is the maximum of ``|x[j]|`` over the samples of age ``t[i] - t[j]``
    below ``window``: the same window and values as `PeakEnvelope` (without its
    ``max_samples`` bound), computed with a sparse table in O(n log n) numpy work and O(n)
    memory. Lag and accuracy: as `PeakEnvelope`.

    Parameters
    ----------
    t : array_like
        Sample times, s, non-decreasing.
    x : array_like
        Swing angle, rad.
    window : float
        Window length, s.

    Returns
    -------
    numpy.ndarray
        Peak amplitude, rad, one per sample.

    """
    t, x = _record(t, x)
    window = check_positive('window', window)
    magnitude = np.abs(x)
    end = np.arange(t.size)
    start = np.searchsorted(t, t - window * (1.0 - _AGE_TOLERANCE), side='right')
    level = np.frexp(end - start + 1)[1] - 1          # floor(log2(samples in window))
    out = np.empty_like(magnitude)
    table, span = magnitude, 1                        # table[j] = max |x[j : j + span]|
    for k in range(int(level.max()) + 1):
        rows = np.flatnonzero(level == k)
        out[rows] = np.maximum(table[start[rows]], table[rows - span + 1])
        table = np.maximum(table[:-span], table[span:])
        span *= 2
    return out


def _select(t, x, t_start):
    """Return the samples at or after t_start (s), at least two of them."""
    keep = t >= t_start
    if np.count_nonzero(keep) < 2 or t[keep][-1] <= t[keep][0]:
        raise SignalError(f't_start = {t_start!r} s leaves fewer than two distinct sample '
                          f'times of the record [{float(t[0])!r}, {float(t[-1])!r}] s')
    return t[keep], x[keep]


def rms(t, x, t_start=None):
    """
    Time-weighted RMS of ``x`` (trapezoidal rule) over the record or from ``t_start``.

    On a uniformly sampled sine of whole periods the trapezoidal mean is exact to rounding,
    so ``sqrt(2) * rms`` is then its amplitude.

    Parameters
    ----------
    t : array_like
        Sample times, s, non-decreasing.
    x : array_like
        Signal, e.g. swing angle, rad.
    t_start : float, optional
        Use only the samples at or after this time, s.

    Returns
    -------
    float
        RMS, in the unit of ``x``.

    """
    t, x = _record(t, x, min_samples=2)
    t, x = _select(t, x, t[0] if t_start is None else float(t_start))
    square = x * x
    integral = np.sum(0.5 * (square[1:] + square[:-1]) * np.diff(t))
    return float(math.sqrt(integral / (t[-1] - t[0])))


def steady_amplitude(t, x, period=None, periods=3, t_start=None, method='max_abs'):
    """
    Return the amplitude of the settled end of a record.

    The settled end is the last ``periods`` periods, or the record from ``t_start``.

    Parameters
    ----------
    t : array_like
        Sample times, s, non-decreasing.
    x : array_like
        Swing angle, rad.
    period : float, optional
        Period of the swing, s; with ``periods`` selects the end of the record. The record
        must be at least ``periods * period`` long.
    periods : float
        Number of periods at the end of the record to use.
    t_start : float, optional
        Use the samples at or after this time, s, instead of ``period`` and ``periods``.
    method : {'max_abs', 'half_range', 'rms'}
        ``max |x|``; ``(max x - min x) / 2``, insensitive to a constant offset of the swing;
        or ``sqrt(2) * rms(x)``.

    Returns
    -------
    float
        Amplitude, rad.

    Notes
    -----
    On a pure sine ``A sin(2 pi f t)`` sampled at ``fs`` with at least one period selected,
    'max_abs' and 'half_range' give ``A cos(pi f / fs) <= value <= A``; 'rms' is exact for
    whole periods.

    """
    check_choice('method', method, ('max_abs', 'half_range', 'rms'))
    t, x = _record(t, x, min_samples=2)
    if (t_start is None) == (period is None):
        raise SignalError(f'give either t_start or period, got t_start={t_start!r} and '
                          f'period={period!r}')
    if t_start is None:
        span = check_positive('period', period) * check_positive('periods', periods)
        if t[-1] - t[0] < span * (1.0 - _AGE_TOLERANCE):
            raise SignalError(f'record of {float(t[-1] - t[0])!r} s is shorter than '
                              f'periods * period = {span!r} s')
        t_start = t[-1] - span * (1.0 + _AGE_TOLERANCE)
    t, x = _select(t, x, float(t_start))
    if method == 'max_abs':
        return float(np.max(np.abs(x)))
    if method == 'half_range':
        return float(0.5 * (np.max(x) - np.min(x)))
    return math.sqrt(2.0) * rms(t, x)


def hilbert_envelope(x):
    """
    Envelope ``|x + i H[x]|`` from the FFT-based analytic signal (numpy only).

    The spectrum is kept at zero and Nyquist frequency, doubled at positive and cleared at
    negative frequencies; the record is taken as one period of a periodic signal. Remove
    any mean offset of the swing first: a constant adds a ripple of its size.

    Lag: none, but acausal (offline only). Accuracy on a pure sine: exact to rounding when
    the record holds a whole number of periods; otherwise the jump of the periodic
    extension causes end effects that decay over a few periods from each end.

    Parameters
    ----------
    x : array_like
        Uniformly sampled signal, e.g. swing angle, rad.

    Returns
    -------
    numpy.ndarray
        Envelope, in the unit of ``x``.

    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise SignalError(f'x must be 1-D with at least one sample, got shape {x.shape}')
    _finite('x', x)
    n = x.size
    weight = np.zeros(n)
    weight[0] = 1.0
    weight[1:(n + 1) // 2] = 2.0
    if n % 2 == 0:
        weight[n // 2] = 1.0
    return np.abs(np.fft.ifft(np.fft.fft(x) * weight))


# --------------------------------------------------------------------------------------------
# Peak of a swing between two samples


def hermite_coefficients(theta_a, rate_a, theta_b, rate_b, h):
    """
    Return ``(va, c2, c3)`` of the cubic Hermite interpolant over one step of ``h`` s.

    With ``s`` in [0, 1] the interpolant ``p(s) = theta_a + s (va + s (c2 + s c3))`` matches
    the angles and the rates (times ``h``) at both ends of the step. Floats or arrays.
    """
    delta = theta_b - theta_a
    va, vb = h * rate_a, h * rate_b
    c2 = 3.0 * delta - 2.0 * va - vb
    c3 = -2.0 * delta + va + vb
    return va, c2, c3


def hermite_peak(theta_a, rate_a, theta_b, rate_b, h):
    """
    Return the largest |angle| of the cubic Hermite interpolant inside a step, on arrays.

    For steps where the rate turns (end rates of opposite signs, the caller's selection):
    the interpolant's derivative ``p'(s) = 3 c3 s^2 + 2 c2 s + va`` (a quadratic, see
    :func:`hermite_coefficients`) has exactly one root in [0, 1], and the value there is the
    crest of the swing between the two samples. Exact for cubics; for a sampled sine of
    ``N`` steps per period the relative error is of order ``(2 pi / N)**4 / 384``. Used by
    the steady-amplitude measurements of the studies (:mod:`crane_absorber.studies.steady`,
    :mod:`crane_absorber.studies.continuation`); :func:`hermite_peak_float` is the same on
    Python floats.
    """
    va, c2, c3 = hermite_coefficients(theta_a, rate_a, theta_b, rate_b, h)
    qa, qb, qc = 3.0 * c3, 2.0 * c2, va           # p'(s) = qa s^2 + qb s + qc
    disc = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
    q = -0.5 * (qb + np.copysign(disc, qb))
    with np.errstate(divide='ignore', invalid='ignore'):
        r1 = np.where(qa != 0.0, q / qa, np.inf)
        r2 = np.where(q != 0.0, qc / q, -qc / np.where(qb != 0.0, qb, 1.0))
    s = np.where((r1 >= 0.0) & (r1 <= 1.0), r1, r2)
    s = np.clip(np.nan_to_num(s, nan=0.5), 0.0, 1.0)
    return np.abs(theta_a + s * (va + s * (c2 + s * c3)))


def hermite_peak_float(theta_a, rate_a, theta_b, rate_b, h):
    """
    Return the largest |angle| over a step: both ends and the interpolant's crest, on floats.

    The float fast path of :func:`hermite_peak` (same interpolant, same
    :func:`hermite_coefficients`), for a step where the rate turns; it also takes the larger
    end value, and without a real root of ``p'`` in [0, 1] returns that.
    """
    va, c2, c3 = hermite_coefficients(theta_a, rate_a, theta_b, rate_b, h)
    qa, qb, qc = 3.0 * c3, 2.0 * c2, va
    best = max(abs(theta_a), abs(theta_b))
    if qa == 0.0:
        roots = (-qc / qb,) if qb != 0.0 else ()
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc < 0.0:
            return best
        root = math.sqrt(disc)
        q = -0.5 * (qb + math.copysign(root, qb))
        roots = (q / qa, qc / q) if q != 0.0 else (-qb / (2.0 * qa),)
    for s in roots:
        if 0.0 <= s <= 1.0:
            value = abs(theta_a + s * (va + s * (c2 + s * c3)))
            if value > best:
                best = value
    return best
