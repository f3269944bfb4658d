"""
Figures of an analysed recording.

Every figure has a ``build_*`` function that takes the result data of
:mod:`crane_absorber.bags.analysis` (an :class:`~crane_absorber.bags.analysis.Analysis`) and
returns the matplotlib Figure (or None when the figure would carry no information), and a
function of the figure's name that builds it and writes it to a path. :func:`save_all` writes
every figure that has data; :func:`not_drawn` says what was left out and why. The analyze
command imports this module lazily; nothing in the core imports it.

What the figures compare is what the analysis compares: a panel that shows a reduction draws
the two amplitudes the metric divided (``Reduction.compared_values`` and
``reference_values``) and names the metric's percentages, so on a spatial bag the payload's
swing along x is drawn against the baseline's along x, along y against along y and the radius
against the radius. Bodies and axes keep one colour in every figure (:data:`COLOURS`). A body
that is 0 throughout and a cable length that does not change get no panel. Angles are drawn
in rad, or in deg with ``degrees=True``. Long records are thinned for drawing with a min/max
decimation that keeps the swing's extremes, so an hour at 50 Hz plots as fast as a minute.
"""

import math
from pathlib import Path

from crane_absorber import plotting
from crane_absorber.bags.metrics import LENGTH_SPAN_MIN
from crane_absorber.bags.telemetry import COMMAND_TOPICS
import numpy as np

plt = plotting.pyplot()

__all__ = ['COLOURS', 'MAX_MARKS', 'PLOT_FILES', 'amplitude_vs_length',
           'build_amplitude_vs_length', 'build_orbit', 'build_spectra', 'build_time_series',
           'not_drawn', 'orbit', 'save_all', 'spectra', 'time_series']

#: File names :func:`save_all` writes.
PLOT_FILES = ('time_series.png', 'spectrum.png', 'amplitude_vs_length.png', 'orbit.png')

#: One colour per body and axis, the same in every figure (keys: the bodies' roles; the
#: payload's swing radius; the baseline along each axis of a spatial bag; the cable).
COLOURS = {'payload': 'tab:blue', 'payload_lateral': 'tab:cyan', 'payload_radius': 'tab:green',
           'absorber': 'tab:orange', 'absorber_lateral': 'tab:red', 'joint': 'tab:olive',
           'baseline': 'tab:gray', 'baseline_x': 'dimgray', 'baseline_y': 'tab:brown',
           'hoist': 'tab:purple'}
#: Most marks of commands and parameter changes on the time axis; more are grouped.
MAX_MARKS = 12

_MAX_POINTS = 4000
_LABEL_CHARS = 24
_AXIS_OF_ROLE = {'payload': 'x', 'absorber': 'x', 'payload_lateral': 'y',
                 'absorber_lateral': 'y'}
_MARK_STYLE = {'command': ('tab:red', ':', 'red'), 'parameter': ('tab:green', '-.', 'green'),
               'mixed': ('k', ':', 'black')}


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


def _unit(degrees):
    """Return ``(unit, scale)`` of the angles drawn."""
    return ('deg', 180.0 / math.pi) if degrees else ('rad', 1.0)


def _bag_name(result):
    """Return the bag's name for titles: its directory or file name, not the whole path."""
    path = Path(str(result.path))
    return path.name or str(result.path)


def _colour(role):
    return COLOURS.get(role, COLOURS['joint'])


def _by_role(result, role):
    return next((b for b in result.bodies if b.role == role), None)


def _spatial(result):
    return _by_role(result, 'payload_lateral') is not None


def _informative(body):
    """Return False for a body whose angle (or amplitude) is 0 or missing throughout."""
    values = body.angle if body.angle is not None else body.envelope
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return values.size > 0 and bool(np.any(values != 0))


def _length_changes(result):
    hoist = result.hoist
    return hoist is not None and hoist.length_max - hoist.length_min >= LENGTH_SPAN_MIN


