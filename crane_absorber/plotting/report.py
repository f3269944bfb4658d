"""
Figures of the paper-reproduction and beyond-the-paper reports.

Imported (lazily) only by the report, :mod:`crane_absorber.report`; nothing in the core imports
it. Every function takes plain data (dicts of numpy arrays and labels, built by the report)
and a path, draws on the backend :mod:`crane_absorber.plotting` chose, writes a PNG (creating
its folder) and returns the path written.

Panel dictionaries
------------------
Line panel: ``{'title', 'xlabel', 'ylabel', 'curves': [...], 'logx', 'logy', 'vlines',
'hlines', 'legend', 'ylim', 'fill'}``; each curve ``{'x', 'y', 'label', 'style', 'color',
'marker', 'width', 'linear'}`` (``style`` a matplotlib line style; ``marker`` alone draws
points; ``linear``: a linear amplitude in degrees, drawn dashed and faint beyond the
small-angle limit, with a legend entry saying so, and the axis clipped above the other
curves when only it goes beyond).

Map panel: ``{'title', 'x', 'y', 'z', 'xlabel', 'ylabel', 'zlabel', 'log', 'levels',
'contours', 'points', 'share', 'labels', 'linear'}``; ``z`` of shape (len(y), len(x));
``contours`` a list of ``(z, levels, color)`` line contours drawn on top; ``points`` a list
of ``(x, y, marker, label)``; panels with the same ``share`` key have one colour scale;
``labels`` (default True) draws a few contour lines with their values; ``linear`` (z a
linear amplitude in degrees) hatches the region beyond the small-angle limit.

"""

import math

from crane_absorber import plotting
from matplotlib import colors as mcolors
from matplotlib import ticker
import numpy as np

plt = plotting.pyplot()
DPI = plotting.DPI
"""Resolution of the report's figures (the package's one DPI)."""

__all__ = ['line_figure', 'map_figure', 'polar_figure']


def _grid(count, ncols, width, height, **kw):
    ncols = max(1, min(ncols, count))
    nrows = int(np.ceil(count / ncols))
    figure, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows),
                                squeeze=False, **kw)
    flat = axes.ravel()
    for axis in flat[count:]:
        axis.set_visible(False)
    return figure, flat[:count]


def _draw_linear(axis, x, y, curve):
    """Draw a linear amplitude curve (deg): as asked within the limit, dashed beyond it."""
    within, beyond = plotting.split_small_angle(y)
    axis.plot(x, within, ls=curve.get('style', ':'), color=curve.get('color'),
              lw=curve.get('width', 1.0), label=curve.get('label'))
    if beyond is not None:
        axis.plot(x, beyond, ls='--', color=curve.get('color'), lw=0.7, alpha=0.5)
    return beyond is not None


def _draw_lines(axis, panel):
    beyond_any = False
    readable, linear_values = [], []
    for curve in panel.get('curves', ()):
        x = np.asarray(curve['x'], dtype=float)
        y = np.asarray(curve['y'], dtype=float)
        if curve.get('linear'):
            beyond_any |= _draw_linear(axis, x, y, curve)
            linear_values.append(y)
            continue
        readable.append(y)
        kwargs = {'label': curve.get('label'), 'color': curve.get('color'),
                  'lw': curve.get('width', 1.4)}
        if curve.get('marker') and not curve.get('style'):
            axis.plot(x, y, ls='none', marker=curve['marker'], ms=curve.get('size', 4),
                      **kwargs)
        else:
            axis.plot(x, y, ls=curve.get('style', '-'), marker=curve.get('marker'),
                      ms=curve.get('size', 4), **kwargs)
        if curve.get('error') is not None:
            axis.errorbar(x, y, yerr=np.asarray(curve['error'], dtype=float), ls='none',
                          color=curve.get('color'), capsize=2)
    for value, label, colour in panel.get('vlines', ()):
        axis.axvline(value, color=colour or 'k', ls=':', lw=1.0, label=label)
    for value, label, colour in panel.get('hlines', ()):
        axis.axhline(value, color=colour or 'k', ls=':', lw=1.0, label=label)
    for x, low, high, colour, label in panel.get('fill', ()):
        axis.fill_between(x, low, high, color=colour, alpha=0.2, label=label)
    if panel.get('logx'):
        axis.set_xscale('log')
        axis.xaxis.set_major_formatter(ticker.FormatStrFormatter('%g'))
        axis.xaxis.set_minor_formatter(ticker.FormatStrFormatter('%g')
                                       if panel.get('minor_labels') else ticker.NullFormatter())
    if panel.get('logy'):
        axis.set_yscale('log')
    if beyond_any:
        axis.plot([], [], ls='--', color='k', lw=0.7, alpha=0.5, label=plotting.BEYOND_LABEL)
        if not panel.get('ylim') and not panel.get('logy'):
            axis.set_ylim(0.0, plotting.readable_top(readable, np.concatenate(linear_values)))
    if panel.get('ylim'):
        axis.set_ylim(*panel['ylim'])
    if panel.get('xlim'):
        axis.set_xlim(*panel['xlim'])
    axis.set_title(panel.get('title', ''), fontsize=10)
    axis.set_xlabel(panel.get('xlabel', ''))
    axis.set_ylabel(panel.get('ylabel', ''))
    axis.grid(True, alpha=0.3)
    if panel.get('legend', True) and axis.get_legend_handles_labels()[0]:
        axis.legend(fontsize=7, loc=panel.get('legend_loc', 'best'))


