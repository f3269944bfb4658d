r"""
2-D maps of the steady swing amplitude of the payload and the absorber over two inputs.

Linear and nonlinear (every point of the grid integrated at once by the batch RK4). Axes
are paper groups (mu, eta, gamma, n, d1, d2, f1, lam: those of the case) or, for a crane
given in physical units, its physical inputs (cable_length, arm_length, ...,
force_frequency, n); a physical crane mapped over group axes keeps its scale (cable length
and suspended mass). ``--case`` takes the paper's case number (none, 1, 2, 3) or the
absorber kind (cable, below, tri_pendulum).

Usage::

    map                                                   # Case III: eta x mu at n = 1
    map --case 3 --x eta 6 30 40 --y mu 0.005 0.3 30 --gamma-rule corrected
    map --case 2 --x eta 0.5 2 40 --y mu 0.01 0.3 30 --d2 0.1 --f1 0.002    # Fig 8a/b
    map --case 1 --x eta 0.5 5 30 --y n 0.5 1.5 40 --mu 0.75 --method linear # Fig 5c/d
    map --case 3 --payload-mass 850 --cable-length 20 --arm-mass 50 --side-arm-length 2 \
        --x cable_length 15 40 26 --y arm_length 2.2 3.2 21
    map --case 3 --x wind_heading_deg 0 90 7 --y absorber_heading_deg 0 90 7   # spatial
    map --case 3 --x wind_heading_deg 0 90 7 --y n 0.8 1.2 9 --second-unit

Spatial maps: an axis or option of the spatial crane (wind_heading_deg: the side force's
heading in the horizontal plane, degrees from the trolley axis x towards y;
absorber_heading_deg: the tri-pendulum unit's plane; second_unit 0/1: a second identical
unit at +90 degrees; follower 0/1: the force follower or horizontal; or --wind-heading,
--absorber-heading, --second-unit held) makes the map spatial, and so does --spatial (the
planar crane at heading 0, in space). A spatial map's CSV has the payload's amplitude
radially (its largest swing angle from the vertical: the payload columns) and per axis
(the _x and _y columns: along x the angle th, along y the asin of the cable direction's y
component), the absorber's and the second unit's; the PNG shows the payload amplitude --show
chooses (radial, x or y). Absorber heading and second unit apply to the tri-pendulum (case 3)
only.

Writes ``map.csv`` (one row per grid point, amplitudes in rad; written as the chunks
arrive, in order, so that no whole map is held) and ``map.png`` (of a map over 500 points
on an axis, every k-th row and column) into ``--out`` (default out/map/); ``--json`` prints
ranges, the best point and timings.
"""

import sys

from crane_absorber import cases, linear
from crane_absorber.errors import check_band, check_non_negative, check_positive, ParameterError
from crane_absorber.errors import check_choice
from crane_absorber.studies import maps, spatial_maps, steady
from crane_absorber.tools import _common
from crane_absorber.tools import _exits
import numpy as np

NAME = 'map'

CURE = ('a smaller --f1 (or --force-amplitude) or more --steps-per-period keeps the swing '
        'bounded')
"""What a runaway swing's ``ERROR:`` line suggests."""


STEP_COST_S = 1e-6
"""
Seconds one RK4 step of one grid point costs in the batch integration (about 1e-6 s, the
baseline included, measured on a 400-point map; an order of magnitude for the estimate).
"""

LINEAR_COST_S = 2e-5
"""Seconds of the linear steady amplitudes of one grid point (an order of magnitude)."""

POINT_BYTES = 8 * 2 * 16
"""Bytes a grid point in a chunk holds (two 16-float states, float64; an estimate)."""


def _axis_parts(spec_text, label):
    """Return the checked ``(name, low, high, count)`` of an axis (nothing allocated)."""
    try:
        name, low, high, count = spec_text
        low, high, count = float(low), float(high), int(count)
    except (TypeError, ValueError):
        raise _common.InputError(f'--{label} {" ".join(map(str, spec_text))}: expected NAME LO '
                                 'HI COUNT') from None
    if count < 1 or not (np.isfinite(low) and np.isfinite(high)):
        raise _common.InputError(f'--{label}: COUNT >= 1 and finite LO, HI')
    if count > 1:
        try:
            check_band(f'--{label}', (low, high), positive=False)
        except ParameterError:
            raise _common.InputError(f'--{label} {name}: expected LO < HI, got {low:g} '
                                     f'{high:g}') from None
    return name.replace('-', '_'), low, high, count


