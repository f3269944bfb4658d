"""
Compare absorber tunings: the paper's Den Hartog rule, the corrected rule, the numerical
optimum at one frequency and the H-infinity optimum over a band.

For each tuning the table gives the geometry (gamma and h1 for the tri-pendulum, eta and L2 for
the absorber below the payload), the absorber damping (d2 = c2 / (J Omega) and c2), the peak
payload swing over the band at the design force, the absorber's own peak swing and stroke
ratio, and the reduction against the payload alone.

Usage::

    tune                                   # the paper's Case III: mu 0.05, eta 10, d1 0.05
    tune --mu 0.05 --eta 15 --json
    tune --case 2 --mu 0.05 --eta 1
    tune --payload-mass 850 --cable-length 20 --arm-mass 50 --side-arm-length 2

    tune --out out/tune                    # also tune.csv (the table) and tune.png (FRFs)
    tune --curves --mus 0.01 0.05 0.1      # gamma(eta) of every rule, eta_lim, strokes

Groups (--mu --eta --gamma --d1 --d2) are the paper's, rates in units of Omega = sqrt(g/l);
physical options are SI. --d2 / --absorber-damping is the damping of the rows that keep it
(the paper's rule, which prescribes none, and the numerical optimum).

The table is printed; files are written only with ``--out DIR`` (``tune.csv``, ``tune.png``).
``--curves`` computes gamma(eta) for several mu (the paper's Fig 10 with the corrected rule,
the numerical optimum at omega = Omega and the H-infinity optimum beside Eq 27), the eta_lim
region and the absorber stroke of each, and writes ``tune_curves.csv`` and
``tune_curves.png`` into ``--out`` (default out/tune/). Existing files are only replaced with
``--force``.
"""

import argparse
from dataclasses import dataclass
import json
import math
import sys

import numpy as np

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import progress as progress_mod
from crane_absorber import tuning
from crane_absorber.tools import _common

GROUP_OPTIONS = ('mu', 'eta', 'gamma', 'd1', 'd2')
PHYSICAL_OPTIONS = ('payload_mass', 'cable_length', 'arm_mass', 'arm_length',
                    'side_arm_length', 'absorber_mass', 'absorber_length', 'payload_damping',
                    'absorber_damping')
GROUP_DEFAULTS = {'mu': tuning.PAPER_SECTION5['mu'], 'eta': tuning.PAPER_SECTION5['eta'],
                  'd1': tuning.PAPER_SECTION5['d1'], 'd2': tuning.PAPER_D2}


def _crane_from_groups(case, options, damping_mode):
    values = dict(GROUP_DEFAULTS)
    values.update({k: options[k] for k in GROUP_OPTIONS if options.get(k) is not None})
    if case == 2:
        if options.get('gamma') is not None:
            raise _common.InputError('--gamma is a Case III group; Case II is tuned by --eta')
        crane, _ = model.case2_from_groups(values['mu'], values['eta'], d1=values['d1'],
                                           d2=values['d2'], damping_mode=damping_mode)
        return crane, options.get('eta') is not None
    gamma = values.get('gamma')
    if gamma is None:
        roots = tuning.gamma_roots('corrected', values['mu'], values['eta'])
        gamma = roots[0] if roots else 1.0 + math.sqrt(3.0)
    crane, _ = model.case3_from_groups(values['mu'], gamma, values['eta'], d1=values['d1'],
                                       d2=values['d2'], damping_mode=damping_mode)
    return crane, options.get('gamma') is not None


def _require(options, names):
    missing = [n for n in names if options.get(n) is None]
    if missing:
        raise _common.InputError('missing ' + ', '.join('--' + n.replace('_', '-') for n in missing))