def line_figure(panels, path, ncols=2, width=5.2, height=3.8, title=None):
    """One or more line panels (see the module docstring)."""
    figure, axes = _grid(len(panels), ncols, width, height)
    for axis, panel in zip(axes, panels):
        _draw_lines(axis, panel)
    if title:
        figure.suptitle(title, fontsize=11)
    return plotting.save(figure, path, make_parent=True)


def _shared_scales(panels):
    """Return {share key: (smallest, smallest positive, largest)} of the panels' finite z."""
    scales = {}
    for panel in panels:
        key = panel.get('share')
        if key is None:
            continue
        z = np.asarray(panel['z'], dtype=float)
        z = z[np.isfinite(z)]
        if not z.size:
            continue
        low, low_pos, high = scales.get(key, (math.inf, math.inf, -math.inf))
        positive = z[z > 0]
        scales[key] = (min(low, float(z.min())),
                       min(low_pos, float(positive.min())) if positive.size else low_pos,
                       max(high, float(z.max())))
    return scales


def _labelled_contours(axis, x, y, z, low, high, log):
    """Draw a few contour lines between ``low`` and ``high`` with their values."""
    if log:
        levels = ticker.LogLocator(subs=(1.0, 2.0, 5.0)).tick_values(low, high)
    else:
        levels = ticker.MaxNLocator(6).tick_values(low, high)
    zmin, zmax = float(np.ma.min(z)), float(np.ma.max(z))
    levels = np.asarray([v for v in levels if zmin < v < zmax], dtype=float)
    if len(levels) > 7:
        levels = levels[::int(math.ceil(len(levels) / 7))]
    if levels.size:
        lines = axis.contour(x, y, z, levels=levels, colors='w', linewidths=0.6, alpha=0.85)
        axis.clabel(lines, fmt='%g', fontsize=7)


