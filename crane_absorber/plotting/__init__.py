"""
Figures: the only sub-package of crane_absorber that imports matplotlib.

The backend is chosen here, once, before pyplot is imported anywhere in the package: the
non-interactive :data:`BACKEND` (Agg), so that figures are written to files on a machine
without a display. Every plotting module takes pyplot from :func:`pyplot` and writes its
figures with :func:`save`:

- :mod:`~crane_absorber.plotting.report`: the reproduction report's figures;
- :mod:`~crane_absorber.plotting.studies`: the study commands' figures (sweep, map, descent,
  tune);
- :mod:`~crane_absorber.plotting.telemetry`: the figures of an analysed recording.

The core never imports this package; the report and the commands import it lazily, only when
a figure is drawn.
"""

import importlib
import math
from pathlib import Path
import re

from crane_absorber import linear
import matplotlib
import matplotlib.text
import numpy as np

BACKEND = 'Agg'
"""The matplotlib backend of every figure of the package (files only, no display)."""

DPI = 110
"""Resolution of every PNG the package writes, dots per inch."""

matplotlib.use(BACKEND)


def pyplot():
    """
    Return ``matplotlib.pyplot``, on the :data:`BACKEND` chosen by this package.

    The import happens here, after :func:`matplotlib.use`, so no module of the package can
    load pyplot before the backend is set.
    """
    return importlib.import_module('matplotlib.pyplot')


def save(figure, path, *, tight_layout=True, make_parent=False):
    """
    Write ``figure`` as a PNG at :data:`DPI` to ``path``, close it and return the path.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure to write; it is closed afterwards.
    path : str or Path
        The PNG to write.
    tight_layout : bool
        Lay the panels out tightly before writing.
    make_parent : bool
        Create the folder of ``path`` if it is missing.

    """
    path = Path(path)
    greek_figure(figure)
    if make_parent:
        path.parent.mkdir(parents=True, exist_ok=True)
    if tight_layout:
        figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    pyplot().close(figure)
    return path


_GREEK = {'mu': r'\mu', 'eta': r'\eta', 'gamma': r'\gamma', 'Omega': r'\Omega',
          'omega': r'\omega', 'zeta': r'\zeta', 'lam': r'\lambda', 'lambda': r'\lambda',
          'theta': r'\theta'}
_GREEK_WORD = re.compile(r'(?<![\\\w])(' + '|'.join(sorted(_GREEK, key=len, reverse=True))
                         + r')(_[A-Za-z0-9]+|\d+)?(\^\d+)?(?!\w)')


def _letter(match):
    name, index, power = match.group(1), match.group(2) or '', match.group(3) or ''
    index = '_{%s}' % index.lstrip('_') if index else ''
    return f'${_GREEK[name]}{index}{power}$'


def greek(text):
    r"""
    Return ``text`` with the spelt-out Greek names of the model's groups in mathtext.

    'mu = 0.05, eta = 10' becomes '$\mu$ = 0.05, $\eta$ = 10' (mu, eta, gamma, Omega,
    omega, zeta, lam/lambda, theta as whole words, with an index or exponent such as
    eta_lim, Omega1 or Omega^2); what is already between dollar signs is left alone, and so
    is a text with an odd number of them.
    """
    if not text or text.count('$') % 2:
        return text
    parts = text.split('$')
    for i in range(0, len(parts), 2):
        parts[i] = _GREEK_WORD.sub(_letter, parts[i])
    return '$'.join(parts)


def greek_figure(figure):
    """Write the Greek names of every text of ``figure`` (titles, labels, legends) as mathtext."""
    for text in figure.findobj(matplotlib.text.Text):
        value = text.get_text()
        new = greek(value)
        if new != value:
            text.set_text(new)


SMALL_ANGLE_DEG = math.degrees(linear.SMALL_ANGLE_LIMIT)
"""The small-angle limit of the linear model in degrees, as the figures draw it."""

BEYOND_LABEL = f'linear (beyond {SMALL_ANGLE_DEG:g}\u00b0: outside the small-angle model)'
"""Legend entry of the dashed part of a linear curve beyond :data:`SMALL_ANGLE_DEG`."""


def split_small_angle(values_deg):
    """
    Split a linear amplitude curve (degrees) at the small-angle limit.

    Returns (within, beyond): copies with NaN where the other part is drawn; each part keeps
    the neighbouring point of the other, so the two join. ``beyond`` is None when the whole
    curve is within the limit.
    """
    values = np.asarray(values_deg, dtype=float)
    over = np.abs(values) > SMALL_ANGLE_DEG
    if not np.any(over):
        return values.copy(), None
    near = over.copy()
    near[1:] |= over[:-1]
    near[:-1] |= over[1:]
    within = np.where(over, np.nan, values)
    beyond = np.where(near, values, np.nan)
    return within, beyond


def readable_top(readable, linear_deg, margin=1.12):
    """
    Return the upper y limit that shows ``readable`` data and a linear curve up to the limit.

    A linear curve beyond :data:`SMALL_ANGLE_DEG` and above every other curve is clipped at
    the larger of the two (its part beyond the limit is no result of the model anyway).
    """
    top = [float(np.nanmax(v)) for v in readable if np.size(v) and np.any(np.isfinite(v))]
    lin = float(np.nanmax(linear_deg)) if np.any(np.isfinite(linear_deg)) else 0.0
    base = max(top) if top else 0.0
    if lin > SMALL_ANGLE_DEG and lin > base:
        return margin * max(base, SMALL_ANGLE_DEG)
    return margin * max(base, lin) if max(base, lin) > 0 else None


__all__ = ['BACKEND', 'BEYOND_LABEL', 'DPI', 'SMALL_ANGLE_DEG', 'greek', 'greek_figure',
           'pyplot', 'readable_top', 'save', 'split_small_angle']
