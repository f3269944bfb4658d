"""
A measured sway record and the checks that come before any identification.

:func:`prepare` turns a :class:`Record` (times and values of one channel) into a
:class:`Prepared` record on a uniform grid, or refuses it with one
:class:`~crane_absorber.errors.IdentificationError` that names what is wrong and what record
would do: NaNs, time that does not increase, gaps, clipping (flat tops at the extremes), no
oscillation, fewer than ``min_periods`` periods of the dominant sway. Non-uniform sampling
without gaps is repaired: the record is interpolated onto a uniform grid, and ``notes`` says
so. A forced harmonic only is refused by :func:`crane_absorber.identification.identify`,
which looks for harmonics first.
"""

from dataclasses import dataclass, field
import math

from crane_absorber.errors import cut, IdentificationError, shown
import numpy as np
import scipy.interpolate
import scipy.signal

ANGLE_UNITS = {'rad': 1.0, 'deg': math.pi / 180.0}
"""Units whose values are swing angles, with their factor to rad (the length correction)."""

MIN_SAMPLES = 32
"""Fewest samples of a record."""

PEAK_TO_FLOOR = 20.0
"""Least ratio of the dominant spectral peak to the median of the spectrum: below it the
record holds no oscillation (white noise averaged over 8 Welch segments stays below ~4)."""


@dataclass(frozen=True)
class Record:
    """
    One measured channel: ``values`` at ``time`` (s).

    Parameters
    ----------
    time : array_like
        Sample times, s, increasing.
    values : array_like
        The sway samples (an angle in ``units``, or any other sway signal).
    name : str
        What was measured (for the messages), e.g. ``'payload_swing'``.
    units : str
        ``'rad'`` or ``'deg'`` for an angle (the cable length's amplitude correction needs
        one); any other text (``'m/s^2'``) is kept and the correction left out.

    """

    time: np.ndarray
    values: np.ndarray
    name: str = ''
    units: str = 'rad'

    def __post_init__(self):
        """Hold the arrays as float arrays (the record itself is not checked here)."""
        object.__setattr__(self, 'time', np.asarray(self.time, dtype=float))
        object.__setattr__(self, 'values', np.asarray(self.values, dtype=float))

    @property
    def label(self):
        """Return the channel's name for a message."""
        return cut(self.name, 40) if self.name else 'the record'


@dataclass(frozen=True)
class Prepared:
    """
    A checked record on a uniform grid.

    Attributes
    ----------
    time, values : ndarray
        Uniform samples (``values`` as measured: offsets and units kept).
    rate : float
        Sampling rate, Hz.
    dominant_frequency : float
        Frequency of the largest spectral peak, Hz.
    name, units : str
        As in the :class:`Record`.
    notes : list of str
        What was repaired (resampling), in words.
    to_rad : float or None
        Factor from ``units`` to rad, None when the values are no angle.

    """

    time: np.ndarray
    values: np.ndarray
    rate: float
    dominant_frequency: float
    name: str = ''
    units: str = 'rad'
    notes: list = field(default_factory=list)
    to_rad: float = None

    @property
    def duration(self):
        """Length of the record, s."""
        return float(self.time[-1] - self.time[0]) + 1.0 / self.rate

    @property
    def label(self):
        """Return the channel's name for a message."""
        return cut(self.name, 40) if self.name else 'the record'


