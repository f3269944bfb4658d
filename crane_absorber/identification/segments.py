"""
A hoisting record cut into stretches of constant cable length, each identified on its own.

The pendulum's frequency follows the cable: a record over which the hoist moves holds no one
mode. :func:`constant_length` finds the stretches where the cable length (the hoist's
telemetry) stays within :data:`TOLERANCE` of its median and does not move faster than
:data:`SPEED`, and leaves out the hoisting moves between them; stretches shorter than
``min_duration`` are left out too (too few periods to identify).
"""

from dataclasses import dataclass

from crane_absorber.errors import IdentificationError
import numpy as np

SPEED = 0.005
"""Fastest hoist speed, m/s, that counts as standing still."""

TOLERANCE = 0.01
"""Relative spread of the cable length, about its median, within one stretch."""


@dataclass(frozen=True)
class Segment:
    """
    One stretch of constant cable length: ``start`` .. ``end`` s, ``length`` m (its median).

    ``index`` counts the stretches kept, from 0.
    """

    index: int
    start: float
    end: float
    length: float

    @property
    def duration(self):
        """Return the length of the stretch, s."""
        return self.end - self.start

    def to_dict(self):
        """Return the fields as a JSON-ready dict."""
        return {'index': self.index, 'start': float(self.start), 'end': float(self.end),
                'commanded_length': float(self.length)}


def _runs(mask):
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    change = np.flatnonzero(np.diff(padded))
    return list(zip(change[::2], change[1::2]))


def constant_length(time, length, min_duration=0.0, speed=SPEED, tolerance=TOLERANCE):
    """
    Return the :class:`Segment` s of constant cable length in a hoist record.

    Parameters
    ----------
    time, length : array_like
        The hoist's telemetry: s, m (increasing times).
    min_duration : float
        Shortest stretch kept, s.
    speed : float
        Fastest change of the length, m/s, within a stretch.
    tolerance : float
        Largest departure of the length from the stretch's median, relative.

    Raises
    ------
    IdentificationError
        Arrays of different lengths, fewer than two samples, or values that are not finite.

    """
    t = np.asarray(time, dtype=float)
    l = np.asarray(length, dtype=float)  # noqa: E741 (the cable length, as in the model)
    if t.shape != l.shape or t.ndim != 1 or len(t) < 2:
        raise IdentificationError(f'hoist record of shapes {t.shape} and {l.shape}: two 1-D '
                                  'arrays of the same length, at least 2 samples, would do')
    if not (np.isfinite(t).all() and np.isfinite(l).all()):
        raise IdentificationError('hoist record: values that are not finite; a finite cable '
                                  'length at finite times would do')
    rate = np.abs(np.gradient(l, t))
    segments = []
    for a, b in _runs(rate <= speed):
        # Cut a run where the length creeps away from its start (a slow move).
        while a < b:
            reference = l[a]
            away = np.flatnonzero(np.abs(l[a:b] - reference) > tolerance * abs(reference))
            end = a + int(away[0]) if len(away) else b
            if t[end - 1] - t[a] >= min_duration and end - a >= 2:
                segments.append((a, end))
            a = end
    out = []
    for a, b in segments:
        out.append(Segment(len(out), float(t[a]), float(t[b - 1]),
                           float(np.median(l[a:b]))))
    return out


def moves(segments, time):
    """Return the ``(start, end)`` s of the hoisting moves and other spans left out."""
    edges = [(float(time[0]), float(time[0]))] + [(s.start, s.end) for s in segments] + \
        [(float(time[-1]), float(time[-1]))]
    return [(a[1], b[0]) for a, b in zip(edges, edges[1:]) if b[0] - a[1] > 0]
