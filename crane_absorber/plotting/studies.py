"""
Figures of the parameter studies: sweeps, maps, descents and tuning curves.

Each function takes the result data of :mod:`crane_absorber.studies.continuation`,
:mod:`crane_absorber.studies.maps`, :mod:`crane_absorber.studies.descent` or the tune command
and a file path, draws on the backend :mod:`crane_absorber.plotting` chose, writes a PNG and
returns its path. Angles are drawn in degrees. The study commands import it lazily; nothing
in the core imports it.
"""

import math
import textwrap

from crane_absorber import plotting
import numpy as np

plt = plotting.pyplot()

__all__ = ['descent_figure', 'map_figure', 'sweep_figure', 'tune_curves_figure',
           'tunings_figure']

_VARIANT_COLOURS = {'baseline': 'tab:gray', 'frozen': 'tab:red', 'retuned': 'tab:blue'}


def _title(text):
    return textwrap.fill(text, 95)


def _deg(values):
    return np.degrees(np.asarray(values, dtype=float))


# --------------------------------------------------------------------------------------------
# Sweeps


def sweep_figure(result, path, title=''):
    """
    Draw payload and absorber amplitude against omega/Omega of a frequency sweep.

    The linear FRF thin on its fine grid (dashed beyond the small-angle limit, where the
    axis is clipped if the nonlinear curves stay below it), the up sweep with triangles up,
    the down sweep with triangles down, hysteresis bands shaded, jumps as arrows.

    Parameters
    ----------
    result : crane_absorber.studies.continuation.Continuation
        The sweep.
    path : str or Path
        The PNG to write.
    title : str
        Figure title (wrapped).

    """
    with_absorber = bool(np.any(result.up_absorber > 0.0))
    panels = 2 if with_absorber else 1
    figure, axes = plt.subplots(panels, 1, figsize=(8, 3.4 * panels + 0.4), sharex=True,
                                squeeze=False)
    axes = axes[:, 0]
    n = result.n
    fine_n, fine = _fine_linear(result)
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    beyond_any = False
    shown = {0: ([], []), 1: ([], [])}
    for c in range(result.curves):
        colour = colours[c % len(colours)]
        label = result.labels[c] if result.labels else f'curve {c}'
        ref = result.reference_frequency[c]
        series = [(0, fine[0][c], result.up_payload[c], result.down_payload[c], 'payload')]
        if with_absorber:
            series.append((1, fine[1][c], result.up_absorber[c], result.down_absorber[c],
                           'absorber'))
        for panel, lin, up, down, body in series:
            ax = axes[panel]
            within, beyond = plotting.split_small_angle(_deg(lin))
            ax.plot(fine_n[c], within, '-', color=colour, lw=0.9, alpha=0.7)
            if beyond is not None:
                beyond_any = True
                ax.plot(fine_n[c], beyond, '--', color=colour, lw=0.9, alpha=0.7)
            ax.plot(n[c], _deg(up), '-^', color=colour, ms=3.5, lw=1.3,
                    label=f'{label}' if body == 'payload' else None)
            ax.plot(n[c], _deg(down), ':v', color=colour, ms=3.5, lw=1.3)
            shown[panel][0].extend([_deg(up), _deg(down)])
            shown[panel][1].append(_deg(lin))
            for low, high in result.bands(c):
                ax.axvspan(low / ref, high / ref, color=colour, alpha=0.12, lw=0)
        for jump in result.jumps:
            if jump.curve != c:
                continue
            axes[0].annotate('', xy=(jump.frequency_to / ref, math.degrees(jump.payload_to)),
                             xytext=(jump.frequency_from / ref,
                                     math.degrees(jump.payload_from)),
                             arrowprops={'arrowstyle': '->', 'color': colour, 'lw': 1.2})
    axes[0].set_ylabel('payload amplitude [deg]')
    if with_absorber:
        axes[1].set_ylabel('absorber amplitude [deg]')
    axes[-1].set_xlabel(r'$n = \omega / \Omega$')
    for panel, ax in enumerate(axes):
        ax.grid(True, alpha=0.3)
        top = plotting.readable_top(shown[panel][0], np.concatenate(shown[panel][1]))
        ax.set_ylim(0.0, top)
    handles = [plt.Line2D([], [], color='k', ls='-', lw=0.9, alpha=0.7, label='linear FRF')]
    if beyond_any:
        handles.append(plt.Line2D([], [], color='k', ls='--', lw=0.9, alpha=0.7,
                                  label=plotting.BEYOND_LABEL))
    handles += [plt.Line2D([], [], color='k', ls='-', marker='^', ms=3.5, label='sweep up'),
                plt.Line2D([], [], color='k', ls=':', marker='v', ms=3.5, label='sweep down')]
    first = axes[0].legend(handles=handles, loc='upper left', fontsize=8)
    axes[0].add_artist(first)
    if result.curves > 1:
        axes[0].legend(loc='upper right', fontsize=8)
    axes[0].set_title(_title(title or 'frequency response: linear and quasi-static '
                             'continuation'), fontsize=9)
    return plotting.save(figure, path)


