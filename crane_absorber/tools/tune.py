"""Compare absorber tunings: the paper's Den Hartog rule, the corrected rule, the numerical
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

Groups (--mu --eta --gamma --d1 --d2) are the paper's, rates in units of Omega = sqrt(g/l);
physical options are SI. --d2 / --absorber-damping is the damping of the rows that keep it
(the paper's rule, which prescribes none, and the numerical optimum).
"""

import argparse
import json
import math
import sys

from crane_absorber import model
from crane_absorber import tuning

GROUP_OPTIONS = ('mu', 'eta', 'gamma', 'd1', 'd2')
PHYSICAL_OPTIONS = ('payload_mass', 'cable_length', 'arm_mass', 'arm_length',
                    'side_arm_length', 'absorber_mass', 'absorber_length', 'payload_damping',
                    'absorber_damping')
GROUP_DEFAULTS = {'mu': tuning.PAPER_SECTION5['mu'], 'eta': tuning.PAPER_SECTION5['eta'],
                  'd1': tuning.PAPER_SECTION5['d1'], 'd2': tuning.PAPER_D2}


class _InputError(Exception):
    """A command-line input that cannot be used."""


def _crane_from_groups(case, options, damping_mode):
    values = dict(GROUP_DEFAULTS)
    values.update({k: options[k] for k in GROUP_OPTIONS if options.get(k) is not None})
    if case == 2:
        if options.get('gamma') is not None:
            raise _InputError('--gamma is a Case III group; Case II is tuned by --eta')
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
        raise _InputError('missing ' + ', '.join('--' + n.replace('_', '-') for n in missing))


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
        raise _InputError('give either paper groups (--' + ', --'.join(groups) + ') or '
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


def command(case=3, mu=None, eta=None, gamma=None, d1=None, d2=None, f1=None,
            payload_mass=None, cable_length=None, arm_mass=None, arm_length=None,
            side_arm_length=None, absorber_mass=None, absorber_length=None,
            payload_damping=None, absorber_damping=None, damping_mode='absolute',
            band=tuning.DEFAULT_BAND, frequency=1.0, json_output=False, out=None, err=None):
    """Check the inputs, tune, print the table (or JSON); 0 on success, 1 on bad input."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    options = {k: v for k, v in locals().items() if k in GROUP_OPTIONS + PHYSICAL_OPTIONS}
    try:
        if case not in (2, 3):
            raise _InputError(f'--case {case!r}: expected 2 (absorber below the payload) or 3 '
                              '(tri-pendulum)')
        model.check_choice('damping_mode', damping_mode, model.DAMPING_MODES)
        fraction = tuning.DESIGN_FORCE_FRACTION if f1 is None else model.check_positive(
            'f1', f1)
        n_low, n_high = (float(v) for v in band)
        if not (0.0 <= n_low < n_high and math.isfinite(n_high)):
            raise model.ParameterError('band', band, 'LOW HIGH with 0 <= LOW < HIGH (units '
                                       'of Omega)')
        frequency = model.check_positive('frequency', frequency)
        crane, given, hold = _build(case, options, damping_mode)
        omega = crane.groups()['omega']
        band_rad = (n_low * omega, n_high * omega)
        force = fraction * crane.reduce().hub_mass * crane.gravity
        rows = _tunings(crane, given, band_rad, frequency * omega, force, hold)
    except (model.ModelError, _InputError) as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    if json_output:
        groups = crane.groups()
        doc = {'case': case, 'groups': groups, 'band': list(band_rad),
               'frequency': frequency * omega, 'force': force,
               'eta_limit': {'paper': tuning.eta_limit(groups['mu']),
                             'corrected': tuning.corrected_eta_limit(groups['mu'])}
               if case == 3 else None,
               'tunings': [dict(r.to_dict(), name=n) if isinstance(r, tuning.Tuning)
                           else {'name': n, 'error': r} for n, r in rows]}
        print(json.dumps(_finite_or_none(doc), indent=2), file=out)
        return 0
    lines = _header(crane, band_rad, force, case)
    base = next((r.performance.baseline_peak for _, r in rows
                 if isinstance(r, tuning.Tuning)), math.nan)
    lines.append(f'payload alone: peak {math.degrees(base):.3f} deg; numerical optimum at '
                 f'omega = {frequency:g} Omega')
    lines.append('')
    lines += _table(rows, case)
    print('\n'.join(lines), file=out)
    return 0


def _float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'{text!r} is not finite')
    return value


def main(argv=None):
    """Entry point: ``tune [--case 2|3] [groups | physical units] [--band LO HI] [--json]``."""
    parser = argparse.ArgumentParser(prog='tune', description=__doc__.split('\n\n')[0],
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
    return command(**vars(parser.parse_args(argv)))


if __name__ == '__main__':
    sys.exit(main())
