r"""
Frequency-response curves: the linear FRF and the nonlinear quasi-static continuation.

Swept up and down, with the jumps and the hysteresis band.

For each curve the forcing frequency steps through the grid; each step starts from the state
the previous one ended in, settles and measures the steady swing of the payload and of the
absorber (:func:`crane_absorber.studies.continuation.sweep`). Both directions run together.
``--case`` takes the paper's case number (none, 1, 2, 3) or the absorber kind (cable,
below, tri_pendulum).

Usage::

    sweep                                         # Case III, the paper's section 5 point
    sweep --case none --d1 0.05 --f1 0.06 --n-range 0.8 1.05 --points 26   # softening jump
    sweep --case 3 --vary d2 0.01 0.04 0.08 --baseline                       # Fig 13a
    sweep --case 2 --mu 0.05 --eta 1 --d2 0.1 --f1 0.002
    sweep --case 3 --payload-mass 850 --cable-length 20 --arm-mass 50 --side-arm-length 2 \
          --payload-damping 14000 --omega-range 0.4 1.0

Writes ``sweep.csv`` (one row per curve and frequency; amplitudes in rad) and ``sweep.png``
into ``--out`` (default out/sweep/); ``--json`` prints the bands, jumps and peaks.
"""

import math
import sys

from crane_absorber import dynamics, integrate, linear
from crane_absorber.studies import continuation
from crane_absorber.tools import _common
from crane_absorber.tools import _exits
import numpy as np

NAME = 'sweep'

CURE = ('a smaller --f1 (or --lam, --force-amplitude) or more --steps-per-period keeps the '
        'swing bounded')
"""What a runaway swing's ``ERROR:`` line suggests."""

ZONE_NAMES = {'peaks': 'between the peaks', 'peak': 'around the peak',
              'hysteresis': 'hysteresis band'}


def _curves(spec, vary, baseline):
    """[(label, crane, force)] of the curves."""
    out = []
    if vary:
        name, values = vary[0], vary[1:]
        dest = name.replace('-', '_').lstrip('_')
        if dest not in spec.names():
            raise _common.InputError(f'--vary {name}: not an input of this crane (inputs: '
                                     f'{", ".join(spec.names())})')
        for value in _common.parse_values(values, dest):
            crane, force = spec.build(**{dest: value})
            out.append((f'{dest} = {value:g}', crane, force))
    else:
        out.append(('with absorber' if spec.kind != 'none' else 'payload alone', spec.crane,
                    spec.force))
    if baseline and spec.kind != 'none':
        out.append(('payload alone', spec.crane.baseline(), spec.force))
    return out


def _frequency_grid(curves, n_range, omega_range, points):
    """Return (grid, scale): curve c sweeps grid * scale[c] rad/s."""
    if omega_range is not None:
        low, high = _common.check_band_option(
            '--omega-range', *omega_range,
            f'--omega-range {omega_range[0]:g} {omega_range[1]:g}: expected 0 < LO < HI rad/s')
        return np.linspace(low, high, points), np.ones(len(curves))
    low, high = _common.check_band_option(
        '--n-range', *n_range, f'--n-range {n_range[0]:g} {n_range[1]:g}: expected 0 < LO < HI')
    return (np.linspace(low, high, points),
            np.array([crane.groups()['omega'] for _, crane, _ in curves]))


STEP_COST_S = 4e-5
"""
Seconds one RK4 step of the continuation costs (about 4e-5 s measured on the default sweep;
an order of magnitude for the estimate).
"""

STEP_BYTES = 8 * 32
"""Bytes the result holds per frequency step of a curve (float64 fields; an estimate)."""

ZONES = 3
"""Most zones (two peaks, a hysteresis band) a curve adds --zone-points to (the estimate)."""


def check_size(curves, points, zone_points, settle, measure, steps_per_period,
               force_size=False):
    """
    Refuse a sweep whose estimated memory or time is over the limits.

    Each curve's ``points`` (and up to :data:`ZONES` times ``zone_points`` more) frequency
    steps of (settle + measure) * steps_per_period RK4 steps (:func:`_common.check_size`).
    """
    frequencies = curves * (_common.count(points) + ZONES * _common.count(zone_points))
    steps = frequencies * (settle + measure) * steps_per_period
    _common.check_size(f'a sweep of {curves} curves x {points} points (with --zone-points '
                       f'{zone_points}), {steps:.3g} RK4 steps', frequencies * STEP_BYTES,
                       steps * STEP_COST_S, force_size,
                       'fewer --points, --settle, --measure or --steps-per-period')