def _axis(spec_text, label):
    name, low, high, count = _axis_parts(spec_text, label)
    return name, np.linspace(low, high, count)


SPATIAL_STEP_COST_S = STEP_COST_S * spatial_maps.COST_FACTOR
"""Seconds of one spatial RK4 step of one grid point (about 1e-5 s: twice the angles, a 4x4
mass matrix, the per-axis trackers; an order of magnitude)."""

SPATIAL_LINEAR_COST_S = 1e-4
"""Seconds of a spatial point's build and linear amplitudes, the baseline's included (an
order of magnitude: about 7e-5 s measured)."""


def check_size(x_count, y_count, method, settle, measure, steps_per_period, chunk,
               force_size=False, spatial=False):
    """
    Refuse a map whose estimated memory or time is over the limits (:func:`_common.check_size`).

    Memory: the two axes and a chunk of points; time: every point's linear amplitudes and,
    unless ``method`` is 'linear', its (settle + measure) * steps_per_period RK4 steps, each
    at :data:`STEP_COST_S` (a spatial map's at :data:`SPATIAL_STEP_COST_S`).
    """
    nx, ny = _common.count(x_count), _common.count(y_count)
    points = nx * ny
    steps = 0.0 if method == 'linear' else points * (settle + measure) * steps_per_period
    step_cost = SPATIAL_STEP_COST_S if spatial else STEP_COST_S
    linear_cost = SPATIAL_LINEAR_COST_S if spatial else LINEAR_COST_S
    seconds = steps * step_cost + (points * linear_cost if method != 'nonlinear' else 0.0)
    memory = 8.0 * (nx + ny) + POINT_BYTES * (2 if spatial else 1) * min(
        points, _common.count(chunk))
    _common.check_size(f'a {"spatial " if spatial else ""}map of {x_count} x {y_count} = '
                       f'{points:.3g} points'
                       + (f', {steps:.3g} {"spatial " if spatial else ""}RK4 steps'
                          if steps else ''), memory, seconds,
                       force_size, 'fewer points, --settle, --measure or --steps-per-period')


def _spec_for_axes(spec, names):
    """Return the spec whose inputs include both axes (a physical crane over groups: groups)."""
    if all(n in spec.names() for n in names):
        return spec
    if spec.mode == 'physical':
        groups = spec.as_groups()
        if all(n in groups.names() for n in names):
            return groups
        raise _common.InputError(f'axes {names[0]} and {names[1]}: give two physical inputs '
                                 f'({", ".join(spec.names())}) or two groups '
                                 f'({", ".join(groups.names())}) of case {spec.case}')
    bad = [n for n in names if n not in spec.names()]
    raise _common.InputError(f'axis {", ".join(bad)}: not an input of case {spec.case} '
                             f'(axes: {", ".join(spec.names())})')


def _inputs(spec, x, y, gamma_rule):
    """Return the spec of the axes, its builder and the held inputs of a map."""
    spec = _spec_for_axes(spec, tuple(n for n in (x[0], y[0])
                                      if n not in spatial_maps.SPATIAL_INPUTS))
    fixed = {k: spec.inputs[k] for k in spec.names()
             if k not in (x[0], y[0]) and spec.inputs.get(k) is not None}
    if gamma_rule is not None:
        if spec.kind != 'tri_pendulum' or spec.mode != 'groups':
            raise _common.InputError('--gamma-rule applies to Case III in paper groups')
        if 'gamma' in (x[0], y[0]):
            raise _common.InputError('--gamma-rule sets gamma: it cannot be a map axis too')
        held = {k: v for k, v in spec.inputs.items() if k in ('mu', 'eta')}
        fixed.pop('gamma', None)
        fixed['gamma'] = maps.with_fixed(dict(held, gamma=maps.gamma_rule(gamma_rule)))['gamma']
    return spec, _builder(spec), fixed


