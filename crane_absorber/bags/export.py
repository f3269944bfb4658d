"""
CSV export of an :class:`~crane_absorber.bags.metrics.Analysis` (``analyze --csv DIR``).

Numbers are written as Python's ``repr`` (round-trip exact) in the per-body tables and with
10 significant digits in the sampled tables; NaN and infinities are empty cells.
"""

import math
from pathlib import Path

import numpy as np

CSV_FILES = ('summary.csv', 'timeseries.csv', 'spectrum.csv', 'amplitude_vs_length.csv',
             'commands.csv', 'parameter_changes.csv')


def _csv_number(value):
    if value is None:
        return ''
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ''
    return str(value)


def _csv_text(value):
    text = str(value)
    if any(c in text for c in ',"\n'):
        text = '"' + text.replace('"', '""') + '"'
    return text


def _write_table(path, header, columns):
    """Write equally long numeric columns with a header line."""
    matrix = np.column_stack(columns) if columns else np.zeros((0, 0))
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(','.join(header) + '\n')
        if matrix.size:
            np.savetxt(stream, matrix, delimiter=',', fmt='%.10g')
    return path


def write_csv(result, directory):
    """
    Write the analysis as CSV files (see :data:`CSV_FILES`) into ``directory``.

    ``summary.csv``: one row per body; ``timeseries.csv``: time, every angle, envelope and
    amplitude channel and the cable length on the JointState time axis (NaN empty);
    ``spectrum.csv``: frequency and each body's amplitude; ``amplitude_vs_length.csv``;
    ``commands.csv``: received commands and rejection reports; ``parameter_changes.csv``:
    the parameters' initial values and recorded changes. Returns the paths.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [_write_summary(directory / 'summary.csv', result),
            _write_timeseries(directory / 'timeseries.csv', result),
            _write_spectrum(directory / 'spectrum.csv', result),
            _write_amplitude_vs_length(directory / 'amplitude_vs_length.csv', result),
            _write_commands(directory / 'commands.csv', result),
            _write_parameter_changes(directory / 'parameter_changes.csv', result)]


def _write_summary(path, result):
    """Write one row per body: the metrics, the recorded amplitude, lines and reduction."""
    fields = ('name', 'role', 'source', 'samples', 'duration', 'peak', 'rms', 'mean',
              'envelope_window', 'envelope_max', 'envelope_mean', 'envelope_final')
    header = list(fields) + ['recorded_max', 'recorded_mean', 'recorded_final',
                             'frequency_1', 'amplitude_1', 'frequency_2', 'amplitude_2',
                             'frequency_3', 'amplitude_3', 'reduction_peak',
                             'reduction_mean', 'reduction_final']
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(','.join(header) + '\n')
        for b in result.bodies:
            cells = [_csv_text(getattr(b, f)) if isinstance(getattr(b, f), str)
                     else _csv_number(getattr(b, f)) for f in fields]
            recorded = b.recorded_amplitude or {}
            cells += [_csv_number(recorded.get(k)) for k in ('max', 'mean', 'final')]
            for k in range(3):
                line = b.dominant[k] if k < len(b.dominant) else None
                cells += [_csv_number(line.frequency if line else None),
                          _csv_number(line.amplitude if line else None)]
            r = b.reduction
            cells += [_csv_number(r.peak if r else None), _csv_number(r.mean if r else None),
                      _csv_number(r.final if r else None)]
            stream.write(','.join(cells) + '\n')
    return path


def _write_timeseries(path, result):
    """Write every channel on the time axis of the body with the most samples."""
    angle_bodies = [b for b in result.bodies if b.angle is not None]
    reference = max(angle_bodies, key=lambda b: b.t.size) if angle_bodies else None
    if reference is None:
        return _write_table(path, ['t'], [])
    t = reference.t
    header, columns = ['t'], [t]
    for b in result.bodies:
        if b.angle is not None:
            header.append(f'{b.name}_angle')
            columns.append(np.interp(t, b.t, b.angle, left=np.nan, right=np.nan))
        header.append(f'{b.name}_envelope' if b.angle is not None else f'{b.name}')
        columns.append(np.interp(t, b.t, b.envelope, left=np.nan, right=np.nan))
    if result.hoist is not None:
        header += ['cable_length', 'hoist_speed']
        columns += [np.interp(t, result.hoist.t, result.hoist.length, left=np.nan,
                              right=np.nan),
                    np.interp(t, result.hoist.t, result.hoist.speed, left=np.nan,
                              right=np.nan)]
    return _write_table(path, header, columns)


def _write_spectrum(path, result):
    """Write each body's spectrum on the finest frequency axis among them."""
    spectra = [b for b in result.bodies if b.spectrum is not None]
    header, columns = ['frequency'], []
    if spectra:
        finest = max(spectra, key=lambda b: b.spectrum.frequency.size)
        frequency = finest.spectrum.frequency
        columns = [frequency]
        for b in spectra:
            header.append(f'{b.name}_amplitude')
            columns.append(np.interp(frequency, b.spectrum.frequency, b.spectrum.amplitude,
                                     left=np.nan, right=np.nan))
    return _write_table(path, header, columns)


def _write_amplitude_vs_length(path, result):
    """Write the mean envelope of each body per cable-length interval."""
    names = [b.name for b in result.bodies]
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(','.join(['length_low', 'length_high', 'samples'] +
                              [_csv_text(n) for n in names]) + '\n')
        for item in result.amplitude_vs_length:
            stream.write(','.join([_csv_number(item.length_low), _csv_number(item.length_high),
                                   str(item.samples)] +
                                  [_csv_number(item.amplitude.get(n)) for n in names]) + '\n')
    return path


def _write_commands(path, result):
    """Write the received commands and the rejection reports, by time."""
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('t,kind,topic,value\n')
        rows = [(c.t, 'received', c.topic, c.value) for c in result.commands]
        rows += [(r.t, 'rejected', ';'.join(f'{k}={v}' for k, v in sorted(r.sources.items())),
                  f'{r.count} rejected; last: {r.last}') for r in result.rejections]
        for t, kind, topic, value in sorted(rows, key=lambda row: row[0]):
            if isinstance(value, list):
                value = ' '.join(repr(float(v)) for v in value)
            stream.write(f'{_csv_number(float(t))},{kind},{_csv_text(topic)},'
                         f'{_csv_text(value)}\n')
    return path


def _parameter_text(value):
    """Return a parameter value as text: bool true/false, floats exact, lists spaced."""
    if value is None:
        return ''
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return ' '.join(_parameter_text(v) for v in value)
    return str(value)


def _parameter_cell(value):
    """Return a parameter value as a CSV cell (quoted when it holds , " or a newline)."""
    return _csv_text(_parameter_text(value))


def _write_parameter_changes(path, result):
    """
    Write the parameters' initial values, then their recorded changes, by time.

    ``kind`` is 'initial' (the value at the start of the recording), 'new', 'changed' or
    'deleted'; ``old`` is the value before the change when the bag holds it
    (``old_known``), else empty.
    """
    rows = list(getattr(result, 'initial_parameters', ())) + list(result.parameter_changes)
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('t,node,name,kind,old_known,old,value\n')
        for p in sorted(rows, key=lambda p: p.t):
            old = _parameter_cell(p.old) if p.old_known else ''
            stream.write(f'{_csv_number(float(p.t))},{_csv_text(p.node)},{_csv_text(p.name)},'
                         f'{p.kind},{_parameter_cell(p.old_known)},{old},'
                         f'{_parameter_cell(p.value)}\n')
    return path