def _percent(value):
    return '-' if value is None or not math.isfinite(value) else f'{100.0 * value:.1f} %'


def reduction_text(reduction):
    """Return the text a panel shows for a reduction: its peak, mean and final percentages."""
    return (f'reduction: peak {_percent(reduction.peak)}, mean {_percent(reduction.mean)}, '
            f'final {_percent(reduction.final)}')


def _short(text, limit=_LABEL_CHARS):
    text = str(text)
    return text if len(text) <= limit else text[:limit - 1] + '\u2026'


def _legend(axis):
    """Put the legend to the right of the axes, off the data."""
    if axis.get_legend_handles_labels()[0]:
        axis.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                    fontsize='small', frameon=False)


def _axis_name(result, body):
    axis = _AXIS_OF_ROLE.get(body.role) if _spatial(result) else None
    return f'{body.name} (along {axis})' if axis else body.name


def _panel_reduction(result, body):
    """Return the reduction a body's panel shows: per axis if spatial, else the payload's."""
    if _spatial(result):
        axis = {'payload': 'x', 'payload_lateral': 'y'}.get(body.role)
        return result.axis_reductions.get(axis) if axis else None
    return body.reduction if body.role == 'payload' else None


def _reference_colour(reduction):
    reference = reduction.reference
    if reference.endswith('.x'):
        return COLOURS['baseline_x']
    if reference.endswith('.y'):
        return COLOURS['baseline_y']
    return COLOURS['baseline']


def _draw_reduction(axis, reduction, colour, scale, both_signs=True):
    """Draw the two amplitudes a reduction compares (solid: compared, dashed: reference)."""
    t, compared = _thin(reduction.t, reduction.compared_values * scale)
    axis.plot(t, compared, color=colour, lw=1.4, label=_short(reduction.compared, 40))
    rt, reference = _thin(reduction.t, reduction.reference_values * scale)
    base = _reference_colour(reduction)
    axis.plot(rt, reference, color=base, lw=1.4, ls='--',
              label=_short(reduction.reference, 40) + ' (no absorber)')
    if both_signs:
        axis.plot(t, -compared, color=colour, lw=1.4)
        axis.plot(rt, -reference, color=base, lw=1.4, ls='--')


def _radius(result):
    """Return ``(t, radius)`` of the payload from its two swing angles, or None."""
    swing, lateral = _by_role(result, 'payload'), _by_role(result, 'payload_lateral')
    if swing is None or lateral is None or swing.t.shape != lateral.t.shape or \
            not np.array_equal(swing.t, lateral.t):
        return None
    return swing.t, np.arccos(np.clip(np.cos(swing.angle) * np.cos(lateral.angle), -1, 1))


# -- marks of commands and parameter changes ---------------------------------------------


def _namespace(result):
    topic = str(result.joint_topic)
    return topic.rsplit('/', 1)[0] + '/' if '/' in topic else '/'


def _value_text(value):
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, (int, float)):
        return f'{value:.4g}'
    if isinstance(value, (list, tuple)):
        return '(' + ', '.join(_value_text(v) for v in value) + ')'
    return str(value)


def _command_name(result, topic):
    namespace = _namespace(result)
    name = topic[len(namespace):] if topic.startswith(namespace) else topic.lstrip('/')
    for known in COMMAND_TOPICS:
        at = name.find(known)
        if at > 0:
            return name[at:]
    return name


def events(result):
    """
    Return the commands and parameter changes of a result as ``(t, name, text, kind)``.

    ``kind`` is ``'command'`` or ``'parameter'``; sorted by time. Parameter changes are read
    with ``getattr`` (``parameter_changes``: items with ``t``, ``name`` and ``value``).
    """
    out = []
    for c in getattr(result, 'commands', None) or []:
        name = _command_name(result, c.topic)
        out.append((float(c.t), name, f'{name} {_value_text(c.value)}', 'command'))
    for p in getattr(result, 'parameter_changes', None) or []:
        out.append((float(p.t), str(p.name), f'{p.name}={_value_text(p.value)}',
                    'parameter'))
    out.sort(key=lambda e: e[0])
    return out