def map_figure(panels, path, ncols=2, width=4.8, height=3.8, title=None):
    """Draw filled contour maps with labelled contour lines (see the module docstring)."""
    figure, axes = _grid(len(panels), ncols, width, height)
    scales = _shared_scales(panels)
    for axis, panel in zip(axes, panels):
        x = np.asarray(panel['x'], dtype=float)
        y = np.asarray(panel['y'], dtype=float)
        z = np.ma.masked_invalid(np.asarray(panel['z'], dtype=float))
        levels = panel.get('levels', 20)
        cmap = panel.get('cmap', 'viridis')
        shared = scales.get(panel.get('share'))
        log = bool(panel.get('log'))
        low = high = None
        if log:
            positive = z[z > 0]
            if positive.size:
                low = float(panel.get('zmin', shared[1] if shared else positive.min()))
                high = float(panel.get('zmax', shared[2] if shared else positive.max()))
                z = np.ma.masked_less_equal(np.clip(z, low, high), 0.0)
                levels = np.geomspace(low, high * 1.0001, 21)
                mesh = axis.contourf(x, y, z, levels=levels, norm=mcolors.LogNorm(low, high),
                                     cmap=cmap)
            else:
                log = False
                mesh = axis.contourf(x, y, z, levels=levels, cmap=cmap)
        elif shared is not None and shared[2] > shared[0]:
            bounds = ticker.MaxNLocator(20).tick_values(shared[0], shared[2])
            low, high = float(bounds[0]), float(bounds[-1])
            mesh = axis.contourf(x, y, z, levels=bounds, vmin=low, vmax=high, cmap=cmap)
        else:
            mesh = axis.contourf(x, y, z, levels=levels, cmap=cmap)
        if panel.get('labels', True) and np.ma.count(z) > 4 and min(z.shape) > 2 \
                and float(np.ma.max(z)) > float(np.ma.min(z)):
            # Values of the panel's own range: a panel that a shared scale shows nearly
            # flat still tells its values.
            _labelled_contours(axis, x, y, z, float(np.ma.min(z)), float(np.ma.max(z)), log)
        if panel.get('linear') and np.ma.count(z) and \
                float(np.ma.max(z)) > plotting.SMALL_ANGLE_DEG:
            top = float(np.ma.max(z))
            axis.contourf(x, y, z, levels=[plotting.SMALL_ANGLE_DEG, top * 1.001],
                          colors='none', hatches=['///'])
            axis.contour(x, y, z, levels=[plotting.SMALL_ANGLE_DEG], colors='r',
                         linewidths=1.0, linestyles='--')
            axis.plot([], [], 'r--', lw=1.0, label=plotting.BEYOND_LABEL + ' (hatched)')
            axis.legend(fontsize=6, loc='lower right')
        bar = figure.colorbar(mesh, ax=axis)
        bar.set_label(panel.get('zlabel', ''))
        if panel.get('log') and isinstance(mesh.norm, mcolors.LogNorm):
            ticks = [float(f'{v:.2g}') for v in np.geomspace(mesh.norm.vmin, mesh.norm.vmax, 6)]
            bar.set_ticks(ticks)
            bar.ax.yaxis.set_major_formatter(ticker.FormatStrFormatter('%.3g'))
            bar.ax.yaxis.set_minor_formatter(ticker.NullFormatter())
        for zz, lev, colour in panel.get('contours', ()):
            zz = np.ma.masked_invalid(np.asarray(zz, dtype=float))
            if np.ma.count(zz) and np.nanmin(zz) < max(lev) and np.nanmax(zz) > min(lev):
                axis.contour(x, y, zz, levels=sorted(lev), colors=colour, linewidths=0.9)
        for px, py, marker, label in panel.get('points', ()):
            axis.plot(px, py, marker, color='w', mec='k', ms=7, label=label)
        if panel.get('points'):
            axis.legend(fontsize=7, loc='upper right')
        if panel.get('logy'):
            axis.set_yscale('log')
        if panel.get('logx'):
            axis.set_xscale('log')
        axis.set_title(panel.get('title', ''), fontsize=10)
        axis.set_xlabel(panel.get('xlabel', ''))
        axis.set_ylabel(panel.get('ylabel', ''))
    if title:
        figure.suptitle(title, fontsize=11)
    return plotting.save(figure, path, make_parent=True)


def polar_figure(panels, path, width=4.8, height=4.8, title=None):
    """
    Polar panels: each ``{'title', 'curves': [{'theta' (rad), 'r', 'label', ...}]}``.

    Headings are drawn from the trolley axis x (0 deg, up) towards y (counter-clockwise,
    REP 103 seen from above).
    """
    figure, axes = _grid(len(panels), len(panels), width, height,
                         subplot_kw={'projection': 'polar'})
    for axis, panel in zip(axes, panels):
        axis.set_theta_zero_location('N')
        for curve in panel['curves']:
            axis.plot(curve['theta'], curve['r'], label=curve.get('label'),
                      color=curve.get('color'), ls=curve.get('style', '-'),
                      lw=curve.get('width', 1.4))
        axis.set_title(panel.get('title', ''), fontsize=10)
        if panel.get('rmax'):
            axis.set_rmax(panel['rmax'])
        axis.legend(fontsize=7, loc='lower left', bbox_to_anchor=(-0.1, -0.15))
    if title:
        figure.suptitle(title, fontsize=11)
    return plotting.save(figure, path, make_parent=True)