def check(spec, *, vary=None, baseline=False, n_range=(0.5, 1.5), omega_range=None,
          points=51, settle=continuation.DEFAULT_PERIODS_SETTLE,
          measure=continuation.DEFAULT_PERIODS_MEASURE,
          steps_per_period=continuation.DEFAULT_STEPS_PER_PERIOD,
          settle_tol=continuation.DEFAULT_SETTLE_TOL, band_tol=continuation.DEFAULT_BAND_TOL,
          zone_points=continuation.DEFAULT_ZONE_POINTS, backend='auto', force_size=False):
    """Check the options of :func:`run` as it and the study check them (before any output)."""
    if points < 2:
        raise _common.InputError(f'--points {points}: at least 2')
    if zone_points < 0:
        raise _common.InputError(f'--zone-points {zone_points}: 0 (none added) or more')
    curves = _curves(spec, vary, baseline)
    check_size(len(curves), points, zone_points, settle, measure, steps_per_period, force_size)
    _frequency_grid(curves, n_range, omega_range, points)
    continuation._check_options(settle, measure, steps_per_period, settle_tol, band_tol,
                                continuation.DEFAULT_MAX_EXTRA, backend, len(curves))


def run(spec, *, vary=None, baseline=False, n_range=(0.5, 1.5), omega_range=None, points=51,
        settle=continuation.DEFAULT_PERIODS_SETTLE, measure=continuation.DEFAULT_PERIODS_MEASURE,
        steps_per_period=continuation.DEFAULT_STEPS_PER_PERIOD,
        settle_tol=continuation.DEFAULT_SETTLE_TOL, band_tol=continuation.DEFAULT_BAND_TOL,
        zone_points=continuation.DEFAULT_ZONE_POINTS, backend='auto', progress=None,
        executor=None, chunk=None):
    """
    Return the :class:`~crane_absorber.studies.continuation.Continuation` of the curves.

    ``points`` frequencies evenly spread, more where a zone (the two resonance peaks, a
    lone peak, a hysteresis band) holds fewer than ``zone_points``
    (:func:`~crane_absorber.studies.continuation.refined_continuation`; 0: none added).
    """
    if points < 2:
        raise _common.InputError(f'--points {points}: at least 2')
    if zone_points < 0:
        raise _common.InputError(f'--zone-points {zone_points}: 0 (none added) or more')
    curves = _curves(spec, vary, baseline)
    grid, scale = _frequency_grid(curves, n_range, omega_range, points)
    params = [c[1:] for c in curves]
    stacked = dynamics.stack_params([dynamics.make_params(c.reduce(), f) for c, f in params])
    return continuation.refined_continuation(
        stacked, grid, scale, zone_points=zone_points, periods_settle=settle,
        periods_measure=measure, steps_per_period=steps_per_period, settle_tol=settle_tol,
        band_tol=band_tol, backend=backend, labels=[c[0] for c in curves], progress=progress,
        executor=executor, chunk=chunk)


def columns(result):
    """CSV columns of a Continuation (one row per curve and frequency)."""
    curves, points = result.frequency.shape
    cols = {'curve': np.repeat(np.arange(curves), points).tolist(),
            'label': [result.labels[c] for c in range(curves) for _ in range(points)],
            'n': result.n.ravel(), 'omega_rad_s': result.frequency.ravel()}
    for name in ('linear_payload', 'up_payload', 'down_payload', 'linear_absorber',
                 'up_absorber', 'down_absorber'):
        cols[name + '_rad'] = getattr(result, name).ravel()
    cols['up_spread'] = result.up_spread.ravel()
    cols['down_spread'] = result.down_spread.ravel()
    cols['hysteresis'] = result.band.ravel().astype(int)
    return cols


