"""
Broadband excitation of the crane: wind gusts and sea states.

By Monte Carlo on the batch integrator and by the linear spectral integral.

The paper forces its cranes with one sine. Real payloads swing under wind gusts and, on a
ship, under the motion of the boom tip in a sea state: both are stationary random processes
described by a one-sided power spectral density S(omega) (units of the input squared per
rad/s). Two inputs exist:

- ``'force'``: a horizontal side force on the payload, N (:class:`DavenportGust`,
  :class:`WhiteNoise`); it enters the model as ``ext_fx``;
- ``'suspension'``: a horizontal acceleration of the suspension point, m/s^2
  (:class:`JonswapSea`, :class:`WhiteNoise`); it enters as ``accel_x``.

The spectra live in :mod:`crane_absorber.studies.spectra` (re-exported here).

Linear spectral prediction
--------------------------
With H(omega) the receptance of an output (payload angle, absorber angle, or the stroke
th2 - th1 in the hub bearing) to the input, from :mod:`crane_absorber.linear`::

    sigma^2 = integral over the band of |H(omega)|^2 S(omega) d omega

(:func:`spectral_response`), by Gauss-Legendre panels refined around every damped mode and
every feature of the spectrum (its peak, its band edges).

Monte Carlo
-----------
:func:`realise` draws input histories by random-phase harmonic superposition on the
frequency grid omega_k = k d_omega, d_omega = 2 pi / duration, inside the band::

    u(t) = Re sum_k c_k exp(i omega_k t),   E |c_k|^2 = 2 S(omega_k) d_omega

with c_k of modulus sqrt(2 S d_omega) and a uniform random phase ('deterministic'
amplitudes, the classical Shinozuka form) or complex Gaussian ('rayleigh' amplitudes: a
Gaussian process). The histories are periodic with period ``duration`` and are evaluated at
the step midpoints by one inverse FFT. :func:`monte_carlo` integrates a batch of cranes x
intensities x realisations at once with :func:`crane_absorber.integrate.integrate_batch`,
one RK4 step at a time with the input held at its midpoint value over the step (second
order in the step), started from the linear steady state of each realisation (so that no
start-up transient has to ring down), and averages the squared angles over one whole
period of the input. In the linear limit the time average of one realisation over one
period is then *exactly* sum_k |c_k|^2 |H(omega_k)|^2 / 2 (:func:`discrete_response`): with
deterministic amplitudes every realisation gives the spectral sum (no sampling error at
all); with Rayleigh amplitudes the realisations scatter and the ensemble has a standard
error. What remains are the nonlinearity and the integration error: at small forcing the
Monte Carlo RMS must agree with the linear prediction within the statistical error (the
test oracle), at large forcing the difference measures the nonlinearity.

Everything is in SI; angles in rad. No rclpy, no matplotlib.

"""

from dataclasses import dataclass, replace
import math

from crane_absorber import dynamics, execution, integrate, linear, model
from crane_absorber.errors import check_band, check_non_negative, check_positive_int
from crane_absorber.errors import check_choice, check_positive
from crane_absorber.studies.spectra import (  # noqa: F401 (re-exported: broadband's inputs)
    AIR_DENSITY, check_spectrum, DavenportGust, INPUTS, JonswapSea, WhiteNoise)
import numpy as np

AMPLITUDES = ('deterministic', 'rayleigh')
"""Harmonic amplitudes of :func:`realise`: fixed modulus, or complex Gaussian."""

OUTPUTS = ('payload', 'absorber', 'relative')
"""Outputs: payload swing angle, absorber swing angle, stroke th2 - th1 in the hub bearing."""

DEFAULT_BAND_FACTORS = (0.1, 5.0)
"""Default frequency band in units of the crane's reference frequency Omega = sqrt(g/L)."""

DEFAULT_STEPS_PER_PERIOD = 60
"""Default Monte Carlo steps per swing period 2 pi / Omega."""

DEFAULT_CHUNK = 64
"""Realisations per chunk of :func:`monte_carlo` on a cluster (here: all in one chunk)."""

