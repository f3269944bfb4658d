"""
The spectrum of a recorded swing: :func:`spectrum` and its :func:`dominant_frequencies`.

A single-sided amplitude spectrum (Hann window, mean removed) of samples that may be
irregular (interpolated first onto a grid of the median step), and its strongest lines
refined by Gaussian interpolation. Times are on the telemetry's time axis (see
:mod:`crane_absorber.bags.metrics`). Its names are also those of
:mod:`crane_absorber.bags.metrics`, where they were first.
"""

from dataclasses import dataclass
import math

from crane_absorber.errors import AnalysisError
import numpy as np


@dataclass
class Spectrum:
    """
    Single-sided amplitude spectrum of a swing (Hann window, mean removed).

    ``amplitude`` is scaled so that a sine of amplitude ``A`` on a bin shows ``A``.
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    step: float
    resampled: bool


@dataclass
class FrequencyPeak:
    """A dominant spectral line: frequency, Hz, and amplitude, in the unit of the signal."""

    frequency: float
    amplitude: float

    @property
    def period(self):
        """Period, s."""
        return 1.0 / self.frequency if self.frequency > 0 else math.inf


def _uniform(t, x):
    """Return the samples on a uniform grid: (step, x, resampled)."""
    steps = np.diff(t)
    step = float(np.median(steps))
    if not step > 0:
        raise AnalysisError('the samples have no positive time step')
    if np.all(np.abs(steps - step) <= 1e-3 * step):
        return step, x, False
    n = int(math.floor((t[-1] - t[0]) / step)) + 1
    grid = t[0] + step * np.arange(n)
    return step, np.interp(grid, t, x), True


def spectrum(t, x):
    """
    Amplitude spectrum of a sampled swing.

    Irregular samples are first interpolated linearly onto a grid of the median step.

    Parameters
    ----------
    t : array_like
        Sample times, s, increasing.
    x : array_like
        Signal, e.g. swing angle, rad.

    Returns
    -------
    Spectrum
        Frequencies, Hz, from 0 to the Nyquist frequency, and amplitudes.

    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.shape != x.shape or t.size < 8:
        raise AnalysisError(f'a spectrum needs at least 8 samples, got {t.size}')
    step, xu, resampled = _uniform(t, x)
    xu = xu - np.mean(xu)
    window = np.hanning(xu.size)
    values = np.abs(np.fft.rfft(xu * window)) * (2.0 / np.sum(window))
    values[0] *= 0.5
    if xu.size % 2 == 0:
        values[-1] *= 0.5
    return Spectrum(np.fft.rfftfreq(xu.size, step), values, step, resampled)


def dominant_frequencies(spec, count=3, min_ratio=0.05):
    """
    Return the strongest local maxima of a spectrum, refined by Gaussian interpolation.

    Parameters
    ----------
    spec : Spectrum
        The spectrum of one signal.
    count : int
        Number of lines, at most.
    min_ratio : float
        Lines weaker than this share of the strongest are dropped (the Hann window's side
        lobes are below 0.03).

    Returns
    -------
    list of FrequencyPeak
        Strongest first.

    """
    a = spec.amplitude
    if a.size < 3:
        return []
    inner = np.arange(1, a.size - 1)
    peaks = inner[(a[inner] > a[inner - 1]) & (a[inner] >= a[inner + 1])]
    if a.size > 1 and a[-1] > a[-2]:
        peaks = np.append(peaks, a.size - 1)
    if peaks.size == 0:
        return []
    peaks = peaks[np.argsort(a[peaks])[::-1]]
    strongest = a[peaks[0]]
    if not strongest > 0:
        return []
    df = spec.frequency[1] - spec.frequency[0]
    out = []
    for i in peaks[:count]:
        if a[i] < min_ratio * strongest:
            break
        frequency, value = spec.frequency[i], a[i]
        if 0 < i < a.size - 1 and a[i - 1] > 0 and a[i + 1] > 0:
            left, centre, right = np.log(a[i - 1]), np.log(a[i]), np.log(a[i + 1])
            curvature = left - 2.0 * centre + right
            if curvature < 0:
                p = 0.5 * (left - right) / curvature
                frequency = spec.frequency[i] + p * df
                value = math.exp(centre - 0.25 * (left - right) * p)
        out.append(FrequencyPeak(float(frequency), float(value)))
    return out


__all__ = ['dominant_frequencies', 'FrequencyPeak', 'spectrum', 'Spectrum']
