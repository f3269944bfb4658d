"""
Compare absorber tunings: the paper's Den Hartog rule, the corrected rule and two optima.

The optima are the numerical one at one frequency and the H-infinity one over a band. For each
tuning the table gives the geometry (gamma and h1 for the tri-pendulum, eta and L2 for
the absorber below the payload), the absorber damping (d2 = c2 / (J Omega) and c2), the peak
payload swing over the band at the design force, the absorber's own peak swing and stroke
ratio, and the reduction against the payload alone.

Usage::

    tune                                   # the paper's Case III: mu 0.05, eta 10, d1 0.05
    tune --mu 0.05 --eta 15 --json
    tune --case 2 --mu 0.05 --eta 1        # or --case below (3: --case tri_pendulum)
    tune --payload-mass 850 --cable-length 20 --arm-mass 50 --side-arm-length 2

    tune --out out/tune                    # also tune.csv (the table) and tune.png (FRFs)
    tune --curves --mus 0.01 0.05 0.1      # gamma(eta) of every rule, eta_lim, strokes
    tune --identified out/identify/identify.json --payload-mass 850 --arm-mass 50 \
         --side-arm-length 2               # for the crane identify measured, with uncertainty

Groups (--mu --eta --gamma --d1 --d2) are the paper's, rates in units of Omega = sqrt(g/l);
physical options are SI. --d2 / --absorber-damping is the damping of the rows that keep it
(the paper's rule, which prescribes none, and the numerical optimum).

Without ``--damping-mode`` the absorber damping is in the hub bearing (relative) with
physical units and the paper's absolute damping with groups; the header says which.

The table is printed; files are written only with ``--out DIR`` (``tune.csv``, ``tune.png``).
A tuning out of the model or not an optimum is flagged by its row (``flags``: ``bound``, the
optimum at the edge of its search; ``height``, a tri-pendulum taller than its cable;
``angle``, a linear peak beyond the small-angle model) and explained in a ``WARNING:``
line below the table (JSON ``warnings``).
``--curves`` computes gamma(eta) for several mu (the paper's Fig 10 with the corrected rule,
the numerical optimum at omega = Omega and the H-infinity optimum beside Eq 27), the eta_lim
region and the absorber stroke of each, and writes ``tune_curves.csv`` and
``tune_curves.png`` into ``--out`` (default out/tune/). Existing files are only replaced with
``--force``.
"""

import argparse
import json
import math
from pathlib import Path
import sys

from crane_absorber import cases
from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.errors import (
    check_choice, check_non_negative, check_positive, check_range, cut, InputError, ModelError,
    ParameterError, shown)
from crane_absorber.tools import _args, _common
from crane_absorber.tools import _exits
from crane_absorber.tuning.compare import compare_tunings, frequency_responses
from crane_absorber.tuning.curves import CURVE_RULES, gamma_curves
from crane_absorber.tuning.geometry import DAMPING_SPAN, damping_unit, geometry_bounds
from crane_absorber.tuning.rules import corrected_gamma

import numpy as np

GROUP_OPTIONS = ('mu', 'eta', 'gamma', 'd1', 'd2')
PHYSICAL_OPTIONS = ('payload_mass', 'cable_length', 'arm_mass', 'arm_length',
                    'side_arm_length', 'absorber_mass', 'absorber_length', 'payload_damping',
                    'absorber_damping')
GROUP_DEFAULTS = {'mu': tuning.PAPER_SECTION5['mu'], 'eta': tuning.PAPER_SECTION5['eta'],
                  'd1': tuning.PAPER_SECTION5['d1'], 'd2': tuning.PAPER_D2}

CASE_NUMBER = {'below': 2, 'tri_pendulum': 3}
"""The paper's case number of each tunable kind, as the output shows it."""

GIVEN_GEOMETRY = {'below': 'absorber_length', 'tri_pendulum': 'arm_length'}
"""The physical option that gives the tuned geometry of each kind."""

__all__ = ['command', 'main']


def _kind(case):
    """
    Return the tunable kind named by ``--case`` (2, 3, 'below', 'tri_pendulum', ...).

    Raises
    ------
    InputError
        Anything else.

    """
    try:
        kind = cases.kind_of(case, 'case')
    except ParameterError:
        kind = None
    if kind not in CASE_NUMBER:
        raise InputError(f'--case {case!r}: expected 2 or below (absorber below the payload) or '
                         '3 or tri_pendulum (tri-pendulum)')
    return kind


