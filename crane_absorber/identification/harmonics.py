"""
Forced harmonics: spectral lines of a steady forcing, told from the crane's modes.

A line of the spectrum is tested over ``segments`` equal parts of the record: at its
frequency f0 the complex amplitude z_k (least-squares cos/sin fit, phase to absolute time)
of a steady forcing is the same in every part, up to noise and to a phase that grows
linearly when f0 is a little off. A mode does not keep both: excited by broadband wind its
amplitude and phase wander from part to part (a narrow-band random process, amplitude
spread ~0.5 of its mean once a part is longer than its decay time 1/(zeta omega)); after a
stop or a push its amplitude falls from part to part. So a line is a *harmonic* when the
spread of |z_k| is below :data:`AMPLITUDE_SPREAD` of its mean, its amplitude changes by less
than :data:`AMPLITUDE_TREND` over the record (the trend of log |z_k|: a lightly damped free
decay changes by zeta omega T, a steady forcing not at all) and the phase, after its linear
trend, spreads less than :data:`PHASE_SPREAD` rad. A harmonic is reported with its
frequency (f0 corrected by the phase trend) and amplitude, and subtracted from the record
before any mode is identified: it is never a mode. Limit: a mode whose decay time exceeds
a part (``duration / segments``) and that is excited by a forcing narrower than its own
peak cannot be told from a harmonic by this test.
"""

from dataclasses import asdict, dataclass
import math

from crane_absorber.identification.record import lines, refine_peak
import numpy as np

AMPLITUDE_SPREAD = 0.1
"""Largest std/mean of a harmonic's amplitude over the parts of the record."""

PHASE_SPREAD = 0.1
"""Largest std (rad) of a harmonic's phase over the parts, its linear trend removed."""

AMPLITUDE_TREND = 0.05
"""Largest change of a harmonic's amplitude over the record (trend of log amplitude)."""

SEGMENTS = 8
"""Parts of the record the test compares."""


@dataclass(frozen=True)
class Harmonic:
    """
    A forced line: frequency (Hz), amplitude (the record's units) and its spreads.

    ``amplitude_spread`` is std/mean of the amplitude over the parts of the record,
    ``amplitude_trend`` its relative change from the first part to the last (fitted),
    ``phase_spread`` the std of the phase (rad) after its linear trend.
    """

    frequency: float
    amplitude: float
    amplitude_spread: float
    phase_spread: float
    amplitude_trend: float = 0.0

    def to_dict(self):
        """Return the fields as a JSON-ready dict."""
        return {k: float(v) for k, v in asdict(self).items()}


def _fit(t, y, f):
    """Least-squares ``(complex amplitude, fitted sinusoid)`` of ``y`` at ``f`` Hz."""
    w = 2.0 * math.pi * f * t
    basis = np.column_stack((np.cos(w), np.sin(w), np.ones_like(t)))
    coef = np.linalg.lstsq(basis, y, rcond=None)[0]
    return complex(coef[0], -coef[1]), basis[:, :2] @ coef[:2]


def line_test(t, y, f0, segments=SEGMENTS):
    """
    Return the :class:`Harmonic` of the line at ``f0`` (Hz), whatever its spreads.

    The parts are ``segments`` equal, non-overlapping spans of ``(t, y)``.
    """
    parts = np.array_split(np.arange(len(t)), segments)
    z = np.array([_fit(t[p], y[p], f0)[0] for p in parts])
    centres = np.array([t[p].mean() for p in parts])
    amplitude = np.abs(z)
    phase = np.unwrap(np.angle(z))
    slope, offset = np.polyfit(centres, phase, 1)
    residual = phase - (slope * centres + offset)
    mean = float(amplitude.mean())
    spread = float(amplitude.std() / mean) if mean > 0 else math.inf
    trend = np.polyfit(centres, np.log(np.maximum(amplitude, 1e-300)), 1)[0]
    change = float(np.expm1(trend * (centres[-1] - centres[0])))
    return Harmonic(f0 + slope / (2.0 * math.pi), mean, spread, float(residual.std()), change)


def candidate_lines(freq, psd, floor_ratio, count=6):
    """Return the indices of the ``count`` largest spectral lines (:func:`record.lines`)."""
    peaks = lines(freq, psd, floor_ratio)
    return peaks[np.argsort(psd[peaks])[::-1][:count]]


def detect(t, y, freq, psd, floor_ratio, segments=SEGMENTS):
    """
    Find the forced harmonics among the spectral lines and subtract them.

    Parameters
    ----------
    t, y : ndarray
        Uniform record (mean removed or not).
    freq, psd : ndarray
        Its spectrum (:func:`crane_absorber.identification.record.welch`).
    floor_ratio : float
        A line must stand this many times above the median of the spectrum.
    segments : int
        Parts of the record compared.

    Returns
    -------
    harmonics : list of Harmonic
        By decreasing amplitude.
    rest : ndarray
        ``y`` without them.

    """
    found = []
    rest = np.array(y, dtype=float)
    for k in candidate_lines(freq, psd, floor_ratio):
        if k < 1 or k >= len(freq) - 1:
            continue
        line = line_test(t, rest, refine_peak(freq, psd, k), segments)
        if (line.amplitude_spread < AMPLITUDE_SPREAD and line.phase_spread < PHASE_SPREAD
                and abs(line.amplitude_trend) < AMPLITUDE_TREND):
            if any(abs(line.frequency - h.frequency) < 2.0 * (freq[1] - freq[0])
                   for h in found):
                continue
            found.append(line)
            rest = rest - _fit(t, rest, line.frequency)[1]
    return sorted(found, key=lambda h: -h.amplitude), rest