def mark_groups(items, span, limit=MAX_MARKS):
    """
    Group events close in time so that at most ``limit`` marks remain.

    Returns ``[(t of the first, label, kind)]``: one event keeps its own label; a group names
    its one topic or parameter and the count (``hoist_length x5``), or counts its events.
    """
    if not items:
        return []
    gap = max(float(span), 1e-9) / 60.0       # about a label's width on the time axis
    while True:
        groups = []
        for item in items:
            if groups and item[0] - groups[-1][0][0] < gap:
                groups[-1].append(item)
            else:
                groups.append([item])
        if len(groups) <= limit:
            break
        gap *= 2.0
    marks = []
    for group in groups:
        kinds = {g[3] for g in group}
        kind = kinds.pop() if len(kinds) == 1 else 'mixed'
        names = {g[1] for g in group}
        if len(group) == 1:
            label = group[0][2]
        elif len(names) == 1:
            label = f'{group[0][1]} x{len(group)}'
        else:
            what = {'command': 'commands', 'parameter': 'parameters'}.get(kind, 'events')
            label = f'{len(group)} {what}'
        marks.append((group[0][0], _short(label), kind))
    return marks


def _draw_marks(label_axis, axes, marks):
    for t, label, kind in marks:
        colour, style, _ = _MARK_STYLE[kind]
        for axis in axes:
            axis.axvline(t, color=colour, ls=style, lw=0.9, alpha=0.8)
        label_axis.text(t, 0.02, label, rotation=90, ha='center', va='bottom',
                        fontsize='x-small', color=colour)


# -- the figures ----------------------------------------------------------------------------


def build_time_series(result, degrees=False):
    """
    Swing angles with their amplitudes, the cable length, and the commands marked.

    One panel per body that moves (a body 0 throughout has none). The payload's panels draw
    the amplitudes its reduction compares, named with the reduction's percentages: on a
    spatial bag per axis (against the baseline along the same axis) plus a panel of the swing
    radius against the baseline's radius; elsewhere each body's envelope. The cable length
    has a panel when it changes. Commands and parameter changes are vertical lines labelled
    in a strip above the panels (at most :data:`MAX_MARKS`; close ones grouped).
    """
    unit, scale = _unit(degrees)
    bodies = [b for b in result.bodies if b.angle is not None and _informative(b)]
    if not bodies:
        return None
    order = ('payload', 'payload_lateral', 'absorber', 'absorber_lateral', 'baseline')
    bodies.sort(key=lambda b: order.index(b.role) if b.role in order else len(order))
    rows = [('body', body) for body in bodies]
    payload = _by_role(result, 'payload')
    if _spatial(result) and payload is not None and payload.reduction is not None:
        after = max((k for k, (_, b) in enumerate(rows)
                     if b.role in ('payload', 'payload_lateral')), default=-1)
        rows.insert(after + 1, ('radius', payload))
    if _length_changes(result):
        rows.append(('hoist', result.hoist))
    marks = mark_groups(events(result), result.duration)
    heights = ([0.9] if marks else []) + [2.3] * len(rows)
    figure, axes = plt.subplots(len(heights), 1, sharex=True, squeeze=False,
                                figsize=(11, sum(heights) + 0.9),
                                gridspec_kw={'height_ratios': heights})
    axes = list(axes[:, 0])
    label_axis = axes.pop(0) if marks else None
    for axis, (kind, item) in zip(axes, rows):
        if kind == 'body':
            _body_panel(axis, result, item, unit, scale)
        elif kind == 'radius':
            _radius_panel(axis, result, item, unit, scale)
        else:
            axis.plot(*_thin(item.t, item.length), color=COLOURS['hoist'],
                      label=f'{item.joint} (cable length)')
            axis.set_ylabel('cable length (m)')
            axis.set_title('cable length', loc='left', fontsize='small')
        axis.grid(True, alpha=0.3)
        _legend(axis)
    axes[-1].set_xlabel('time (s)')
    title = f'{_bag_name(result)}: swing over time'
    if result.hoist is not None and not _length_changes(result):
        title += f' (cable length {result.hoist.length_start:.3f} m throughout)'
    if label_axis is not None:
        label_axis.set_ylim(0.0, 1.0)
        label_axis.set_yticks([])
        for side in ('left', 'right', 'top'):
            label_axis.spines[side].set_visible(False)
        label_axis.tick_params(axis='x', labelbottom=False)
        _draw_marks(label_axis, axes, marks)
        kinds = {kind for _, _, kind in marks}
        key = [f'{_MARK_STYLE[k][2]}: {text}' for k, text in (
            ('command', 'commands'), ('parameter', 'parameter changes'),
            ('mixed', 'both')) if k in kinds]
        label_axis.text(1.01, 0.5, '\n'.join(key), transform=label_axis.transAxes,
                        fontsize='x-small', va='center')
    figure.suptitle(title, x=0.01, ha='left')
    figure.tight_layout()
    return figure