def _crane_from_groups(kind, options, damping_mode):
    """Return (crane, geometry given?) from the paper groups and their defaults."""
    values = dict(GROUP_DEFAULTS)
    values.update({k: options[k] for k in GROUP_OPTIONS if options.get(k) is not None})
    if kind == 'below':
        if options.get('gamma') is not None:
            raise InputError('--gamma is a Case III group; Case II is tuned by --eta')
        given = options.get('eta') is not None
    else:
        if values.get('gamma') is None:
            values['gamma'] = corrected_gamma(values['mu'], values['eta'])
        given = options.get('gamma') is not None
    crane, _ = cases.from_groups(kind, damping_mode=damping_mode, **values)
    return crane, given


def _crane_from_physics(kind, options, damping_mode):
    """
    Return (crane, geometry given?) from SI values.

    A missing geometry is the tuning's neutral start, not a tuned default: L2 = l (Case II),
    h1 = h2 (1 + sqrt 3) (Case III); a missing absorber damping is 0.
    """
    values = {n: options.get(n) for n in PHYSICAL_OPTIONS}
    values['absorber_damping'] = values['absorber_damping'] or 0.0
    values['damping_mode'] = damping_mode
    name = GIVEN_GEOMETRY[kind]
    given = values[name] is not None
    if given:
        check_positive(name, values[name])
    elif kind == 'below':
        values[name] = values['cable_length']
    elif values['side_arm_length'] is not None:
        values[name] = values['side_arm_length'] * (1.0 + math.sqrt(3.0))
    crane, _, _ = tuning.from_physical(kind, values)
    return crane, given


def _build(kind, options, damping_mode):
    """Return (crane, geometry given?, what the damping-keeping rows hold: 'd2' or 'c2')."""
    physical = [n for n in PHYSICAL_OPTIONS if options.get(n) is not None]
    groups = [n for n in GROUP_OPTIONS if options.get(n) is not None]
    if physical and groups:
        raise InputError('give either paper groups (--' + ', --'.join(groups) + ') or '
                         'physical units (--' + ', --'.join(physical).replace('_', '-')
                         + '), not both')
    if physical:
        return _crane_from_physics(kind, options, damping_mode) + ('c2',)
    return _crane_from_groups(kind, options, damping_mode) + ('d2',)


def _header(crane, band, force, kind, damping=None):
    """
    Return the lines above the table: the crane, the eta limits, the band and force.

    ``damping``: the header's words for the damping in use (default: its mode).
    """
    groups = crane.groups()
    omega, mu, d1 = groups['omega'], groups['mu'], groups['d1']
    length, hub_mass = crane.payload.cable_length, crane.reduce().hub_mass
    mode = damping or 'damping ' + crane.absorber.damping_mode
    if kind == 'tri_pendulum':
        lines = [f'Case III tri-pendulum: mu = {mu:.4g}, eta = l/h2 = {groups["eta"]:.4g}, '
                 f'd1 = {d1:.4g} (l = {length:.4g} m, h2 = '
                 f'{crane.absorber.side_arm_length:.4g} m, arm mass '
                 f'{crane.absorber.arm_mass:.4g} kg, m + 3M = {hub_mass:.4g} kg, {mode})',
                 f'eta_lim: paper (Eq 27) {tuning.eta_limit(mu):.4f}, corrected '
                 f'{tuning.corrected_eta_limit(mu):.4f}']
    else:
        lines = [f'Case II absorber below the payload: mu = {mu:.4g}, d1 = {d1:.4g} '
                 f'(l = {length:.4g} m, absorber {crane.absorber.mass:.4g} kg, m_t = '
                 f'{hub_mass:.4g} kg, {mode})']
    lines.append(f'band {band[0] / omega:.3g}-{band[1] / omega:.3g} Omega '
                 f'({band[0]:.4g}-{band[1]:.4g} rad/s, Omega = {omega:.4g} rad/s), '
                 f'design force {force:.4g} N')
    return lines


SEARCHED = ('numerical', 'optimal')
"""The rows found by a search within :func:`~crane_absorber.tuning.geometry.geometry_bounds`."""

BOUND_TOLERANCE = 1e-4
"""A searched value this close to a bound (relative) is at the bound, not an optimum."""


def _at_bound(value, low, high):
    """Return 'lower' or 'upper' if ``value`` sits on that bound, else None."""
    for bound, side in ((low, 'lower'), (high, 'upper')):
        if abs(value - bound) <= BOUND_TOLERANCE * abs(bound):
            return side
    return None