def _crane_from_physics(case, options, damping_mode):
    _require(options, ('payload_mass', 'cable_length'))
    payload = model.Payload(*(options[n] for n in ('payload_mass', 'cable_length')),
                            options.get('payload_damping') or 0.0)
    damping = options.get('absorber_damping') or 0.0
    if case == 2:
        _require(options, ('payload_mass', 'cable_length', 'absorber_mass'))
        given = options.get('absorber_length') is not None
        length = options['absorber_length'] if given else options['cable_length']
        absorber = model.HangingAbsorber(options['absorber_mass'], length, damping,
                                         damping_mode)
        return model.Crane(payload, absorber), given
    _require(options, ('payload_mass', 'cable_length', 'arm_mass', 'side_arm_length'))
    given = options.get('arm_length') is not None
    h2 = options['side_arm_length']
    h1 = options['arm_length'] if given else h2 * (1.0 + math.sqrt(3.0))
    absorber = model.TriPendulum(options['arm_mass'], h1, h2, damping, damping_mode)
    return model.Crane(payload, absorber), given


def _build(case, options, damping_mode):
    """(crane, geometry given?, what the damping-keeping rows hold: 'd2' or 'c2')."""
    physical = [n for n in PHYSICAL_OPTIONS if options.get(n) is not None]
    groups = [n for n in GROUP_OPTIONS if options.get(n) is not None]
    if physical and groups:
        raise _common.InputError('give either paper groups (--' + ', --'.join(groups) + ') or '
                          'physical units (--' + ', --'.join(physical).replace('_', '-')
                          + '), not both')
    if physical:
        return _crane_from_physics(case, options, damping_mode) + ('c2',)
    return _crane_from_groups(case, options, damping_mode) + ('d2',)


def _tunings(crane, given, band, frequency, force, hold):
    """(name, Tuning or error message) in table order."""
    rows = []
    if given:
        rows.append(('given', lambda: tuning.evaluate(crane, band=band, force=force)))
    rows += [('paper', lambda: tuning.den_hartog_tuning(crane, 'paper', band=band,
                                                        force=force, hold=hold)),
             ('corrected', lambda: tuning.den_hartog_tuning(crane, 'corrected', band=band,
                                                            force=force)),
             ('numerical', lambda: tuning.numerical_optimum(crane, frequency, band=band,
                                                            force=force, hold=hold)),
             ('optimal', lambda: tuning.hinf_optimum(crane, band, force=force))]
    out = []
    for name, make in rows:
        try:
            out.append((name, make()))
        except tuning.TuningError as exc:
            out.append((name, str(exc)))
    # Critical damping (Figs 12, 13a) at the corrected geometry, when there is one.
    corrected = dict(out).get('corrected')
    if isinstance(corrected, tuning.Tuning):
        try:
            out.append(('critical', tuning.critical_damping(corrected.crane, band,
                                                            force=force)))
        except tuning.TuningError as exc:
            out.append(('critical', str(exc)))
    return out


def _finite_or_none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def _header(crane, band, force, case):
    groups = crane.groups()
    omega = groups['omega']
    lines = []
    if case == 3:
        lines.append(f"Case III tri-pendulum: mu = {groups['mu']:.4g}, eta = l/h2 = "
                     f"{groups['eta']:.4g}, d1 = {groups['d1']:.4g} "
                     f"(l = {crane.payload.cable_length:.4g} m, h2 = "
                     f"{crane.absorber.side_arm_length:.4g} m, arm mass "
                     f"{crane.absorber.arm_mass:.4g} kg, m + 3M = "
                     f"{crane.reduce().hub_mass:.4g} kg, damping {crane.absorber.damping_mode})")
        lines.append(f"eta_lim: paper (Eq 27) {tuning.eta_limit(groups['mu']):.4f}, corrected "
                     f"{tuning.corrected_eta_limit(groups['mu']):.4f}")
    else:
        lines.append(f"Case II absorber below the payload: mu = {groups['mu']:.4g}, "
                     f"d1 = {groups['d1']:.4g} (l = {crane.payload.cable_length:.4g} m, "
                     f"absorber {crane.absorber.mass:.4g} kg, m_t = "
                     f"{crane.reduce().hub_mass:.4g} kg, damping {crane.absorber.damping_mode})")
    lines.append(f'band {band[0] / omega:.3g}-{band[1] / omega:.3g} Omega '
                 f'({band[0]:.4g}-{band[1]:.4g} rad/s, Omega = {omega:.4g} rad/s), '
                 f'design force {force:.4g} N')
    return lines