def _builder(spec):
    """
    Return the spec's builder; for a crane in groups, with the batch of the paper's cases.

    The batch (:func:`crane_absorber.cases.batch_from_groups`) builds a chunk's points at
    once, with the numbers of ``spec.build(**point)``; a point it does not surely accept,
    or inputs it does not take, are built one by one (their error texts).
    """
    build = spec.builder()
    if spec.mode != 'groups':
        return build

    def batch(inputs, size):
        if set(inputs) - set(spec.names()):
            return None
        values = _common._group_kwargs(spec.kind, dict(spec.inputs, **inputs))
        return cases.batch_from_groups(spec.kind, values, size)
    build.batch = batch
    return build


def run(spec, x, y, *, method='both', gamma_rule=None, settle=steady.DEFAULT_PERIODS_SETTLE,
        measure=steady.DEFAULT_PERIODS_MEASURE,
        steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=maps.DEFAULT_CHUNK,
        progress=None, executor=None, spatial=None):
    """
    Return the spec and the :class:`~crane_absorber.studies.maps.MapResult` over two axes.

    ``spatial``: the held spatial inputs of a spatial map (a dict, maybe empty), or None for
    a planar map (unless an axis is spatial).
    """
    spec, builder, fixed = _inputs(spec, x, y, gamma_rule)
    if spatial is not None or spatial_maps.is_spatial((x[0], y[0])):
        return spec, spatial_maps.spatial_map(
            builder, x, y, dict(fixed, **(spatial or {})), method=method,
            periods_settle=settle, periods_measure=measure,
            steps_per_period=steps_per_period, chunk=chunk, progress=progress,
            executor=executor)
    return spec, maps.steady_map(builder, x, y, fixed, method=method, periods_settle=settle,
                                 periods_measure=measure, steps_per_period=steps_per_period,
                                 chunk=chunk, progress=progress, executor=executor)


def stream(spec, x, y, csv_path, *, method='both', gamma_rule=None,
           settle=steady.DEFAULT_PERIODS_SETTLE, measure=steady.DEFAULT_PERIODS_MEASURE,
           steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=maps.DEFAULT_CHUNK,
           progress=None, executor=None, preview=True, spatial=None):
    """
    Compute a map over two axes, writing its CSV as the chunks arrive; hold no whole map.

    ``spatial`` as in :func:`run` (a spatial map: :func:`crane_absorber.studies.
    spatial_maps.stream_spatial_map`).

    Returns ``(spec, info, stats, preview)``: the spec of the axes, the
    :class:`~crane_absorber.studies.maps.MapInfo`, the :class:`~crane_absorber.studies.maps.
    MapStats` of the summary and the :class:`~crane_absorber.studies.maps.MapPreview` of
    the figure (None without ``preview``).
    """
    spec, builder, fixed = _inputs(spec, x, y, gamma_rule)
    in_space = spatial is not None or spatial_maps.is_spatial((x[0], y[0]))
    stats = maps.MapStats(x, y)
    preview_type = spatial_maps.SpatialMapPreview if in_space else maps.MapPreview
    shown = preview_type(x, y, PREVIEW_CELLS) if preview else None
    streamer = maps.stream_map
    if in_space:
        streamer = spatial_maps.stream_spatial_map
        fixed = dict(fixed, **(spatial or {}))
    with _common.CsvStream(csv_path) as table:
        def on_part(part):
            table.write(maps.part_columns(part, x, y))
            stats(part)
            if shown is not None:
                shown(part)

        info = streamer(builder, x, y, fixed, on_part=on_part, method=method,
                        periods_settle=settle, periods_measure=measure,
                        steps_per_period=steps_per_period, chunk=chunk, progress=progress,
                        executor=executor)
        table.finish()
    return spec, info, stats, shown


PREVIEW_CELLS = 500
"""Rows and columns of a map the figure shows at most (every k-th of a larger map)."""


