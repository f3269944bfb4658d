"""
What a map's chunks are gathered into: its arrays, its CSV columns, its summary, a preview.

Part of :mod:`crane_absorber.studies.maps` (which re-exports every name here): the
:class:`MapResult` and the ``on_part`` sinks of :func:`crane_absorber.studies.maps.
stream_map`.
"""

import dataclasses
from dataclasses import dataclass, field
import math

from crane_absorber.errors import ModelError
from crane_absorber.studies.map_chunks import MapPart
import numpy as np


@dataclass(frozen=True)
class MapResult:
    """
    Steady amplitudes over a grid of two inputs (arrays of shape (len(y), len(x))).

    Attributes
    ----------
    case : str
        The builder's absorber kind (``builder.case``: 'none', 'cable', 'below',
        'tri_pendulum') or '' for a builder without one.
    x_name, y_name : str
    x, y : ndarray
        Axis values (in the builder's units: groups are nondimensional).
    fixed : dict
        The inputs held (callables shown by name).
    linear_payload, linear_absorber : ndarray or None
        Linear steady amplitudes, rad (None if not computed).
    payload, absorber : ndarray or None
        Nonlinear steady amplitudes, rad (None if not computed).
    baseline : ndarray or None
        Linear steady amplitude of the payload alone under the same force, rad.
    frequency : ndarray
        Forcing frequency of each point, rad/s.
    valid : ndarray of bool
        Points the builder accepted.
    settled : ndarray of bool
        Valid points whose nonlinear integration ran to the end (all valid points for a
        linear map).
    reasons : dict
        Builder error text -> number of rejected points.
    step, t_end : float
        Integration step and simulated time of the nonlinear map, s (NaN if linear).
    periods_settle, periods_measure : float
    elapsed : dict
        Wall time, s, of the 'scan' of a nonlinear map (the builder over every point, for
        the step and the pacer) and of its 'chunks' (build and compute).
    best_known : dict
        ``{nonlinear: (x, y, payload)}`` that :meth:`best` returns instead of searching
        (a preview of a larger map carries the whole map's best points).

    """

    case: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    fixed: dict
    linear_payload: np.ndarray
    linear_absorber: np.ndarray
    payload: np.ndarray
    absorber: np.ndarray
    baseline: np.ndarray
    frequency: np.ndarray
    valid: np.ndarray
    settled: np.ndarray
    reasons: dict = field(default_factory=dict)
    step: float = math.nan
    t_end: float = math.nan
    periods_settle: float = math.nan
    periods_measure: float = math.nan
    elapsed: dict = field(default_factory=dict)
    best_known: dict = field(default_factory=dict)

    FIELDS = MapPart.FIELDS
    """The amplitude fields (those of its parts)."""

    @property
    def shape(self):
        """(len(y), len(x))."""
        return self.valid.shape

    def reduction(self, nonlinear=False):
        """Return baseline / payload amplitude (> 1: the absorber helps), over the grid."""
        payload = self.payload if nonlinear else self.linear_payload
        if payload is None or self.baseline is None:
            raise ModelError('this map has no ' + ('nonlinear' if nonlinear else 'linear')
                             + ' payload amplitudes or no baseline')
        with np.errstate(divide='ignore', invalid='ignore'):
            return self.baseline / payload

    def best(self, nonlinear=False):
        """(x, y, payload amplitude rad) of the smallest payload amplitude on the grid."""
        if bool(nonlinear) in self.best_known:
            return self.best_known[bool(nonlinear)]
        payload = self.payload if nonlinear else self.linear_payload
        if payload is None or not np.any(np.isfinite(payload)):
            return (math.nan, math.nan, math.nan)
        i, j = np.unravel_index(np.nanargmin(payload), payload.shape)
        return float(self.x[j]), float(self.y[i]), float(payload[i, j])

    def columns(self):
        """Return the flat columns, name -> 1-D array, one row per grid point, x fastest."""
        yy, xx = np.meshgrid(self.y, self.x, indexing='ij')
        return _columns(self, self.x_name, xx.ravel(), self.y_name, yy.ravel(),
                        lambda value: value.ravel())


COLUMN_LABELS = {'payload': 'nonlinear_payload', 'absorber': 'nonlinear_absorber',
                 'baseline': 'baseline_linear_payload', 'payload_x': 'nonlinear_payload_x',
                 'payload_y': 'nonlinear_payload_y',
                 'second_absorber': 'nonlinear_second_absorber'}
"""CSV column names of the amplitude fields (plus ``_rad``), where not the field's name."""


def _columns(fields, x_name, x, y_name, y, flat):
    """Return the CSV columns of a map or a part of one (``flat``: a field as 1-D)."""
    out = {x_name: x, y_name: y, 'frequency_rad_s': flat(fields.frequency)}
    for name in fields.FIELDS:
        value = getattr(fields, name)
        if value is not None:
            out[COLUMN_LABELS.get(name, name) + '_rad'] = flat(value)
    out['valid'] = flat(fields.valid).astype(int)
    out['settled'] = flat(fields.settled).astype(int)
    return out


