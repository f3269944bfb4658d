"""
Frequency responses of a linearised crane and their exact peaks over a band.

:class:`Spectrum` writes |H(omega)|^2 of each output (payload, absorber, the absorber's
swing in its bearing) as a rational function of x = (omega / Omega)^2; the peaks are the
roots of its derivative's numerator, so they are exact, not sampled. :func:`performance`
turns them into the :class:`Performance` of a crane at the design side force, the payload
alone beside it. The numerical and H-infinity tunings search on these peaks.

Amplitudes are magnitudes of the linear FRF (the sign of the paper's -F does not matter).
"""

import contextlib
from dataclasses import dataclass
import math
import threading

from crane_absorber import cases
from crane_absorber import linear
from crane_absorber import model
from crane_absorber.errors import check_non_negative, ParameterError
from crane_absorber.tuning.geometry import reference_frequency

import numpy as np

DESIGN_FORCE_FRACTION = cases.DESIGN_FORCE_FRACTION
"""Default design side force as a fraction of the suspended weight m_t g (the paper's f1)."""

DEFAULT_BAND = (0.5, 1.5)
"""Default frequency band for peaks, in units of the reference frequency Omega = sqrt(g/l)."""

_REAL_TOL = 1e-7       # a root of the FRF's derivative polynomial counts as real below this

_PACE = threading.local()   # .pause: called before each Spectrum is built, in this thread


@contextlib.contextmanager
def paced(pause):
    """
    Call ``pause()`` before each frequency response this thread builds, within the block.

    A tuning search in a thread of a live process pauses (sleeps) between its frequency
    responses so that it never holds the GIL for long (the retune worker's last resort,
    :class:`crane_absorber.live.retune.RetuneWorker`). Other threads are not affected.
    """
    before = getattr(_PACE, 'pause', None)
    _PACE.pause = pause
    try:
        yield
    finally:
        _PACE.pause = before


@dataclass(frozen=True)
class Performance:
    """
    Linear response of a crane to a side force over a frequency band.

    Attributes
    ----------
    band : (float, float)
        Frequency band, rad/s (one frequency when both ends are equal).
    force : float
        Side-force amplitude on the payload, N.
    peak_frequency : float
        Frequency of the payload's largest amplitude in the band, rad/s.
    payload_peak : float
        Largest payload swing amplitude in the band, rad.
    absorber_peak : float
        Largest absorber swing amplitude (its absolute angle) in the band, rad.
    relative_peak : float
        Largest swing of the absorber relative to the hub (the stroke in the bearing, what its
        clearance must allow), rad.
    stroke_ratio : float
        absorber_peak / payload_peak.
    baseline_peak : float
        Largest swing amplitude of the payload alone (same payload mass, cable, damping and
        force, no absorber) in the band, rad.
    reduction : float
        baseline_peak / payload_peak (> 1: the absorber helps).
    payload_maxima : int
        Number of local maxima of the payload amplitude inside the band.

    """

    band: tuple
    force: float
    peak_frequency: float
    payload_peak: float
    absorber_peak: float
    relative_peak: float
    stroke_ratio: float
    baseline_peak: float
    reduction: float
    payload_maxima: int


# --------------------------------------------------------------------------------------------
# Polynomials (ascending coefficients)


def _sub(p, q):
    """Return p - q for ascending coefficient arrays of any lengths."""
    out = np.zeros(max(len(p), len(q)), dtype=np.result_type(p, q))
    out[:len(p)] += p
    out[:len(q)] -= q
    return out


def _der(p):
    """Return the derivative of an ascending coefficient array."""
    if len(p) < 2:
        return np.zeros(1, dtype=p.dtype)
    return p[1:] * np.arange(1, len(p))


def _abs2(coefficients):
    """Return |p(omega)|^2 as a real polynomial in x = omega^2 (p(omega) = sum r_k (i omega)^k)."""
    return np.convolve(coefficients, np.conj(coefficients)).real[::2]


def _horner_scalar(coefficients, x):
    """Return ascending ``coefficients`` (a list) at one number ``x``."""
    out = 0.0
    for coefficient in reversed(coefficients):
        out = out * x + coefficient
    return out


def _horner(coefficients, x):
    """Return ascending ``coefficients`` (an array) at ``x`` (a number or an array)."""
    out = np.zeros(np.shape(x), dtype=np.result_type(coefficients, x))
    for coefficient in coefficients[::-1]:
        out = out * x + coefficient
    return out


# --------------------------------------------------------------------------------------------
# The spectrum of a linear model