def _title(spec, result, preview=None, measure=None):
    held = ', '.join(f'{k} = {v:.4g}' if isinstance(v, float) else f'{k}: {v}'
                     for k, v in result.fixed.items())
    shown = '' if preview is None or preview.whole else (
        f'; every {preview.kx}th column and {preview.ky}th row shown')
    space = '' if measure is None else (
        f'spatial, payload {"radially" if measure == "radial" else "along " + measure}, ')
    return (f'steady amplitudes, case {spec.case} ({space}{spec.mode}, force '
            f'{spec.inputs["direction"]}, damping {spec.inputs["damping_mode"]}); {held}'
            f'{shown}')


def edge_warnings(info, stats):
    """
    Return a warning for each smallest payload amplitude on the edge of the grid.

    An axis of three values or more whose smallest amplitude lies at its first or last value
    has its minimum there or beyond: the map does not show the optimum. (Of one or two values
    every point is an edge: not flagged.)
    """
    found = {}
    for nonlinear, label in ((False, 'linear'), (True, 'nonlinear')):
        if nonlinear not in stats.best:
            continue
        bx, by, amp = stats.best[nonlinear]
        if not amp == amp:
            continue
        edges = []
        for name, values, at in ((info.x_name, info.x, bx), (info.y_name, info.y, by)):
            values = np.asarray(values, dtype=float)
            if values.size >= 3 and at in (values[0], values[-1]):
                side = 'lowest' if at == values[0] else 'highest'
                edges.append(f'{name} = {at:.4g} ({side} of its axis)')
        if edges:
            found.setdefault(' and '.join(edges), []).append(label)
    return [f'the smallest {" and ".join(labels)} payload amplitude is on the edge of the '
            f'grid, at {where}: the optimum may lie beyond; widen that axis'
            for where, labels in found.items()]


def amplitude_warnings(doc, limit=linear.SMALL_ANGLE_LIMIT):
    """Return a warning when the linear amplitudes of a map exceed ``limit`` rad."""
    out = []
    for name in ('linear_payload', 'linear_absorber'):
        span = doc['ranges'].get(name)
        if span is not None and span['max'] is not None and span['max'] > limit:
            out.append(f'{name.replace("_", " ")} amplitudes up to '
                       f'{np.degrees(span["max"]):.3g} deg, over {np.degrees(limit):.3g} '
                       f'deg: {linear.BEYOND_SMALL_ANGLE}; trust the nonlinear columns there')
    return out


def _check_run_options(settle, measure, steps_per_period, chunk):
    """Check the integration and chunk options as the study will (before any output)."""
    check_non_negative('periods_settle', settle)
    check_positive('periods_measure', measure)
    check_positive('steps_per_period', steps_per_period)
    check_positive('chunk', chunk)


def summary(info, stats):
    """JSON-ready ranges, best points, counts and timings of a map (its MapInfo, MapStats)."""
    doc = {'x': {'name': info.x_name, 'values': info.x},
           'y': {'name': info.y_name, 'values': info.y},
           'fixed': dict(info.fixed), 'points': int(info.points),
           'invalid': stats.invalid, 'diverged': stats.diverged,
           'over_the_top': stats.over_the_top,
           'rejections': info.reasons, 'step_s': info.step, 't_end_s': info.t_end,
           'elapsed_s': info.elapsed, 'ranges': {}}
    for name, span in stats.ranges.items():
        if span is not None:
            doc['ranges'][name] = {'min': span[0], 'max': span[1]}
    for label, nonlinear in (('best_linear', False), ('best_nonlinear', True)):
        if nonlinear in stats.best:
            bx, by, amp = stats.best[nonlinear]
            doc[label] = {info.x_name: bx, info.y_name: by, 'payload': amp}
    if stats.ratio is not None:
        doc['nonlinear_over_linear'] = {'min': stats.ratio[0], 'max': stats.ratio[1]}
    return doc