def _fine_linear(result):
    """Return (n, (payload, absorber)) of the sweep's fine linear FRF (its grid if none)."""
    if getattr(result, 'fine_frequency', None) is None:
        return result.n, (result.linear_payload, result.linear_absorber)
    return result.fine_n, (result.fine_payload, result.fine_absorber)


# --------------------------------------------------------------------------------------------
# Maps


_AXIS_LABELS = {'mu': r'$\mu$', 'eta': r'$\eta$', 'gamma': r'$\gamma$',
                'n': r'$n = \omega/\Omega$', 'd1': r'$d_1$', 'd2': r'$d_2$', 'f1': r'$f_1$',
                'lam': r'$\lambda$'}


def _edges(values):
    values = np.asarray(values, dtype=float)
    if values.size == 1:
        return np.array([values[0] - 0.5, values[0] + 0.5])
    mid = 0.5 * (values[1:] + values[:-1])
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def map_figure(result, path, title=''):
    """
    Colour maps of the steady amplitudes (degrees) over the two axes of a map.

    Panels: payload and absorber, linear and nonlinear (those computed); the linear and the
    nonlinear panel of one body share one colour scale, and their contours carry their
    values; invalid points blank; the smallest payload amplitude marked with a cross; in a
    linear panel the region beyond the small-angle limit hatched behind a dashed contour.

    Parameters
    ----------
    result : crane_absorber.studies.maps.MapResult
        The map.
    path : str or Path
        The PNG to write.
    title : str
        Figure title (wrapped).

    """
    fields = [(name, label) for name, label in
              (('linear_payload', 'payload, linear'), ('payload', 'payload, nonlinear'),
               ('linear_absorber', 'absorber, linear'), ('absorber', 'absorber, nonlinear'))
              if getattr(result, name) is not None]
    if result.case == 'none':
        fields = [f for f in fields if 'absorber' not in f[0]]
    cols = 2 if len(fields) > 1 else 1
    rows = int(math.ceil(len(fields) / cols))
    figure, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    xe, ye = _edges(result.x), _edges(result.y)
    scales = {}
    for name, _ in fields:
        body = name.replace('linear_', '')
        values = _deg(getattr(result, name))
        if np.any(np.isfinite(values)):
            low, high = scales.get(body, (math.inf, -math.inf))
            scales[body] = (min(low, float(np.nanmin(values))),
                            max(high, float(np.nanmax(values))))
    for ax, (name, label) in zip(axes.ravel(), fields):
        data = np.ma.masked_invalid(_deg(getattr(result, name)))
        vmin, vmax = scales.get(name.replace('linear_', ''), (None, None))
        mesh = ax.pcolormesh(xe, ye, data, shading='flat', cmap='viridis', vmin=vmin,
                             vmax=vmax)
        figure.colorbar(mesh, ax=ax, label='amplitude [deg]')
        if result.x.size > 2 and result.y.size > 2 and data.count() > 4 and vmax is not None \
                and vmax > vmin:
            levels = _contour_levels(vmin, vmax)
            inside = levels[(levels > float(data.min())) & (levels < float(data.max()))]
            if inside.size:
                lines = ax.contour(result.x, result.y, data, levels=inside, colors='w',
                                   linewidths=0.6, alpha=0.8)
                ax.clabel(lines, fmt='%g', fontsize=7)
            if name.startswith('linear') and float(data.max()) > plotting.SMALL_ANGLE_DEG:
                _hatch_beyond(ax, result.x, result.y, data)
        if 'payload' in name:
            bx, by, _ = result.best(nonlinear=(name == 'payload'))
            if math.isfinite(bx):
                ax.plot([bx], [by], 'rx', ms=8, mew=2)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel(_AXIS_LABELS.get(result.x_name, result.x_name))
        ax.set_ylabel(_AXIS_LABELS.get(result.y_name, result.y_name))
    for ax in axes.ravel()[len(fields):]:
        ax.set_visible(False)
    held = ', '.join(f'{k} = {v:.4g}' if isinstance(v, float) else f'{k}: {v}'
                     for k, v in result.fixed.items()
                     if k not in ('damping_mode', 'direction'))
    figure.suptitle(_title(title or f'steady amplitudes, case {result.case}' + (
        f' ({held})' if held else '')), fontsize=9)
    return plotting.save(figure, path)