class Spectrum:
    """
    |H(omega)|^2 of a linear model's outputs as rational functions of x = (omega/w0)^2.

    Rows of K - omega^2 M + i omega C are scaled by the diagonal of K (H is unchanged), so the
    coefficients are O(1) and the stationary points are roots of a low-degree polynomial: the
    peaks are exact, not sampled. Coefficients are ascending. Outputs are keyed 0 (th1),
    1 (th2) or 'relative' (th2 - th1).
    """

    def __init__(self, lm, w0):
        pause = getattr(_PACE, 'pause', None)
        if pause is not None:
            pause()
        n = lm.dof
        m, c, k = lm.mass[:n, :n], lm.damping[:n, :n], lm.stiffness[:n, :n]
        scale = 1.0 / np.diag(k)
        z = [[np.array([k[i, j], 1j * w0 * c[i, j], -w0 * w0 * m[i, j]]) * scale[i]
              for j in range(n)] for i in range(n)]
        b = lm.force_input[:n] * scale
        if n == 1:
            det, self._nums = z[0][0], [np.array([b[0] + 0j]), np.zeros(1, complex)]
        else:
            det = np.convolve(z[0][0], z[1][1]) - np.convolve(z[0][1], z[1][0])
            self._nums = [z[1][1] * b[0] - z[0][1] * b[1], z[0][0] * b[1] - z[1][0] * b[0]]
        self._det = det
        self.den = _abs2(det)
        self._num = {}
        self._slope = {}
        self._slope_lists = {}
        self._lists = {}

    def _numerator(self, key):
        return (self._nums[1] - self._nums[0]) if key == 'relative' else self._nums[key]

    def num(self, key):
        """Return |numerator|^2 of output ``key``."""
        if key not in self._num:
            self._num[key] = _abs2(self._numerator(key))
        return self._num[key]

    def value(self, key, x):
        """
        Return |H|^2 at x = (omega/w0)^2, (rad/N)^2 (inf on an undamped resonance).

        Evaluated from the complex numerator and determinant, never negative (the squared
        polynomials can cancel badly where the determinant is small).
        """
        w = np.sqrt(np.asarray(x, dtype=float))
        numerator = np.abs(_horner(self._numerator(key), w)) ** 2
        with np.errstate(divide='ignore'):
            return numerator / np.abs(_horner(self._det, w)) ** 2

    def slope(self, key):
        """Return (r, r') with r = p' q - p q' (same sign as d|H|^2/dx) for ``key``, cached."""
        if key not in self._slope:
            p, q = self.num(key), self.den
            r = _sub(np.convolve(_der(p), q), np.convolve(p, _der(q)))
            nonzero = np.flatnonzero(r)
            r = r[:nonzero[-1] + 1] if len(nonzero) else r[:1]
            self._slope[key] = (r, _der(r))
        return self._slope[key]

    def stationary(self, key, x_low, x_high):
        """Return [(x, is a maximum)] of the stationary points of |H|^2 in (x_low, x_high)."""
        r, dr = self.slope(key)
        if len(r) < 2:
            return []
        out = []
        for root in np.roots(r[::-1]):
            x = root.real
            if abs(root.imag) <= _REAL_TOL * max(1.0, abs(x)) and x_low < x < x_high:
                out.append((x, bool(_horner(dr, x) < 0.0)))
        return out

    def peak(self, key, x_low, x_high):
        """Return (x at the largest |H|^2 in [x_low, x_high], that |H|^2, interior maxima)."""
        if not np.any(self.num(key)):
            return x_low, 0.0, 0
        if x_high <= x_low:
            return x_low, float(self.value(key, x_low)), 0
        found = self.stationary(key, x_low, x_high)
        candidates = [x_low, x_high] + [x for x, _ in found]
        values = self.value(key, candidates)
        best = int(np.argmax(values))
        return candidates[best], float(values[best]), sum(top for _, top in found)

    def maxima(self, key, x_low, x_high):
        """Return the ascending x of the interior local maxima of |H|^2 in (x_low, x_high)."""
        return sorted(float(x) for x, top in self.stationary(key, x_low, x_high) if top)

    def refine(self, key, x, x_low, x_high):
        """Return the local maximum of |H|^2 next to ``x`` (Newton on r), or None."""
        if key not in self._slope_lists:
            self._slope_lists[key] = tuple(c.tolist() for c in self.slope(key))
        r, dr = self._slope_lists[key]
        x = float(x)
        for _ in range(4):
            curvature = _horner_scalar(dr, x)
            if not curvature < 0.0:
                return None
            move = _horner_scalar(r, x) / curvature
            x -= move
            if not x_low < x < x_high:
                return None
            if abs(move) <= 1e-15 * max(1.0, abs(x)):
                break
        return x

    def value_at(self, key, x):
        """Return :meth:`value` at one x, in plain floats (the local search's inner loop)."""
        if key not in self._lists:
            self._lists[key] = (self._numerator(key).tolist(), self._det.tolist())
        numerator, det = self._lists[key]
        w = math.sqrt(x)
        bottom = abs(_horner_scalar(det, w)) ** 2
        return abs(_horner_scalar(numerator, w)) ** 2 / bottom if bottom > 0.0 else math.inf