def _row_warnings(name, result):
    """
    Return [(flag, text)] of what is wrong with one tuning (empty: nothing).

    'bound': a searched row at the edge of its search (:data:`SEARCHED`; the geometry within
    :func:`~crane_absorber.tuning.geometry.geometry_bounds`, the H-infinity damping within
    :data:`~crane_absorber.tuning.geometry.DAMPING_SPAN` Omega J), so no optimum inside it;
    'height': the absorber does not fit its cable (:func:`~crane_absorber.tools._common.
    absorber_fit`); 'angle': a linear peak beyond :data:`~crane_absorber.linear.
    SMALL_ANGLE_LIMIT`.
    """
    out = []
    crane = result.crane
    if name in SEARCHED:
        low, high = geometry_bounds(crane)
        side = _at_bound(result.value, low, high)
        if side is not None:
            if side == 'upper' and result.geometry == 'arm_length':
                edge = (f'h2 (1 + sqrt 3) = {high:.4g} m, where the arms give the absorber '
                        'its highest frequency')
            else:
                edge = f'{low if side == "lower" else high:.4g} m'
            out.append(('bound', f'{name}: {result.geometry} = {result.value:.4g} m is the '
                                 f'{side} bound of its search, {edge}; not an optimum'))
        if name == 'optimal':
            d = result.damping / damping_unit(crane)
            side = _at_bound(d, *DAMPING_SPAN)
            if side is not None:
                out.append(('bound', f'{name}: damping c2 = {result.damping:.4g} N m s/rad is '
                                     f'the {side} bound of its search ({d:.3g} Omega J)'))
    out += [('height', f'{name}: {text}') for text in _common.absorber_fit(crane)]
    p = result.performance
    for what, peak in (('payload', p.payload_peak), ('absorber', p.absorber_peak)):
        if linear.beyond_small_angle(peak):
            out.append(('angle', f'{name}: linear {what} peak {math.degrees(peak):.3g} deg, '
                                 f'{linear.BEYOND_SMALL_ANGLE} '
                                 f'({math.degrees(linear.SMALL_ANGLE_LIMIT):g} deg)'))
    return out


def _warnings(rows):
    """Return {row name: [(flag, text)]} of the rows with something to flag."""
    found = {}
    for name, result in rows:
        if not isinstance(result, str):
            flagged = _row_warnings(name, result)
            if flagged:
                found[name] = flagged
    return found


def _flags(flagged):
    """Return the row's flags as one cell: 'bound,height' ('' for none)."""
    return ','.join(dict.fromkeys(flag for flag, _ in flagged))


def _group_name(kind):
    """Return the group the table shows for the geometry: gamma (Case III) or eta."""
    return 'gamma' if kind == 'tri_pendulum' else 'eta'


def _table(rows, kind, flagged=None):
    """Return the lines of the table of tunings (``flagged``: :func:`_warnings`)."""
    flagged = flagged or {}
    group = _group_name(kind)
    geometry = 'h1 [m]' if kind == 'tri_pendulum' else 'L2 [m]'
    head = (f"{'rule':<10} {group:>7} {geometry:>8} {'eps':>8} {'d2':>7} {'c2 [N m s]':>11} "
            f"{'payload':>8} {'absorber':>9} {'bearing':>8} {'stroke':>7} {'reduct.':>7}")
    lines = [head, f"{'':<10} {'':>7} {'':>8} {'':>8} {'':>7} {'':>11} {'[deg]':>8} "
                   f"{'[deg]':>9} {'[deg]':>8} {'ratio':>7} {'x':>7}"]
    for name, result in rows:
        if isinstance(result, str):
            lines.append(f'{name:<10} no solution: {result}')
            continue
        g, p = result.groups, result.performance
        lines.append(
            f'{name:<10} {g[group]:7.4f} {result.value:8.4f} {result.effective_mass_ratio:8.5f} '
            f"{g['d2']:7.4f} {result.damping:11.4g} {math.degrees(p.payload_peak):8.3f} "
            f'{math.degrees(p.absorber_peak):9.3f} {math.degrees(p.relative_peak):8.3f} '
            f'{p.stroke_ratio:7.2f} {p.reduction:7.3f}'
            + (f'  {_flags(flagged[name])}' if name in flagged else ''))
    return lines


