"""
Identify the crane from a measured sway record: modes, damping, cable length, absorber pair.

SOURCE is a bag (any rosbag2 MCAP, or the name of a bag installed with the package, such as
sample) or a CSV file. From a bag, --topic picks a JointState (with --joint, default
payload_swing, and --field position or velocity), Imu (--field pitch or roll, angles from
its orientation, or angular_velocity.x|y|z, linear_acceleration.x|y|z), PointStamped or
Vector3Stamped (--field x|y|z) or Float64 topic; the default is the bag's joint_states and
its payload_swing. From a CSV, the first column is the time in seconds and --column picks the
sway (a header name, or an index counted from 0, the time; default 1, the second column).

Usage::

    identify sample                                  # the sample bag's payload swing
    identify run.mcap --topic /hook/imu --field pitch --json
    identify sway.csv --column angle_deg --units deg --method ssi --out out/site

The report: each mode (frequency Hz, damping ratio, amplitude, 95 % intervals), the forced
harmonics (reported as such, never as modes), the effective pendulum length g / omega0^2
with its finite-amplitude correction and interval, and the payload-absorber estimate when
two modes are found (--absorber-frequency, --payload-frequency or --mass-ratio: the one
value it takes as known). When the bag records the hoist (the hoist joint of joint_states),
the record is cut into stretches of constant cable length (the hoisting moves left out) and
each is identified, its commanded length beside the identified one.

Writes identify.json, identify.csv and identify.png to --out DIR (default out/identify/, where
the command replaces its own earlier outputs; elsewhere --force). A record that cannot be
identified (too short, NaNs, gaps, clipped, no oscillation, a forced harmonic only) is one
ERROR line naming what is wrong and what would do; a record that was repaired (resampled
onto a uniform grid) says so in a note.
"""

import argparse
import csv
import json
import math
from pathlib import Path
import sys

from crane_absorber import errors
from crane_absorber.errors import (CraneAbsorberError, cut, IdentificationError, InputError,
                                   shown)
from crane_absorber.tools import _args, _common, _exits, _share

COMMAND = 'identify'
FILES = ('identify.json', 'identify.csv', 'identify.png')
UNITS_HELP = ("units of the values: rad or deg (an angle: the cable length's amplitude "
              "correction), or any other text (no correction); default: the field's (rad "
              'for angles and JointState positions, m for PointStamped) and rad for a CSV')
CSV_LIMIT = 20_000_000
"""Largest CSV read, bytes."""


class Channel:
    """What was read from SOURCE: times, values, units, the hoist (or None) and notes."""

    def __init__(self, time, values, name, units, source, hoist=None, notes=(),
                 time_base=''):
        self.time, self.values, self.name, self.units = time, values, name, units
        self.source, self.hoist, self.notes, self.time_base = source, hoist, list(notes), \
            time_base


def _is_csv(path):
    return path.is_file() and path.suffix.lower() in ('.csv', '.txt')


def read_csv(path, column=None, units=None):
    """
    Read a CSV sway record: the time (s) in the first column, the sway in ``column``.

    ``column``: a header name or an index from 0 (the time); default 1.

    Raises
    ------
    InputError
        An unreadable file, a cell that is no number, a column that is not there.

    """
    import numpy as np
    try:
        size = path.stat().st_size
        if size > CSV_LIMIT:
            raise InputError(f'{cut(str(path), 200)}: {size} bytes, more than the '
                             f'{CSV_LIMIT} a CSV may have here; a shorter record would do')
        with open(path, newline='', encoding='utf-8') as stream:
            rows = [row for row in csv.reader(stream) if any(cell.strip() for cell in row)]
    except UnicodeDecodeError:
        raise InputError(f'{cut(str(path), 200)} is not a text (UTF-8) CSV file') from None
    except csv.Error as exc:
        raise InputError(f'{cut(str(path), 200)}: not a CSV file ({cut(exc, 200)})') from None
    if not rows:
        raise InputError(f'{cut(str(path), 200)} is empty: a header line (optional) and rows '
                         'of time, value would do')
    header = None
    if not _numeric(rows[0][0]):
        header, rows = [cell.strip() for cell in rows[0]], rows[1:]
    width = len(header) if header else max(len(r) for r in rows) if rows else 0
    index = _column(column, header, width, path)
    if not rows:
        raise InputError(f'{cut(str(path), 200)} has a header and no rows')
    times, values = [], []
    first = 2 if header else 1
    for n, row in enumerate(rows, start=first):
        if len(row) <= index:
            raise InputError(f'{cut(str(path), 200)} line {n}: {len(row)} cells, no column '
                             f'{index}; every row needs the time and the value')
        for k in (0, index):
            if not _numeric(row[k]) and row[k].strip() != '':
                what = header[k] if header and k < len(header) else f'column {k}'
                raise InputError(f'{cut(str(path), 200)} line {n}, {cut(what)}: '
                                 f'{shown(row[k])} is not a number; numbers (time in s, the '
                                 'sway) would do (an empty cell or nan is a missing value)')
        times.append(_float(row[0]))
        values.append(_float(row[index]))
    name = header[index] if header else f'column {index}'
    return Channel(np.array(times), np.array(values), f'{path.name} {name}', units or 'rad',
                   str(path), time_base='the first column (s)')


