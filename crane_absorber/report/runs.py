"""
The sweeps and maps the report runs, and the curves and panels it draws from them.

Every figure section of the report calls these: a frequency sweep of several cranes (each
with a stable RK4 step), a steady-amplitude map of one absorber kind, the line curves of a
sweep and the colour panels of a map for :mod:`crane_absorber.plotting.report`, which
:func:`plots` imports lazily (matplotlib only when a figure is drawn).
"""

import math

from crane_absorber import cases, linear, model
from crane_absorber.report.settings import DEG
from crane_absorber.studies import continuation
from crane_absorber.studies import maps
import numpy as np

STABLE_STEP = 1.5
"""Largest omega_max h of the RK4 step on the fastest mode (stability ends at 2.83; at 1.5 that
mode, barely excited by forcing near Omega, keeps 94 % of its amplitude per step)."""

MIN_STEPS = 40
"""Fewest RK4 steps per forcing period of any sweep or map."""

COLORS = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple')
"""Colours of a family of curves, in order."""

AXIS_LABELS = {'eta': r'$\eta$', 'mu': r'$\mu$', 'n': r'$n = \omega / \Omega$',
               'd2': r'$d_2$'}
"""Axis labels of the map inputs."""


def plots():
    """Return :mod:`crane_absorber.plotting.report`, imported now (matplotlib: lazily)."""
    from crane_absorber.plotting import report as report_plots
    return report_plots


def fastest_mode(crane):
    """Return the crane's fastest linear mode frequency in units of its Omega."""
    freqs = linear.linearize_crane(crane).modes()[0]
    return float(np.max(freqs)) / crane.groups()['omega']


def stable_steps(fastest, n, minimum=MIN_STEPS):
    """Return RK4 steps per forcing period at ``n`` that keep omega_max h <= STABLE_STEP."""
    return max(minimum, int(math.ceil(2.0 * math.pi * fastest / (n * STABLE_STEP))))


def steps_per_period(cranes, n_low, minimum=MIN_STEPS):
    """Return RK4 steps per forcing period of ``cranes`` at the lowest forcing ``n_low``."""
    top = 0.0
    for crane in cranes:
        top = max(top, fastest_mode(crane))
    return stable_steps(top, n_low, minimum)