def _table(rows, case):
    group = 'gamma' if case == 3 else 'eta'
    geometry = 'h1 [m]' if case == 3 else 'L2 [m]'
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
            f'{p.stroke_ratio:7.2f} {p.reduction:7.3f}')
    return lines


@dataclass(frozen=True)
class GammaCurves:
    """
    gamma(eta) of the tuning rules and optima for several mu (Case III), with strokes.

    Arrays of shape (len(mu), len(eta)); NaN where a rule has no real root (eta below its
    eta_lim) or an optimum was not computed.

    Attributes
    ----------
    mu, eta : ndarray
    gamma : dict
        Rule -> gamma: 'paper' (Eq 27, smaller root), 'corrected' (b = 1 - eps, smaller
        root), 'numerical' (least payload amplitude at omega = Omega, d2 held), 'optimal'
        (H-infinity over the band, d2 free).
    gamma_upper : dict
        'paper' and 'corrected': the larger root.
    d2 : dict
        Rule -> absorber damping group c2 / (J Omega) of that tuning.
    payload_peak, absorber_peak, relative_peak, reduction : dict
        Rule -> linear response over the band at the design force (rad; reduction =
        payload alone / payload).
    eta_limit : dict
        'paper' and 'corrected' -> eta_lim per mu.
    d1, d2_held, f1 : float
        Payload damping, the d2 of the rules that keep it, design force (fraction of the
        suspended weight).
    band : (float, float)
        Units of Omega.

    """

    mu: np.ndarray
    eta: np.ndarray
    gamma: dict
    gamma_upper: dict
    d2: dict
    payload_peak: dict
    absorber_peak: dict
    relative_peak: dict
    reduction: dict
    eta_limit: dict
    d1: float
    d2_held: float
    f1: float
    band: tuple

    def columns(self):
        """CSV columns, one row per (mu, eta)."""
        mm, ee = np.meshgrid(self.mu, self.eta, indexing='ij')
        cols = {'mu': mm.ravel(), 'eta': ee.ravel(),
                'eta_lim_paper': np.repeat(self.eta_limit['paper'], self.eta.size),
                'eta_lim_corrected': np.repeat(self.eta_limit['corrected'], self.eta.size)}
        for rule in self.gamma:
            cols[f'gamma_{rule}'] = self.gamma[rule].ravel()
            if rule in self.gamma_upper:
                cols[f'gamma_{rule}_upper'] = self.gamma_upper[rule].ravel()
            cols[f'd2_{rule}'] = self.d2[rule].ravel()
            cols[f'payload_peak_{rule}_rad'] = self.payload_peak[rule].ravel()
            cols[f'absorber_peak_{rule}_rad'] = self.absorber_peak[rule].ravel()
            cols[f'bearing_peak_{rule}_rad'] = self.relative_peak[rule].ravel()
            cols[f'reduction_{rule}'] = self.reduction[rule].ravel()
        return cols


CURVE_RULES = ('paper', 'corrected', 'numerical', 'optimal')


