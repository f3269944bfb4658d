"""
Analyse a recorded run: swing metrics per body, hoist profile, commands.

Reads a bag of the crane_absorber node, or any rosbag2 MCAP that holds a
sensor_msgs/msg/JointState topic, without a running ROS graph, and prints per body (every
joint but the hoist, plus the baseline channel) the peak and RMS swing, the envelope, the
dominant frequencies, the reduction of the payload swing against the baseline, the hoist
profile, the amplitude against the cable length, the commands received and rejected and the
parameter changes (``/parameter_events``: time, name, old value where the bag knows it -> new).

Usage::

    analyze sample                               # the sample bag installed with the package
    analyze bags/sample --json result.json       # also the summary as JSON ('-': stdout only)
    analyze bags/sample --csv out/csv --plots out/plots [--force]

Existing output files are not overwritten without --force. A recording that was killed
before it was closed must be repaired first: ``salvage BAG``.
"""

import json
import math
from pathlib import Path
import sys

from crane_absorber import bags
from crane_absorber import errors
from crane_absorber.bags import analysis
from crane_absorber.tools import _args, _exits, _share
from crane_absorber.tools._share import BAG_HELP

_TABLE_COMMANDS = 20
#: Longest echo of a node's message (the last rejection of a report) in the table.
_TABLE_MESSAGE = 200
#: The node's read-only mirrors of the absorber fields in use (``ros/parameters.py``): the
#: simulation sets them itself, up to twice a second, so the table counts them apart.
_MIRRORS = 'tuning.active.'


def _number(value, digits=4):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    return f'{value:.{digits}g}'


def _percent(value):
    if value is None or not math.isfinite(value):
        return '-'
    return f'{100.0 * value:.1f} %'


def _db(value):
    return '-' if not math.isfinite(value) else f'{value:+.1f} dB'


class _Angles:
    """How the table shows angles: rad (SI, the default) or deg (``--degrees``)."""

    def __init__(self, degrees=False):
        self.unit = 'deg' if degrees else 'rad'
        self.scale = 180.0 / math.pi if degrees else 1.0

    def __call__(self, value, digits=4):
        return _number(None if value is None else value * self.scale, digits)


def format_table(result, degrees=False):
    """
    Return the human-readable report of an :class:`~crane_absorber.bags.analysis.Analysis`.

    ``degrees`` shows the angles in degrees (the analysis itself stays in radians).
    """
    angle = _Angles(degrees)
    lines = [f'Bag {result.path}: JointState {errors.cut(result.joint_topic)}, '
             f'{result.duration:.2f} s '
             f'(time: {result.time_description})', '']
    header = (f'{"body":<26} {"role":<16} {"samples":>8} {"peak":>9} {"rms":>9} '
              f'{"env max":>9} {"env mean":>9} {"env final":>9}  dominant Hz (amplitude)')
    lines += [f'Swing ({angle.unit}; envelope = sliding peak of |angle|)', header,
              '-' * len(header)]
    for body in result.bodies:
        dominant = ', '.join(f'{p.frequency:.4g} ({angle(p.amplitude, 3)})'
                             for p in body.dominant)
        lines.append(
            f'{body.name[:26]:<26} {body.role:<16} {body.samples:>8} {angle(body.peak):>9} '
            f'{angle(body.rms):>9} {angle(body.envelope_max):>9} '
            f'{angle(body.envelope_mean):>9} {angle(body.envelope_final):>9}  '
            f'{dominant or "-"}')
        recorded = body.recorded_amplitude
        if recorded and body.angle is not None:
            lines.append(f'{"":<26} recorded {errors.cut(recorded["topic"])}: max '
                         f'{angle(recorded["max"])}, mean {angle(recorded["mean"])}, '
                         f'final {angle(recorded["final"])}')
    lines += _reduction_lines(result)
    lines += _orbit_lines(result, angle)
    lines += _hoist_lines(result, angle)
    lines += _command_lines(result)
    lines += _parameter_lines(result)
    for note in result.notes:
        lines.append(f'Note: {note}')
    return '\n'.join(lines)


