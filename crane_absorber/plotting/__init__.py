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
from pathlib import Path

import matplotlib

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
    if make_parent:
        path.parent.mkdir(parents=True, exist_ok=True)
    if tight_layout:
        figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    pyplot().close(figure)
    return path


__all__ = ['BACKEND', 'DPI', 'pyplot', 'save']
