"""
The time axis of a recording: simulated time where it differs from the log time.

A bag's log time is when the recorder received (or the node recorded) a message. The node
stamps and logs its messages with its simulated time only with ``publish_clock``; at a
``real_time_factor`` other than 1 without it, the log times and the header stamps are both the
wall clock while the simulation runs faster or slower. :func:`choose` picks the time axis
deterministically from what the bag holds, best first:

1. ``/clock`` (``rosgraph_msgs/msg/Clock``): the clock value against the log time of each
   message;
2. the JointState header stamps, when they are set and are not the log times themselves (they
   were stamped by another clock, e.g. the simulator's ``/clock`` recorded by ``ros2 bag
   record``);
3. the ``simulation`` status of the node's diagnostics: ``sim_time`` against the log time of
   each report (``real_time_factor`` as the rate when there is a single report).

Between two pairs the axis is interpolated linearly; before the first and after the last it
runs at the mean rate of the pairs. A source whose time jumps back (a reset, a looped
replay) is not used. When no source establishes the simulated time, the log time is used, and
for a recording of the crane node (whose simulation may have run at another rate) a note says
the time base is not established.

``mode`` forces a choice: ``'log'`` the log time, ``'header'`` the JointState header stamps
(the log time where they are zero), ``'sim'`` the simulated time or an
:class:`~crane_absorber.errors.AnalysisError` when there is none; ``'auto'`` (the default) is
the simulated time when established, else the log time.
"""

from dataclasses import dataclass, field
import math
import struct
from typing import List, Optional

from crane_absorber.errors import AnalysisError, CdrError, shown
import numpy as np

MODES = ('auto', 'sim', 'log', 'header')
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
CLOCK_TOPIC = '/clock'
#: A time axis differs from the log time when the two part by more than this share of the
#: record (at least :data:`DIFFER_MIN` s) somewhere in it.
DIFFER_SHARE = 0.005
DIFFER_MIN = 0.05
#: Two sources disagree (a note) when their mean rates differ by more than this share.
RATE_TOLERANCE = 0.02

_DESCRIPTIONS = {'clock': 'simulated, from /clock',
                 'header': 'simulated, from the JointState header stamps',
                 'diagnostics': 'simulated, from the simulation diagnostics (sim_time)'}


@dataclass
class SimulationReports:
    """The node's ``simulation`` status over a recording: ``sim_time`` per report."""

    log_ns: np.ndarray
    sim_ns: np.ndarray
    real_time_factor: List[str] = field(default_factory=list)
    statuses: int = 0