def _reduction_lines(result):
    """Return the report lines of the payload swing reduction."""
    payload = result.body('payload')
    lines = ['']
    if payload is not None and payload.reduction is not None:
        r = payload.reduction
        lines.append(f'Reduction of the payload swing against the baseline ({r.compared} vs '
                     f'{r.reference}):')
        lines.append(f'  peak {_percent(r.peak)} ({_db(r.peak_db)}), mean {_percent(r.mean)} '
                     f'({_db(r.mean_db)}), final {_percent(r.final)}')
    else:
        lines.append('Reduction: no baseline channel (or no payload joint) in this bag')
    for axis, r in sorted(result.axis_reductions.items()):
        lines.append(f'  along {axis} ({r.compared} vs {r.reference}): peak {_percent(r.peak)} '
                     f'({_db(r.peak_db)}), mean {_percent(r.mean)} ({_db(r.mean_db)}), final '
                     f'{_percent(r.final)}')
    return lines


def _orbit_lines(result, angle):
    """Return the report lines of the sway in both axes (spatial bags only)."""
    sway = result.orbit
    if sway is None:
        return []
    unit = angle.unit
    headings = ', '.join(f'{h:.0f}: {angle(a)}' for h, a in sway.by_heading)
    return ['', 'Sway in both axes (payload; swing radius = the cable angle from the vertical):',
            f'  radius peak {angle(sway.radius_peak)} {unit}, final '
            f'{angle(sway.radius_final)} {unit}; principal axis {sway.heading:.1f} deg from x '
            f'towards y, ellipticity {sway.ellipticity:.3f} (0: one plane, 1: a circular '
            f'whirl)',
            f'  final peak along x {angle(sway.axis_peak["x"])} {unit}, along y '
            f'{angle(sway.axis_peak["y"])} {unit}',
            f'  final peak by heading (deg: {unit}): {headings}']


def _hoist_lines(result, angle):
    """Return the report lines of the hoist profile and the amplitude against length."""
    hoist = result.hoist
    lines = ['']
    if hoist is not None:
        lines.append(
            f'Hoist ({hoist.joint}): {hoist.length_start:.3f} m -> {hoist.length_end:.3f} m '
            f'(min {hoist.length_min:.3f}, max {hoist.length_max:.3f}), travel '
            f'{hoist.travel:.3f} m, max speed {hoist.max_speed:.3f} m/s, moving '
            f'{hoist.moving_time:.1f} s in {hoist.moves_total} move(s)')
        for t0, t1, l0, l1 in hoist.moves[:10]:
            lines.append(f'  {t0:9.2f} s - {t1:9.2f} s: {l0:.3f} m -> {l1:.3f} m')
        if result.amplitude_vs_length and len(result.amplitude_vs_length) > 1:
            names = [b.name for b in result.bodies]
            lines += ['', f'Mean envelope against cable length ({angle.unit})',
                      f'{"length (m)":<17} {"samples":>8} ' +
                      ' '.join(f'{n[:16]:>16}' for n in names)]
            for item in result.amplitude_vs_length:
                lines.append(f'{item.length_low:7.3f}-{item.length_high:<9.3f} '
                             f'{item.samples:>8} ' + ' '.join(
                                 f'{angle(item.amplitude.get(n)):>16}' for n in names))
    else:
        lines.append('Hoist: no hoist joint in this bag')
    return lines


def _command_lines(result):
    """Return the report lines of the commands received and rejected."""
    lines = ['']
    counts = result.command_counts()
    if counts:
        lines.append(f'Commands received: {len(result.commands)} ({_counted(counts)})')
        for c in result.commands[:_TABLE_COMMANDS]:
            lines.append(f'  {c.t:9.3f} s  {errors.cut(c.topic)}: {errors.shown(c.value)}')
        if len(result.commands) > _TABLE_COMMANDS:
            lines.append(f'  ... {len(result.commands) - _TABLE_COMMANDS} more (see --json '
                         f'or --csv)')
    else:
        lines.append('Commands received: none recorded')
    if result.rejections:
        lines.append(f'Commands rejected: {result.rejected_total}')
        for r in result.rejections[:_TABLE_COMMANDS]:
            sources = ', '.join(f'{errors.cut(k)} {v}' for k, v in sorted(r.sources.items()))
            lines.append(f'  {r.t:9.3f} s  {r.count} rejected ({sources or "?"}); last: '
                         f'{errors.cut(r.last, _TABLE_MESSAGE)}')
    else:
        lines.append('Commands rejected: none reported')
    return lines