_GL_ORDER = 16
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(_GL_ORDER)
_MODE_OFFSETS = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0)
_LOG_PANELS = 48
_PROBE = 1e-6


# --------------------------------------------------------------------------------------------
# Linear transfer


def reference_frequency(crane):
    """Omega = sqrt(g / payload distance), rad/s."""
    return math.sqrt(crane.gravity / crane.reduce().payload_distance)


def band_around(crane, factors):
    """Return the band ``factors`` (low, high) times the crane's Omega, rad/s."""
    omega = reference_frequency(crane)
    return (factors[0] * omega, factors[1] * omega)


def default_band(crane):
    """Return :data:`DEFAULT_BAND_FACTORS` times the crane's Omega, rad/s."""
    return band_around(crane, DEFAULT_BAND_FACTORS)


def _check_band(band):
    """Return the band ``(low, high)``, rad/s: finite, ``0 <= low < high`` (errors.check_band)."""
    low, high = check_band('band', band, positive=False)
    check_non_negative('band low', low)
    return (low, high)


def input_model(crane, source='force'):
    """
    Return the crane's :class:`~crane_absorber.linear.LinearModel` with one input's vector.

    ``source`` (one of :data:`INPUTS`): ``'force'``, a horizontal force on the payload (B
    in m: generalised force per N); ``'suspension'``, a horizontal acceleration of the
    suspension point (kg m: generalised force per m/s^2), taken from
    :func:`crane_absorber.dynamics.dynamics` by a difference quotient at rest, like
    :func:`crane_absorber.linear.linearize` takes B.
    """
    check_choice('input', source, INPUTS)
    lm = linear.linearize_crane(crane)
    if source == 'force':
        return lm
    two_body = crane.reduce()
    still = dynamics.make_params(two_body)
    pushed = dynamics.make_params(two_body, suspension_accel=(_PROBE, 0.0))
    zero = (0.0, 0.0, 0.0, 0.0)
    acc = (np.array(dynamics.dynamics(0.0, zero, pushed)[2:])
           - np.array(dynamics.dynamics(0.0, zero, still)[2:])) / _PROBE
    b = lm.mass @ acc
    if not two_body.has_body2:
        b[1] = 0.0
    return replace(lm, force_input=b)


def receptances(lm, omega):
    """Receptances of (payload, absorber, relative) to the model's input, shape (3, len)."""
    h = lm.frf(omega)
    payload = 1 if lm.payload_on_body2 else 0
    if not lm.has_body2:
        zero = np.zeros(h.shape[0], dtype=complex)
        return np.stack([h[:, 0], zero, zero])
    return np.stack([h[:, payload], h[:, 1 - payload], h[:, 1] - h[:, 0]])


def _modes(lm):
    """(frequency, half-width) of every damped mode, rad/s; raise if one is undamped."""
    out = []
    for lam in lm.damped_modes():
        if lam.real >= 0.0:
            raise model.ParameterError('damping', float(-lam.real),
                                       'a crane whose every swing mode is damped (> 0): an '
                                       'undamped mode has an infinite broadband response')
        out.append((abs(lam.imag), -lam.real))
    return out


def _panel_edges(band, modes, features):
    low, high = band
    points = {low, high}
    start = max(low, 1e-6 * high)
    points.update(np.geomspace(start, high, _LOG_PANELS + 1).tolist())
    for centre, width in list(modes) + list(features):
        for k in _MODE_OFFSETS:
            for p in (centre - k * width, centre + k * width):
                if low < p < high:
                    points.add(float(p))
            if width == 0.0:
                break
    return np.array(sorted(points))


def _quadrature(band, modes, features):
    """Nodes and weights of Gauss-Legendre panels on the band, refined where needed."""
    edges = _panel_edges(band, modes, features)
    a, b = edges[:-1, None], edges[1:, None]
    nodes = 0.5 * (a + b) + 0.5 * (b - a) * _GL_NODES[None, :]
    weights = 0.5 * (b - a) * _GL_WEIGHTS[None, :]
    return nodes.ravel(), weights.ravel()


