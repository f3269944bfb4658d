"""
Figures of an analysed recording.

Every function takes the result data of :mod:`crane_absorber.bags.analysis` (an
:class:`~crane_absorber.bags.analysis.Analysis`) and a file path, draws on the backend
:mod:`crane_absorber.plotting` chose and returns the path written (or None when the data for
that figure is absent). The analyze command imports it lazily; nothing in the core imports it.
Long records are thinned for drawing with a min/max decimation that keeps the swing's
extremes, so an hour at 50 Hz plots as fast as a minute.
"""

from pathlib import Path

from crane_absorber import plotting
import numpy as np

plt = plotting.pyplot()

__all__ = ['PLOT_FILES', 'amplitude_vs_length', 'save_all', 'spectra', 'time_series']

#: File names :func:`save_all` writes.
PLOT_FILES = ('time_series.png', 'spectrum.png', 'amplitude_vs_length.png', 'orbit.png')

_MAX_POINTS = 4000
_COLOURS = {'payload': 'tab:blue', 'absorber': 'tab:orange', 'baseline': 'tab:gray',
            'joint': 'tab:green'}


def _thin(t, x, max_points=_MAX_POINTS):
    """Min/max decimation: at most about ``max_points`` points with every local extreme."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.size <= max_points:
        return t, x
    buckets = max_points // 2
    edges = np.linspace(0, t.size, buckets + 1).astype(int)
    starts, ends = edges[:-1], edges[1:]
    keep = []
    for a, b in zip(starts.tolist(), ends.tolist()):
        if b <= a:
            continue
        segment = x[a:b]
        finite = np.isfinite(segment)
        if not finite.any():
            keep.append(a)
            continue
        low = a + int(np.nanargmin(segment))
        high = a + int(np.nanargmax(segment))
        keep.extend(sorted((low, high)))
    index = np.unique(np.asarray(keep, dtype=int))
    return t[index], x[index]


def time_series(result, path):
    """
    Swing angle with its envelope for every body, and the cable length below.

    The payload panel also shows the baseline amplitude (the crane without absorber).
    """
    bodies = [b for b in result.bodies if b.angle is not None]
    baseline = next((b for b in result.bodies if b.role == 'baseline'), None)
    if not bodies:
        return None
    rows = len(bodies) + (1 if result.hoist is not None else 0)
    figure, axes = plt.subplots(rows, 1, sharex=True, figsize=(10, 2.4 * rows + 0.6),
                                squeeze=False)
    axes = axes[:, 0]
    for axis, body in zip(axes, bodies):
        colour = _COLOURS.get(body.role, 'tab:green')
        axis.plot(*_thin(body.t, body.angle), color=colour, lw=0.6, alpha=0.7,
                  label=f'{body.name}')
        t, envelope = _thin(body.t, body.envelope)
        axis.plot(t, envelope, color='k', lw=1.2,
                  label=f'envelope ({body.envelope_window:.3g} s window)')
        axis.plot(t, -envelope, color='k', lw=1.2)
        if body.role == 'payload' and baseline is not None and baseline is not body:
            bt, bv = _thin(baseline.t, baseline.envelope)
            axis.plot(bt, bv, color=_COLOURS['baseline'], lw=1.2, ls='--',
                      label='baseline (no absorber)')
            axis.plot(bt, -bv, color=_COLOURS['baseline'], lw=1.2, ls='--')
        axis.set_ylabel('angle (rad)')
        axis.legend(loc='upper right', fontsize='small')
        axis.grid(True, alpha=0.3)
    if result.hoist is not None:
        axis = axes[-1]
        axis.plot(*_thin(result.hoist.t, result.hoist.length), color='tab:purple')
        axis.set_ylabel('cable length (m)')
        axis.grid(True, alpha=0.3)
    axes[-1].set_xlabel('time (s)')
    axes[0].set_title(f'{result.path}: {result.joint_topic}')
    figure.tight_layout()
    return plotting.save(figure, path, tight_layout=False)


def spectra(result, path):
    """Amplitude spectrum of every body's swing, dominant frequencies marked."""
    bodies = [b for b in result.bodies if b.spectrum is not None]
    if not bodies:
        return None
    figure, axis = plt.subplots(figsize=(10, 4.5))
    top = 0.0
    for body in bodies:
        spec = body.spectrum
        colour = _COLOURS.get(body.role, None)
        axis.semilogy(spec.frequency[1:], np.maximum(spec.amplitude[1:], 1e-12), lw=0.9,
                      color=colour, label=body.name)
        for line in body.dominant:
            axis.plot(line.frequency, line.amplitude, 'o', color=colour or 'k', ms=4)
            axis.annotate(f'{line.frequency:.3g} Hz', (line.frequency, line.amplitude),
                          textcoords='offset points', xytext=(4, 4), fontsize='x-small')
            top = max(top, line.frequency)
    nyquist = min(b.spectrum.frequency[-1] for b in bodies)
    axis.set_xlim(0.0, min(nyquist, 4.0 * top) if top > 0 else nyquist)
    peak = max(float(np.max(b.spectrum.amplitude)) for b in bodies)
    if peak > 0:
        axis.set_ylim(peak * 1e-5, peak * 3.0)
    axis.set_xlabel('frequency (Hz)')
    axis.set_ylabel('amplitude (rad)')
    axis.set_title('Swing spectrum (Hann window)')
    axis.grid(True, which='both', alpha=0.3)
    axis.legend(fontsize='small')
    figure.tight_layout()
    return plotting.save(figure, path, tight_layout=False)