def _table_columns(rows, kind, flagged=None):
    """Return the columns of tune.csv: one row per tuning, the error where it has none."""
    flagged = flagged or {}
    group = _group_name(kind)
    cols = {k: [] for k in ('rule', group, 'geometry_m', 'eps', 'd2', 'c2_N_m_s',
                            'payload_peak_rad', 'absorber_peak_rad', 'bearing_peak_rad',
                            'stroke_ratio', 'reduction', 'baseline_peak_rad', 'error',
                            'flags')}
    for name, result in rows:
        cols['rule'].append(name)
        cols['flags'].append(_flags(flagged.get(name, ())))
        if isinstance(result, str):
            for k in cols:
                if k not in ('rule', 'flags'):
                    cols[k].append(result if k == 'error' else math.nan)
            continue
        g, p = result.groups, result.performance
        for k, v in ((group, g[group]), ('geometry_m', result.value),
                     ('eps', result.effective_mass_ratio), ('d2', g['d2']),
                     ('c2_N_m_s', result.damping), ('payload_peak_rad', p.payload_peak),
                     ('absorber_peak_rad', p.absorber_peak),
                     ('bearing_peak_rad', p.relative_peak), ('stroke_ratio', p.stroke_ratio),
                     ('reduction', p.reduction), ('baseline_peak_rad', p.baseline_peak),
                     ('error', '')):
            cols[k].append(v)
    return cols


def _curves_inputs(mus, eta_range, points, d1, d2, f1, band):
    """Return the checked (mus, (low, high), (n_low, n_high), d1, d2, f1) of ``--curves``."""
    if mus is None:
        mus = (0.01, 0.05, 0.1)
    for value in mus:
        check_range('mu', value, 0.0, 1.0 / 3.0, True, True)
    low, high = (float(v) for v in eta_range)
    if not 0.0 < low < high:
        raise InputError(f'--eta-range {low:g} {high:g}: expected 0 < LO < HI')
    if points < 2:
        raise InputError(f'--points {points}: at least 2')
    n_low, n_high = (float(v) for v in band)
    if not 0.0 <= n_low < n_high:
        raise ParameterError('band', band, 'LOW HIGH with 0 <= LOW < HIGH')
    d1 = tuning.PAPER_SECTION5['d1'] if d1 is None else check_non_negative('d1', d1)
    d2 = tuning.PAPER_D2 if d2 is None else check_non_negative('d2', d2)
    f1 = tuning.DESIGN_FORCE_FRACTION if f1 is None else check_positive('f1', f1)
    return mus, (low, high), (n_low, n_high), d1, d2, f1


CURVE_POINT_COST_S = {True: 0.5, False: 0.01}
"""
Seconds one (mu, eta) point of ``--curves`` costs with and without the H-infinity optimum
(an order of magnitude for the estimate).
"""

CURVE_POINT_BYTES = 8 * 64
"""Bytes the curves hold per (mu, eta) point (float64 fields of every rule; an estimate)."""


def check_curves_size(mus, points, optimal, force_size=False):
    """Refuse ``--curves`` whose estimated memory or time is over the limits."""
    count = len(mus) * _common.count(points)
    cure = 'fewer --points or --mus' + (', or --no-optimal' if optimal else '')
    _common.check_size(f'--curves over {len(mus)} mus x {points} points', count
                       * CURVE_POINT_BYTES, count * CURVE_POINT_COST_S[bool(optimal)],
                       force_size, cure)