def summary(result):
    """JSON-ready description: per curve peaks, bands, jumps; totals."""
    doc = {'backend': result.backend, 'elapsed_s': result.elapsed,
           'frequencies': int(result.frequency.shape[1]),
           'passes': int(result.extra.get('passes', 1)),
           'periods_settle': result.periods_settle, 'periods_measure': result.periods_measure,
           'steps_per_period': result.steps_per_period, 'unsteady_steps': result.unsteady(),
           'over_the_top_steps': int(sum(np.sum(getattr(result, name) > _common.OVER_THE_TOP)
                                         for name in ('up_payload', 'down_payload',
                                                      'up_absorber', 'down_absorber'))),
           'over_the_top': {body: int(sum(np.sum(getattr(result, f'{way}_{body}')
                                                 > _common.OVER_THE_TOP)
                                          for way in ('up', 'down')))
                            for body in ('payload', 'absorber')},
           'curves': []}
    for c in range(result.curves):
        ref = float(result.reference_frequency[c])
        doc['curves'].append({
            'label': result.labels[c], 'reference_frequency': ref,
            'peak': {name: float(np.nanmax(getattr(result, name)[c])) for name in
                     ('linear_payload', 'up_payload', 'down_payload', 'linear_absorber',
                      'up_absorber', 'down_absorber')},
            'hysteresis_bands': [{'low': lo, 'high': hi, 'n_low': lo / ref, 'n_high': hi / ref}
                                 for lo, hi in result.bands(c)],
            'jumps': [dict(j.to_dict(), n_from=j.frequency_from / ref,
                           n_to=j.frequency_to / ref) for j in result.jumps if j.curve == c],
            'zones': [dict(z.to_dict(), n_low=z.low / ref, n_high=z.high / ref)
                      for z in result.zones if z.curve == c],
            'linear_beyond_small_angle_model': bool(
                np.nanmax(result.fine_payload[c]) > linear.SMALL_ANGLE_LIMIT
                or np.nanmax(result.fine_absorber[c]) > linear.SMALL_ANGLE_LIMIT)})
    return doc


def _force_point(spec):
    """Return the force of the crane in the groups, as a divergence names it (or None)."""
    if spec is None:
        return None
    g = spec.groups()
    return f"f1 = {g['f1']:.4g} ({spec.force.amplitude:.4g} N)"


