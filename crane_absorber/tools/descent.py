r"""
Run a descent: the payload swing while the cable pays out, frozen tuning against retuning.

The payload swing while the cable pays out from one length to another: the absorber's
tuning frozen at the start against the retuning schedule the live node uses.

Three cranes run under the same hoist profile and side force: the payload alone, the
absorber tuned at the start length and left there, and the absorber retuned as the cable
length crosses each bin, its masses moving at a bounded speed
(:func:`crane_absorber.studies.descent.descent`, which steps the live engine itself).

Usage::

    descent                                    # Case III, 20 -> 40 m at 0.5 m/s, resonant
    descent --to-eta 20 --mode optimal
    descent --case 2 --mu 0.05 --eta 1 --to-length 30 --forcing fixed --n 1.0
    descent --payload-mass 850 --cable-length 20 --arm-mass 50 --side-arm-length 2 \
            --payload-damping 14000 --to-length 45 --speed 1.0 --mass-speed 0.1

Writes ``descent.csv`` (time histories, angles in rad), ``descent_quasi_static.csv`` (linear
steady amplitudes along the cable length) and ``descent.png`` into ``--out`` (default
out/descent/); ``--json`` prints peak and final amplitudes per crane.
"""

import math
import sys

from crane_absorber import integrate, linear, model, tuning
from crane_absorber.errors import check_non_negative, check_positive
from crane_absorber.studies import descent
from crane_absorber.tools import _common
from crane_absorber.tools import _exits

NAME = 'descent'

CURE = ('a smaller --f1 (or --force-amplitude) or a smaller --step keeps the swing '
        'bounded')
"""What a runaway swing's ``ERROR:`` line suggests."""


def _end_length(spec, to_length, to_eta):
    if (to_length is None) == (to_eta is None):
        if to_length is None:
            return 2.0 * spec.crane.payload.cable_length
        raise _common.InputError('give --to-length or --to-eta, not both')
    if to_length is not None:
        return check_positive('to_length', to_length)
    to_eta = check_positive('to_eta', to_eta)
    a = spec.crane.absorber
    unit = a.side_arm_length if spec.kind == 'tri_pendulum' else a.length
    return to_eta * unit


STEP_COST_S = 1e-4
"""
Seconds one sub-step of a descent costs: the three cranes on the live engine (about 9e-5 s
measured on the default descent; an order of magnitude for the estimate).
"""

ROW_BYTES = 600
"""
Bytes one recorded row (every ``GEOMETRY_EVERY`` sub-steps) holds: a tuple of 13 Python
floats while running, then its float64 array and CSV columns (an estimate).
"""


def check_size(spec, end, speed, acceleration, hold_before, hold_after, step,
               force_size=False):
    """
    Refuse a descent whose estimated sub-steps (time) or recorded rows (memory) are too many.

    The sub-steps: (hold before + the hoist's travel + hold after) / step, the travel at
    ``speed`` with ramps of ``acceleration``, the hold after by default three swing periods
    at the end length (as :func:`~crane_absorber.studies.descent.descent` takes them). With
    the limit of :data:`_common.TIME_LIMIT_S` and :data:`STEP_COST_S` this bounds the hold
    times, the travel (--to-length over --speed) and --step alike.
    """
    distance = abs(end - spec.crane.payload.cable_length)
    ramp = speed / acceleration
    travel = (distance / speed + ramp) if distance > speed * ramp else 2.0 * math.sqrt(
        distance / acceleration)
    if hold_after is None:
        r = spec.crane.reduce()
        lever = r.payload_lever if r.payload_on_body2 else 0.0
        hold_after = 3.0 * 2.0 * math.pi * math.sqrt((end + lever) / spec.crane.gravity)
    seconds = hold_before + travel + hold_after
    steps = seconds / step
    limit = _common.TIME_LIMIT_S / STEP_COST_S
    _common.check_size(
        f'a descent of {seconds:.3g} s simulated (--hold-before {hold_before:g} s, the hoist '
        f'{travel:.3g} s, --hold-after {hold_after:.3g} s) at --step {step:g} s = {steps:.3g} '
        'sub-steps', steps / descent.GEOMETRY_EVERY * ROW_BYTES, steps * STEP_COST_S,
        force_size, f'at most about {limit:.3g} sub-steps, {limit * step:.3g} s simulated at '
        'this --step')