def gamma_curves(mus=(0.01, 0.05, 0.1), etas=None, *, d1=tuning.PAPER_SECTION5['d1'],
                 d2=tuning.PAPER_D2, f1=tuning.PAPER_SECTION5['f1'], band=tuning.DEFAULT_BAND,
                 rules=CURVE_RULES, damping_mode='absolute', progress=None):
    """
    gamma(eta) of each rule for several mu, with the stroke of each tuning (Case III).

    Parameters
    ----------
    mus : sequence of float
        Mass ratios M / (m + 3M).
    etas : array_like, optional
        l1 / h2; default 30 values from 4 to 30.
    d1, d2, f1 : float
        Payload damping, the absorber damping of the paper's rule and the numerical optimum
        (units of Omega), design force (fraction of the suspended weight).
    band : (float, float)
        Band of the peaks, units of Omega.
    rules : sequence of str
        Of :data:`CURVE_RULES`; 'optimal' (a global H-infinity search) costs about 0.1-0.3 s per
        point.
    damping_mode : {'absolute', 'relative'}
    progress : callable, optional
        ``progress(done, total)`` in points.

    Returns
    -------
    GammaCurves

    """
    mus = np.atleast_1d(np.asarray(mus, dtype=float))
    etas = np.linspace(4.0, 30.0, 30) if etas is None else np.atleast_1d(
        np.asarray(etas, dtype=float))
    for rule in rules:
        model.check_choice('rule', rule, CURVE_RULES)
    shape = (mus.size, etas.size)

    def blank():
        return {rule: np.full(shape, np.nan) for rule in rules}

    gamma, d2s, pay, absb, rel, red = blank(), blank(), blank(), blank(), blank(), blank()
    upper = {rule: np.full(shape, np.nan) for rule in ('paper', 'corrected') if rule in rules}
    limits = {'paper': np.array([tuning.eta_limit(m) for m in mus]),
              'corrected': np.array([tuning.corrected_eta_limit(m) for m in mus])}
    total, done = mus.size * etas.size, 0
    for i, mu in enumerate(mus):
        for j, eta in enumerate(etas):
            results = {}
            for rule in ('paper', 'corrected'):
                if rule not in rules:
                    continue
                roots = tuning.gamma_roots(rule, mu, eta)
                if roots:
                    upper[rule][i, j] = roots[-1]
                    maker = (tuning.paper_den_hartog if rule == 'paper'
                             else tuning.corrected_den_hartog)
                    extra = {'d2': d2} if rule == 'paper' else {}
                    results[rule] = maker(mu, eta, d1=d1, f1=f1, n_band=band,
                                          damping_mode=damping_mode, **extra)
            if 'numerical' in rules or 'optimal' in rules:
                roots = tuning.gamma_roots('corrected', mu, eta)
                start = roots[0] if roots else 1.0 + math.sqrt(3.0)
                crane, force = model.case3_from_groups(mu, start, eta, f1=f1, d1=d1, d2=d2,
                                                       damping_mode=damping_mode)
                omega = crane.groups()['omega']
                band_rad = (band[0] * omega, band[1] * omega)
                if 'numerical' in rules:
                    results['numerical'] = tuning.numerical_optimum(
                        crane, omega, band=band_rad, force=force.amplitude, hold='d2')
                if 'optimal' in rules:
                    results['optimal'] = tuning.hinf_optimum(crane, band_rad,
                                                             force=force.amplitude)
            for rule, result in results.items():
                g, p = result.groups, result.performance
                gamma[rule][i, j] = g['gamma']
                d2s[rule][i, j] = g['d2']
                pay[rule][i, j] = p.payload_peak
                absb[rule][i, j] = p.absorber_peak
                rel[rule][i, j] = p.relative_peak
                red[rule][i, j] = p.reduction
            done += 1
            progress_mod.report(progress, done, total)
    return GammaCurves(mu=mus, eta=etas, gamma=gamma, gamma_upper=upper, d2=d2s,
                       payload_peak=pay, absorber_peak=absb, relative_peak=rel, reduction=red,
                       eta_limit=limits, d1=float(d1), d2_held=float(d2), f1=float(f1),
                       band=tuple(band))


def _table_columns(rows, case):
    group = 'gamma' if case == 3 else 'eta'
    cols = {k: [] for k in ('rule', group, 'geometry_m', 'eps', 'd2', 'c2_N_m_s',
                            'payload_peak_rad', 'absorber_peak_rad', 'bearing_peak_rad',
                            'stroke_ratio', 'reduction', 'baseline_peak_rad', 'error')}
    for name, result in rows:
        cols['rule'].append(name)
        if isinstance(result, str):
            for k in cols:
                if k != 'rule':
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


def _responses(rows, crane, band, force):
    """omega/Omega grid and name -> (payload, absorber) linear amplitudes of each tuning."""
    omega = crane.groups()['omega']
    n = np.linspace(band[0] / omega, band[1] / omega, 400)
    out = {}
    base = linear.linearize_crane(crane.baseline())
    out['baseline'] = (np.abs(base.payload_frf(n * omega)) * force, None)
    for name, result in rows:
        if isinstance(result, str):
            continue
        lm = linear.linearize_crane(result.crane)
        out[name] = (np.abs(lm.payload_frf(n * omega)) * force,
                     np.abs(lm.absorber_frf(n * omega)) * force)
    return n, out