@dataclass(frozen=True)
class SpectralResult:
    """
    Linear stationary response of a crane to a broadband input.

    Attributes
    ----------
    band : (float, float)
        rad/s.
    input_variance : float
        Variance of the input inside the band, input units^2.
    payload_variance, absorber_variance, relative_variance : float
        rad^2 (0 for the absorber and relative outputs of the payload alone).

    """

    band: tuple
    input_variance: float
    payload_variance: float
    absorber_variance: float
    relative_variance: float

    @property
    def payload_rms(self):
        return math.sqrt(self.payload_variance)

    @property
    def absorber_rms(self):
        return math.sqrt(self.absorber_variance)

    @property
    def relative_rms(self):
        return math.sqrt(self.relative_variance)

    def rms(self, output):
        """RMS of one output of :data:`OUTPUTS`, rad."""
        check_choice('output', output, OUTPUTS)
        return math.sqrt(getattr(self, f'{output}_variance'))


def spectral_response(crane, spectrum, band=None):
    """
    sigma^2 = integral |H(omega)|^2 S(omega) d omega of the linearised crane, per output.

    Parameters
    ----------
    crane : Crane
        Any kind; every swing mode must be damped.
    spectrum : WhiteNoise, DavenportGust, JonswapSea or any object with ``input`` and
        ``density(omega)``
    band : (float, float), optional
        Integration band, rad/s; default :func:`default_band`.

    Returns
    -------
    SpectralResult

    """
    check_spectrum(spectrum)
    band = _check_band(default_band(crane) if band is None else band)
    lm = input_model(crane, spectrum.input)
    features = getattr(spectrum, 'features', lambda: ())()
    nodes, weights = _quadrature(band, _modes(lm), features)
    s = spectrum.density(nodes)
    h = receptances(lm, nodes)
    var = (np.abs(h) ** 2 * (s * weights)[None, :]).sum(axis=1)
    return SpectralResult(band=band, input_variance=float(np.sum(s * weights)),
                          payload_variance=float(var[0]), absorber_variance=float(var[1]),
                          relative_variance=float(var[2]))


# --------------------------------------------------------------------------------------------
# Realisations