def _counted(counts, most=_TABLE_COMMANDS):
    """Return ``name n, ...`` of a ``{name: count}``, sorted, each name bounded, ``most`` shown."""
    listed = ', '.join(f'{errors.cut(name)} {n}' for name, n in sorted(counts.items())[:most])
    more = len(counts) - most
    return listed + (f' and {more} more' if more > 0 else '')


def _parameter_lines(result):
    """Return the report lines of the parameter changes (``/parameter_events``)."""
    changes = result.parameter_changes
    initial = _initial_lines(result.initial_parameters)
    if not changes:
        return ['Parameter changes: none recorded'] + initial
    counts = result.parameter_counts()
    lines = [f'Parameter changes: {len(changes)} ({_counted(counts)})'] + initial
    several = len({c.node for c in changes}) > 1
    listed = [c for c in changes if not c.name.startswith(_MIRRORS)]
    for c in listed[:_TABLE_COMMANDS]:
        name = f'{errors.cut(c.node)} {errors.cut(c.name)}' if several else errors.cut(c.name)
        old = errors.shown(c.old) if c.old_known else '?'
        if c.kind == 'new':
            text = f'{errors.shown(c.value)} (new)'
        elif c.kind == 'deleted':
            text = f'{old} -> (deleted)'
        else:
            text = f'{old} -> {errors.shown(c.value)}'
        lines.append(f'  {c.t:9.3f} s  {name}: {text}')
    more = len(listed) - _TABLE_COMMANDS
    mirrored = len(changes) - len(listed)
    if more > 0 or mirrored:
        left = [f'{more} more'] if more > 0 else []
        if mirrored:
            left.append(f'{mirrored} of the read-only {_MIRRORS}* mirrors')
        lines.append(f'  ... {" and ".join(left)} (see --json)')
    return lines


def _initial_lines(initial):
    """Return the line counting the parameters' values at the start of the recording."""
    if not initial:
        return []
    nodes = len({p.node for p in initial})
    of = f' of {nodes} nodes' if nodes > 1 else ''
    return [f'  initial values: {len(initial)} parameters{of} at {initial[0].t:.3f} s '
            f'(not changes; see --json)']


def _taken(directory, names):
    """Return the files among ``names`` that already exist in ``directory``."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        return [str(directory)]
    return [str(directory / n) for n in names if (directory / n).exists()]


def command(path, topic=None, json_path=None, csv_dir=None, plots_dir=None, force=False,
            window=None, peaks=3, length_bins=20, time_base='auto', hoist_joint='hoist',
            out=None, err=None, degrees=False):
    """
    Analyse one bag and write the requested outputs; return 0, or 1 after ``ERROR:``.

    ``degrees`` shows angles in degrees in the table and the plots; JSON and CSV stay SI.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err

    def fail(message):
        print(_exits.one_line(f'ERROR: {message}'), file=err)
        return 1

    try:
        path = _share.find_bag(path)
    except bags.BagError as exc:
        return fail(str(exc))
    if not Path(path).exists():
        return fail(f'no bag at {errors.cut(path, 300)}')
    if not force:
        taken = []
        if json_path not in (None, '-') and Path(json_path).exists():
            taken.append(str(json_path))
        if csv_dir is not None:
            taken += _taken(csv_dir, analysis.CSV_FILES)
        if plots_dir is not None:
            from crane_absorber.plotting.telemetry import PLOT_FILES
            taken += _taken(plots_dir, PLOT_FILES)
        if taken:
            return fail(f'{", ".join(taken)} already exist(s); use --force to overwrite')
    try:
        result = analysis.analyze_bag(path, joint_topic=topic, time_base=time_base,
                                      window=window, peaks=peaks, length_bins=length_bins,
                                      hoist_joint=hoist_joint)
    except bags.BagError as exc:
        return fail(bags.error_message(exc, path, 'analyze'))
    except analysis.AnalysisError as exc:
        return fail(str(exc))
    except (ValueError, OSError) as exc:
        return fail(f'cannot analyse {errors.cut(path, 300)}: {errors.cut(exc, 300)}')
    for note in result.notes:
        if isinstance(note, bags.BagWarning):  # also a note of the table and the JSON
            print(f'WARNING: {note}', file=err)
    try:
        if json_path == '-':
            json.dump(result.to_dict(), out, indent=2, allow_nan=False)
            out.write('\n')
        else:
            print(format_table(result, degrees=degrees), file=out)
        if json_path not in (None, '-'):
            Path(json_path).parent.mkdir(parents=True, exist_ok=True)
            with open(json_path, 'w', encoding='utf-8') as stream:
                json.dump(result.to_dict(), stream, indent=2, allow_nan=False)
                stream.write('\n')
            print(f'wrote {json_path}', file=err)
        if csv_dir is not None:
            written = analysis.write_csv(result, csv_dir)
            print(f'wrote {len(written)} CSV files to {csv_dir}', file=err)
        if plots_dir is not None:
            from crane_absorber.plotting import telemetry as plots
            written = plots.save_all(result, plots_dir, degrees=degrees)
            print(f'wrote {len(written)} plots to {plots_dir}: ' +
                  ', '.join(p.name for p in written), file=err)
            for note in plots.not_drawn(result):
                print(f'Note: {note}', file=err)
    except OSError as exc:
        return fail(f'cannot write the output: {exc}')
    return 0