def command(out_dir=None, force=False, json_output=False, progress=False, x=None, y=None,
            method='both', gamma_rule=None, settle=steady.DEFAULT_PERIODS_SETTLE,
            measure=steady.DEFAULT_PERIODS_MEASURE,
            steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=maps.DEFAULT_CHUNK,
            name=NAME, plot=True, out=None, err=None, workers=None, scheduler=None,
            force_size=False, spatial=False, wind_heading=None, absorber_heading=None,
            second_unit=False, measure_shown='radial', **case_options):
    """Check the inputs, compute the map, write CSV/PNG, print a summary (or JSON); 0 or 1."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    try:
        spec = _common.build_case(case_options)
        if x is None:
            x = ('eta', 6.0, 30.0, 25) if spec.kind == 'tri_pendulum' else (
                'eta', 0.5, 2.0, 25)
            if spec.kind == 'none':
                x = ('n', 0.5, 1.5, 41)
        if y is None:
            y = ('mu', 0.01, 0.3, 20) if spec.kind != 'none' else ('d1', 0.01, 0.1, 10)
        x_parts, y_parts = _axis_parts(x, 'x'), _axis_parts(y, 'y')
        check_choice('method', method, maps.METHODS)
        check_choice('measure', measure_shown, spatial_maps.MEASURES)
        _check_run_options(settle, measure, steps_per_period, chunk)
        held = {k: v for k, v in (('wind_heading_deg', wind_heading),
                                  ('absorber_heading_deg', absorber_heading),
                                  ('second_unit', 1.0 if second_unit else None))
                if v is not None}
        in_space = (bool(spatial) or bool(held)
                    or spatial_maps.is_spatial((x_parts[0], y_parts[0])))
        held_spatial = held if in_space else None
        check_size(x_parts[3], y_parts[3], method, settle, measure, steps_per_period, chunk,
                   force_size, in_space)
        x_axis, y_axis = _axis(x, 'x'), _axis(y, 'y')
        if x_axis[0] == y_axis[0]:
            raise _common.InputError(f'--x and --y are both {x_axis[0]}')
        for axis in (x_axis, y_axis):
            if axis[0] in held:
                raise _common.InputError(f'{axis[0]} is an axis: it cannot be held too')
        _inputs(spec, x_axis, y_axis, gamma_rule)        # the axes of the case, the rule
        if in_space:
            spatial_maps.check_spatial(spec.kind, dict((x_axis, y_axis)), held)
        _common.check_execution(workers, scheduler)
        files = [f'{name}.csv'] + ([f'{name}.png'] if plot else [])
        paths = _common.output_paths(out_dir, NAME, files, force)
        given = spec.mode
        _common.make_directory(paths[files[0]].parent)
        with _common.executor(workers, scheduler, err=err) as runner, \
                _common.progress_bar(NAME, progress, err) as bar:
            spec, result, stats, preview = stream(
                spec, x_axis, y_axis, paths[f'{name}.csv'], method=method,
                gamma_rule=gamma_rule, settle=settle, measure=measure,
                steps_per_period=steps_per_period, chunk=chunk, progress=bar,
                executor=runner, preview=plot, spatial=held_spatial)
        _common.record_outputs(paths)
        if plot:
            from crane_absorber.plotting import studies as study_plots

            shown = preview.result(result, stats.best)
            if in_space:
                shown = shown.measure(measure_shown)
            study_plots.map_figure(shown, paths[f'{name}.png'],
                                   _title(spec, shown, preview,
                                          measure_shown if in_space else None))
            _common.record_outputs(paths)
    except _common.STUDY_ERRORS as exc:
        print(f'ERROR: {exc}', file=err)
        return 1
    except KeyboardInterrupt:
        print('interrupted: the chunks not yet done were cancelled', file=err)
        return _common.INTERRUPTED
    doc = summary(result, stats)
    doc.update(spec.summary())
    doc['warnings'] += edge_warnings(result, stats) + amplitude_warnings(doc)
    if doc['over_the_top']:
        doc['warnings'].append(f"{doc['over_the_top']} amplitudes over the top (beyond 180 "
                               'deg): those bodies rotate, the force is beyond what the model '
                               'can carry there; a smaller --f1 (or --force-amplitude)')
    if doc['diverged']:
        doc['warnings'].append(f"{doc['diverged']} of {result.points} points diverged (a swing "
                               'ran away: their nonlinear amplitudes are empty, NaN in the CSV); '
                               + CURE)
    doc.update(case=spec.case, mode=spec.mode, input_mode=given, crane=spec.describe(),
               notes=spec.notes, spatial=in_space,
               method=method, files={k: str(v) for k, v in paths.items()})
    if json_output:
        _common.print_json(doc, out)
        return 0
    lines = [spec.describe()] + [f'note: {n}' for n in spec.notes]
    lines.append(f'{result.x_name} ({result.x.size}) x {result.y_name} ({result.y.size}) = '
                 f'{result.points} points, {doc["invalid"]} rejected, {doc["diverged"]} '
                 'diverged; ' + ', '.join(f'{k} {v:.2f} s' for k, v in result.elapsed.items()))
    if in_space:
        lines.append('spatial map: the payload radially (payload columns) and along x and y '
                     f'(_x, _y columns); the figure shows it {measure_shown}'
                     + ('' if measure_shown == 'radial' else ' (along that axis)'))
    for key, label in (('best_linear', 'linear'), ('best_nonlinear', 'nonlinear')):
        if key in doc and doc[key]['payload'] == doc[key]['payload']:
            best = doc[key]
            lines.append(f'smallest payload amplitude ({label}): '
                         f'{np.degrees(best["payload"]):.4g} deg at {result.x_name} = '
                         f'{best[result.x_name]:.4g}, {result.y_name} = {best[result.y_name]:.4g}')
    if 'nonlinear_over_linear' in doc:
        r = doc['nonlinear_over_linear']
        lines.append(f'nonlinear / linear payload amplitude: {r["min"]:.4f} .. {r["max"]:.4f}')
    lines += _common.warning_lines(doc['warnings'])
    for text, count in list(result.reasons.items())[:3]:
        lines.append(f'rejected {count} points: {text}')
    lines += [f'wrote {p}' for p in paths.values()]
    print('\n'.join(lines), file=out)
    return 0


def build_parser():
    """Return the argparse parser of ``map``."""
    parser = _common.new_parser(NAME, __doc__)
    _common.add_case_options(parser)
    m = parser.add_argument_group('map')
    m.add_argument('--x', nargs=4, metavar=('NAME', 'LO', 'HI', 'COUNT'),
                   help='column axis (default: eta; the payload alone: n)')
    m.add_argument('--y', nargs=4, metavar=('NAME', 'LO', 'HI', 'COUNT'),
                   help='row axis (default: mu; the payload alone: d1)')
    m.add_argument('--method', default='both', choices=maps.METHODS,
                   help='linear, nonlinear or both (default)')
    m.add_argument('--gamma-rule', choices=('paper', 'corrected'),
                   help='Case III: gamma from this Den Hartog rule at every point')
    s = parser.add_argument_group(
        'spatial map (any of these, or a spatial axis, makes the map spatial)')
    s.add_argument('--spatial', action='store_true',
                   help='map the crane in space (at the headings below, default 0)')
    s.add_argument('--wind-heading', type=float, metavar='DEG',
                   help="the side force's heading, degrees from the trolley axis x towards y")
    s.add_argument('--absorber-heading', type=float, metavar='DEG',
                   help="case 3: the heading of the tri-pendulum unit's plane, degrees")
    s.add_argument('--second-unit', action='store_true',
                   help='case 3: a second identical unit at the heading + 90 degrees')
    s.add_argument('--show', dest='measure_shown', default='radial',
                   choices=spatial_maps.MEASURES,
                   help='the payload amplitude the PNG shows: radial (default), x or y '
                        '(the CSV has all three)')
    _common.add_integration_options(m, steady.DEFAULT_PERIODS_SETTLE,
                                    steady.DEFAULT_PERIODS_MEASURE,
                                    steady.DEFAULT_STEPS_PER_PERIOD)
    _common.add_execution_options(parser, maps.DEFAULT_CHUNK, 'grid points')
    _common.add_output_options(parser, NAME, plot_option=True)
    return parser


@_exits.guarded(cure=CURE)
def main(argv=None):
    """Entry point of ``map``."""
    args = _common.parse_command_args(build_parser(), argv)
    return command(**args)


if __name__ == '__main__':
    sys.exit(main())