def spectrum_of(crane):
    """Return (:class:`Spectrum` of the linearised crane, its reference frequency w0 rad/s)."""
    w0 = reference_frequency(crane)
    return Spectrum(linear.linearize_crane(crane), w0), w0


def payload_output(crane):
    """Return the :class:`Spectrum` key of the payload's swing (1 when it hangs on body 2)."""
    return 1 if crane.reduce().payload_on_body2 else 0


def payload_peak(crane, band):
    """Return (peak |H_payload| over ``band`` rad/s, rad/N; number of interior maxima)."""
    spec, w0 = spectrum_of(crane)
    x_low, x_high = (band[0] / w0) ** 2, (band[1] / w0) ** 2
    _, value, maxima = spec.peak(payload_output(crane), x_low, x_high)
    return math.sqrt(value), maxima


# --------------------------------------------------------------------------------------------
# Performance at the design force


def design_band(crane, band):
    """
    Return ``band`` as (low, high) rad/s, or :data:`DEFAULT_BAND` times Omega when None.

    One frequency (low == high) is a band too; low may be 0.

    Raises
    ------
    ParameterError
        Not a pair of finite numbers with 0 <= low <= high, high > 0.

    """
    if band is None:
        omega = reference_frequency(crane)
        return (DEFAULT_BAND[0] * omega, DEFAULT_BAND[1] * omega)
    try:
        low, high = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ParameterError('band', band, '(low, high) in rad/s') from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high and high > 0.0):
        raise ParameterError('band', band, '(low, high) rad/s with 0 <= low <= high, '
                             'high > 0, both finite')
    return (low, high)


def tuning_input(crane, force=None):
    """
    Return ``(crane, force)`` of a tuning function's inputs: a Crane or a (Crane, SideForce) pair.

    The pair's force is the design force when ``force`` is None and its amplitude is above
    zero (the group constructors' default ``lam = 0`` leaves the default design force).

    Raises
    ------
    ParameterError
        Neither form (:func:`crane_absorber.model.crane_and_force`).

    """
    crane, given = model.crane_and_force(crane)
    if force is None and given is not None and given.amplitude > 0.0:
        force = given
    return crane, force


def design_force(crane, force):
    """
    Return the side-force amplitude, N, of ``force`` (a number or a SideForce).

    None is :data:`DESIGN_FORCE_FRACTION` of the suspended weight.
    """
    if force is None:
        return DESIGN_FORCE_FRACTION * crane.reduce().hub_mass * crane.gravity
    amplitude = force.amplitude if isinstance(force, model.SideForce) else force
    return check_non_negative('force', amplitude)


def performance(crane, band=None, force=None):
    """
    Return the linear response of ``crane`` over a band, at the design force.

    Parameters
    ----------
    crane : Crane or (Crane, SideForce)
        Any kind (the payload alone gives zero absorber amplitudes); a pair as
        :func:`tuning_input` takes it.
    band : (float, float), optional
        rad/s; default :data:`DEFAULT_BAND` times Omega = sqrt(g / payload distance).
    force : float or SideForce, optional
        Side-force amplitude, N; default :data:`DESIGN_FORCE_FRACTION` of the suspended weight.

    Returns
    -------
    Performance

    """
    crane, force = tuning_input(crane, force)
    band = design_band(crane, band)
    amplitude = design_force(crane, force)
    spec, w0 = spectrum_of(crane)
    x_low, x_high = (band[0] / w0) ** 2, (band[1] / w0) ** 2
    key = payload_output(crane)
    x_peak, payload, maxima = spec.peak(key, x_low, x_high)
    absorber = spec.peak(1 - key, x_low, x_high)[1]
    relative = spec.peak('relative', x_low, x_high)[1] if crane.reduce().has_body2 else 0.0
    base = Spectrum(linear.linearize_crane(crane.baseline()), w0)
    baseline = base.peak(0, x_low, x_high)[1]
    payload, absorber = math.sqrt(payload) * amplitude, math.sqrt(absorber) * amplitude
    baseline = math.sqrt(baseline) * amplitude
    return Performance(
        band=band, force=amplitude, peak_frequency=w0 * math.sqrt(x_peak),
        payload_peak=payload, absorber_peak=absorber,
        relative_peak=math.sqrt(relative) * amplitude,
        stroke_ratio=absorber / payload if payload > 0 else math.nan,
        baseline_peak=baseline, reduction=baseline / payload if payload > 0 else math.nan,
        payload_maxima=maxima)