@dataclass
class TimeBase:
    """
    The time axis of a recording and why it was chosen.

    Attributes
    ----------
    mode : str
        What was asked (one of :data:`MODES`).
    base : {'sim', 'log', 'header'}
        What the axis is: simulated time, the log time, or (asked for) the header stamps.
    source : {'clock', 'header', 'diagnostics', 'log'}
        Where the axis comes from.
    description : str
        In words, e.g. ``'simulated, from /clock'``.
    established : bool
        False when the bag gives no simulated time although its simulation may not have run
        in real time (the log time is used).
    differs : bool
        The axis parts from the log time (by more than :data:`DIFFER_SHARE` of the record).
    rate : float
        Axis seconds per log second over the record (1 for the log time).
    start_ns, end_ns : int
        Log times of the bag's first and last message.
    notes : list of str
        What the choice is worth saying (also in the analysis notes).

    """

    mode: str
    base: str
    source: str
    description: str
    established: bool
    start_ns: int
    end_ns: int
    notes: List[str] = field(default_factory=list)
    log_s: Optional[np.ndarray] = field(default=None, repr=False)
    axis_s: Optional[np.ndarray] = field(default=None, repr=False)
    axis_ref_ns: int = 0
    slope: float = 1.0

    def _axis(self, log_ns):
        """Axis time, s after ``axis_ref_ns``, at these log times, ns (float array)."""
        return self._axis_at((np.asarray(log_ns, dtype=np.int64) - self.start_ns) / 1e9)

    def _axis_at(self, x):
        """Axis time, s after ``axis_ref_ns``, at ``x`` s of log time after the start."""
        x = np.asarray(x, dtype=float)
        if self.log_s is None:
            return x
        xp, yp = self.log_s, self.axis_s
        y = np.interp(x, xp, yp)
        before, after = x < xp[0], x > xp[-1]
        y = np.where(before, yp[0] + (x - xp[0]) * self.slope, y)
        return np.where(after, yp[-1] + (x - xp[-1]) * self.slope, y)

    @property
    def origin_ns(self):
        """Axis time of the bag's first message, ns (absolute, as the source gives it)."""
        if self.log_s is None:
            return int(self.start_ns)
        return self.axis_ref_ns + int(round(float(self._axis(self.start_ns)) * 1e9))

    def seconds(self, log_ns):
        """Axis seconds since the bag's first message at these log times, ns."""
        y = self._axis(log_ns)
        if self.log_s is None:
            return y
        return y - float(self._axis(self.start_ns))

    def from_log_seconds(self, log_s):
        """Axis seconds since the bag's first message at log seconds since it."""
        if self.log_s is None:
            return np.asarray(log_s, dtype=float)
        return self._axis_at(log_s) - float(self._axis_at(0.0))

    def stamp_seconds(self, stamp_ns):
        """Seconds since the bag's first message of stamps in the axis' own clock, ns."""
        return (np.asarray(stamp_ns, dtype=np.int64) - self.origin_ns) / 1e9

    def joint_seconds(self, log_ns, stamp_ns):
        """Axis seconds of JointState samples: their stamps when the axis is theirs."""
        if self.source == 'header':
            return self.stamp_seconds(stamp_ns)
        return self.seconds(log_ns)

    def ns(self, log_ns):
        """Return the absolute axis time in nanoseconds (at least 0) at a log time."""
        if self.log_s is None:
            return int(log_ns)
        return max(0, self.axis_ref_ns + int(round(float(self._axis(log_ns)) * 1e9)))

    @property
    def log_duration(self):
        """Log time between the bag's first and last message, s."""
        return (self.end_ns - self.start_ns) / 1e9

    @property
    def duration(self):
        """Axis time between the bag's first and last message, s."""
        return float(self.seconds(self.end_ns))

    @property
    def rate(self):
        """Axis seconds per log second over the record."""
        span = self.log_duration
        return self.duration / span if span > 0 else 1.0

    @property
    def differs(self):
        """Whether the axis parts from the log time anywhere in the record."""
        if self.log_s is None:
            return False
        x = np.concatenate(([0.0], self.log_s, [self.log_duration]))
        gap = np.max(np.abs(self.from_log_seconds(x) - x))
        return bool(gap > max(DIFFER_MIN, DIFFER_SHARE * self.log_duration))

    def summary(self):
        """Describe the axis (``'simulated, from /clock'``), with its rate if not the log's."""
        if self.differs:
            return (f'{self.description}: {self.duration:.6g} s in {self.log_duration:.6g} s '
                    f'of log time (x{self.rate:.4g})')
        return self.description

    def to_dict(self):
        """JSON-ready summary."""
        return {'base': self.base, 'source': self.source, 'description': self.description,
                'established': self.established, 'differs_from_log': self.differs,
                'duration': self.duration, 'log_duration': self.log_duration,
                'rate': self.rate}


def log_time(mode, start_ns, end_ns, description='log time', established=True, notes=()):
    """Return the log-time axis."""
    return TimeBase(mode, 'log', 'log', description, established, int(start_ns), int(end_ns),
                    list(notes))