def _body_panel(axis, result, body, unit, scale):
    colour = _colour(body.role)
    axis.plot(*_thin(body.t, body.angle * scale), color=colour, lw=0.6, alpha=0.45,
              label=f'{body.name} angle')
    reduction = _panel_reduction(result, body)
    name = _axis_name(result, body)
    if reduction is not None:
        _draw_reduction(axis, reduction, colour, scale)
        axis.set_title(f'{name}, {reduction_text(reduction)}', loc='left', fontsize='small')
    else:
        t, envelope = _thin(body.t, body.envelope * scale)
        axis.plot(t, envelope, color=colour, lw=1.4,
                  label=f'envelope ({body.envelope_window:.3g} s window)')
        axis.plot(t, -envelope, color=colour, lw=1.4)
        axis.set_title(name, loc='left', fontsize='small')
    axis.set_ylabel(f'angle ({unit})')


def _radius_panel(axis, result, payload, unit, scale):
    colour = COLOURS['payload_radius']
    radius = _radius(result)
    if radius is not None:
        axis.plot(*_thin(radius[0], radius[1] * scale), color=colour, lw=0.6, alpha=0.45,
                  label='swing radius')
    _draw_reduction(axis, payload.reduction, colour, scale, both_signs=False)
    axis.set_title(f'payload swing radius (angle from the vertical), '
                   f'{reduction_text(payload.reduction)}', loc='left', fontsize='small')
    axis.set_ylabel(f'angle ({unit})')


def time_series(result, path, degrees=False):
    """Write :func:`build_time_series` to ``path``; return the path, or None without data."""
    return _save(build_time_series(result, degrees), path)


def build_spectra(result, degrees=False):
    """Amplitude spectrum of every moving body's swing, dominant frequencies marked."""
    unit, scale = _unit(degrees)
    bodies = [b for b in result.bodies if b.spectrum is not None and _informative(b)]
    if not bodies:
        return None
    figure, axis = plt.subplots(figsize=(11, 4.5))
    top = 0.0
    spatial = _spatial(result)
    for body in bodies:
        spec = body.spectrum
        colour = _colour(body.role)
        axis.semilogy(spec.frequency[1:], np.maximum(spec.amplitude[1:] * scale, 1e-12),
                      lw=0.9, color=colour, label=_axis_name(result, body) if spatial
                      else body.name)
        for line in body.dominant:
            axis.plot(line.frequency, line.amplitude * scale, 'o', color=colour, ms=4)
            axis.annotate(f'{line.frequency:.3g} Hz', (line.frequency, line.amplitude * scale),
                          textcoords='offset points', xytext=(4, 4), fontsize='x-small')
            top = max(top, line.frequency)
    nyquist = min(b.spectrum.frequency[-1] for b in bodies)
    axis.set_xlim(0.0, min(nyquist, 4.0 * top) if top > 0 else nyquist)
    peak = max(float(np.max(b.spectrum.amplitude)) for b in bodies) * scale
    if peak > 0:
        axis.set_ylim(peak * 1e-5, peak * 3.0)
    axis.set_xlabel('frequency (Hz)')
    axis.set_ylabel(f'amplitude ({unit})')
    axis.set_title(f'{_bag_name(result)}: swing spectrum (Hann window)', loc='left')
    axis.grid(True, which='both', alpha=0.3)
    _legend(axis)
    figure.tight_layout()
    return figure