def _contour_levels(low, high, count=6):
    """Return round contour values spread over (low, high), about ``count`` of them."""
    from matplotlib import ticker

    return np.asarray(ticker.MaxNLocator(count).tick_values(low, high), dtype=float)


def _hatch_beyond(ax, x, y, data):
    """Hatch where a linear map exceeds the small-angle limit, behind a dashed contour."""
    limit = plotting.SMALL_ANGLE_DEG
    top = float(data.max())
    ax.contourf(x, y, data, levels=[limit, max(top, limit) * 1.001 + 1e-9], colors='none',
                hatches=['///'])
    ax.contour(x, y, data, levels=[limit], colors='r', linewidths=1.0, linestyles='--')
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(facecolor='none', edgecolor='r', hatch='///', ls='--',
                             label=plotting.BEYOND_LABEL)], fontsize=6, loc='lower right',
              framealpha=0.8)


# --------------------------------------------------------------------------------------------
# Descent


def descent_figure(result, path, title=''):
    """
    Hoist and geometry, payload envelopes over time, and amplitude against cable length.

    The linear steady state along the length dashed, dotted and faint beyond the small-angle
    limit (the axis then clipped above the time-domain envelopes).

    Parameters
    ----------
    result : crane_absorber.studies.descent.DescentResult
        The descent.
    path : str or Path
        The PNG to write.
    title : str
        Figure title (wrapped).

    """
    from crane_absorber.studies.descent import VARIANTS

    figure, axes = plt.subplots(3, 1, figsize=(8, 10))
    ax = axes[0]
    ax.plot(result.t, result.cable_length, 'k-', lw=1.2, label='cable length')
    ax.set_ylabel('cable length [m]')
    ax.set_xlabel('time [s]')
    twin = ax.twinx()
    twin.plot(result.t, result.geometry, '-', color='tab:blue', lw=1.2,
              label=f'retuned {result.geometry_name}')
    twin.plot(result.t, result.geometry_target, ':', color='tab:blue', lw=1.0,
              label='target')
    twin.axhline(result.frozen_geometry, color='tab:red', lw=1.0, ls='--',
                 label=f'frozen {result.geometry_name}')
    twin.set_ylabel(f'{result.geometry_name} [m]')
    lines = ax.get_legend_handles_labels()
    more = twin.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc='best')
    ax.grid(True, alpha=0.3)
    ax = axes[1]
    for i, name in enumerate(VARIANTS):
        colour = _VARIANT_COLOURS[name]
        ax.plot(result.t, _deg(result.payload[i]), '-', color=colour, lw=0.4, alpha=0.35)
        ax.plot(result.t, _deg(result.payload_envelope[i]), '-', color=colour, lw=1.6,
                label=name)
    ax.axvline(result.t_hoist_end, color='k', lw=0.8, ls=':')
    ax.set_xlabel('time [s]')
    ax.set_ylabel('payload swing [deg]')
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax = axes[2]
    moving = result.t <= result.t_hoist_end
    for i, name in enumerate(VARIANTS):
        colour = _VARIANT_COLOURS[name]
        ax.plot(result.cable_length[moving], _deg(result.payload_envelope[i][moving]), '-',
                color=colour, lw=1.6, label=f'{name} (during the descent)')
    qs = result.quasi_static
    if qs is not None:
        beyond_any, linear_values = False, []
        for name, values in (('baseline', qs.baseline), ('frozen', qs.frozen),
                             ('retuned', qs.retuned)):
            within, beyond = plotting.split_small_angle(_deg(values))
            linear_values.append(_deg(values))
            ax.plot(qs.cable_length, within, '--', color=_VARIANT_COLOURS[name], lw=1.0,
                    label=f'{name}, linear steady state')
            if beyond is not None:
                beyond_any = True
                ax.plot(qs.cable_length, beyond, ':', color=_VARIANT_COLOURS[name], lw=1.0,
                        alpha=0.5)
        if beyond_any:
            ax.plot([], [], 'k:', lw=1.0, alpha=0.5, label=plotting.BEYOND_LABEL)
            readable = [_deg(result.payload_envelope[i][moving]) for i in range(len(VARIANTS))]
            ax.set_ylim(0.0, plotting.readable_top(readable, np.concatenate(linear_values)))
    ax.set_xlabel('cable length [m]')
    ax.set_ylabel('payload amplitude [deg]')
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    axes[0].set_title(_title(title or f'descent {result.start_length:g} -> '
                             f'{result.end_length:g} m at {result.speed:g} m/s, retune mode '
                             f'{result.mode}, forcing {result.forcing}'), fontsize=9)
    return plotting.save(figure, path)