def _curves_command(mus, eta_range, points, optimal, d1, d2, f1, band, damping_mode,
                    out_dir, overwrite, progress, json_output, out, err, where_to_run=None,
                    force_size=False):
    """Compute, write and print the gamma(eta) curves; return the exit status."""
    try:
        mus, (low, high), (n_low, n_high), d1, d2, f1 = _curves_inputs(
            mus, eta_range, points, d1, d2, f1, band)
        check_curves_size(mus, points, optimal, force_size)
        damping_mode = damping_mode or _common.DAMPING_DEFAULTS['groups']
        check_choice('damping_mode', damping_mode, model.DAMPING_MODES)
        workers, scheduler, chunk = where_to_run or (None, None, None)
        _common.check_execution(workers, scheduler)
        if chunk is not None:
            check_positive('chunk', chunk)
        paths = _common.output_paths(out_dir, 'tune', ['tune_curves.csv', 'tune_curves.png'],
                                     overwrite)
        rules = CURVE_RULES if optimal else CURVE_RULES[:3]
        with _common.executor(workers, scheduler, err=err) as runner, \
                _common.progress_bar('tune', progress, err) as bar:
            curves = gamma_curves(mus, np.linspace(low, high, points), d1=d1, d2=d2, f1=f1,
                                  band=(n_low, n_high), rules=rules,
                                  damping_mode=damping_mode, progress=bar,
                                  executor=runner, chunk=chunk)
        _common.make_directory(paths['tune_curves.csv'].parent)
        _common.write_csv(paths['tune_curves.csv'], curves.columns())
        from crane_absorber.plotting import studies as study_plots

        study_plots.tune_curves_figure(curves, paths['tune_curves.png'],
                                       f'Case III: d1 = {d1:g}, d2 = {d2:g} (paper rule, '
                                       f'numerical), f1 = {f1:g}, band {n_low:g}-{n_high:g} '
                                       f'Omega, damping {damping_mode}')
        _common.record_outputs(paths)
    except _common.STUDY_ERRORS as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    except KeyboardInterrupt:
        print('interrupted: the chunks not yet done were cancelled', file=err)
        return _common.INTERRUPTED
    if json_output:
        doc = {'mu': curves.mu, 'eta': curves.eta, 'eta_limit': curves.eta_limit,
               'gamma': curves.gamma, 'gamma_upper': curves.gamma_upper, 'd2': curves.d2,
               'payload_peak': curves.payload_peak, 'absorber_peak': curves.absorber_peak,
               'bearing_peak': curves.relative_peak, 'reduction': curves.reduction,
               'absorber_peak_beyond_small_angle_model': curves.beyond_small_angle(),
               'files': {k: str(v) for k, v in paths.items()}}
        _common.print_json(doc, out)
        return 0
    lines = [f'gamma(eta) for mu = {", ".join(f"{m:g}" for m in curves.mu)}; eta '
             f'{low:g}..{high:g} ({points} points); rules: {", ".join(rules)}']
    for i, mu in enumerate(curves.mu):
        lines.append(f'mu = {mu:g}: eta_lim paper {curves.eta_limit["paper"][i]:.4f}, '
                     f'corrected {curves.eta_limit["corrected"][i]:.4f}')
        j = int(np.argmin(np.abs(curves.eta - 10.0)))
        cells = ', '.join(f'{r} {curves.gamma[r][i, j]:.4f}' for r in rules)
        lines.append(f'  at eta = {curves.eta[j]:.4g}: gamma {cells}')
    lines += curves.small_angle_notes()
    lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


def _damping_mode(damping_mode, options):
    """
    Return (mode, defaulted): --damping-mode, or the default of the way the crane is given.

    Physical units: relative (the hub bearing's damper); paper groups: absolute (the
    paper's); see :data:`crane_absorber.tools._common.DAMPING_DEFAULTS`.
    """
    if damping_mode is not None:
        return damping_mode, False
    physical = any(options.get(n) is not None for n in PHYSICAL_OPTIONS)
    return _common.DAMPING_DEFAULTS['physical' if physical else 'groups'], True


def _tune_inputs(case, damping_mode, f1, band, frequency):
    """Return the checked (kind, design force fraction, (n_low, n_high), frequency)."""
    kind = _kind(case)
    check_choice('damping_mode', damping_mode, model.DAMPING_MODES)
    fraction = tuning.DESIGN_FORCE_FRACTION if f1 is None else check_positive('f1', f1)
    n_low, n_high = (float(v) for v in band)
    if not (0.0 <= n_low < n_high and math.isfinite(n_high)):
        raise ParameterError('band', band, 'LOW HIGH with 0 <= LOW < HIGH (units of Omega)')
    return kind, fraction, (n_low, n_high), check_positive('frequency', frequency)