@_exits.guarded
def main(argv=None):
    """Entry point of ``analyze``."""
    parser = _args.parser(
        'analyze', __doc__,
        epilog='Angles are in rad (--degrees: deg in the table and plots; JSON and CSV stay '
               'in rad), lengths in m, frequencies in Hz, times in s since the first message '
               'of the bag, in the simulated time of the recording when it differs from the '
               'log time (see --time-base).')
    parser.add_argument('bag', help=BAG_HELP)
    parser.add_argument('--topic', help='JointState topic (default: found automatically)')
    parser.add_argument('--json', nargs='?', const='-', metavar='FILE', dest='json_path',
                        help="write the summary as JSON to FILE; without FILE (or '-') print "
                             'it instead of the table')
    parser.add_argument('--csv', metavar='DIR', dest='csv_dir',
                        help='write CSV files (summary, time series, spectrum, amplitude '
                             'against cable length, commands) to DIR')
    parser.add_argument('--plots', metavar='DIR', dest='plots_dir',
                        help='write PNG plots (time series with envelope, spectrum, amplitude '
                             'against cable length) to DIR')
    parser.add_argument('--force', action='store_true', help='overwrite existing outputs')
    parser.add_argument('--window', type=_args.number(errors.check_positive, note='s'),
                        metavar='S',
                        help='envelope window, s (default: the period of the strongest line)')
    parser.add_argument('--peaks', type=int, default=3, metavar='N',
                        help='dominant frequencies per body (default 3)')
    parser.add_argument('--length-bins', type=int, default=20, metavar='N',
                        help='cable-length intervals of the amplitude table (default 20)')
    parser.add_argument('--time-base', '--time', choices=('auto', 'sim', 'log', 'header'),
                        default='auto', dest='time_base',
                        help='time axis: auto (default) the simulated time when the bag gives '
                             'it (/clock, else JointState header stamps that are not the log '
                             'times, else the simulation diagnostics), else the log time; sim: '
                             'the simulated time or an error; log: the log time; header: the '
                             'JointState header stamps')
    parser.add_argument('--hoist-joint', default='hoist', metavar='NAME',
                        help="joint whose position is the cable length (default 'hoist')")
    parser.add_argument('--degrees', action='store_true',
                        help='angles in degrees in the table and the plots (JSON and CSV keep '
                             'radians)')
    args = parser.parse_args(argv)
    return command(args.bag, topic=args.topic, json_path=args.json_path,
                   csv_dir=args.csv_dir, plots_dir=args.plots_dir, force=args.force,
                   window=args.window, peaks=args.peaks, length_bins=args.length_bins,
                   time_base=args.time_base, hoist_joint=args.hoist_joint,
                   degrees=args.degrees)


if __name__ == '__main__':
    sys.exit(main())
