"""
The zones a frequency sweep must resolve, from the fine linear FRF and the hysteresis band.

A :class:`Zone` is a stretch of one curve's frequencies: the two-peak zone (or a lone peak's
half-power band) of the linear payload FRF on a fine grid (:func:`fine_linear`,
:func:`linear_zones`), or a run of the hysteresis band of a sweep (:func:`band_zones`). The
refinement of :func:`crane_absorber.studies.continuation.refined_continuation` spreads more
sweep frequencies over a zone that holds too few (:func:`_zone_frequencies`, :func:`_merge`).
Re-exported by :mod:`crane_absorber.studies.continuation`. No matplotlib, no rclpy.
"""

from dataclasses import dataclass
import math

from crane_absorber import dynamics
from crane_absorber.studies import maps
import numpy as np

LINEAR_POINTS = 1201
"""Frequencies of the fine linear FRF of every curve (over its sweep's span): the linear
response is cheap, so it is drawn smooth whatever the sweep's grid."""

PEAK_SIGNIFICANCE = 0.05
"""A local maximum of the linear payload FRF below this fraction of its largest is no peak."""

ZONE_KINDS = ('peaks', 'peak', 'hysteresis')


@dataclass(frozen=True)
class Zone:
    """
    A stretch of one curve's frequencies that a sweep must resolve.

    Attributes
    ----------
    curve : int
        Index of the curve.
    kind : {'peaks', 'peak', 'hysteresis'}
        'peaks': between the two largest resonance peaks of the linear payload FRF (the
        two-peak zone of a tuned absorber); 'peak': the half-power band of a lone linear
        peak; 'hysteresis': a run of the hysteresis band (both branches steady and apart).
    low, high : float
        Its ends, rad/s: the peaks of the fine linear FRF, the half-power frequencies, the
        first and last sweep frequency of the band.
    points : int
        Sweep frequencies in [low, high].

    """

    curve: int
    kind: str
    low: float
    high: float
    points: int

    def to_dict(self):
        """Plain numbers for JSON."""
        return dict(self.__dict__)


def _runs(mask):
    """(first, last) index of every run of True in a 1-D boolean array."""
    out = []
    i, n = 0, len(mask)
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((i, j))
            i = j + 1
        else:
            i += 1
    return out


def fine_linear(flat, freq, points=LINEAR_POINTS):
    """
    Return the linear FRF of every curve on ``points`` frequencies over its sweep's span.

    ``flat`` one parameter set per curve (1-D fields), ``freq`` (curves, grid) rad/s.
    Returns (frequency, payload, absorber), each (curves, points), rad/s and rad.
    """
    fine = np.linspace(freq[:, 0], freq[:, -1], points, axis=1)
    grid = dynamics.Params(*(np.broadcast_to(np.asarray(v, dtype=float)[:, None], fine.shape)
                             for v in flat))
    payload, absorber = maps.linear_amplitudes(grid._replace(
        force_frequency=fine, force_phase=np.zeros(fine.shape)))
    has_body2 = np.asarray(flat.first_moment) > 0.0
    return fine, payload, np.where(has_body2[:, None], absorber, 0.0)


def _peak_indices(values):
    """Return the significant interior local maxima of a 1-D array, largest first."""
    values = np.asarray(values, dtype=float)
    if values.size < 3 or not np.any(np.isfinite(values)):
        return []
    top = np.nanmax(values)
    mid = values[1:-1]
    found = np.flatnonzero((mid > values[:-2]) & (mid >= values[2:])
                           & (mid >= PEAK_SIGNIFICANCE * top)) + 1
    return sorted(found.tolist(), key=lambda i: -values[i])


def _count(grid, low, high):
    """Sweep frequencies in [low, high] (ends within rounding of the grid)."""
    tol = 1e-9 * max(abs(high), 1.0)
    return int(np.sum((grid >= low - tol) & (grid <= high + tol)))


def linear_zones(fine_frequency, fine_payload, freq):
    """
    Return the peak zones of every curve (see :class:`Zone`) from its fine linear FRF.

    Two or more peaks: the zone between the two largest ('peaks'); one peak: its half-power
    band ('peak'); none inside the span (a monotonic response): no zone.
    """
    zones = []
    for c in range(freq.shape[0]):
        f, a = fine_frequency[c], fine_payload[c]
        peaks = _peak_indices(a)
        if len(peaks) >= 2:
            i, j = sorted(peaks[:2])
            kind = 'peaks'
        elif len(peaks) == 1:
            k = peaks[0]
            above = a >= a[k] / math.sqrt(2.0)
            i = j = k
            while i > 0 and above[i - 1]:
                i -= 1
            while j < a.size - 1 and above[j + 1]:
                j += 1
            kind = 'peak'
        else:
            continue
        low, high = float(f[i]), float(f[j])
        zones.append(Zone(c, kind, low, high, _count(freq[c], low, high)))
    return zones


def band_zones(freq, band):
    """Return one 'hysteresis' :class:`Zone` per run of the band of every curve."""
    return [Zone(c, 'hysteresis', float(freq[c, i]), float(freq[c, j]), j - i + 1)
            for c in range(freq.shape[0]) for i, j in _runs(band[c])]


def _zone_frequencies(zone, grid, points):
    """
    Return the frequencies to add so that ``zone`` holds ``points`` of the curve's grid.

    A peak zone gets ``points`` + 1 frequencies from end to end. A hysteresis run is
    spread with the spacing that puts ``points`` in it, from the grid frequency below it to
    the one above it (where its jumps are), at most 4 ``points`` + 1 frequencies: the band
    measured again may be wider than the run.
    """
    if zone.kind != 'hysteresis':
        return np.linspace(zone.low, zone.high, points + 1)
    i = int(np.searchsorted(grid, zone.low))
    j = int(np.searchsorted(grid, zone.high))
    below, above = grid[max(i - 1, 0)], grid[min(j + 1, grid.size - 1)]
    inner = (zone.high - zone.low) if j > i else (above - below)
    spacing = inner / points
    count = min(4 * points + 1, int(math.ceil((above - below) / spacing)) + 1)
    return np.linspace(below, above, max(count, 2))


def _merge(grid, extra):
    """Return the union of two ascending grids, no points within rounding of each other."""
    merged = np.unique(np.concatenate([grid, extra]))
    keep = np.concatenate([[True], np.diff(merged) > 1e-9 * (merged[-1] - merged[0])])
    return merged[keep]