def _tune_command(case, options, damping_mode, f1, band, frequency, out_dir, overwrite,
                  json_output, out, err, identified=None):
    """
    Tune, write the files with ``out_dir``, print the table or JSON; return the status.

    ``identified``: ``(Measured, the user's c1 or None)`` of ``--identified``: the H-infinity
    row's uncertainty is propagated from the identification's intervals.
    """
    try:
        damping_mode, defaulted = _damping_mode(damping_mode, options)
        kind, fraction, (n_low, n_high), frequency = _tune_inputs(case, damping_mode, f1,
                                                                  band, frequency)
        crane, given, hold = _build(kind, options, damping_mode)
        damping = _common.damping_text(damping_mode, defaulted, hold == 'c2')
        paths = None
        if out_dir is not None:
            paths = _common.output_paths(out_dir, 'tune', ['tune.csv', 'tune.png'], overwrite)
        omega = crane.groups()['omega']
        band_rad = (n_low * omega, n_high * omega)
        design = fraction * crane.reduce().hub_mass * crane.gravity
        header = _header(crane, band_rad, design, kind, damping)
        rows = compare_tunings(crane, given, band_rad, frequency * omega, design, hold)
        flagged = _warnings(rows)
        spread = _identified_spread(rows, identified, (n_low, n_high))
        if paths is not None:
            _common.make_directory(out_dir)
            _common.write_csv(paths['tune.csv'], _table_columns(rows, kind, flagged))
            from crane_absorber.plotting import studies as study_plots

            n, responses = frequency_responses(rows, crane, band_rad, design)
            study_plots.tunings_figure(n, responses, paths['tune.png'], header[0])
    except (ModelError, InputError) as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    warnings = [text for found in flagged.values() for _, text in found]
    if json_output:
        groups = crane.groups()
        doc = {'case': CASE_NUMBER[kind], 'damping_mode': damping_mode,
               'damping_default': defaulted, 'warnings': warnings,
               'groups': groups, 'band': list(band_rad),
               'frequency': frequency * omega, 'force': design,
               'eta_limit': {'paper': tuning.eta_limit(groups['mu']),
                             'corrected': tuning.corrected_eta_limit(groups['mu'])}
               if kind == 'tri_pendulum' else None,
               'tunings': [dict(r.to_dict(), name=n,
                                flags=[f for f, _ in flagged.get(n, ())])
                           if isinstance(r, tuning.Tuning)
                           else {'name': n, 'error': r} for n, r in rows]}
        if paths is not None:
            doc['files'] = {k: str(v) for k, v in paths.items()}
        if identified is not None:
            doc['identified'] = dict(identified[0].to_dict(), uncertainty=spread)
        _common.print_json(doc, out)
        return 0
    lines = list(header)
    if identified is not None:
        lines += _identified_lines(identified[0], spread)
    base = next((r.performance.baseline_peak for _, r in rows
                 if isinstance(r, tuning.Tuning)), math.nan)
    lines.append(f'payload alone: peak {math.degrees(base):.3f} deg; numerical optimum at '
                 f'omega = {frequency:g} Omega')
    lines.append('')
    lines += _table(rows, kind, flagged)
    lines += _common.warning_lines(warnings)
    if paths is not None:
        lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


def _identified_spread(rows, identified, band_n):
    """Return the propagated uncertainty of the H-infinity row (None without one)."""
    if identified is None:
        return None
    optimal = dict(rows).get('optimal')
    if not isinstance(optimal, tuning.Tuning):
        return None
    from crane_absorber.tuning.identified import propagate
    return propagate(optimal, identified[0], band_n, identified[1])


def _identified_lines(measured, spread):
    """Return the lines of what the identification gave and the design's uncertainty."""
    m = measured
    zeta = (f'damping ratio {m.zeta:.4g} +- {m.zeta_sigma:.2g} (c1 = '
            f'{m.payload_damping():.4g} N m s/rad)' if m.zeta is not None else
            'payload damping not identified')
    lines = [f'identified ({m.source}): cable length {m.length:.4g} +- {m.length_sigma:.2g} m, '
             f'{zeta}, payload mass {m.payload_mass:.4g}'
             + (f' +- {m.mass_sigma:.2g}' if m.mass_sigma else '') + ' kg (1 sigma)']
    lines += [f'  {note}' for note in m.notes]
    if spread is None:
        return lines + ['  no H-infinity optimum: no uncertainty propagated', '']
    low, high = (spread['reduction_of_the_design'][k] for k in ('low', 'high'))
    lines += [f'optimal: {spread["geometry"]} {spread["value"]:.4g} +- '
              f'{spread["value_sigma"]:.2g} m, damping c2 {spread["damping"]:.4g} +- '
              f'{spread["damping_sigma"]:.2g} N m s/rad, predicted reduction '
              f'{spread["reduction"]:.3g} x +- {spread["reduction_sigma"]:.2g} (1 sigma, '
              'linearised)',
              f'  the design on the crane as it may be (95 %, Monte Carlo over the '
              f'intervals): reduction {low:.3g} .. {high:.3g} x', '']
    return lines