# --------------------------------------------------------------------------------------------
# Tuning


def _rule_legend(ax, styles, mus, colours):
    handles = [plt.Line2D([], [], color='k', ls=ls or 'none', marker=marker, ms=4, label=rule)
               for rule, (ls, marker) in styles.items()]
    handles += [plt.Line2D([], [], color=colours[i % len(colours)], lw=4,
                           label=rf'$\mu$ = {mu:g}') for i, mu in enumerate(mus)]
    ax.legend(handles=handles, fontsize=7, ncol=2)


def tune_curves_figure(curves, path, title=''):
    """
    gamma(eta) of the rules and optima for several mu, the eta_lim region, and strokes.

    Left: the compact (smaller) gamma of each rule against eta, with each mu's paper
    eta_lim dotted (the larger roots are in the CSV). Middle: the paper's eta_lim(mu) region
    (Fig 10 right) and the corrected limit. Right: the absorber's peak swing over the band at
    the design force for each tuning (linear).

    Parameters
    ----------
    curves : crane_absorber.tuning.curves.GammaCurves
        The rule and optimum curves of the tune command.
    path : str or Path
        The PNG to write.
    title : str
        Figure title (wrapped).

    """
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    rule_styles = (('paper', ('--', None)), ('corrected', ('-', None)),
                   ('numerical', ('', 'o')), ('optimal', ('', 'x')))
    styles = {rule: style for rule, style in rule_styles if rule in curves.gamma}
    ax = axes[0]
    for i, mu in enumerate(curves.mu):
        colour = colours[i % len(colours)]
        for rule, (ls, marker) in styles.items():
            ax.plot(curves.eta, curves.gamma[rule][i], ls=ls or 'none', marker=marker, ms=4,
                    color=colour)
        ax.axvline(curves.eta_limit['paper'][i], color=colour, lw=0.8, ls=':')
    ax.set_ylim(1.0, 1.0 + math.sqrt(3.0) + 0.2)
    ax.set_xlabel(r'$\eta = l_1 / h_2$')
    ax.set_ylabel(r'$\gamma = h_1 / h_2$')
    ax.set_title(r'tuned arm ratio (dotted: paper $\eta_{lim}$)', fontsize=9)
    _rule_legend(ax, styles, curves.mu, colours)
    ax.grid(True, alpha=0.3)
    ax = axes[1]
    mus = np.linspace(1e-3, 0.33, 200)
    paper = 2.0 * (1.0 + math.sqrt(3.0)) / (1.0 + mus) ** 2
    corrected = 2.0 * (1.0 + np.sqrt(3.0 * (1.0 - mus)))
    top = max(float(np.max(curves.eta)), float(np.max(paper))) * 1.1
    ax.fill_between(mus, paper, top, color='tab:green', alpha=0.2,
                    label='paper: Eq 27 has real gamma')
    ax.plot(mus, paper, 'g-', lw=1.2, label=r'paper $\eta_{lim} = 2(1+\sqrt{3})/(1+\mu)^2$')
    ax.plot(mus, corrected, 'k--', lw=1.2,
            label=r'corrected $\eta_{lim} = 2(1+\sqrt{3(1-\mu)})$')
    ax.set_xlabel(r'$\mu$')
    ax.set_ylabel(r'$\eta$')
    ax.set_ylim(0.0, top)
    ax.set_title(r'$\eta_{lim}$: the shortest cable an absorber of arm $h_2$ can be tuned '
                 'for', fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    ax = axes[2]
    beyond_any = False
    for i, mu in enumerate(curves.mu):
        colour = colours[i % len(colours)]
        for rule, (ls, marker) in styles.items():
            peak = _deg(curves.absorber_peak[rule][i])
            within, beyond = plotting.split_small_angle(peak)
            ax.plot(curves.eta, within, ls=ls or 'none', marker=marker, ms=4, color=colour)
            if beyond is not None:
                beyond_any = True
                ax.plot(curves.eta, beyond, ls=ls or 'none', marker=marker, ms=4,
                        color=colour, alpha=0.3)
    if beyond_any:
        ax.axhspan(plotting.SMALL_ANGLE_DEG, 1e4, color='tab:red', alpha=0.07, lw=0)
        ax.axhline(plotting.SMALL_ANGLE_DEG, color='tab:red', lw=0.8, ls='--')
        everything = np.concatenate([_deg(v).ravel() for v in curves.absorber_peak.values()])
        ax.set_ylim(0.0, min(float(np.nanmax(everything)) * 1.05,
                             3.0 * plotting.SMALL_ANGLE_DEG))
    ax.set_xlabel(r'$\eta$')
    ax.set_ylabel('absorber peak swing [deg] (linear)')
    ax.set_title(f'absorber stroke over the band at $f_1$ = {curves.f1:g}' + (
        f'\nfaint, shaded: {plotting.BEYOND_LABEL}' if beyond_any else ''), fontsize=9)
    _rule_legend(ax, styles, curves.mu, colours)
    ax.grid(True, alpha=0.3)
    if title:
        figure.suptitle(_title(title), fontsize=10)
    return plotting.save(figure, path)


def tunings_figure(frequency_ratio, responses, path, title=''):
    """
    Payload and absorber FRF amplitude of several tunings of one crane.

    Parameters
    ----------
    frequency_ratio : array_like
        omega / Omega.
    responses : dict
        name -> (payload amplitude rad, absorber amplitude rad) arrays; a name 'baseline'
        has no absorber curve.
    path : str or Path
        The PNG to write.
    title : str
        Figure title (wrapped).

    """
    figure, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for name, (payload, absorber) in responses.items():
        style = {'color': 'tab:gray', 'ls': '--'} if name == 'baseline' else {}
        axes[0].plot(frequency_ratio, _deg(payload), label=name, lw=1.3, **style)
        if absorber is not None and name != 'baseline':
            axes[1].plot(frequency_ratio, _deg(absorber), label=name, lw=1.3, **style)
    axes[0].set_ylabel('payload amplitude [deg]')
    axes[1].set_ylabel('absorber amplitude [deg]')
    axes[1].set_xlabel(r'$n = \omega / \Omega$')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_ylim(bottom=0.0)
    axes[0].set_title(_title(title or 'linear response of each tuning at the design force'),
                      fontsize=9)
    return plotting.save(figure, path)