def _mapped(mode, base, source, description, start_ns, end_ns, log_ns, axis_ns):
    """
    Return the axis from (log time, axis time) pairs, ns, or None when they cannot make one.

    Duplicate log times keep their last value; the pairs are ordered by log time.
    """
    log_ns = np.asarray(log_ns, dtype=np.int64)
    axis_ns = np.asarray(axis_ns, dtype=np.int64)
    order = np.argsort(log_ns, kind='stable')
    log_ns, axis_ns = log_ns[order], axis_ns[order]
    last = np.append(log_ns[1:] != log_ns[:-1], True)
    log_ns, axis_ns = log_ns[last], axis_ns[last]
    if log_ns.size < 2:
        return None
    ref = int(axis_ns[0])
    x = (log_ns - int(start_ns)) / 1e9
    y = (axis_ns - ref) / 1e9
    tolerance = max(DIFFER_MIN, DIFFER_SHARE * (int(end_ns) - int(start_ns)) / 1e9)
    if np.any(np.diff(y) < -tolerance) or not y[-1] > y[0]:
        return None
    y = np.maximum.accumulate(y)      # jitter smaller than the tolerance
    slope = (y[-1] - y[0]) / (x[-1] - x[0])
    return TimeBase(mode, base, source, description, True, int(start_ns), int(end_ns), [],
                    x, y, ref, float(slope))


def _single_report(mode, start_ns, end_ns, reports):
    """Return the axis from one report and the real-time factor, or None."""
    try:
        rate = float(reports.real_time_factor[-1])
    except (IndexError, ValueError):
        return None
    if not (math.isfinite(rate) and rate > 0):
        return None
    x = np.array([(int(reports.log_ns[0]) - int(start_ns)) / 1e9])
    return TimeBase(mode, 'sim', 'diagnostics',
                    _DESCRIPTIONS['diagnostics'] + f' and real_time_factor {rate:g}', True,
                    int(start_ns), int(end_ns), [], np.concatenate((x, x + 1.0)),
                    np.array([0.0, rate]), int(reports.sim_ns[0]), rate)


def _header_is_log(log_ns, stamp_ns, start_ns, end_ns):
    """Tell whether the header stamps are the log times themselves (within the tolerance)."""
    tolerance = max(DIFFER_MIN, DIFFER_SHARE * (int(end_ns) - int(start_ns)) / 1e9)
    offset = (np.asarray(stamp_ns, dtype=np.int64) - np.asarray(log_ns, dtype=np.int64)) / 1e9
    return bool(np.max(np.abs(offset - offset[0])) <= tolerance)


def _rtf_evidence(reports):
    """Tell whether the reports say the simulation may not have run in real time."""
    if reports is None:
        return False
    for text in reports.real_time_factor:
        try:
            if float(text) != 1.0:
                return True
        except ValueError:
            return True       # 'as fast as possible'
    return reports.statuses > 0