def _curves_command(mus, eta_range, points, optimal, d1, d2, f1, band, damping_mode,
                    out_dir, overwrite, progress, json_output, out, err):
    try:
        if mus is None:
            mus = (0.01, 0.05, 0.1)
        for value in mus:
            model.check_range('mu', value, 0.0, 1.0 / 3.0, True, True)
        low, high = (float(v) for v in eta_range)
        if not 0.0 < low < high:
            raise _common.InputError(f'--eta-range {low:g} {high:g}: expected 0 < LO < HI')
        if points < 2:
            raise _common.InputError(f'--points {points}: at least 2')
        n_low, n_high = (float(v) for v in band)
        if not 0.0 <= n_low < n_high:
            raise model.ParameterError('band', band, 'LOW HIGH with 0 <= LOW < HIGH')
        d1 = tuning.PAPER_SECTION5['d1'] if d1 is None else model.check_non_negative('d1', d1)
        d2 = tuning.PAPER_D2 if d2 is None else model.check_non_negative('d2', d2)
        f1 = tuning.DESIGN_FORCE_FRACTION if f1 is None else model.check_positive('f1', f1)
        paths = _common.output_paths(out_dir, 'tune', ['tune_curves.csv', 'tune_curves.png'],
                                     overwrite)
        rules = CURVE_RULES if optimal else CURVE_RULES[:3]
        with _common.progress_bar('tune', progress, err) as bar:
            curves = gamma_curves(mus, np.linspace(low, high, points), d1=d1, d2=d2, f1=f1,
                                  band=(n_low, n_high), rules=rules,
                                  damping_mode=damping_mode, progress=bar)
        _common.make_directory(paths['tune_curves.csv'].parent)
        _common.write_csv(paths['tune_curves.csv'], curves.columns())
        from crane_absorber.plotting import studies as study_plots

        study_plots.tune_curves_figure(curves, paths['tune_curves.png'],
                                       f'Case III: d1 = {d1:g}, d2 = {d2:g} (paper rule, '
                                       f'numerical), f1 = {f1:g}, band {n_low:g}-{n_high:g} '
                                       f'Omega, damping {damping_mode}')
    except (model.ModelError, _common.InputError) as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    if json_output:
        doc = {'mu': curves.mu, 'eta': curves.eta, 'eta_limit': curves.eta_limit,
               'gamma': curves.gamma, 'gamma_upper': curves.gamma_upper, 'd2': curves.d2,
               'payload_peak': curves.payload_peak, 'absorber_peak': curves.absorber_peak,
               'bearing_peak': curves.relative_peak, 'reduction': curves.reduction,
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
    lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


def command(case=3, mu=None, eta=None, gamma=None, d1=None, d2=None, f1=None,
            payload_mass=None, cable_length=None, arm_mass=None, arm_length=None,
            side_arm_length=None, absorber_mass=None, absorber_length=None,
            payload_damping=None, absorber_damping=None, damping_mode='absolute',
            band=tuning.DEFAULT_BAND, frequency=1.0, json_output=False, out_dir=None,
            force=False, progress=False, curves=False, mus=None, eta_range=(4.0, 30.0),
            points=27, optimal=True, out=None, err=None):
    """
    Check the inputs, tune, print the table (or JSON), write files with ``out_dir``.

    With ``curves`` compute :func:`gamma_curves` instead (Case III groups: mus, eta_range,
    points, d1, d2, f1, band) and write tune_curves.csv/png (default out/tune/). Returns 0 on
    success, 1 on bad input.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    options = {k: v for k, v in locals().items() if k in GROUP_OPTIONS + PHYSICAL_OPTIONS}
    if curves:
        given = [k for k in PHYSICAL_OPTIONS + ('mu', 'eta', 'gamma') if options.get(k)
                 is not None]
        if given or case != 3:
            print('ERROR: --curves maps Case III groups: use --mus, --eta-range, --d1, --d2, '
                  '--f1 (not ' + ', '.join('--' + k.replace('_', '-') for k in given)
                  + (' --case 2' if case != 3 else '') + ')', file=err)
            return 1
        return _curves_command(mus, eta_range, points, optimal, d1, d2, f1, band,
                               damping_mode, out_dir, force, progress, json_output, out, err)
    try:
        if case not in (2, 3):
            raise _common.InputError(f'--case {case!r}: expected 2 (absorber below the payload) or 3 '
                              '(tri-pendulum)')
        model.check_choice('damping_mode', damping_mode, model.DAMPING_MODES)
        fraction = tuning.DESIGN_FORCE_FRACTION if f1 is None else model.check_positive(
            'f1', f1)
        n_low, n_high = (float(v) for v in band)
        if not (0.0 <= n_low < n_high and math.isfinite(n_high)):
            raise model.ParameterError('band', band, 'LOW HIGH with 0 <= LOW < HIGH (units '
                                       'of Omega)')
        frequency = model.check_positive('frequency', frequency)
        paths = None
        if out_dir is not None:
            paths = _common.output_paths(out_dir, 'tune', ['tune.csv', 'tune.png'], force)
        crane, given, hold = _build(case, options, damping_mode)
        omega = crane.groups()['omega']
        band_rad = (n_low * omega, n_high * omega)
        design = fraction * crane.reduce().hub_mass * crane.gravity
        rows = _tunings(crane, given, band_rad, frequency * omega, design, hold)
        if paths is not None:
            _common.make_directory(out_dir)
            _common.write_csv(paths['tune.csv'], _table_columns(rows, case))
            from crane_absorber.plotting import studies as study_plots

            n, responses = _responses(rows, crane, band_rad, design)
            study_plots.tunings_figure(n, responses, paths['tune.png'],
                                       ' '.join(_header(crane, band_rad, design, case)[:1]))
    except (model.ModelError, _common.InputError) as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    if json_output:
        groups = crane.groups()
        doc = {'case': case, 'groups': groups, 'band': list(band_rad),
               'frequency': frequency * omega, 'force': design,
               'eta_limit': {'paper': tuning.eta_limit(groups['mu']),
                             'corrected': tuning.corrected_eta_limit(groups['mu'])}
               if case == 3 else None,
               'tunings': [dict(r.to_dict(), name=n) if isinstance(r, tuning.Tuning)
                           else {'name': n, 'error': r} for n, r in rows]}
        if paths is not None:
            doc['files'] = {k: str(v) for k, v in paths.items()}
        print(json.dumps(_finite_or_none(doc), indent=2), file=out)
        return 0
    lines = _header(crane, band_rad, design, case)
    base = next((r.performance.baseline_peak for _, r in rows
                 if isinstance(r, tuning.Tuning)), math.nan)
    lines.append(f'payload alone: peak {math.degrees(base):.3f} deg; numerical optimum at '
                 f'omega = {frequency:g} Omega')
    lines.append('')
    lines += _table(rows, case)
    if paths is not None:
        lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


_float = _common.finite_float


def main(argv=None):
    """Entry point: ``tune [--case 2|3] [groups | physical units] [--band LO HI] [--json]``."""
    parser = argparse.ArgumentParser(prog='tune', description=__doc__.strip().split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--case', type=int, default=3, choices=(2, 3),
                        help='3: tri-pendulum on the cage (default); 2: absorber below')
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
    parser.add_argument('--damping-mode', default='absolute', choices=model.DAMPING_MODES,
                        help='absorber damping on its absolute angle (paper) or in the '
                             'bearing (relative)')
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
    c.add_argument('--points', type=int, default=27, help='etas (default %(default)s)')
    c.add_argument('--no-optimal', dest='optimal', action='store_false',
                   help='skip the H-infinity optimum (about 0.5 s per point)')
    parser.add_argument('--out', dest='out_dir', metavar='DIR',
                        help='write tune.csv and tune.png here (curves: default out/tune/)')
    parser.add_argument('--force', action='store_true', help='replace existing outputs')
    parser.add_argument('--progress', action='store_true',
                        help='draw the progress bar even when stderr is not a terminal')
    return command(**vars(parser.parse_args(argv)))


if __name__ == '__main__':
    sys.exit(main())