def check(spec, *, to_length=None, to_eta=None, mode='den_hartog', forcing='resonant',
          speed=descent.DEFAULT_SPEED, acceleration=descent.DEFAULT_ACCELERATION,
          mass_speed=descent.DEFAULT_MASS_SPEED, length_step=descent.DEFAULT_LENGTH_STEP,
          hold_before=0.0, hold_after=None, step=integrate.DEFAULT_STEP, start=None,
          initial_angle=0.05, tune_start=True, window=None, force_size=False):
    """
    Check the options of :func:`run` as the study checks them, before any output.

    Raises the errors :func:`~crane_absorber.studies.descent.descent` raises for bad options
    (what only the run finds, e.g. no tuning at the start length, it raises then).
    """
    if spec.kind not in ('below', 'tri_pendulum'):
        raise _common.InputError(f'--case {spec.case}: a descent retunes Case II (absorber '
                                 'below the payload) or Case III (tri-pendulum)')
    end = _end_length(spec, to_length, to_eta)
    if start is None:
        start = 'rest' if forcing == 'free' else 'steady'
    descent._check_crane(spec.crane)
    descent._check_inputs(spec.force, {
        'mode': mode, 'forcing': forcing, 'start': start,
        'start_length': spec.crane.payload.cable_length, 'end_length': end, 'speed': speed,
        'acceleration': acceleration, 'mass_speed': mass_speed, 'length_step': length_step,
        'length_origin': descent.DEFAULT_LENGTH_ORIGIN, 'hold_before': hold_before,
        'step': step, 'record_every': descent.GEOMETRY_EVERY, 'initial_angle': initial_angle,
        'tune_start': tune_start})
    if hold_after is not None:
        check_non_negative('hold_after', hold_after)
    if window is not None:
        check_positive('window', window)
    check_size(spec, end, speed, acceleration, hold_before, hold_after, step, force_size)


def run(spec, *, to_length=None, to_eta=None, mode='den_hartog', forcing='resonant',
        speed=descent.DEFAULT_SPEED, acceleration=descent.DEFAULT_ACCELERATION,
        mass_speed=descent.DEFAULT_MASS_SPEED, length_step=descent.DEFAULT_LENGTH_STEP,
        hold_before=0.0, hold_after=None, step=integrate.DEFAULT_STEP, start=None,
        initial_angle=0.05, tune_start=True, window=None, progress=None):
    """Return the :class:`~crane_absorber.studies.descent.DescentResult` of a command's crane."""
    if spec.kind not in ('below', 'tri_pendulum'):
        raise _common.InputError(f'--case {spec.case}: a descent retunes Case II (absorber '
                                 'below the payload) or Case III (tri-pendulum)')
    end = _end_length(spec, to_length, to_eta)
    if start is None:
        start = 'rest' if forcing == 'free' else 'steady'
    return descent.descent(
        spec.crane, spec.force, spec.crane.payload.cable_length, end, mode=mode,
        forcing=forcing, speed=speed, acceleration=acceleration, mass_speed=mass_speed,
        length_step=length_step, hold_before=hold_before, hold_after=hold_after, step=step,
        start=start, initial_angle=initial_angle, tune_start=tune_start, window=window,
        progress=progress)


def columns(result):
    """CSV columns of the time histories."""
    cols = {'t_s': result.t, 'cable_length_m': result.cable_length,
            'hoist_speed_m_s': result.hoist_speed, 'force_frequency_rad_s': result.frequency}
    for i, name in enumerate(descent.VARIANTS):
        cols[f'payload_{name}_rad'] = result.payload[i]
        cols[f'payload_envelope_{name}_rad'] = result.payload_envelope[i]
    for i, name in enumerate(descent.VARIANTS[1:], start=1):
        cols[f'absorber_{name}_rad'] = result.absorber[i]
        cols[f'absorber_envelope_{name}_rad'] = result.absorber_envelope[i]
    cols[f'retuned_{result.geometry_name}_m'] = result.geometry
    cols[f'target_{result.geometry_name}_m'] = result.geometry_target
    cols['retuned_damping_N_m_s'] = result.damping
    return cols


def quasi_static_columns(qs):
    """CSV columns of the quasi-static reference."""
    return {'cable_length_m': qs.cable_length, 'force_frequency_rad_s': qs.frequency,
            'baseline_payload_rad': qs.baseline, 'frozen_payload_rad': qs.frozen,
            'retuned_payload_rad': qs.retuned, 'retuned_absorber_rad': qs.retuned_absorber}