def sweep_grid(settings, low=0.5, high=1.6, dense=(0.82, 1.18)):
    """Return the frequency ratios of a sweep, dense around the resonance."""
    n = settings.sweep_points
    outer = max(2, n // 6)
    inner = max(2, n - 2 * outer)
    return np.unique(np.concatenate([np.linspace(low, dense[0], outer, endpoint=False),
                                     np.linspace(dense[0], dense[1], inner),
                                     np.linspace(dense[1], high, outer + 1)[1:]]))


def sweep(pairs, n, settings, labels, spp=None):
    """
    Sweep ``(crane, force)`` pairs up and down over ``n`` (continuation.sweep, scalar).

    The scalar backend: each branch at its own frequency and step (the batch backend steps
    every branch with the shortest step for the longest period of the batch, which for up and
    down branches at opposite ends of the grid costs several times more).
    """
    cranes = [c for c, _ in pairs]
    spp = spp or steps_per_period(cranes, float(np.min(n)))
    return continuation.sweep(pairs, n, labels=labels, periods_settle=settings.sweep_settle,
                              steps_per_period=spp, max_extra=settings.sweep_extra,
                              backend='scalar', executor=settings.executor,
                              zone_points=settings.sweep_zone_points or None)


class Joined:
    """
    Several one-curve continuation results seen as one.

    Each crane swept with its own step (:func:`sweep_each`) and grid (refined where its own
    zones need it); the attributes are those of a
    :class:`~crane_absorber.studies.continuation.Continuation`, one row per crane (a list of
    rows: their lengths may differ).
    """

    def __init__(self, results):
        self.parts = results
        for name in ('n', 'up_payload', 'down_payload', 'linear_payload', 'band',
                     'up_absorber', 'fine_n', 'fine_payload', 'fine_absorber'):
            setattr(self, name, [row for r in results for row in getattr(r, name)])
        self.jumps = tuple(j for r in results for j in r.jumps)

    def unsteady(self):
        """Return the number of sweep points that did not settle, over every part."""
        return sum(r.unsteady() for r in self.parts)


def sweep_each(pairs, n, settings, labels):
    """:func:`sweep` crane by crane, each with the step its own fastest mode needs."""
    return Joined([sweep([pair], n, settings, [label]) for pair, label in zip(pairs, labels)])


def with_baseline(pairs):
    """Return ``pairs`` and, last, the payload alone under the first pair's force."""
    return pairs + [(pairs[0][0].baseline(), pairs[0][1])]


def frc_curves(result, index, label, color, style='-', linear_too=True):
    """
    Return the curves of sweep ``index`` of ``result``, in degrees.

    The up branch; the down branch dash-dotted where the sweep found hysteresis; the linear
    amplitude dotted on its fine grid (faint and dashed beyond the small-angle limit), unless
    ``linear_too`` is false.
    """
    n = result.n[index]
    curves = [{'x': n, 'y': result.up_payload[index] * DEG, 'label': label, 'color': color,
               'style': style}]
    if np.any(result.band[index]):
        curves.append({'x': n, 'y': result.down_payload[index] * DEG, 'label': None,
                       'color': color, 'style': '-.', 'width': 0.9})
    if linear_too:
        curves.append({'x': result.fine_n[index], 'y': result.fine_payload[index] * DEG,
                       'label': None, 'color': color, 'style': ':', 'width': 1.0,
                       'linear': True})
    return curves


def curve_family(result, first, labels):
    """Return the curves of sweeps ``first``, ``first + 1`` ... one per label, in COLORS."""
    return [c for i, label in enumerate(labels)
            for c in frc_curves(result, first + i, label, COLORS[i])]


def payload_alone_curves(result, index, style):
    """Return the black curves of the payload alone, sweep ``index`` of ``result``."""
    return frc_curves(result, index, 'payload alone', 'k', style)


def sweep_panel(title, curves, xlabel=r'$n = \omega / \Omega$'):
    """Return a line panel of payload amplitudes against the frequency ratio."""
    return {'title': title, 'curves': curves, 'xlabel': xlabel,
            'ylabel': 'payload amplitude, deg'}


def map_steps(builder, fixed, axes, n_high):
    """
    Return RK4 steps per shortest forcing period of a map: omega_max h <= STABLE_STEP.

    The fastest mode is looked for at the corners and middles of the grid.
    """
    (xn, xv), (yn, yv) = axes
    top = 0.0
    for xi in (xv[0], xv[len(xv) // 2], xv[-1]):
        for yi in (yv[0], yv[len(yv) // 2], yv[-1]):
            point = {xn: float(xi), yn: float(yi)}
            kwargs = {k: (v(dict(fixed, **point)) if callable(v) else v)
                      for k, v in fixed.items()}
            kwargs.update(point)
            try:
                crane, _ = builder(**kwargs)
            except model.ModelError:
                continue
            top = max(top, fastest_mode(crane))
    return stable_steps(top, n_high)


def steady_map(kind, x, y, fixed, settings, method=None):
    """
    Return the steady-amplitude map of absorber ``kind`` over axes ``x`` and ``y``.

    :func:`crane_absorber.studies.maps.steady_map` on the groups of ``kind``
    (:func:`crane_absorber.cases.groups_builder`), with the settings' method and settling and
    a step stable on the fastest mode of the grid.
    """
    method = method or settings.map_method
    builder = cases.groups_builder(kind)
    fixed = maps.with_fixed(fixed)
    n_high = float(np.max(y[1])) if y[0] == 'n' else float(
        np.max(x[1])) if x[0] == 'n' else float(fixed.get('n', 1.0))
    spp = map_steps(builder, dict(fixed), (x, y), n_high)
    return maps.steady_map(builder, x, y, fixed, method=method,
                           periods_settle=settings.map_settle, steps_per_period=spp,
                           executor=settings.executor)


def amplitude(result, which):
    """Return the nonlinear amplitudes of a map where computed, else the linear ones, rad."""
    value = getattr(result, which)
    return getattr(result, f'linear_{which}') if value is None else value


def map_panel(result, which, title, log=True):
    """Return the colour panel of the ``which`` amplitude of a map, deg (nonlinear if any)."""
    linear_only = getattr(result, which) is None
    return {'title': title, 'x': result.x, 'y': result.y, 'z': amplitude(result, which) * DEG,
            'log': log, 'xlabel': AXIS_LABELS.get(result.x_name, result.x_name),
            'ylabel': AXIS_LABELS.get(result.y_name, result.y_name),
            'zlabel': f'{which} amplitude, deg', 'share': which, 'linear': linear_only}


def amplitude_maps(kind, eta, mu, n, fixed, mus, settings):
    """
    Return the three maps of Figs 5 and 8: over (eta, mu) at n = 1, over (eta, n) at ``mus``.

    ``fixed`` holds the other groups of every map.
    """
    top = steady_map(kind, ('eta', eta), ('mu', mu), dict(fixed, n=1.0), settings)
    return [top] + [steady_map(kind, ('eta', eta), ('n', n), dict(fixed, mu=m), settings)
                    for m in mus]


def amplitude_maps_figure(results, tags, path, title):
    """Draw absorber (left) and payload (right) of each map, one row per tag; return path."""
    panels = []
    for res, tag in zip(results, tags):
        panels.append(map_panel(res, 'absorber', f'absorber, {tag}'))
        panels.append(map_panel(res, 'payload', f'payload, {tag}'))
    return plots().map_figure(panels, path, ncols=2, title=title)


def linear_payload_amplitude(crane, force):
    """Return the linear steady payload amplitude of ``crane`` under ``force``, rad."""
    return abs(linear.linearize_crane(crane).payload_frf(force.frequency)[0]) * force.amplitude


def finite_max(values):
    """Return the largest finite value (NaN if none)."""
    values = np.asarray(values, dtype=float)
    return float(np.nanmax(values)) if np.any(np.isfinite(values)) else math.nan