def welch(values, rate, segments=8, pad=4):
    """
    One-sided PSD (units^2/Hz) by Welch's method, linear trend removed per segment.

    ``segments`` Hann segments with 50 % overlap (fewer when the record is short: each has at
    least 64 samples), zero-padded ``pad`` times. Returns ``(frequency, psd)``.
    """
    nperseg = segment_length(len(values), segments)
    return scipy.signal.welch(values, rate, window='hann', nperseg=nperseg,
                              noverlap=nperseg // 2, nfft=pad * nperseg, detrend='linear')


def segment_length(n, segments=8):
    """Return the samples per Welch segment of :func:`welch` for ``n`` samples."""
    return int(min(n, max(64, 2 * n // (segments + 1))))


def dominant_peak(freq, psd, low=0.0):
    """
    Return ``(frequency, peak / median)`` of the largest local maximum above ``low`` Hz.

    The frequency is refined by a parabola through the log PSD at the peak and its two
    neighbours. ``(nan, 0)`` when there is no local maximum.
    """
    floor = float(np.median(psd[1:])) if len(psd) > 2 else 0.0
    peaks, _ = scipy.signal.find_peaks(psd)
    peaks = peaks[freq[peaks] > low]
    if not len(peaks):
        return math.nan, 0.0
    k = int(peaks[np.argmax(psd[peaks])])
    return refine_peak(freq, psd, k), (float(psd[k]) / floor if floor > 0 else math.inf)


def lines(freq, psd, floor_ratio=PEAK_TO_FLOOR, share=0.0):
    """
    Return the indices of the spectral lines.

    A line is a local maximum more than ``floor_ratio`` x the median PSD, at least ``share``
    of the largest and a factor 3 above the valleys on either side (the ripple of a Welch
    estimate over a broad peak is not a line).
    """
    floor = float(np.median(psd[1:]))
    logp = np.log(np.maximum(psd, 1e-300))
    peaks, _ = scipy.signal.find_peaks(logp, prominence=math.log(3.0))
    keep = (psd[peaks] > floor_ratio * floor) & (psd[peaks] >= share * psd.max()) \
        & (freq[peaks] > 0)
    return peaks[keep]


def refine_peak(freq, psd, k):
    """Frequency of peak ``k`` of a sampled spectrum, by a parabola in the log PSD."""
    a, b, c = np.log(np.maximum(psd[k - 1:k + 2], 1e-300))
    den = a - 2.0 * b + c
    shift = 0.5 * (a - c) / den if den < 0 else 0.0
    return float(freq[k] + np.clip(shift, -0.5, 0.5) * (freq[1] - freq[0]))


def _fail(record, what, would):
    raise IdentificationError(f'{record.label}: {what}; {would}')


def _check_arrays(record):
    t, y = record.time, record.values
    if t.ndim != 1 or y.ndim != 1 or len(t) != len(y):
        _fail(record, f'time has shape {t.shape} and values {y.shape}',
              'one time and one value per sample (two 1-D arrays of the same length) would do')
    if len(t) < MIN_SAMPLES:
        _fail(record, f'{len(t)} samples', f'at least {MIN_SAMPLES} would do')
    bad_t = ~np.isfinite(t)
    if bad_t.any():
        i = int(np.argmax(bad_t))
        _fail(record, f'time[{i}] = {shown(float(t[i]))} is not finite',
              'finite sample times would do')
    bad = ~np.isfinite(y)
    if bad.any():
        i = int(np.argmax(bad))
        _fail(record, f'{int(bad.sum())} of {len(y)} values are not finite (NaN or inf), the '
              f'first at t = {t[i]:.6g} s', 'a record without them would do: cut it to a '
              'span without NaNs, or fill the few missing samples before identifying')
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0))
        _fail(record, f'time does not increase at sample {i + 1} (t = {t[i]:.6g} s, then '
              f'{t[i + 1]:.6g} s)', 'strictly increasing sample times would do')
    return t, y, dt


def _uniform(record, t, y, dt, gap_factor, jitter, notes):
    step = float(np.median(dt))
    gaps = np.flatnonzero(dt > gap_factor * step)
    if len(gaps):
        i = int(gaps[np.argmax(dt[gaps])])
        edges = np.concatenate(([0], gaps + 1, [len(t)]))
        longest = int(np.argmax(np.diff(edges)))
        a, b = t[edges[longest]], t[edges[longest + 1] - 1]
        _fail(record, f'{len(gaps)} gap(s) in the sampling, the longest {dt[i]:.6g} s at '
              f't = {t[i]:.6g} s (the sampling step is {step:.6g} s)',
              f'a record without gaps would do, e.g. its longest part t = {a:.6g} .. {b:.6g} '
              f's, or each part on its own')
    if np.max(np.abs(dt - step)) <= jitter * step:
        return t, y, 1.0 / float(np.mean(dt))
    n = int(math.floor((t[-1] - t[0]) / step)) + 1
    grid = t[0] + step * np.arange(n)
    values = scipy.interpolate.CubicSpline(t, y)(grid)
    notes.append(f'resampled: the sampling was not uniform (steps {dt.min():.6g} .. '
                 f'{dt.max():.6g} s, median {step:.6g} s); the record was interpolated '
                 f'(cubic spline) onto a uniform grid of {n} samples at {1.0 / step:.6g} Hz')
    return grid, values, 1.0 / step


def _runs(mask):
    """Return ``(starts, lengths)`` of the runs of True in a boolean array."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    change = np.flatnonzero(np.diff(padded))
    return change[::2], change[1::2] - change[::2]


def _check_clipping(record, y, rate, dominant):
    """Refuse flat tops at an extreme longer than a smooth crest stays at its quantum."""
    levels = np.unique(y)
    span = float(levels[-1] - levels[0])
    quantum = float(np.min(np.diff(levels))) if len(levels) > 1 else 0.0
    amplitude = 0.5 * span
    # A smooth crest A cos(w t) stays within one quantum q of its top for 2 sqrt(2 q / A) / w.
    crest = 2.0 * math.sqrt(2.0 * quantum / amplitude) / (2.0 * math.pi * dominant)
    longest_smooth = max(3, int(math.ceil(3.0 * crest * rate)))
    for side, level in (('largest', levels[-1]), ('smallest', levels[0])):
        starts, lengths = _runs(np.abs(y - level) <= 1e-12 * max(span, abs(level)))
        flat = lengths >= longest_smooth
        if flat.sum() >= 2:
            _fail(record, f'clipped: it stays at its {side} value {level:.6g} {record.units} '
                  f'in {int(flat.sum())} flat runs (the longest {lengths.max() / rate:.3g} s, '
                  f'{lengths[flat].sum() / len(y):.2%} of the samples)',
                  'the sensor saturated or the range was cut; a record within the '
                  "sensor's range would do (a wider range, or only the part that is not "
                  'clipped)')


def prepare(record, min_periods=5.0, gap_factor=3.0, jitter=0.01):
    """
    Check a record and put it on a uniform grid.

    Parameters
    ----------
    record : Record
        The measured channel.
    min_periods : float
        Fewest periods of the dominant sway the record must hold.
    gap_factor : float
        A step longer than this many median steps is a gap (refused).
    jitter : float
        Largest deviation of a step from the median step, relative, that counts as uniform;
        beyond it (and below a gap) the record is interpolated onto a uniform grid.

    Returns
    -------
    Prepared

    Raises
    ------
    IdentificationError
        The record has NaNs, time that does not increase, gaps, is clipped, holds no
        oscillation, or fewer than ``min_periods`` periods; the message says what would do.

    """
    if not isinstance(record, Record):
        raise IdentificationError(f'record = {shown(record)}: a Record(time, values) would do')
    notes = []
    t, y, dt = _check_arrays(record)
    t, y, rate = _uniform(record, t, y, dt, gap_factor, jitter, notes)
    centred = y - np.mean(y)
    if np.max(np.abs(centred)) <= 1e-12 * max(1.0, float(np.max(np.abs(y)))):
        _fail(record, f'constant at {y[0]:.6g} {record.units}: no oscillation',
              'a record of the sway (after a stop or a push, or in the wind) would do')
    duration = float(t[-1] - t[0]) + 1.0 / rate
    freq, psd = welch(centred, rate)
    dominant, ratio = dominant_peak(freq, psd, low=1.0 / duration)
    if ratio < PEAK_TO_FLOOR or dominant * segment_length(len(y)) / rate < 2.0:
        # A short record: its sway may be slower than one Welch segment. One Hann window
        # over the whole record resolves it; its peak must stand out far more (2 degrees of
        # freedom per bin instead of 16).
        once, ratio_once = dominant_peak(*welch(centred, rate, segments=1, pad=8),
                                         low=1.0 / duration)
        if ratio_once >= 5.0 * PEAK_TO_FLOOR:
            dominant, ratio = once, ratio_once
    if ratio < PEAK_TO_FLOOR:
        _fail(record, 'no oscillation: the largest spectral peak'
              + (f' (at {dominant:.4g} Hz)' if math.isfinite(dominant) else '')
              + f' is {ratio:.3g} times the median of the spectrum, below {PEAK_TO_FLOOR:g}',
              'a record in which the payload sways (after a stop or a push, or in the wind) '
              'would do')
    _check_clipping(record, y, rate, dominant)
    periods = duration * dominant
    if periods < min_periods:
        _fail(record, f'{duration:.4g} s hold {periods:.3g} periods of its dominant '
              f'{dominant:.4g} Hz sway', f'at least {min_periods:g} periods '
              f'({min_periods / dominant:.4g} s) would do')
    return Prepared(t, y, rate, dominant, record.name, record.units, notes,
                    ANGLE_UNITS.get(record.units))