def command(out_dir=None, force=False, json_output=False, progress=False, vary=None,
            baseline=False, n_range=(0.5, 1.5), omega_range=None, points=51,
            settle=continuation.DEFAULT_PERIODS_SETTLE,
            measure=continuation.DEFAULT_PERIODS_MEASURE,
            steps_per_period=continuation.DEFAULT_STEPS_PER_PERIOD,
            settle_tol=continuation.DEFAULT_SETTLE_TOL, band_tol=continuation.DEFAULT_BAND_TOL,
            zone_points=continuation.DEFAULT_ZONE_POINTS, backend='auto', name=NAME,
            plot=True, out=None, err=None, workers=None, scheduler=None, chunk=None,
            force_size=False, **case_options):
    """Check the inputs, sweep, write CSV/PNG, print a summary (or JSON); 0 or 1."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    spec = None
    try:
        spec = _common.build_case(case_options)
        check(spec, vary=vary, baseline=baseline, n_range=n_range, omega_range=omega_range,
              points=points, settle=settle, measure=measure,
              steps_per_period=steps_per_period, settle_tol=settle_tol, band_tol=band_tol,
              zone_points=zone_points, backend=backend, force_size=force_size)
        _common.check_execution(workers, scheduler)
        files = [f'{name}.csv'] + ([f'{name}.png'] if plot else [])
        paths = _common.output_paths(out_dir, NAME, files, force)
        bar = _common.progress_bar(NAME, progress, err)
        with _common.executor(workers, scheduler, err=err) as runner, bar:
            result = run(spec, vary=vary, baseline=baseline, n_range=n_range,
                         omega_range=omega_range, points=points, settle=settle,
                         measure=measure, steps_per_period=steps_per_period,
                         settle_tol=settle_tol, band_tol=band_tol, zone_points=zone_points,
                         backend=backend, progress=bar, executor=runner, chunk=chunk)
        _common.make_directory(paths[files[0]].parent)
        _common.write_csv(paths[f'{name}.csv'], columns(result))
        if plot:
            from crane_absorber.plotting import studies as study_plots

            study_plots.sweep_figure(result, paths[f'{name}.png'], spec.describe())
        _common.record_outputs(paths)
    except integrate.DivergenceError as exc:
        print(_exits.divergence_line(exc, CURE, _force_point(spec)), file=err)
        return 1
    except _common.STUDY_ERRORS as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    except KeyboardInterrupt:
        print('interrupted: the chunks not yet done were cancelled', file=err)
        return _common.INTERRUPTED
    doc = summary(result)
    doc.update(spec.summary())
    unsteady = _common.unsteady_warning(result.unsteady(), settle, measure)
    doc['warnings'] += [unsteady] if unsteady else []
    for body, count in doc['over_the_top'].items():
        flag = _common.over_the_top_warning(body, count, 'a smaller --f1 (or --lam, '
                                            '--force-amplitude)')
        doc['warnings'] += [flag] if flag else []
    doc.update(case=spec.case, mode=spec.mode, crane=spec.describe(), groups=spec.groups(),
               notes=spec.notes, files={k: str(v) for k, v in paths.items()})
    if json_output:
        _common.print_json(doc, out)
        return 0
    lines = [spec.describe()] + [f'note: {n}' for n in spec.notes]
    lines.append(f'{result.curves} curves x {result.frequency.shape[1]} frequencies '
                 f"({doc['passes']} sweeps), {result.backend} backend, "
                 f'{result.elapsed:.1f} s; unsteady steps: {result.unsteady()}')
    lines += _common.warning_lines(doc['warnings'])
    for curve in doc['curves']:
        peak = curve['peak']
        lines.append(f"  {curve['label']}: payload peak linear "
                     f"{np.degrees(peak['linear_payload']):.3f} deg, up "
                     f"{np.degrees(peak['up_payload']):.3f}, down "
                     f"{np.degrees(peak['down_payload']):.3f} deg")
        if curve['linear_beyond_small_angle_model']:
            lines.append(f'    linear FRF beyond {math.degrees(linear.SMALL_ANGLE_LIMIT):g} deg: '
                         f'{linear.BEYOND_SMALL_ANGLE}')
        for zone in curve['zones']:
            lines.append(f"    {ZONE_NAMES[zone['kind']]} n = {zone['n_low']:.4g} .. "
                         f"{zone['n_high']:.4g}: {zone['points']} frequencies")
        for band in curve['hysteresis_bands']:
            lines.append(f"    hysteresis n = {band['n_low']:.4g} .. {band['n_high']:.4g}")
        for jump in curve['jumps']:
            lines.append(f"    jump ({jump['direction']}) n {jump['n_from']:.4g} -> "
                         f"{jump['n_to']:.4g}: {np.degrees(jump['payload_from']):.3f} -> "
                         f"{np.degrees(jump['payload_to']):.3f} deg")
    lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


def build_parser():
    """Return the argparse parser of ``sweep``."""
    parser = _common.new_parser(NAME, __doc__)
    _common.add_case_options(parser)
    s = parser.add_argument_group('sweep')
    grid = s.add_mutually_exclusive_group()
    grid.add_argument('--n-range', type=_common.finite_float, nargs=2, metavar=('LO', 'HI'),
                      default=(0.5, 1.5), help='omega/Omega range (default 0.5 1.5)')
    grid.add_argument('--omega-range', type=_common.finite_float, nargs=2,
                      metavar=('LO', 'HI'), help='frequency range in rad/s instead')
    s.add_argument('--points', type=_common.point_count, default=51,
                   help='frequencies per curve (default %(default)s)')
    s.add_argument('--zone-points', type=int, default=continuation.DEFAULT_ZONE_POINTS,
                   help='fewest frequencies between the two resonance peaks (or around a lone '
                        'one) and in every hysteresis band: added there, and the sweep run '
                        'again, up to %d times (default %%(default)s; 0: the even grid '
                        'only)' % (continuation.DEFAULT_REFINE_PASSES - 1))
    s.add_argument('--vary', nargs='+', metavar=('NAME', 'VALUE'),
                   help='one curve per value of an input, e.g. --vary eta 5 10 20 or '
                        '--vary cable-length 20 30 40')
    s.add_argument('--baseline', action='store_true',
                   help='add the payload alone under the same force')
    _common.add_integration_options(s, continuation.DEFAULT_PERIODS_SETTLE,
                                    continuation.DEFAULT_PERIODS_MEASURE,
                                    continuation.DEFAULT_STEPS_PER_PERIOD)
    s.add_argument('--settle-tol', type=_common.finite_float,
                   default=continuation.DEFAULT_SETTLE_TOL,
                   help='per-period peak spread that counts as steady (default %(default)s)')
    s.add_argument('--band-tol', type=_common.finite_float,
                   default=continuation.DEFAULT_BAND_TOL,
                   help='relative up/down difference that counts as hysteresis '
                        '(default %(default)s)')
    s.add_argument('--backend', default='auto', choices=continuation.BACKENDS,
                   help='batch integrator or Python floats (auto: batch from '
                        f'{continuation.BATCH_MIN_BRANCHES} branches)')
    _common.add_execution_options(parser, None, 'curves')
    _common.add_output_options(parser, NAME, plot_option=True)
    return parser


@_exits.guarded(cure=CURE)
def main(argv=None):
    """Entry point of ``sweep``."""
    args = _common.parse_command_args(build_parser(), argv)
    if args['vary'] is not None and len(args['vary']) < 2:
        print('ERROR: --vary NAME VALUE [VALUE ...]: give at least one value', file=sys.stderr)
        return 1
    return command(**args)


if __name__ == '__main__':
    sys.exit(main())