def amplitude_vs_length(result, path):
    """Envelope of every body against the cable length, with the binned means."""
    hoist = result.hoist
    if hoist is None or not result.amplitude_vs_length:
        return None
    figure, axis = plt.subplots(figsize=(8, 4.5))
    for body in result.bodies:
        colour = _COLOURS.get(body.role, None)
        envelope = np.interp(hoist.t, body.t, body.envelope, left=np.nan, right=np.nan)
        step = max(1, hoist.t.size // 5000)
        axis.plot(hoist.length[::step], envelope[::step], '.', ms=1.5, alpha=0.3,
                  color=colour)
        centres = [0.5 * (b.length_low + b.length_high) for b in result.amplitude_vs_length]
        means = [b.amplitude.get(body.name, np.nan) for b in result.amplitude_vs_length]
        axis.plot(centres, means, '-o', ms=3, color=colour, label=body.name)
    axis.set_xlabel('cable length (m)')
    axis.set_ylabel('swing amplitude (rad)')
    axis.set_title('Swing amplitude against cable length')
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize='small')
    figure.tight_layout()
    return plotting.save(figure, path, tight_layout=False)


def orbit(result, path):
    """Draw the payload's horizontal trace (x against y), the final quarter darker."""
    sway = result.orbit
    if sway is None:
        return None
    figure, axis = plt.subplots(figsize=(6, 6))
    t_final = sway.t[-1] - max(0.25 * (sway.t[-1] - sway.t[0]), 0.0)
    early = sway.t < t_final
    stride = max(1, sway.t.size // _MAX_POINTS)     # a curve in the plane: every n-th point
    axis.plot(sway.y[early][::stride], sway.x[early][::stride], color='tab:blue', lw=0.5,
              alpha=0.4, label='earlier')
    axis.plot(sway.y[~early][::stride], sway.x[~early][::stride], color='tab:blue', lw=1.0,
              label='final quarter')
    unit = 'm' if sway.length_scaled else 'm per m of cable'
    axis.set_xlabel(f'y, bridge ({unit})')
    axis.set_ylabel(f'x, trolley ({unit})')
    axis.invert_xaxis()                       # REP 103 seen from above: y to the left
    axis.set_aspect('equal', adjustable='datalim')
    axis.grid(True, alpha=0.3)
    axis.legend(loc='upper right', fontsize='small')
    axis.set_title(f'payload orbit: principal axis {sway.heading:.0f} deg, '
                   f'ellipticity {sway.ellipticity:.2f}')
    figure.tight_layout()
    return plotting.save(figure, path, tight_layout=False)


def save_all(result, directory):
    """Write the figures of :data:`PLOT_FILES` that have data; return the paths written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, draw in zip(PLOT_FILES, (time_series, spectra, amplitude_vs_length, orbit)):
        path = draw(result, directory / name)
        if path is not None:
            written.append(path)
    return written