def _identified_options(path, case, options):
    """Return ``(options, (Measured, user c1))`` with the crane from ``--identified`` FILE."""
    from crane_absorber.tuning.identified import measured
    given = [k for k in GROUP_OPTIONS + ('cable_length',) if options.get(k) is not None]
    if given:
        raise InputError('--identified gives the cable length (and the damping): not with --'
                         + ', --'.join(g.replace('_', '-') for g in given))
    try:
        doc = json.loads(Path(path).read_text(encoding='utf-8'))
    except OSError as exc:
        raise InputError(f'--identified {shown(str(path))}: {cut(exc, 200)}') from None
    except ValueError as exc:
        raise InputError(f'--identified {shown(str(path))}: not JSON ({cut(exc, 200)}); the '
                         'identify.json that identify writes would do') from None
    kind = _kind(case)
    m = measured(doc, kind, options.get('payload_mass'), options.get('absorber_mass'),
                 where=f'--identified {cut(str(path), 80)}')
    user = options.get('payload_damping')
    options = dict(options, cable_length=m.length, payload_mass=m.payload_mass,
                   payload_damping=user if user is not None else m.payload_damping())
    return options, (m, user)


def _is_case3(case):
    """Return True if ``case`` names Case III (the tri-pendulum), False for anything else."""
    try:
        return cases.kind_of(case, 'case') == 'tri_pendulum'
    except ParameterError:
        return False