def linear_steady_state(qs):
    """
    Return the JSON of the linear steady state at the end length, with its small-angle flags.

    None without the quasi-static reference; else the cable length, each variant's payload
    amplitude (rad) and ``beyond_small_angle_model`` (the variants whose amplitude exceeds
    :data:`crane_absorber.linear.SMALL_ANGLE_LIMIT`, where the linear model does not hold).
    """
    if qs is None:
        return None
    values = {'baseline': float(qs.baseline[-1]), 'frozen': float(qs.frozen[-1]),
              'retuned': float(qs.retuned[-1])}
    return {'cable_length': float(qs.cable_length[-1]), 'payload_rad': values,
            'small_angle_limit_rad': linear.SMALL_ANGLE_LIMIT,
            'beyond_small_angle_model': [k for k, v in values.items()
                                         if linear.beyond_small_angle(v)]}


def command(out_dir=None, force=False, json_output=False, progress=False, to_length=None,
            to_eta=None, mode='den_hartog', forcing='resonant', speed=descent.DEFAULT_SPEED,
            acceleration=descent.DEFAULT_ACCELERATION, mass_speed=descent.DEFAULT_MASS_SPEED,
            length_step=descent.DEFAULT_LENGTH_STEP, hold_before=0.0, hold_after=None,
            step=integrate.DEFAULT_STEP, start=None, initial_angle=0.05, tune_start=True,
            window=None, name=NAME, plot=True, out=None, err=None, force_size=False,
            **case_options):
    """Check the inputs, run the descent, write CSV/PNG, print a summary (or JSON); 0 or 1."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    try:
        spec = _common.build_case(case_options)
        check(spec, to_length=to_length, to_eta=to_eta, mode=mode, forcing=forcing,
              speed=speed, acceleration=acceleration, mass_speed=mass_speed,
              length_step=length_step, hold_before=hold_before, hold_after=hold_after,
              step=step, start=start, initial_angle=initial_angle, tune_start=tune_start,
              window=window, force_size=force_size)
        files = [f'{name}.csv', f'{name}_quasi_static.csv'] + ([f'{name}.png'] if plot else [])
        paths = _common.output_paths(out_dir, NAME, files, force)
        with _common.progress_bar(NAME, progress, err) as bar:
            result = run(spec, to_length=to_length, to_eta=to_eta, mode=mode, forcing=forcing,
                         speed=speed, acceleration=acceleration, mass_speed=mass_speed,
                         length_step=length_step, hold_before=hold_before,
                         hold_after=hold_after, step=step, start=start,
                         initial_angle=initial_angle, tune_start=tune_start, window=window,
                         progress=bar)
        _common.make_directory(paths[files[0]].parent)
        _common.write_csv(paths[f'{name}.csv'], columns(result))
        if result.quasi_static is not None:
            _common.write_csv(paths[f'{name}_quasi_static.csv'],
                              quasi_static_columns(result.quasi_static))
        else:
            paths.pop(f'{name}_quasi_static.csv')
        if plot:
            from crane_absorber.plotting import studies as study_plots

            study_plots.descent_figure(result, paths[f'{name}.png'])
        _common.record_outputs(paths)
    except (_common.InputError, model.ModelError) as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    except integrate.DivergenceError as exc:
        print(_exits.divergence_line(exc, CURE), file=err)
        return 1
    doc = result.summary()
    doc['linear_steady_state'] = linear_steady_state(result.quasi_static)
    doc.update(spec.summary())
    doc.update(case=spec.case, crane=spec.describe(), notes=spec.notes + list(result.notes),
               elapsed_s=result.elapsed, files={k: str(v) for k, v in paths.items()})
    if json_output:
        _common.print_json(doc, out)
        return 0
    lines = [spec.describe()] + [f'note: {n}' for n in doc['notes']]
    lines += _common.warning_lines(doc['warnings'])
    lines.append(f'cable {result.start_length:g} -> {result.end_length:g} m at '
                 f'{result.speed:g} m/s (reached at t = {result.t_hoist_end:.1f} s), retune '
                 f'mode {result.mode}, forcing {result.forcing}, {result.retunes} retunes, '
                 f'{result.elapsed:.1f} s')
    lines.append(f'{result.geometry_name}: frozen {result.frozen_geometry:.4g} m; retuned '
                 f'{result.geometry[0]:.4g} -> {result.geometry[-1]:.4g} m (largest lag '
                 f'{doc["geometry_lag_max"]:.3g} m)')
    for name_, v in doc['variants'].items():
        extra = ''
        if 'reduction_during_descent' in v and v['reduction_during_descent']:
            extra = f', reduction x{v["reduction_during_descent"]:.3g}'
        lines.append(f'  {name_:8s}: payload peak during the descent '
                     f'{math.degrees(v["payload_peak_during_descent"]):.3f} deg, at the end '
                     f'{math.degrees(v["payload_final"]):.3f} deg, absorber peak '
                     f'{math.degrees(v["absorber_peak"]):.2f} deg{extra}')
    qs = result.quasi_static
    if qs is not None:
        lines.append(f'linear steady state at {qs.cable_length[-1]:g} m: ' + ', '.join(
            f'{variant} {math.degrees(value):.3f}' + (
                f' deg ({linear.BEYOND_SMALL_ANGLE})' if linear.beyond_small_angle(value)
                else '') for variant, value in (('baseline', qs.baseline[-1]),
                                                ('frozen', qs.frozen[-1]),
                                                ('retuned', qs.retuned[-1])))
            + ('' if linear.beyond_small_angle(qs.retuned[-1]) else ' deg'))
    lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


def build_parser():
    """Return the argparse parser of ``descent``."""
    parser = _common.new_parser(NAME, __doc__)
    _common.add_case_options(parser, cases=('below', 'tri_pendulum'))
    d = parser.add_argument_group('descent (the start length is --cable-length or --length)')
    d.add_argument('--to-length', type=_common.finite_float,
                   help='end cable length, m (default twice the start)')
    d.add_argument('--to-eta', type=_common.finite_float,
                   help='end length as eta: l/h2 (Case III) or l/L2 (Case II) of the start '
                        'absorber')
    d.add_argument('--mode', default='den_hartog', choices=tuning.RETUNE_MODES,
                   help='retune mode of the live node (default %(default)s)')
    d.add_argument('--forcing', default='resonant', choices=descent.FORCINGS,
                   help='resonant: the force follows sqrt(g/l); fixed: --n / '
                        '--force-frequency; free: an initial swing (default %(default)s)')
    d.add_argument('--speed', type=_common.finite_float, default=descent.DEFAULT_SPEED,
                   help='hoist speed, m/s (default %(default)s)')
    d.add_argument('--acceleration', type=_common.finite_float,
                   default=descent.DEFAULT_ACCELERATION,
                   help='hoist acceleration, m/s^2 (default %(default)s)')
    d.add_argument('--mass-speed', type=_common.finite_float,
                   default=descent.DEFAULT_MASS_SPEED,
                   help='speed of the moving absorber mass, m/s (default %(default)s)')
    d.add_argument('--length-step', type=_common.finite_float,
                   default=descent.DEFAULT_LENGTH_STEP,
                   help='cable-length bin of retuning, m (default %(default)s)')
    d.add_argument('--hold-before', type=_common.finite_float, default=0.0,
                   help='seconds at the start length first (default 0)')
    d.add_argument('--hold-after', type=_common.finite_float,
                   help='seconds at the end length (default three swing periods)')
    d.add_argument('--step', type=_common.finite_float, default=integrate.DEFAULT_STEP,
                   help='RK4 sub-step, s (default %(default)s, the live node)')
    d.add_argument('--start', choices=descent.STARTS,
                   help='steady (linear steady state; default when forced) or rest')
    d.add_argument('--initial-angle', type=_common.finite_float, default=0.05,
                   help='rest start tilt, rad (default %(default)s)')
    d.add_argument('--no-tune-start', dest='tune_start', action='store_false',
                   help='start both absorbers as given instead of tuned by --mode')
    d.add_argument('--window', type=_common.finite_float,
                   help='envelope window, s (default the longest swing period)')
    _common.add_output_options(parser, NAME, plot_option=True)
    return parser


@_exits.guarded(cure=CURE)
def main(argv=None):
    """Entry point of ``descent``."""
    args = _common.parse_command_args(build_parser(), argv)
    return command(**args)


if __name__ == '__main__':
    sys.exit(main())