@dataclass(frozen=True)
class Realisations:
    """
    Input histories by harmonic superposition, periodic with period ``duration``.

    u_r(t) = Re sum_k coefficients[r, k] exp(i omega[k] t).

    Attributes
    ----------
    spectrum : object
    band : (float, float)
        rad/s.
    duration : float
        Period of the histories, s (= 2 pi / d_omega).
    step : float
        Time step, s; duration / step is an integer.
    omega : ndarray, shape (K,)
        Harmonic frequencies, rad/s.
    coefficients : ndarray, shape (count, K), complex
    values : ndarray, shape (count, n)
        u at the step midpoints (j + 1/2) step, j = 0 .. n - 1.
    amplitudes : str

    """

    spectrum: object
    band: tuple
    duration: float
    step: float
    omega: np.ndarray
    coefficients: np.ndarray
    values: np.ndarray
    amplitudes: str

    @property
    def count(self):
        return self.coefficients.shape[0]

    @property
    def steps(self):
        return self.values.shape[1]

    def at(self, t):
        """Return u at times ``t`` by the direct sum, shape (count, len(t)) (slow; for checks)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        phase = np.exp(1j * self.omega[:, None] * t[None, :])
        return (self.coefficients @ phase).real

    def variance(self):
        """Time variance of each history over one period, sum |c_k|^2 / 2, shape (count,)."""
        return 0.5 * np.sum(np.abs(self.coefficients) ** 2, axis=1)


def _generator(seed):
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def realise(spectrum, band, duration, step, count, seed=None, amplitudes='deterministic'):
    """
    Draw ``count`` input histories of a spectrum (random-phase harmonic superposition).

    Parameters
    ----------
    spectrum : object
        With ``density(omega)`` and ``input``.
    band : (float, float)
        rad/s; harmonics k d_omega inside it are used.
    duration : float
        Period of the histories, s: d_omega = 2 pi / duration.
    step : float
        s; adjusted down so that duration / step is an integer.
    count : int
        Number of realisations, >= 1.
    seed : int, numpy.random.Generator or None
        Seed of the numpy Generator that draws the phases (and amplitudes).
    amplitudes : {'deterministic', 'rayleigh'}
        Fixed modulus sqrt(2 S d_omega) with a random phase, or complex Gaussian.

    Returns
    -------
    Realisations

    Raises
    ------
    ParameterError
        Bad inputs, a band with no harmonic, or a band above the Nyquist frequency pi / step.

    """
    check_spectrum(spectrum)
    band = _check_band(band)
    duration = check_positive('duration', duration)
    step = check_positive('step', step)
    check_choice('amplitudes', amplitudes, AMPLITUDES)
    count = check_positive_int('count', count)
    n = int(math.ceil(duration / step - 1e-9))
    h = duration / n
    d_omega = 2.0 * math.pi / duration
    k_low = max(1, int(math.ceil(band[0] / d_omega - 1e-9)))
    k_high = int(math.floor(band[1] / d_omega + 1e-9))
    if k_high < k_low:
        raise model.ParameterError('duration', duration,
                                   f'long enough for a harmonic 2 pi k / duration inside the '
                                   f'band {band} rad/s')
    if 2 * k_high >= n:
        raise model.ParameterError('step', step,
                                   f'< pi / {band[1]:.6g} s (the band must lie below the '
                                   'Nyquist frequency pi / step)')
    k = np.arange(k_low, k_high + 1)
    omega = k * d_omega
    level = np.sqrt(np.maximum(spectrum.density(omega), 0.0) * d_omega)
    rng = _generator(seed)
    if amplitudes == 'deterministic':
        phase = rng.uniform(0.0, 2.0 * math.pi, size=(count, k.size))
        coefficients = math.sqrt(2.0) * level[None, :] * np.exp(1j * phase)
    else:
        z = rng.standard_normal(size=(count, k.size, 2))
        coefficients = level[None, :] * (z[..., 0] + 1j * z[..., 1])
    spectrum_full = np.zeros((count, n // 2 + 1), dtype=complex)
    spectrum_full[:, k] = coefficients * np.exp(0.5j * omega * h)[None, :] * (0.5 * n)
    values = np.fft.irfft(spectrum_full, n=n, axis=1)
    return Realisations(spectrum=spectrum, band=band, duration=duration, step=h,
                        omega=omega, coefficients=coefficients, values=values,
                        amplitudes=amplitudes)


def discrete_response(crane, realisations):
    """
    Linear mean squares of each realisation over one period, sum |c_k H_k|^2 / 2.

    The exact linear-limit target of :func:`monte_carlo` for those realisations.

    Returns
    -------
    dict
        output name -> ndarray, shape (count,), rad^2.

    """
    lm = input_model(crane, realisations.spectrum.input)
    h = receptances(lm, realisations.omega)
    power = np.abs(realisations.coefficients) ** 2
    return {name: 0.5 * power @ (np.abs(h[i]) ** 2) for i, name in enumerate(OUTPUTS)}


# --------------------------------------------------------------------------------------------
# Monte Carlo


@dataclass(frozen=True)
class MonteCarloResult:
    """
    Time statistics of every crane x intensity x realisation of a Monte Carlo run.

    Arrays have shape ``batch + (count,)``, ``batch`` being the shape of the cranes (``()``
    for one crane) followed by that of the intensity scales (``()`` without scales). Mean
    squares are time averages over one period of the input (about zero), peaks max |angle|
    at the step ends of that period, rad^2 and rad.

    Attributes
    ----------
    payload_mean_square, absorber_mean_square, relative_mean_square : ndarray
    payload_peak, absorber_peak : ndarray
    duration, settle, step : float
        Measured period, discarded settling time and step, s.
    history_t : ndarray or None
        Times of the recorded history, s.
    history : ndarray or None
        Payload and absorber angles of the first realisations, shape
        ``batch + (kept, 2, len(history_t))``, rad.

    """

    payload_mean_square: np.ndarray
    absorber_mean_square: np.ndarray
    relative_mean_square: np.ndarray
    payload_peak: np.ndarray
    absorber_peak: np.ndarray
    duration: float
    settle: float
    step: float
    history_t: object = None
    history: object = None

    @property
    def count(self):
        return self.payload_mean_square.shape[-1]

    def mean_square(self, output):
        """Ensemble mean of the mean square, ``batch`` shape, rad^2."""
        check_choice('output', output, OUTPUTS)
        return getattr(self, f'{output}_mean_square').mean(axis=-1)

    def mean_square_error(self, output):
        """Return the standard error of :meth:`mean_square` over the realisations, rad^2."""
        ms = getattr(self, f'{output}_mean_square')
        if self.count < 2:
            return np.full(ms.shape[:-1], np.nan)
        return ms.std(axis=-1, ddof=1) / math.sqrt(self.count)

    def rms(self, output):
        """Return the square root of the ensemble mean square, rad."""
        return np.sqrt(self.mean_square(output))

    def rms_error(self, output):
        """Return the standard error of :meth:`rms` (delta method), rad."""
        rms = self.rms(output)
        with np.errstate(divide='ignore', invalid='ignore'):
            return np.where(rms > 0, self.mean_square_error(output) / (2.0 * rms), 0.0)


def _as_batch(cranes):
    if isinstance(cranes, model.Crane):
        return [cranes], ()
    cranes = list(cranes)
    if not cranes or not all(isinstance(c, model.Crane) for c in cranes):
        raise model.ParameterError('cranes', cranes, 'a Crane or a non-empty list of Cranes')
    return cranes, (len(cranes),)


def monte_carlo(cranes, spectrum, *, duration, count, seed=None, step=None, band=None,
                amplitudes='deterministic', scales=None, settle=0.0, keep_history=0,
                realisations=None, executor=None, chunk=None, progress=None):
    """
    Monte Carlo swing statistics of cranes under a broadband input, on the batch integrator.

    Every crane sees the same realisations (common random numbers: differences between the
    cranes are measured with less scatter than the cranes themselves).

    Parameters
    ----------
    cranes : Crane or sequence of Crane
        One crane, or a batch axis of them.
    spectrum : object
        With ``density(omega)`` and ``input`` ('force': horizontal force on the payload,
        'suspension': horizontal suspension acceleration).
    duration : float
        Measured time, s: one period of the input histories (d_omega = 2 pi / duration).
    count : int
        Realisations.
    seed : int, Generator or None
        Seed of the numpy Generator that draws the histories.
    step : float, optional
        s; default the shortest swing period 2 pi / Omega of the cranes over
        :data:`DEFAULT_STEPS_PER_PERIOD`, and below pi / (8 band high).
    band : (float, float), optional
        rad/s; default :func:`default_band` of the first crane.
    amplitudes : {'deterministic', 'rayleigh'}
        Harmonic amplitudes of the histories, see :func:`realise`.
    scales : array_like, optional
        Intensity factors multiplying the input (an extra batch axis): the spectrum is
        scaled by scale^2.
    settle : float
        Time integrated before the measured period, s (the linear steady-state start makes
        it unnecessary in the linear limit; use it for strongly nonlinear runs).
    keep_history : int
        Keep the payload and absorber angles of this many realisations at every step.
    realisations : Realisations, optional
        Reuse these histories (then ``duration``, ``step``, ``band``, ``count``, ``seed``
        and ``amplitudes`` come from them).
    executor : optional
        Where the chunks of realisations run (:mod:`crane_absorber.execution`);
        default here. The histories are drawn here, once; each chunk integrates its own
        realisations for every crane and scale, so the result is the same bit for bit
        whatever ``chunk`` and wherever it runs.
    chunk : int, optional
        Realisations per chunk (default: all in one chunk here,
        :data:`DEFAULT_CHUNK` on a cluster).
    progress : callable, optional
        ``progress(done, total)`` in realisations, as chunks complete.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ParameterError
        Bad inputs.
    crane_absorber.integrate.DivergenceError
        A realisation ran away (forcing far too strong).

    """
    check_spectrum(spectrum)
    crane_list, crane_shape = _as_batch(cranes)
    scale_values, scale_shape = _scale_axis(scales)
    settle = check_non_negative('settle', settle)
    keep_history = check_positive_int('keep_history', keep_history, minimum=0)
    if realisations is None:
        band = _check_band(default_band(crane_list[0]) if band is None else band)
        if step is None:
            fastest = max(reference_frequency(c) for c in crane_list)
            step = min(2.0 * math.pi / fastest / DEFAULT_STEPS_PER_PERIOD,
                       math.pi / (8.0 * band[1]))
        realisations = realise(spectrum, band, duration, step, count, seed, amplitudes)
    elif realisations.spectrum.input != spectrum.input:
        raise model.ParameterError('realisations', realisations.spectrum.input,
                                   f'histories of a {spectrum.input!r} input')
    h, n, count = realisations.step, realisations.steps, realisations.count
    keep = min(int(keep_history), count)
    n_settle = int(math.ceil(settle / h - 1e-9))
    x0 = _linear_start(crane_list, spectrum.input, realisations, scale_values)
    sums, peaks, history = _run_chunks(crane_list, spectrum.input, realisations,
                                       scale_values, x0, n_settle, keep, executor, chunk,
                                       progress)
    out_shape = crane_shape + scale_shape + (count,)

    def shaped(a):
        return a.reshape(out_shape)

    history_t = None
    if keep:
        history = history.reshape(crane_shape + scale_shape + (keep, 2, n))
        history_t = (n_settle + 1 + np.arange(n)) * h
    return MonteCarloResult(
        payload_mean_square=shaped(sums[0]), absorber_mean_square=shaped(sums[1]),
        relative_mean_square=shaped(sums[2]), payload_peak=shaped(peaks[0]),
        absorber_peak=shaped(peaks[1]), duration=n * h, settle=n_settle * h, step=h,
        history_t=history_t, history=history)


def _scale_axis(scales):
    """Return the intensity factors of :func:`monte_carlo` and their batch shape."""
    if scales is None:
        return np.ones(1), ()
    scale_values = np.atleast_1d(np.asarray(scales, dtype=float))
    if scale_values.ndim != 1 or not np.all(np.isfinite(scale_values)):
        raise model.ParameterError('scales', scales, 'a 1-D array of finite factors')
    return scale_values, (scale_values.size,)


def _linear_start(crane_list, source, realisations, scale_values):
    """
    Linear steady state at t = 0 of every realisation for each crane, scaled.

    Shape (cranes, scales, realisations, 4).
    """
    count = realisations.count
    x0 = np.zeros((len(crane_list), scale_values.size, count, 4))
    for i, crane in enumerate(crane_list):
        lm = input_model(crane, source)
        frf = lm.frf(realisations.omega)                            # (K, 2)
        c = realisations.coefficients                               # (count, K)
        x0[i, :, :, 0] = (c @ frf[:, 0]).real[None, :]
        x0[i, :, :, 1] = (c @ frf[:, 1]).real[None, :]
        x0[i, :, :, 2] = (c @ (1j * realisations.omega * frf[:, 0])).real[None, :]
        x0[i, :, :, 3] = (c @ (1j * realisations.omega * frf[:, 1])).real[None, :]
    x0 *= scale_values[None, :, None, None]
    return x0


def _run_chunks(crane_list, source, realisations, scale_values, x0, n_settle, keep,
                executor, chunk, progress):
    """Run :func:`monte_carlo_chunk` over chunks of realisations; assemble the outputs."""
    count = realisations.count
    if chunk is None:
        chunk = count if execution.is_local(executor) else DEFAULT_CHUNK
    parts = execution.split(count, chunk)
    shape = x0.shape[:-1]
    sums = np.zeros((3,) + shape)
    peaks = np.zeros((2,) + shape)
    history = np.zeros(shape[:2] + (keep, 2, realisations.steps)) if keep else None
    chunks = [execution.Chunk((crane_list, source, realisations.values[part],
                               realisations.step, scale_values, x0[:, :, part], n_settle,
                               max(0, min(keep, part.stop) - part.start)),
                              part.stop - part.start, part.start) for part in parts]

    def store(index, result):
        part = parts[index]
        s, p, h = result
        sums[..., part], peaks[..., part] = s, p
        if h is not None:
            history[:, :, part.start:part.start + h.shape[2]] = h

    def where(index, chunk_, point):
        return f'realisations {chunk_.start}..{chunk_.start + chunk_.size - 1}'

    execution.run(monte_carlo_chunk, chunks, executor=executor, label='monte_carlo',
                  on_result=store, progress=progress, where=where)
    return sums, peaks, history


def monte_carlo_chunk(crane_list, source, values, h, scale_values, x0, n_settle, keep):
    """
    Integrate every crane x scale x realisation step by step, the input held per step.

    One chunk of :func:`monte_carlo`, a pure function of its inputs (what travels to a
    worker): the cranes, the input kind, the chunk's input histories ``values`` (count, n)
    at the step midpoints, the step ``h`` s, the intensity factors, the starts x0 (cranes,
    scales, count, 4), the settling steps and how many histories to keep. Returns the summed
    squares of (payload, absorber, relative) over the measured period divided by its step
    count, (3, cranes, scales, count); the peaks of (payload, absorber), (2, ...); and the
    history of the first ``keep`` realisations (or None).
    """
    n = values.shape[1]
    shape = x0.shape[:-1]                               # (crane, scale, realisation)
    base = dynamics.stack_params([dynamics.make_params(c.reduce()) for c in crane_list])
    base = dynamics.Params(*(np.asarray(v, dtype=float)[:, None, None] for v in base))
    # Uniform fields as floats once, so that each one-step call does scalar work for them.
    base = integrate.compact_params(base)
    field = 'ext_fx' if source == 'force' else 'accel_x'
    pick = np.array([c.reduce().payload_on_body2 for c in crane_list])[:, None, None]
    has_body2 = np.array([c.reduce().has_body2 for c in crane_list])[:, None, None]
    sums = np.zeros((3,) + shape)
    peaks = np.zeros((2,) + shape)
    history = np.zeros(shape[:2] + (keep, 2, n)) if keep else None
    x = x0
    t = 0.0
    scale = scale_values[None, :, None]
    for j in range(n_settle + n):
        u = values[:, j % n][None, None, :] * scale
        params = base._replace(**{field: u})
        _, states = integrate.integrate_batch(params, x, t + h, h, t0=t)
        x = states[-1]
        t = (j + 1) * h
        if j < n_settle:
            continue
        th1, th2 = x[..., 0], x[..., 1]
        payload = np.where(pick, th2, th1)
        absorber = np.where(has_body2, np.where(pick, th1, th2), 0.0)
        relative = np.where(has_body2, th2 - th1, 0.0)
        sums[0] += payload * payload
        sums[1] += absorber * absorber
        sums[2] += relative * relative
        np.maximum(peaks[0], np.abs(payload), out=peaks[0])
        np.maximum(peaks[1], np.abs(absorber), out=peaks[1])
        if keep:
            history[:, :, :, 0, j - n_settle] = payload[:, :, :keep]
            history[:, :, :, 1, j - n_settle] = absorber[:, :, :keep]
    sums /= n
    return sums, peaks, history


__all__ = ['AIR_DENSITY', 'AMPLITUDES', 'DEFAULT_BAND_FACTORS', 'DEFAULT_STEPS_PER_PERIOD',
           'DEFAULT_CHUNK', 'DavenportGust', 'INPUTS', 'JonswapSea', 'MonteCarloResult',
           'OUTPUTS', 'Realisations', 'SpectralResult', 'WhiteNoise', 'band_around',
           'default_band', 'discrete_response', 'input_model', 'monte_carlo',
           'monte_carlo_chunk', 'realise', 'receptances', 'reference_frequency',
           'spectral_response']