def _numeric(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _float(text):
    return float(text) if text.strip() else math.nan


def _column(column, header, width, path):
    if column is None:
        index = 1
    elif header and column in header:
        index = header.index(column)
    else:
        try:
            index = int(column)
        except ValueError:
            listed = ', '.join(cut(h) for h in (header or [])[:12]) or 'none (no header)'
            raise InputError(f'--column {shown(column)}: not a column of {cut(str(path), 200)}'
                             f'; a name ({listed}) or an index 1 .. {width - 1} would do'
                             ) from None
    if not 1 <= index < max(width, 2):
        raise InputError(f'--column {shown(column)}: {cut(str(path), 200)} has {width} '
                         f'column(s), the first the time; an index 1 .. {width - 1} would do'
                         if width > 1 else f'{cut(str(path), 200)} has one column: the time '
                         'in the first and the sway in another would do')
    return index


def read_source(source, topic=None, joint=None, field=None, column=None, units=None,
                time_base='auto'):
    """Return the :class:`Channel` of a bag or a CSV file (SOURCE)."""
    path = Path(source)
    if _is_csv(path):
        given = [n for n, v in (('--topic', topic), ('--joint', joint), ('--field', field))
                 if v is not None]
        if given:
            raise InputError(f'{", ".join(given)}: bag options; a CSV takes --column')
        return read_csv(path, column, units)
    if column is not None:
        raise InputError('--column: a CSV option; a bag takes --topic, --joint and --field')
    from crane_absorber.bags import sway
    path = _share.find_bag(source)
    if not path.exists():
        raise InputError(f'no bag or CSV file at {cut(str(source), 300)}')
    if path.is_file() and path.suffix.lower() != '.mcap':
        raise InputError(f'{cut(str(source), 300)}: neither a CSV (.csv, .txt) nor a rosbag2 '
                         'MCAP (.mcap, or its folder)')
    channel = sway.read_channel(path, topic, joint, field, time_base)
    return Channel(channel.time, channel.values, channel.name, units or channel.units,
                   str(path), channel.hoist, channel.notes, channel.time_base)


def _window(channel, start, end):
    """Cut the channel (and its hoist) to ``start`` .. ``end`` s; return a note or None."""
    t = channel.time
    if start is None and end is None or not len(t):
        return None
    t0, t1 = float(t[0]), float(t[-1])
    lo = t0 if start is None else start
    hi = t1 if end is None else end
    if hi <= lo or hi <= t0 or lo >= t1:
        raise InputError(f'--start {shown(start)} --end {shown(end)}: a window with start < '
                         f'end that overlaps the record, {t0:.6g} .. {t1:.6g} s, would do')
    keep = (t >= lo) & (t <= hi)
    channel.time, channel.values = t[keep], channel.values[keep]
    if channel.hoist is not None:
        ht, hl = channel.hoist
        inside = (ht >= lo) & (ht <= hi)
        channel.hoist = (ht[inside], hl[inside])
    return f'window {max(lo, t0):.6g} .. {min(hi, t1):.6g} s of the record'


def _segments(channel, min_periods, gravity):
    """Return the stretches of constant cable length, or None when the hoist did not move."""
    if channel.hoist is None or len(channel.hoist[0]) < 2:
        return None, []
    from crane_absorber.identification import segments as cut_up
    ht, hl = channel.hoist
    found = cut_up.constant_length(ht, hl)
    span = float(channel.time[-1] - channel.time[0]) if len(channel.time) else 0.0
    notes = []
    if len(found) == 1 and found[0].duration >= 0.95 * (float(ht[-1]) - float(ht[0])):
        return None, [f'the hoist holds {found[0].length:.4g} m (commanded) over the record']
    if not found:
        return None, ['the hoist moves over the whole record: no stretch of constant cable '
                      'length; the record is identified whole']
    kept = []
    for s in found:
        period = 2.0 * math.pi * math.sqrt(s.length / gravity)
        if s.duration >= min_periods * period:
            kept.append(s)
        else:
            notes.append(f'{s.start:.6g} .. {s.end:.6g} s at {s.length:.4g} m left out: '
                         f'{s.duration:.3g} s, under {min_periods:g} periods of a '
                         f'{s.length:.4g} m pendulum')
    if not kept:
        raise IdentificationError(
            'hoisting record: no stretch of constant cable length holds enough periods to '
            'identify: ' + '; '.join(n.split(' left out: ')[0] + ': ' + n.split(' left out: ')[1]
                                     for n in notes)
            + '; a longer stay at one length would do (or --no-segments: the record whole, '
            'its frequency then a mean over the lengths)')
    moves = cut_up.moves(found, channel.time)
    moving = sum(b - a for a, b in moves)
    notes.insert(0, f'hoisting record: {len(found)} stretch(es) of constant cable length, '
                 f'{moving:.4g} s of {span:.4g} s left out (hoisting moves)')
    return kept, notes


def _record(channel, lo=None, hi=None):
    from crane_absorber.identification import Record
    t, y = channel.time, channel.values
    if lo is not None:
        keep = (t >= lo) & (t <= hi)
        t, y = t[keep], y[keep]
    return Record(t, y, channel.name, channel.units)


def _numbers(value, digits=4):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    return f'{value:.{digits}g}'


def _interval(pair, digits=4):
    if not pair or any(v is None or not math.isfinite(v) for v in pair):
        return '-'
    return f'{pair[0]:.{digits}g} .. {pair[1]:.{digits}g}'


def result_lines(result, units):
    """Return the report lines of one :class:`~crane_absorber.identification.Identification`."""
    lines = [f'method: {result.method} ({result.reason})']
    head = (f'{"mode":<5} {"frequency Hz":>12} {"95 % interval":>21} {"damping":>8} '
            f'{"95 % interval":>19} {"amplitude":>10}')
    lines += [head, '-' * len(head)]
    for k, m in enumerate(result.modes, start=1):
        lines.append(f'{k:<5} {m.frequency:>12.5g} {_interval(m.frequency_ci, 5):>21} '
                     f'{m.damping_ratio:>8.3g} {_interval(m.damping_ci, 3):>19} '
                     f'{m.amplitude:>10.4g}')
    for h in result.harmonics:
        lines.append(f'forced harmonic (not a mode): {h.frequency:.5g} Hz, amplitude '
                     f'{h.amplitude:.4g} {units} (amplitude spread {h.amplitude_spread:.2g}, '
                     f'phase spread {h.phase_spread:.2g} rad)')
    c = result.cable_length
    if c is not None:
        if c.amplitude is None:
            correction = 'no amplitude correction (the values are no angle)'
        else:
            correction = (f'corrected for the swing amplitude {c.amplitude:.3g} rad: '
                          f'{c.frequency:.5g} Hz measured, {c.small_amplitude_frequency:.5g} '
                          'Hz at small amplitude')
        lines.append(f'effective pendulum length {c.length:.4g} m (95 % {_interval(c.ci)} m; '
                     f'{correction}; g = {c.gravity:g} m/s^2)')
    p = result.two_mode
    if p is not None:
        lines.append(f'two modes: payload {p.payload_frequency:.5g} Hz (absorber held), '
                     f'absorber {p.absorber_frequency:.5g} Hz (payload held), tuning '
                     f'{p.tuning:.4g} (95 % {_interval(p.tuning_ci)}), mass ratio '
                     f'{p.mass_ratio:.4g} (95 % {_interval(p.mass_ratio_ci)}; largest the '
                     f'frequencies allow {p.largest_mass_ratio:.4g}), payload cable '
                     f'{p.cable_length:.4g} m (95 % {_interval(p.cable_length_ci)})')
        lines.append(f'  assumed: {p.assumed}')
    return lines


def _csv_columns(identified):
    """Return the columns of identify.csv: one row per mode, harmonic and derived value."""
    names = ('segment', 'start', 'end', 'commanded_length', 'kind', 'frequency',
             'frequency_lo', 'frequency_hi', 'damping_ratio', 'damping_lo', 'damping_hi',
             'amplitude', 'value', 'value_lo', 'value_hi', 'method')
    rows = []
    nan = math.nan
    for item in identified:
        doc, seg = item['result'].to_dict(), item['segment']
        base = (seg['index'] if seg else 0, seg['start'] if seg else item['start'],
                seg['end'] if seg else item['end'],
                seg['commanded_length'] if seg else item.get('commanded', nan))
        for m in doc['modes']:
            rows.append(base + ('mode', m['frequency'], *m['frequency_ci'], m['damping_ratio'],
                                *m['damping_ci'], m['amplitude'], nan, nan, nan, doc['method']))
        for h in doc['harmonics']:
            rows.append(base + ('harmonic', h['frequency'], nan, nan, nan, nan, nan,
                                h['amplitude'], nan, nan, nan, doc['method']))
        if doc['cable_length'] is not None:
            rows.append(base + ('cable_length', doc['cable_length_detail']
                                ['small_amplitude_frequency'], nan, nan, nan, nan, nan,
                                doc['cable_length_detail']['amplitude'], doc['cable_length'],
                                *doc['cable_length_ci'], doc['method']))
        pair = doc['two_mode']
        if pair is not None:
            for key, ci in (('mass_ratio', 'mass_ratio_ci'), ('tuning', 'tuning_ci'),
                            ('cable_length', 'cable_length_ci')):
                rows.append(base + (f'two_mode_{key}', nan, nan, nan, nan, nan, nan, nan,
                                    pair[key], *pair[ci], doc['method']))
    columns = {n: [] for n in names}
    for row in rows:
        for n, v in zip(names, row):
            columns[n].append(nan if v is None else v)
    return columns


def command(source, topic=None, joint=None, field=None, column=None, units=None,
            method='auto', max_modes=2, band=None, absorber_frequency=None,
            payload_frequency=None, mass_ratio=None, gravity=9.81, start=None, end=None,
            min_periods=5.0, time_base='auto', segment=True, json_output=False, out_dir=None,
            force=False, plot=True, out=None, err=None):
    """Identify SOURCE, write the files, print the report or JSON; return 0, or 1 (ERROR)."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    try:
        return _command(source, topic, joint, field, column, units, method, max_modes, band,
                        absorber_frequency, payload_frequency, mass_ratio, gravity, start,
                        end, min_periods, time_base, segment, json_output, out_dir, force,
                        plot, out, err)
    except CraneAbsorberError as exc:
        print(_exits.one_line(f'ERROR: {exc}'), file=err)
        return 1


def _command(source, topic, joint, field, column, units, method, max_modes, band,
             absorber_frequency, payload_frequency, mass_ratio, gravity, start, end,
             min_periods, time_base, segment, json_output, out_dir, force, plot, out, err):
    from crane_absorber.identification import identify
    known = [n for n, v in (('--absorber-frequency', absorber_frequency),
                            ('--payload-frequency', payload_frequency),
                            ('--mass-ratio', mass_ratio)) if v is not None]
    if len(known) > 1:
        raise InputError(f'{" and ".join(known)}: one of them would do (the two-mode '
                         'estimate takes one value as known)')
    channel = read_source(source, topic, joint, field, column, units, time_base)
    notes = list(channel.notes)
    window = _window(channel, start, end)
    if window:
        notes.append(window)
    paths = _common.output_paths(out_dir, COMMAND, FILES, force)
    options = {'method': method, 'max_modes': max_modes, 'gravity': gravity, 'band': band,
               'absorber_frequency': absorber_frequency,
               'payload_frequency': payload_frequency, 'mass_ratio': mass_ratio,
               'min_periods': min_periods}
    stretches, segment_notes = _segments(channel, min_periods, gravity) if segment else \
        (None, [])
    notes += segment_notes
    identified = []
    failures = []
    if stretches is None:
        result = identify(_record(channel), **options)
        commanded = float(channel.hoist[1][len(channel.hoist[1]) // 2]) \
            if channel.hoist is not None and len(channel.hoist[1]) else math.nan
        identified.append({'segment': None, 'result': result, 'commanded': commanded,
                           'start': float(channel.time[0]), 'end': float(channel.time[-1])})
    else:
        for s in stretches:
            try:
                result = identify(_record(channel, s.start, s.end), **options)
            except IdentificationError as exc:
                failures.append((s, str(exc)))
                continue
            identified.append({'segment': s.to_dict(), 'result': result})
        if not identified:
            reasons = '; '.join(f'{s.start:.6g} .. {s.end:.6g} s: {why}'
                                for s, why in failures) or 'no stretch long enough'
            raise IdentificationError(f'no stretch of constant cable length could be '
                                      f'identified: {reasons}')
    main = max(identified, key=lambda i: (i['result'].cable_length is not None,
                                          i['segment']['end'] - i['segment']['start']
                                          if i['segment'] else 0.0))
    doc = _document(channel, identified, main, failures, notes)
    _write(paths, doc, identified, main, channel, plot)
    if json_output:
        _common.print_json(doc, out)
        return 0
    print('\n'.join(_report(channel, identified, failures, notes, paths)), file=out)
    return 0


def _document(channel, identified, main, failures, notes):
    doc = main['result'].to_dict()
    doc['notes'] = notes + doc['notes']
    doc.update({'source': channel.source, 'channel': channel.name, 'units': channel.units,
                'time_base': channel.time_base})
    if main['segment'] is not None:
        doc['segment'] = main['segment']
        segments = []
        for item in identified:
            entry = dict(item['segment'])
            entry.update(item['result'].to_dict())
            segments.append(entry)
        for s, why in failures:
            entry = s.to_dict()
            entry['error'] = why
            segments.append(entry)
        doc['segments'] = sorted(segments, key=lambda e: e['start'])
    elif math.isfinite(main.get('commanded', math.nan)):
        doc['commanded_length'] = main['commanded']
    return doc


def _write(paths, doc, identified, main, channel, plot):
    _common.make_directory(paths.directory)
    doc['files'] = {name: str(path) for name, path in paths.items()}
    with open(paths['identify.json'], 'w', encoding='utf-8') as stream:
        json.dump(_common.clean(doc), stream, indent=2)
        stream.write('\n')
    _common.write_csv(paths['identify.csv'], _csv_columns(identified))
    if plot:
        from crane_absorber.plotting.identification import identification_figure
        title = f'{cut(channel.name, 80)}: {main["result"].method}'
        if main['segment'] is not None:
            title += (f', stretch {main["segment"]["start"]:.0f}-{main["segment"]["end"]:.0f}'
                      f' s at {main["segment"]["commanded_length"]:.4g} m')
        identification_figure(main['result'], paths['identify.png'], title, channel.units,
                              doc.get('segments'))
    else:
        paths.pop('identify.png', None)
        doc['files'].pop('identify.png', None)
    _common.record_outputs(paths)


def _report(channel, identified, failures, notes, paths):
    t = channel.time
    lines = [f'{cut(channel.source, 200)}: {cut(channel.name, 120)} ({channel.units}), '
             f'{len(t)} samples, {float(t[-1] - t[0]):.6g} s (time: {channel.time_base})']
    if identified[0]['segment'] is None:
        item = identified[0]
        lines += [''] + result_lines(item['result'], channel.units)
        if math.isfinite(item.get('commanded', math.nan)):
            c = item['result'].cable_length
            lines.append(f'commanded cable length {item["commanded"]:.4g} m'
                         + (f' (identified {c.length / item["commanded"] - 1:+.2%})'
                            if c is not None else ''))
        notes = notes + item['result'].notes
    else:
        head = (f'{"stretch":<17} {"commanded m":>11} {"identified m":>12} '
                f'{"95 % interval":>17} {"frequency Hz":>12} {"damping":>8} {"method":>10}')
        lines += ['', 'Stretches of constant cable length', head, '-' * len(head)]
        for item in sorted(identified, key=lambda i: i['segment']['start']):
            s, r = item['segment'], item['result']
            c = r.cable_length
            lines.append(f'{s["start"]:7.5g}-{s["end"]:<9.5g} {s["commanded_length"]:>11.4g} '
                         f'{_numbers(c.length if c else None):>12} '
                         f'{_interval(c.ci if c else None):>17} '
                         f'{r.modes[0].frequency:>12.5g} {r.modes[0].damping_ratio:>8.3g} '
                         f'{r.method:>10}')
        for s, why in failures:
            lines.append(f'{s.start:7.5g}-{s.end:<9.5g} {s.length:>11.4g} not identified: '
                         f'{cut(why, 300)}')
        for item in sorted(identified, key=lambda i: i['segment']['start']):
            s = item['segment']
            lines += ['', f'stretch {s["start"]:.5g}-{s["end"]:.5g} s, commanded '
                          f'{s["commanded_length"]:.4g} m:']
            lines += ['  ' + line for line in result_lines(item['result'], channel.units)]
            notes = notes + [f'stretch {s["start"]:.5g}-{s["end"]:.5g} s: {n}'
                             for n in item['result'].notes]
    lines += [f'Note: {n}' for n in notes]
    lines += [f'wrote {p}' for p in paths.values()]
    return lines


def _units(text):
    text = str(text).strip()
    if not text or len(text) > 20:
        raise argparse.ArgumentTypeError(
            _args.refusal(text, 'rad, deg or another unit of at most 20 characters'))
    return text


@_exits.guarded
def main(argv=None):
    """Entry point of ``identify``."""
    parser = _args.parser(COMMAND, __doc__)
    positive = _args.number(errors.check_positive)
    finite = _args.number(errors.check_finite)
    parser.add_argument('source', metavar='SOURCE',
                        help='a bag (folder or .mcap; or a bag name such as sample) or a CSV '
                             'file (time in s in the first column)')
    parser.add_argument('--topic', help='bag: the sway topic (default: the JointState topic)')
    parser.add_argument('--joint', help='bag, JointState: the joint (default payload_swing)')
    parser.add_argument('--field', help='bag: the field (JointState position|velocity; Imu '
                                        'pitch|roll|angular_velocity.x|...; x|y|z; data)')
    parser.add_argument('--column', help='CSV: the sway column, a header name or an index '
                                         'from 0 (the time; default 1)')
    parser.add_argument('--units', type=_units, help=UNITS_HELP)
    parser.add_argument('--method', choices=('auto', 'free_decay', 'ssi'), default='auto',
                        help='auto (default: a free decay when the record is one, else SSI), '
                             'free_decay or ssi')
    parser.add_argument('--max-modes', type=_args.number(errors.check_range, 1, 8,
                                                         allowed='an integer 1 .. 8'),
                        default=2, metavar='N', help='most modes reported (default 2)')
    parser.add_argument('--band', type=finite, nargs=2, metavar=('LO', 'HI'),
                        help='frequencies a mode may have, Hz (default: all)')
    parser.add_argument('--absorber-frequency', type=positive, metavar='HZ',
                        help="two-mode estimate: the absorber's own frequency (payload held), "
                             'Hz')
    parser.add_argument('--payload-frequency', type=positive, metavar='HZ',
                        help="two-mode estimate: the payload's own frequency (absorber "
                             'held), Hz')
    parser.add_argument('--mass-ratio', type=_args.number(errors.check_range, 0.0, 1.0),
                        metavar='KAPPA', help='two-mode estimate: the mass ratio (0 .. 1)')
    parser.add_argument('--gravity', type=positive, default=9.81, metavar='G',
                        help='g, m/s^2 (default 9.81)')
    parser.add_argument('--start', type=finite, metavar='S',
                        help='first second of the record used (s from its start)')
    parser.add_argument('--end', type=finite, metavar='S', help='last second used')
    parser.add_argument('--min-periods', type=positive, default=5.0, metavar='N',
                        help='fewest periods of the dominant sway a record needs (default 5)')
    parser.add_argument('--time-base', choices=('auto', 'sim', 'log', 'header'), default='auto',
                        help='JointState: the time axis (see analyze --help; default auto)')
    parser.add_argument('--no-segments', dest='segment', action='store_false',
                        help='identify a hoisting record whole, not per stretch of constant '
                             'cable length')
    parser.add_argument('--json', dest='json_output', action='store_true',
                        help='print the JSON (as written to identify.json) instead of the '
                             'report')
    parser.add_argument('--out', dest='out_dir', metavar='DIR',
                        help='output folder (default out/identify/)')
    parser.add_argument('--force', action='store_true', help='replace existing outputs')
    args = parser.parse_args(argv)
    if args.max_modes != int(args.max_modes):
        parser.error(f'argument --max-modes: {args.max_modes!r} is not allowed: expected an '
                     'integer 1 .. 8')
    args.max_modes = int(args.max_modes)
    if args.band is not None:
        args.band = tuple(args.band)
    return command(**vars(args))


if __name__ == '__main__':
    sys.exit(main())