class MapArrays:
    """
    An ``on_part`` of :func:`stream_map` that fills the map's arrays (for a :class:`MapResult`).

    Holds the whole map: use it for maps that fit in memory (every map of the paper); a
    command that writes a large map streams it to its file instead. A subclass sets the
    types of its parts and result (a spatial map's).
    """

    part_type = MapPart
    result_type = MapResult

    def __init__(self, shape):
        self.shape = tuple(shape)
        size = self.shape[0] * self.shape[1]
        self.arrays = {'valid': np.zeros(size, dtype=bool),
                       'settled': np.zeros(size, dtype=bool),
                       'frequency': np.full(size, np.nan)}

    def __call__(self, part):
        """Write a :class:`MapPart` into the arrays."""
        where = slice(part.start, part.stop)
        for name in ('valid', 'settled', 'frequency') + part.FIELDS:
            value = getattr(part, name)
            if value is None:
                continue
            if name not in self.arrays:
                self.arrays[name] = np.full(self.shape[0] * self.shape[1], np.nan)
            self.arrays[name][where] = value

    def result(self, info):
        """Return the :class:`MapResult` of the map ``info`` (a :class:`MapInfo`)."""
        fields = {name: (self.arrays[name].reshape(self.shape) if name in self.arrays
                         else None) for name in ('valid', 'settled', 'frequency')
                  + self.part_type.FIELDS}
        # MapInfo.baseline is the flag, MapResult.baseline the array: the arrays win.
        shared = {f.name: getattr(info, f.name) for f in dataclasses.fields(self.result_type)
                  if hasattr(info, f.name) and f.name not in fields}
        return self.result_type(**shared, **fields)


def part_columns(part, x, y):
    """
    Return the CSV columns of a :class:`MapPart` (:meth:`MapResult.columns` of its rows).

    ``x`` and ``y`` are the map's ``(name, values)`` axes.
    """
    rows, cols = np.divmod(np.arange(part.start, part.stop), np.size(x[1]))
    return _columns(part, x[0], np.asarray(x[1], dtype=float)[cols], y[0],
                    np.asarray(y[1], dtype=float)[rows], np.asarray)


class MapStats:
    """
    An ``on_part`` of :func:`stream_map` that keeps what a map's summary needs, not the map.

    Attributes
    ----------
    ranges : dict
        Field name -> [min, max] of its finite values.
    best : dict
        ``{nonlinear: (x, y, payload)}``, the smallest payload amplitude (the first point
        of the smallest, as :meth:`MapResult.best`).
    invalid, diverged, over_the_top : int
        Rejected points, valid points whose integration diverged, amplitudes > pi.
    ratio : list or None
        [min, max] of the nonlinear / linear payload amplitude.

    """

    def __init__(self, x, y):
        self.x = np.asarray(x[1], dtype=float)
        self.y = np.asarray(y[1], dtype=float)
        self.ranges, self.best, self.ratio = {}, {}, None
        self.invalid = self.diverged = self.over_the_top = 0

    @staticmethod
    def _widen(span, values):
        values = values[np.isfinite(values)]
        if values.size == 0:
            return span
        low, high = float(values.min()), float(values.max())
        return [low, high] if span is None else [min(span[0], low), max(span[1], high)]

    def __call__(self, part):
        """Take in a :class:`MapPart` (in chunk order)."""
        self.invalid += int(np.count_nonzero(~part.valid))
        self.diverged += int(np.count_nonzero(part.valid & ~part.settled))
        for name in part.FIELDS:
            value = getattr(part, name)
            if value is None:
                continue
            self.ranges[name] = self._widen(self.ranges.get(name), value)
            if name in ('payload', 'absorber'):
                self.over_the_top += int(np.count_nonzero(value > np.pi))
        for nonlinear, value in ((False, part.linear_payload), (True, part.payload)):
            if value is None:
                continue
            self.best.setdefault(nonlinear, (math.nan, math.nan, math.nan))
            if np.any(np.isfinite(value)):
                at = int(np.nanargmin(value))
                if not value[at] >= self.best[nonlinear][2]:    # NaN: none yet
                    row, col = divmod(part.start + at, self.x.size)
                    self.best[nonlinear] = (float(self.x[col]), float(self.y[row]),
                                            float(value[at]))
        if part.payload is not None and part.linear_payload is not None:
            with np.errstate(invalid='ignore', divide='ignore'):
                self.ratio = self._widen(self.ratio, part.payload / part.linear_payload)


class MapPreview(MapArrays):
    """
    An ``on_part`` of :func:`stream_map` that keeps every k-th row and column of a map.

    At most ``cells`` rows and columns (a map of up to that many per axis is kept whole):
    what a figure of the map can show, whatever the map's size.
    """

    def __init__(self, x, y, cells=500):
        self.nx, ny = np.size(x[1]), np.size(y[1])
        self.kx, self.ky = -(-self.nx // cells), -(-ny // cells)
        self.x = np.asarray(x[1], dtype=float)[::self.kx]
        self.y = np.asarray(y[1], dtype=float)[::self.ky]
        super().__init__((self.y.size, self.x.size))

    @property
    def whole(self):
        """Return True when the preview is the whole map."""
        return self.kx == self.ky == 1

    def __call__(self, part):
        """Keep the points of a :class:`MapPart` on the kept rows and columns."""
        rows, cols = np.divmod(np.arange(part.start, part.stop), self.nx)
        keep = (rows % self.ky == 0) & (cols % self.kx == 0)
        if not np.any(keep):
            return
        where = (rows[keep] // self.ky) * self.x.size + cols[keep] // self.kx
        for name in ('valid', 'settled', 'frequency') + part.FIELDS:
            value = getattr(part, name)
            if value is None:
                continue
            if name not in self.arrays:
                self.arrays[name] = np.full(self.shape[0] * self.shape[1], np.nan)
            self.arrays[name][where] = value[keep]

    def result(self, info, best=None):
        """Return the preview as a :class:`MapResult` (``best``: the whole map's best)."""
        result = super().result(info)
        return dataclasses.replace(result, x=self.x, y=self.y, best_known=dict(best or {}))
