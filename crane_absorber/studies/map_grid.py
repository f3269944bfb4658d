"""
The grid of a map: its axes, held inputs and builder, and the rejections of its points.

Part of :mod:`crane_absorber.studies.maps` (which re-exports every name here): a
:class:`MapGrid` is what every chunk of a map needs to build its own points.
"""

from dataclasses import dataclass

from crane_absorber import cases, model
from crane_absorber.errors import ParameterError
from crane_absorber.studies import steady
import numpy as np


def _describe(value):
    if callable(value):
        return getattr(value, 'description', getattr(value, '__name__', 'rule'))
    return value


REJECTED = (model.ModelError, ValueError, ArithmeticError)
"""Builder errors that reject a point (NaN in the map) instead of stopping it."""

REASONS_KEPT = 100
"""Distinct rejection texts a map keeps; further ones are counted under :data:`OTHER_REASONS`."""

OTHER_REASONS = '(other reasons)'


@dataclass(frozen=True)
class MapGrid:
    """
    What every chunk of a map needs to build its own points: the builder, axes, held inputs.

    It travels with each chunk (a few kB: the two axes, not the points); point ``index`` of
    the map is row ``index // len(x)``, column ``index % len(x)`` (x fastest).
    """

    builder: object
    x_name: str
    x: np.ndarray
    y_name: str
    y: np.ndarray
    fixed: dict
    baseline: bool = True

    @property
    def shape(self):
        """(len(y), len(x))."""
        return (self.y.size, self.x.size)

    @property
    def size(self):
        """Points of the map."""
        return self.y.size * self.x.size

    def point(self, index):
        """Return the axis values of flat point ``index``, ``{x_name: x, y_name: y}``."""
        row, col = divmod(int(index), self.x.size)
        return {self.x_name: float(self.x[col]), self.y_name: float(self.y[row])}

    def describe(self, index):
        """Return ``'x = .., y = ..'`` of flat point ``index`` (for messages)."""
        row, col = divmod(int(index), self.x.size)
        return (f'{self.x_name} = {self.x[col]:.6g}, {self.y_name} = {self.y[row]:.6g}')

    def build(self, index):
        """Return ``builder(**inputs)`` at flat point ``index`` (``(crane, force)``)."""
        return self.builder(**steady._point_inputs(self.fixed, self.point(index)))

    def axis_values(self, start, stop):
        """Return the x and y values of the flat points ``start .. stop - 1``."""
        rows, cols = np.divmod(np.arange(start, stop), self.x.size)
        return self.x[cols], self.y[rows]


def map_grid(builder, x, y, fixed=None, baseline=True):
    """Return the :class:`MapGrid` of a map (axes checked as :func:`steady.grid_params`)."""
    if isinstance(builder, (str, int)):
        builder = cases.groups_builder(builder)
    (x_name, x_values), (y_name, y_values) = x, y
    if x_name == y_name:
        raise ParameterError('y', y_name, f'two different inputs on x and y (x is '
                             f'{x_name!r} too)')
    x_values = steady.grid_axis(x_name, x_values)
    y_values = steady.grid_axis(y_name, y_values)
    fixed = {k: v for k, v in (fixed or {}).items() if k not in (x_name, y_name)}
    return MapGrid(builder, x_name, x_values, y_name, y_values, fixed, bool(baseline))


def _count(reasons, text, count=1):
    """Add ``count`` rejections of ``text`` to ``reasons`` (at most REASONS_KEPT texts)."""
    if text not in reasons and len(reasons) >= REASONS_KEPT:
        text = OTHER_REASONS
    reasons[text] = reasons.get(text, 0) + count