def spectra(result, path, degrees=False):
    """Write :func:`build_spectra` to ``path``; return the path, or None without data."""
    return _save(build_spectra(result, degrees), path)


def _binned(result, t, values):
    """Mean of ``values`` (sampled at ``t``) over the analysis' cable-length bins."""
    hoist = result.hoist
    sampled = np.interp(hoist.t, t, values, left=np.nan, right=np.nan)
    centres, means = [], []
    last = len(result.amplitude_vs_length) - 1
    for k, item in enumerate(result.amplitude_vs_length):
        inside = (hoist.length >= item.length_low) & (
            (hoist.length <= item.length_high) if k == last else
            (hoist.length < item.length_high))
        chosen = sampled[inside]
        chosen = chosen[np.isfinite(chosen)]
        centres.append(0.5 * (item.length_low + item.length_high))
        means.append(float(np.mean(chosen)) if chosen.size else math.nan)
    return centres, means


def build_amplitude_vs_length(result, degrees=False):
    """
    Swing amplitude of every moving body against the cable length, with the binned means.

    None when the cable length did not change (the figure would be one vertical line). On a
    spatial bag a second panel compares the payload's swing radius with the baseline's, and
    the baseline along x and y joins the per-axis panel, each as its reduction compares it.
    """
    hoist = result.hoist
    if hoist is None or not result.amplitude_vs_length or not _length_changes(result):
        return None
    unit, scale = _unit(degrees)
    spatial = _spatial(result)
    payload = _by_role(result, 'payload')
    radial = spatial and payload is not None and payload.reduction is not None
    figure, axes = plt.subplots(2 if radial else 1, 1, figsize=(10, 8.4 if radial else 4.8),
                                squeeze=False, sharex=True)
    axes = list(axes[:, 0])
    axis = axes[0]
    centres = [0.5 * (b.length_low + b.length_high) for b in result.amplitude_vs_length]
    step = max(1, hoist.t.size // 5000)
    for body in result.bodies:
        if not _informative(body) or (spatial and body.role == 'baseline'):
            continue
        colour = _colour(body.role)
        envelope = np.interp(hoist.t, body.t, body.envelope, left=np.nan, right=np.nan)
        axis.plot(hoist.length[::step], envelope[::step] * scale, '.', ms=1.5, alpha=0.3,
                  color=colour)
        means = [b.amplitude.get(body.name, np.nan) * scale for b in result.amplitude_vs_length]
        axis.plot(centres, means, '-o', ms=3, color=colour,
                  label=_axis_name(result, body) if spatial else body.name)
    for name in ('x', 'y'):
        reduction = result.axis_reductions.get(name)
        if reduction is not None:
            x, means = _binned(result, reduction.t, reduction.reference_values)
            axis.plot(x, np.asarray(means) * scale, '--o', ms=3,
                      color=_reference_colour(reduction),
                      label=_short(reduction.reference, 40) + ' (no absorber)')
    axis.set_title(f'{_bag_name(result)}: swing amplitude against cable length', loc='left')
    if radial:
        axis.set_title(f'{_bag_name(result)}: along x and y', loc='left')
        right = axes[1]
        r = payload.reduction
        x, means = _binned(result, r.t, r.compared_values)
        right.plot(x, np.asarray(means) * scale, '-o', ms=3, color=COLOURS['payload_radius'],
                   label=_short(r.compared, 40))
        x, means = _binned(result, r.t, r.reference_values)
        right.plot(x, np.asarray(means) * scale, '--o', ms=3, color=COLOURS['baseline'],
                   label=_short(r.reference, 40) + ' (no absorber)')
        right.set_title('swing radius', loc='left')
    for axis in axes:
        axis.set_ylabel(f'swing amplitude ({unit})')
        axis.grid(True, alpha=0.3)
        _legend(axis)
    axes[-1].set_xlabel('cable length (m)')
    figure.tight_layout()
    return figure


def amplitude_vs_length(result, path, degrees=False):
    """Write :func:`build_amplitude_vs_length` to ``path``; return the path, or None."""
    return _save(build_amplitude_vs_length(result, degrees), path)


def build_orbit(result, degrees=False):
    """Draw the payload's horizontal trace (x against y), the final quarter darker (m)."""
    sway = result.orbit
    if sway is None:
        return None
    figure, axis = plt.subplots(figsize=(7.5, 6))
    t_final = sway.t[-1] - max(0.25 * (sway.t[-1] - sway.t[0]), 0.0)
    early = sway.t < t_final
    stride = max(1, sway.t.size // _MAX_POINTS)     # a curve in the plane: every n-th point
    axis.plot(sway.y[early][::stride], sway.x[early][::stride], color=COLOURS['payload'],
              lw=0.5, alpha=0.4, label='earlier')
    axis.plot(sway.y[~early][::stride], sway.x[~early][::stride], color=COLOURS['payload'],
              lw=1.0, label='final quarter')
    unit = 'm' if sway.length_scaled else 'm per m of cable'
    axis.set_xlabel(f'y, bridge ({unit})')
    axis.set_ylabel(f'x, trolley ({unit})')
    axis.invert_xaxis()                       # REP 103 seen from above: y to the left
    axis.set_aspect('equal', adjustable='datalim')
    axis.grid(True, alpha=0.3)
    _legend(axis)
    axis.set_title(f'{_bag_name(result)}: payload orbit\nprincipal axis {sway.heading:.0f} '
                   f'deg, ellipticity {sway.ellipticity:.2f}', loc='left')
    figure.tight_layout()
    return figure


def orbit(result, path, degrees=False):
    """Write :func:`build_orbit` to ``path``; return the path, or None for a planar bag."""
    return _save(build_orbit(result, degrees), path)


def _save(figure, path):
    return None if figure is None else plotting.save(figure, path, tight_layout=False)


def not_drawn(result):
    """Return one note per figure, panel or curve left out of :func:`save_all`, and why."""
    notes = []
    for body in result.bodies:
        if not _informative(body):
            notes.append(f'{body.name} is 0 throughout: no panel or curve drawn for it')
    if result.hoist is None:
        notes.append('amplitude_vs_length.png not drawn: no cable length (hoist joint) in '
                     'the bag')
    elif not _length_changes(result):
        notes.append(f'amplitude_vs_length.png not drawn: the cable length did not change '
                     f'({result.hoist.length_start:.3f} m)')
    baseline = _by_role(result, 'baseline')
    if _spatial(result) and baseline is not None and not result.axis_reductions:
        notes.append('no per-axis baseline (baseline/swing_amplitude_axes) in the bag: the '
                     'x and y panels show no baseline; the radius panel compares the radius')
    return notes


def save_all(result, directory, degrees=False):
    """Write the figures of :data:`PLOT_FILES` that carry data; return the paths written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, draw in zip(PLOT_FILES, (time_series, spectra, amplitude_vs_length, orbit)):
        path = draw(result, directory / name, degrees)
        if path is not None:
            written.append(path)
    return written