def choose(mode, start_ns, end_ns, clock=None, joint_log_ns=None, joint_stamp_ns=None,
           reports=None, simulated=False, joint_topic='the JointState topic'):
    """
    Return the :class:`TimeBase` of a recording.

    Parameters
    ----------
    mode : {'auto', 'sim', 'log', 'header'}
        What to use (see the module docstring).
    start_ns, end_ns : int
        Log times of the bag's first and last message.
    clock : (numpy.ndarray, numpy.ndarray) or None
        Log times and values, ns, of the recorded /clock.
    joint_log_ns, joint_stamp_ns : numpy.ndarray or None
        Log times and header stamps, ns, of the JointState samples.
    reports : SimulationReports or None
        The node's ``simulation`` diagnostics.
    simulated : bool
        The recording is of a simulation (the crane node's joints or diagnostics): without
        a simulated time, its time base is not established.
    joint_topic : str
        For the notes.

    Raises
    ------
    AnalysisError
        A bad ``mode``; ``mode='sim'`` and no simulated time in the bag.

    """
    if mode not in MODES:
        raise AnalysisError(f'time base must be one of {", ".join(MODES)}, got {shown(mode)}')
    candidates, notes = _candidates(mode, start_ns, end_ns, clock, joint_log_ns,
                                    joint_stamp_ns, reports, joint_topic)
    if mode == 'header':
        header = next((c for c in candidates if c.source == 'header'), None)
        if header is None and joint_stamp_ns is not None and len(joint_stamp_ns) and \
                np.any(np.asarray(joint_stamp_ns) != 0):
            header = _mapped(mode, 'header', 'header', 'the JointState header stamps',
                             start_ns, end_ns, joint_log_ns, joint_stamp_ns)
        if header is not None:
            header.base, header.description = 'header', 'the JointState header stamps'
            return header
        stamped = joint_stamp_ns is not None and np.any(np.asarray(joint_stamp_ns) != 0)
        why = 'jump back' if stamped else 'are zero'
        return log_time(mode, start_ns, end_ns, f'log time (the header stamps {why})',
                        notes=[f'{joint_topic}: header stamps {why}; using log times'])
    best = candidates[0] if candidates else None
    if best is not None:
        best.notes = notes + _disagreements(best, candidates[1:])
    if mode == 'log':
        chosen = log_time(mode, start_ns, end_ns, 'log time (asked for)')
        if best is not None and best.differs:
            chosen.notes.append(f'log time as asked; the {best.summary()}')
        return chosen
    if best is not None:
        if best.differs:
            best.notes.append(f'time: {best.summary()}; every time, duration and frequency '
                              f'here is in simulated time (--time-base log for the log time)')
        return best
    if mode == 'sim':
        raise AnalysisError(
            'no simulated time in the bag: no /clock, the JointState header stamps are zero '
            'or the log times, and no simulation diagnostics with sim_time; use '
            '--time-base log (or auto)')
    if simulated or _rtf_evidence(reports):
        description = 'log time: the simulated time is not established'
        notes.append(
            'time base not established: no /clock, the JointState header stamps are zero or '
            'the log times, and no simulation diagnostics with sim_time; the log time is '
            'used, so if the simulation did not run at real_time_factor 1 every time, '
            'duration and frequency here is off by that factor')
        return log_time(mode, start_ns, end_ns, description, established=False, notes=notes)
    return log_time(mode, start_ns, end_ns, 'log time (no simulated time recorded)',
                    notes=notes)


def _candidates(mode, start_ns, end_ns, clock, joint_log_ns, joint_stamp_ns, reports,
                joint_topic):
    """Return the usable simulated-time axes, best first, and notes on the unusable ones."""
    candidates, notes = [], []
    if clock is not None and len(clock[0]):
        made = _mapped(mode, 'sim', 'clock', _DESCRIPTIONS['clock'], start_ns, end_ns,
                       *clock)
        if made is None:
            notes.append('/clock jumps back or holds fewer than two distinct times: not used '
                         'as the time base')
        else:
            candidates.append(made)
    if joint_stamp_ns is not None and len(joint_stamp_ns) and \
            np.all(np.asarray(joint_stamp_ns) != 0):
        if not _header_is_log(joint_log_ns, joint_stamp_ns, start_ns, end_ns):
            made = _mapped(mode, 'sim', 'header', _DESCRIPTIONS['header'], start_ns, end_ns,
                           joint_log_ns, joint_stamp_ns)
            if made is None:
                notes.append(f'{joint_topic}: the header stamps jump back: not used as the '
                             f'time base')
            else:
                candidates.append(made)
    if reports is not None and reports.log_ns.size:
        made = _mapped(mode, 'sim', 'diagnostics', _DESCRIPTIONS['diagnostics'], start_ns,
                       end_ns, reports.log_ns, reports.sim_ns)
        if made is None and reports.log_ns.size == 1:
            made = _single_report(mode, start_ns, end_ns, reports)
        if made is None:
            notes.append("the simulation diagnostics' sim_time jumps back (a reset?) or does "
                         'not advance: not used as the time base')
        else:
            candidates.append(made)
    return candidates, notes


def _disagreements(best, others):
    """Return notes on the other sources whose rate differs from the chosen one."""
    notes = []
    for other in others:
        if abs(other.rate - best.rate) > RATE_TOLERANCE * max(abs(best.rate), 1e-12):
            notes.append(f'time sources disagree: {best.description} runs at x{best.rate:.4g} '
                         f'of the log time, {other.description} at x{other.rate:.4g}; '
                         f'using the first')
    return notes


# --- decoding --------------------------------------------------------------------------------