def command(case=3, mu=None, eta=None, gamma=None, d1=None, d2=None, f1=None,
            payload_mass=None, cable_length=None, arm_mass=None, arm_length=None,
            side_arm_length=None, absorber_mass=None, absorber_length=None,
            payload_damping=None, absorber_damping=None, damping_mode=None,
            band=tuning.DEFAULT_BAND, frequency=1.0, json_output=False, out_dir=None,
            force=False, progress=False, curves=False, mus=None, eta_range=(4.0, 30.0),
            points=27, optimal=True, out=None, err=None, workers=None, scheduler=None,
            chunk=None, force_size=False, identified=None):
    """
    Check the inputs, tune, print the table (or JSON), write files with ``out_dir``.

    ``case`` is 3 or 'tri_pendulum' (default) or 2 or 'below' (the paper's other case
    aliases of :func:`crane_absorber.cases.kind_of` work too). With ``curves`` compute
    :func:`~crane_absorber.tuning.curves.gamma_curves` instead (Case III groups: mus,
    eta_range, points, d1, d2, f1, band) and write tune_curves.csv/png (default out/tune/).
    ``workers``, ``scheduler`` and ``chunk`` say where the curves' chunks run (with
    ``curves`` only). ``identified``: the JSON file of ``identify``: the crane's cable length
    and payload damping (and the payload mass, see :mod:`crane_absorber.tuning.identified`)
    come from it, and the uncertainty of the H-infinity design is propagated from its
    intervals. Returns 0 on success, 1 on bad input.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    options = {k: v for k, v in locals().items() if k in GROUP_OPTIONS + PHYSICAL_OPTIONS}
    if curves and identified is not None:
        print('ERROR: --identified designs one absorber; --curves maps the paper groups',
              file=err)
        return 1
    if curves:
        given = [k for k in PHYSICAL_OPTIONS + ('mu', 'eta', 'gamma') if options.get(k)
                 is not None]
        if given or not _is_case3(case):
            print('ERROR: --curves maps Case III groups: use --mus, --eta-range, --d1, --d2, '
                  '--f1 (not ' + ', '.join('--' + k.replace('_', '-') for k in given)
                  + ('' if _is_case3(case) else f' --case {case}') + ')', file=err)
            return 1
        return _curves_command(mus, eta_range, points, optimal, d1, d2, f1, band,
                               damping_mode, out_dir, force, progress, json_output, out, err,
                               (workers, scheduler, chunk), force_size)
    if workers is not None or scheduler or chunk is not None:
        print('ERROR: --workers, --scheduler and --chunk apply to --curves (one tuning runs '
              'here)', file=err)
        return 1
    measured = None
    if identified is not None:
        try:
            options, measured = _identified_options(identified, case, options)
        except InputError as exc:
            print(_exits.one_line(f'ERROR: {exc}'), file=err)
            return 1
    return _tune_command(case, options, damping_mode, f1, band, frequency, out_dir, force,
                         json_output, out, err, measured)


def _case_option(text):
    """Return the argparse type of ``--case``: the kind it names, if it can be tuned."""
    try:
        return _kind(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


_float = _common.finite_float


@_exits.guarded
def main(argv=None):
    """Entry point: ``tune [--case 2|3|below|tri_pendulum] [groups | physical] [--json]``."""
    parser = _args.parser('tune', __doc__, epilog='')
    parser.add_argument('--case', type=_case_option, default='tri_pendulum',
                        metavar='{2,3,below,tri_pendulum}',
                        help='3 or tri_pendulum: tri-pendulum on the cage (default); 2 or '
                             'below: absorber below')
    groups = parser.add_argument_group('paper groups (default mu 0.05, eta 10, d1 0.05, '
                                       'd2 0.04; rates in units of Omega)')
    groups.add_argument('--mu', type=_float, help='M/(m+3M) (Case III) or M2/(M1+M2)')
    groups.add_argument('--eta', type=_float, help='l1/h2 (Case III) or L1/L2 (Case II)')
    groups.add_argument('--gamma', type=_float, help='h1/h2 of the given tri-pendulum')
    groups.add_argument('--d1', type=_float, help='c1/((m+3M) l^2), units of Omega')
    groups.add_argument('--d2', type=_float, help='c2/J, units of Omega')
    physical = parser.add_argument_group('physical units (SI)')
    physical.add_argument('--payload-mass', type=_float, help='payload (with cage), kg')
    physical.add_argument('--cable-length', type=_float, help='m')
    physical.add_argument('--arm-mass', type=_float, help='tri-pendulum mass per arm, kg')
    physical.add_argument('--arm-length', type=_float, help='h1 of the given absorber, m')
    physical.add_argument('--side-arm-length', type=_float, help='h2 (kept), m')
    physical.add_argument('--absorber-mass', type=_float, help='Case II absorber, kg')
    physical.add_argument('--absorber-length', type=_float, help='Case II L2 given, m')
    physical.add_argument('--payload-damping', type=_float, help='c1, N m s/rad')
    physical.add_argument('--absorber-damping', type=_float, help='c2, N m s/rad')
    parser.add_argument('--identified', metavar='FILE.json',
                        help='design for an identified crane: the cable length and payload '
                             'damping from the JSON of identify (with --payload-mass and the '
                             "absorber's options), the uncertainty from its intervals")
    parser.add_argument('--damping-mode', choices=model.DAMPING_MODES,
                        help=_common.DAMPING_HELP)
    parser.add_argument('--f1', type=_float,
                        help='design side force as a fraction of the suspended weight '
                             f'(default {tuning.DESIGN_FORCE_FRACTION})')
    parser.add_argument('--band', type=_float, nargs=2, metavar=('LO', 'HI'),
                        default=tuning.DEFAULT_BAND, help='band in units of Omega '
                        '(default %(default)s)')
    parser.add_argument('--frequency', type=_float, default=1.0,
                        help='forcing frequency of the numerical optimum, units of Omega')
    parser.add_argument('--json', dest='json_output', action='store_true',
                        help='print JSON instead of the table')
    c = parser.add_argument_group('gamma(eta) curves (Case III groups)')
    c.add_argument('--curves', action='store_true',
                   help='gamma(eta) of every rule for several mu, eta_lim, strokes')
    c.add_argument('--mus', type=_float, nargs='+', help='mass ratios (default 0.01 0.05 0.1)')
    c.add_argument('--eta-range', type=_float, nargs=2, metavar=('LO', 'HI'),
                   default=(4.0, 30.0), help='eta range (default 4 30)')
    c.add_argument('--points', type=_common.point_count, default=27,
                   help='etas (default %(default)s)')
    c.add_argument('--no-optimal', dest='optimal', action='store_false',
                   help='skip the H-infinity optimum (about 0.5 s per point)')
    parser.add_argument('--out', dest='out_dir', metavar='DIR',
                        help='write tune.csv and tune.png here (curves: default out/tune/)')
    parser.add_argument('--force', action='store_true', help='replace existing outputs')
    parser.add_argument('--progress', action='store_true',
                        help='draw the progress bar even when stderr is not a terminal')
    _common.add_force_size_option(c)
    _common.add_execution_options(parser, None, '--curves: (mu, eta) points')
    return command(**vars(parser.parse_args(argv)))


if __name__ == '__main__':
    sys.exit(main())