def clock_values(raw):
    """
    Return the values, ns, of a ``rosgraph_msgs/msg/Clock`` topic (a ``RawSeries``).

    Raises
    ------
    crane_absorber.errors.CdrError
        A message is not a plain CDR Clock (a ``ValueError`` too).

    """
    values = np.empty(len(raw), dtype=np.int64)
    for i, data in enumerate(raw.items):
        values[i] = _stamp(data)
    return values


def header_stamps(raw):
    """Return the header stamps, ns, of a topic whose messages start with a std_msgs/Header."""
    return clock_values(raw)


def _stamp(data):
    """Return the builtin_interfaces/Time at the start of a plain CDR message, ns."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise CdrError('not a plain CDR message with a time first')
    sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
    return sec * 1_000_000_000 + nanosec


def simulation_reports(raw):
    """
    Return the node's ``simulation`` status of a DiagnosticArray topic (a ``RawSeries``).

    Read straight from the CDR bytes (the status named ``simulation`` or ``*: simulation``,
    its ``sim_time`` and ``real_time_factor``): deserialising every report with rclpy would
    cost about a millisecond each. None when no message has the status.
    """
    log_ns, sim_ns, factors, statuses = [], [], [], 0
    for ns, data in zip(np.asarray(raw.log_time).tolist(), raw.items):
        values = _simulation_values(bytes(data))
        if values is None:
            continue
        statuses += 1
        if 'real_time_factor' in values:
            factors.append(values['real_time_factor'])
        try:
            seconds = float(values['sim_time'])
        except (KeyError, ValueError):
            continue
        if math.isfinite(seconds):
            log_ns.append(ns)
            sim_ns.append(int(round(seconds * 1e9)))
    if not statuses:
        return None
    return SimulationReports(np.asarray(log_ns, dtype=np.int64),
                             np.asarray(sim_ns, dtype=np.int64), factors, statuses)


_SIMULATION = b'simulation\x00'


def _simulation_values(data):
    """
    Return the key/value pairs of the ``simulation`` status in a CDR DiagnosticArray, or None.

    A DiagnosticStatus is: octet level, string name, string message, string hardware_id,
    sequence of KeyValue (string key, string value); strings are a uint32 length (with the
    NUL) then the bytes, aligned to 4 from the end of the encapsulation header.
    """
    if len(data) < 8 or data[0] != 0 or data[1] not in (0, 1):
        return None
    order = '<I' if data[1] == 1 else '>I'
    end = 0
    while True:
        end = data.find(_SIMULATION, end)
        if end < 0:
            return None
        end += len(_SIMULATION)          # just after the NUL of a candidate name
        if _is_status_name(data, end, order):
            values = _status_values(data, end, order)
            if values is not None and ('sim_time' in values or
                                       'real_time_factor' in values):
                return values


def _status_values(data, pos, order):
    """Return the key/value pairs of the status whose name ends at ``pos``, or None."""
    try:
        for _ in range(2):               # message, hardware_id
            pos, _text = _string(data, pos, order)
        pos += (-(pos - 4)) % 4
        (count,) = struct.unpack_from(order, data, pos)
        pos += 4
        values = {}
        for _ in range(min(count, len(data))):
            pos, key = _string(data, pos, order)
            pos, value = _string(data, pos, order)
            values[key] = value
    except (struct.error, ValueError):
        return None
    return values


def _is_status_name(data, end, order):
    """Tell whether the CDR string ending at ``end`` is a status name ``[*: ]simulation``."""
    for length in range(len(_SIMULATION), min(end - 4, 512) + 1):
        start = end - length
        if (start - 8) % 4 or start < 8:
            continue
        if struct.unpack_from(order, data, start - 4)[0] == length:
            name = data[start:end - 1]
            return name == b'simulation' or name.endswith(b': simulation')
    return False


def _string(data, pos, order):
    """Return (position after, text) of the CDR string at ``pos`` (aligned first)."""
    pos += (-(pos - 4)) % 4
    (length,) = struct.unpack_from(order, data, pos)
    pos += 4
    if length == 0:
        return pos, ''
    if pos + length > len(data):
        raise CdrError('string past the end')
    return pos + length, data[pos:pos + length - 1].decode('utf-8', 'replace')
