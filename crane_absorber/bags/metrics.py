"""
Swing metrics of a recorded run: :func:`analyze` a :class:`~.telemetry.Telemetry`.

Per body (every joint except the hoist, plus the baseline channel) the peak and RMS swing,
the envelope (sliding-window peak of ``|angle|``,
:func:`crane_absorber.amplitude.peak_envelope`), the dominant frequencies of the spectrum
(:mod:`~crane_absorber.bags.spectrum`),
the reduction of the payload swing against the baseline (the same crane without absorber,
under the same inputs), the hoist profile, the swing amplitude against the cable length, and
the commands received and rejected.  Results are dataclasses holding numpy arrays (for plots
and CSV) with ``to_dict()`` giving the JSON-ready summary.

Every time-based figure (durations, spectra and dominant frequencies, envelope windows, the
final windows, hoist speeds and moves, the reduction windows) is on the telemetry's time
axis: the recording's simulated time when it differs from the log time
(:mod:`crane_absorber.bags.timebase`), so a run at ``real_time_factor`` 5 shows its swing
at the pendulum's frequency, not at five times it.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional

from crane_absorber import amplitude
from crane_absorber.bags.spectrum import dominant_frequencies, FrequencyPeak, spectrum
from crane_absorber.bags.spectrum import Spectrum
from crane_absorber.bags.telemetry import (
    Command, HOIST_JOINT, JOINT_ROLES, load, ParameterChange, PAYLOAD_JOINT,
    PAYLOAD_LATERAL_JOINT, Rejection, TRAVEL_JOINTS,
)
from crane_absorber.errors import AnalysisError, cut
import numpy as np

#: Speed above which the hoist counts as moving, m/s.
HOIST_MOVING_SPEED = 1e-3
#: Cable-length span below which the amplitude is given in one bin, m.
LENGTH_SPAN_MIN = 1e-3
#: Share of the record (at least one envelope window) that the 'final' values average.
FINAL_SHARE = 0.1
#: Longest text (characters) or list (items) the JSON summary holds of what a bag recorded:
#: a longer command or parameter value is cut with its true length beside it (``value_size``,
#: ``old_size``), any other longer text (a topic, a diagnostic value, a note) ends with
#: ``... (N characters)``. The CSV files keep every value whole.
JSON_VALUE_LIMIT = 1000


@dataclass
class Reduction:
    """
    Reduction of the payload swing amplitude against the baseline (no absorber).

    ``peak``, ``mean`` and ``final`` are ``1 - payload / baseline`` of the largest, the
    time-averaged and the final (last :data:`FINAL_SHARE` of the record) amplitude; 0.6 means
    the absorber removes 60 % of the swing. ``compared`` and ``reference`` name the two
    amplitude sources; ``t``, ``compared_values`` and ``reference_values`` are the two
    amplitudes as compared (the reference interpolated onto ``t``), for the plots.
    """

    peak: float
    mean: float
    final: float
    compared: str
    reference: str
    t: Optional[np.ndarray] = field(default=None, repr=False)
    compared_values: Optional[np.ndarray] = field(default=None, repr=False)
    reference_values: Optional[np.ndarray] = field(default=None, repr=False)

    def to_dict(self):
        """JSON-ready summary (no arrays)."""
        return {'peak': self.peak, 'mean': self.mean, 'final': self.final,
                'peak_db': self.peak_db, 'mean_db': self.mean_db, 'compared': self.compared,
                'reference': self.reference}

    @property
    def peak_db(self):
        """Peak amplitude ratio, dB (negative: less swing)."""
        return _db(1.0 - self.peak)

    @property
    def mean_db(self):
        """Mean amplitude ratio, dB."""
        return _db(1.0 - self.mean)


def _db(ratio):
    return 20.0 * math.log10(ratio) if ratio > 0 else -math.inf


@dataclass
class BodyMetrics:
    """
    Swing metrics of one body.

    Angles in rad (or the joint's unit for joints of other bags). For the baseline channel
    (an amplitude topic without angle) only the amplitude fields are filled and the angle
    fields are NaN.

    Attributes
    ----------
    name : str
        Joint name, or the topic for an amplitude-only channel.
    role : {'payload', 'absorber', 'baseline', 'joint'}
    source : str
        Where the samples come from (``topic[joint]`` or a topic).
    samples : int
    duration : float
        s.
    peak, rms, mean : float
        ``max |angle|``, time-weighted RMS of the angle, mean angle.
    envelope_window : float
        Window of the envelope (sliding peak of ``|angle|``), s.
    envelope_max, envelope_mean, envelope_final : float
        Largest, time-averaged and final value of the envelope (for the baseline channel: of
        its amplitude topic).
    recorded_amplitude : dict or None
        ``{'topic', 'max', 'mean', 'final'}`` of the node's own amplitude topic of this body.
    dominant : list of FrequencyPeak
    reduction : Reduction or None
        Payload only, when a baseline channel exists.
    t, angle, envelope : numpy.ndarray
        The samples and the envelope, for plots and CSV (not in ``to_dict``).
    spectrum : Spectrum or None

    """

    name: str
    role: str
    source: str
    samples: int
    duration: float
    peak: float
    rms: float
    mean: float
    envelope_window: float
    envelope_max: float
    envelope_mean: float
    envelope_final: float
    recorded_amplitude: Optional[dict]
    dominant: List[FrequencyPeak]
    reduction: Optional[Reduction]
    t: np.ndarray = field(repr=False)
    angle: Optional[np.ndarray] = field(repr=False)
    envelope: np.ndarray = field(repr=False)
    spectrum: Optional[Spectrum] = field(repr=False)


@dataclass
class HoistProfile:
    """
    Cable length over the run (the ``hoist`` joint), m and m/s.

    ``moves`` lists the hoisting phases as ``(t_start, t_end, length_start, length_end)``
    (at most ``MAX_MOVES``; ``moves_total`` counts them all).
    """

    joint: str
    length_start: float
    length_end: float
    length_min: float
    length_max: float
    travel: float
    max_speed: float
    moving_time: float
    moves: list
    moves_total: int
    t: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    speed: np.ndarray = field(repr=False)

    MAX_MOVES = 50


@dataclass
class AmplitudeBin:
    """Mean envelope of each body (and the baseline) over a cable-length interval."""

    length_low: float
    length_high: float
    samples: int
    amplitude: Dict[str, float]


@dataclass
class Orbit:
    """
    The payload's sway in both horizontal axes (bags of the spatial model).

    From the joints ``payload_swing`` (th, the swing along x) and ``payload_swing_lateral``
    (ps, along y, REP 103): the cable direction is (sin th, cos th sin ps, -cos th cos ps),
    so the horizontal offset of the hub is l (sin th, cos th sin ps) and the swing radius
    (the cable's angle from the vertical) is arccos(cos th cos ps). Over the final window
    (the last :data:`FINAL_SHARE` of the record, at least one envelope window):

    Attributes
    ----------
    radius_peak, radius_final : float
        Largest swing radius, rad, over the record and over the final window.
    heading : float
        Direction of the swing's principal axis, deg from x towards y, in (-90, 90].
    ellipticity : float
        Minor over major axis of the swing (RMS along the principal axes): 0 for a swing in
        one plane, 1 for a circular whirl.
    axis_peak : dict
        Largest final-window swing along x and along y, rad (``{'x': ..., 'y': ...}``).
    by_heading : list of (float, float)
        ``(heading deg, largest final-window swing angle along that heading, rad)``, every
        15 deg over [0, 180).
    length_scaled : bool
        True when the offsets are metres (a ``hoist`` joint gives l), else per metre of cable.
    t, x, y : numpy.ndarray
        The horizontal offset of the hub, for the orbit plot (not in ``to_dict``).

    """

    radius_peak: float
    radius_final: float
    heading: float
    ellipticity: float
    axis_peak: Dict[str, float]
    by_heading: list
    length_scaled: bool
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)

    HEADING_STEP = 15.0

    def to_dict(self):
        """JSON-ready summary (no arrays)."""
        return {'radius_peak': self.radius_peak, 'radius_final': self.radius_final,
                'heading_deg': self.heading, 'ellipticity': self.ellipticity,
                'axis_peak': dict(self.axis_peak),
                'by_heading': [{'heading_deg': h, 'peak': a} for h, a in self.by_heading],
                'offset_unit': 'm' if self.length_scaled else 'm per m of cable'}


def orbit(t, swing, lateral, length=None, window=0.0):
    """
    Return the :class:`Orbit` of the payload from its two swing angles, rad.

    ``length`` (m, per sample) scales the offsets; ``window`` (s) is the least span of the
    final window. None when fewer than two samples have both angles.
    """
    keep = np.isfinite(swing) & np.isfinite(lateral)
    if length is not None:
        keep &= np.isfinite(length)
    t, th, ps = t[keep], swing[keep], lateral[keep]
    if t.size < 2:
        return None
    scale = 1.0 if length is None else length[keep]
    u, v = np.sin(th), np.cos(th) * np.sin(ps)          # direction of the cable, horizontal
    radius = np.arccos(np.clip(np.cos(th) * np.cos(ps), -1.0, 1.0))
    final = _final_mask(t, window)
    uf, vf = u[final], v[final]
    cov = np.cov(np.vstack([uf, vf]), bias=True) if uf.size > 1 else np.zeros((2, 2))
    values, vectors = np.linalg.eigh(cov)
    major = vectors[:, 1]
    heading = math.degrees(math.atan2(major[1], major[0]))
    heading = heading - 180.0 if heading > 90.0 else heading + 180.0 if heading <= -90.0 \
        else heading
    ellipticity = math.sqrt(max(values[0], 0.0) / values[1]) if values[1] > 0 else 0.0
    by_heading = []
    for k in range(int(180.0 / Orbit.HEADING_STEP)):
        phi = math.radians(k * Orbit.HEADING_STEP)
        along = min(1.0, float(np.max(np.abs(uf * math.cos(phi) + vf * math.sin(phi)))))
        by_heading.append((k * Orbit.HEADING_STEP, math.asin(along)))
    return Orbit(
        radius_peak=float(np.max(radius)), radius_final=float(np.max(radius[final])),
        heading=float(heading), ellipticity=float(ellipticity),
        axis_peak={'x': float(np.arcsin(np.max(np.abs(uf)))),
                   'y': float(np.arcsin(np.max(np.abs(vf))))},
        by_heading=by_heading, length_scaled=length is not None, t=t, x=u * scale,
        y=v * scale)


@dataclass
class Analysis:
    """Everything :func:`analyze` finds in a bag; ``to_dict()`` is the JSON summary."""

    path: str
    joint_topic: str
    duration: float
    time_base: str
    bodies: List[BodyMetrics]
    hoist: Optional[HoistProfile]
    amplitude_vs_length: List[AmplitudeBin]
    commands: List[Command]
    rejections: List[Rejection]
    diagnostics: Dict[str, Dict[str, str]]
    notes: List[str]
    orbit: Optional[Orbit] = None
    #: Spatial bags: ``{'x': Reduction, 'y': Reduction}``, the payload's swing along each
    #: axis against the baseline's along the same axis (``*/swing_amplitude_axes``).
    axis_reductions: Dict[str, Reduction] = field(default_factory=dict)
    #: The recorded parameter changes (``/parameter_events``), by time.
    parameter_changes: List[ParameterChange] = field(default_factory=list)
    #: The parameters' values at the start of the recording (not changes; see
    #: :attr:`crane_absorber.bags.telemetry.Telemetry.initial_parameters`).
    initial_parameters: List[ParameterChange] = field(default_factory=list)
    #: The time axis of every time, duration and frequency here, and why
    #: (:class:`crane_absorber.bags.timebase.TimeBase`); None for a hand-made telemetry.
    time: Optional[object] = None

    @property
    def time_description(self):
        """Describe the time axis in words (``'simulated, from /clock'``, ``'log time'``)."""
        return self.time.summary() if self.time is not None else f'{self.time_base} time'

    def body(self, name_or_role):
        """Return the :class:`BodyMetrics` with this name or role (first match), or None."""
        for body in self.bodies:
            if body.name == name_or_role:
                return body
        for body in self.bodies:
            if body.role == name_or_role:
                return body
        return None

    @property
    def rejected_total(self):
        """Commands the node reported as rejected during the recording."""
        return sum(r.count for r in self.rejections)

    def command_counts(self):
        """``{topic: number of commands received}``."""
        counts = {}
        for command in self.commands:
            counts[command.topic] = counts.get(command.topic, 0) + 1
        return counts

    def parameter_counts(self):
        """``{parameter name: number of recorded changes}``."""
        counts = {}
        for change in self.parameter_changes:
            counts[change.name] = counts.get(change.name, 0) + 1
        return counts

    def to_dict(self):
        """JSON-ready summary (no sample arrays; NaN and infinities as None)."""
        bodies = []
        for b in self.bodies:
            item = {k: getattr(b, k) for k in (
                'name', 'role', 'source', 'samples', 'duration', 'peak', 'rms', 'mean',
                'envelope_window', 'envelope_max', 'envelope_mean', 'envelope_final',
                'recorded_amplitude')}
            item['dominant_frequencies'] = [
                {'frequency': p.frequency, 'period': p.period, 'amplitude': p.amplitude}
                for p in b.dominant]
            item['reduction'] = None if b.reduction is None else b.reduction.to_dict()
            bodies.append(item)
        hoist = None
        if self.hoist is not None:
            h = self.hoist
            hoist = {k: getattr(h, k) for k in (
                'joint', 'length_start', 'length_end', 'length_min', 'length_max', 'travel',
                'max_speed', 'moving_time', 'moves_total')}
            hoist['moves'] = [{'t_start': a, 't_end': b, 'length_start': c, 'length_end': d}
                              for a, b, c, d in h.moves]
        document = {
            'bag': self.path,
            'joint_topic': self.joint_topic,
            'duration': self.duration,
            'time_base': self.time_base,
            'time': None if self.time is None else self.time.to_dict(),
            'units': {'angle': 'rad', 'length': 'm', 'speed': 'm/s', 'time': 's',
                      'frequency': 'Hz'},
            'bodies': bodies,
            'hoist': hoist,
            'amplitude_vs_length': [
                {'length_low': b.length_low, 'length_high': b.length_high,
                 'samples': b.samples, 'amplitude': b.amplitude}
                for b in self.amplitude_vs_length],
            'commands': {'received': self.command_counts(), 'total': len(self.commands),
                         'list': [_bounded({'t': c.t, 'topic': c.topic, 'type': c.type},
                                           value=c.value) for c in self.commands]},
            'parameter_changes': {
                'changed': self.parameter_counts(), 'total': len(self.parameter_changes),
                'list': [_bounded({'t': p.t, 'node': p.node, 'name': p.name, 'kind': p.kind},
                                  old=p.old, old_known=p.old_known, value=p.value)
                         for p in self.parameter_changes],
                'initial': {'total': len(self.initial_parameters),
                            'list': [_bounded({'t': p.t, 'node': p.node, 'name': p.name},
                                              value=p.value)
                                     for p in self.initial_parameters]}},
            'rejected': {'total': self.rejected_total,
                         'reports': [{'t': r.t, 'count': r.count, 'total': r.total,
                                      'sources': r.sources, 'last': r.last}
                                     for r in self.rejections]},
            'diagnostics': self.diagnostics,
            'orbit': None if self.orbit is None else self.orbit.to_dict(),
            'axis_reductions': {k: r.to_dict() for k, r in self.axis_reductions.items()},
            'notes': self.notes,
        }
        return _clean(document)


def _bounded(item, **values):
    """
    Add ``values`` to the JSON ``item``, each cut to :data:`JSON_VALUE_LIMIT` when longer.

    A cut text keeps its first characters and ends with ``...``, a cut list its first items;
    ``<key>_size`` then gives the true length (characters or items).
    """
    for key, value in values.items():
        size = len(value) if isinstance(value, (str, list, tuple)) else 0
        if size > JSON_VALUE_LIMIT:
            value = (value[:JSON_VALUE_LIMIT - 3] + '...' if isinstance(value, str)
                     else list(value[:JSON_VALUE_LIMIT]))
        item[key] = value
        if size > JSON_VALUE_LIMIT:
            item[key + '_size'] = size
    return item


def _clean(value):
    if isinstance(value, dict):
        return {cut(k, JSON_VALUE_LIMIT): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, str) and len(value) > JSON_VALUE_LIMIT:
        return cut(value, JSON_VALUE_LIMIT)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _time_mean(t, x):
    """Time-weighted mean (trapezoid); the plain mean for a single sample."""
    if t.size == 1 or t[-1] <= t[0]:
        return float(np.mean(x))
    return float(np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(t)) / (t[-1] - t[0]))


def _final_mask(t, window):
    span = max(FINAL_SHARE * (t[-1] - t[0]), window)
    return t >= t[-1] - span


def _amplitude_stats(t, values, window):
    """(max, mean, final) of an amplitude series, ignoring NaN."""
    keep = np.isfinite(values)
    t, values = t[keep], values[keep]
    if values.size == 0:
        return math.nan, math.nan, math.nan
    final = _final_mask(t, window)
    return float(np.max(values)), _time_mean(t, values), _time_mean(t[final], values[final])


def _envelope_window(dominant, t, requested):
    if requested is not None:
        return float(requested)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    if dominant and dominant[0].frequency > 0:
        window = dominant[0].period
    else:
        window = duration / 4.0 if duration > 0 else step
    return float(min(max(window, 5.0 * step), max(duration, step)))


def _body(name, role, source, t, x, window, peaks, recorded):
    keep = np.isfinite(x)
    t, x = t[keep], x[keep]
    if t.size < 2:
        return None
    spec = spectrum(t, x) if t.size >= 8 else None
    dominant = dominant_frequencies(spec, peaks) if spec is not None else []
    window = _envelope_window(dominant, t, window)
    envelope = amplitude.peak_envelope(t, x, window)
    env_max, env_mean, env_final = _amplitude_stats(t, envelope, window)
    return BodyMetrics(
        name=name, role=role, source=source, samples=int(t.size),
        duration=float(t[-1] - t[0]), peak=float(np.max(np.abs(x))),
        rms=amplitude.rms(t, x) if t[-1] > t[0] else float(np.sqrt(np.mean(x * x))),
        mean=_time_mean(t, x), envelope_window=window, envelope_max=env_max,
        envelope_mean=env_mean, envelope_final=env_final, recorded_amplitude=recorded,
        dominant=dominant, reduction=None, t=t, angle=x, envelope=envelope, spectrum=spec)


def _recorded(series, window):
    if series is None or series.value.size == 0:
        return None
    peak, mean, final = _amplitude_stats(series.t, series.value, window)
    return {'topic': series.topic, 'max': peak, 'mean': mean, 'final': final}


def _reduction(payload, baseline, telemetry, window):
    """Compare like with like: the node's two amplitude topics if both exist."""
    compared_series = telemetry.amplitudes.get('payload')
    if baseline.angle is None and compared_series is not None:
        t, compared, name = compared_series.t, compared_series.value, compared_series.topic
    else:
        t, compared, name = payload.t, payload.envelope, f'envelope of {payload.source}'
    reference = baseline.source if baseline.angle is None else \
        f'envelope of {baseline.source}'
    return _compare(t, compared, name, baseline.t, baseline.envelope, reference, window)


def _compare(t, compared, name, base_t, base, reference, window):
    """Return the :class:`Reduction` of one amplitude against a reference one, or None."""
    keep = np.isfinite(compared)
    t, compared = t[keep], compared[keep]
    base = np.interp(t, base_t, base, left=np.nan, right=np.nan)
    inside = np.isfinite(base) & (base > 0)
    if np.count_nonzero(inside) < 2:
        return None
    t, compared, base = t[inside], compared[inside], base[inside]
    final = _final_mask(t, window)

    def ratio(a, b):
        return 1.0 - a / b if b > 0 else math.nan

    return Reduction(
        peak=ratio(float(np.max(compared)), float(np.max(base))),
        mean=ratio(_time_mean(t, compared), _time_mean(t, base)),
        final=ratio(_time_mean(t[final], compared[final]), _time_mean(t[final], base[final])),
        compared=name, reference=reference, t=t, compared_values=compared,
        reference_values=base)


def _axis_reductions(telemetry, bodies, window):
    """
    Per axis, the payload's swing against the baseline's along the same axis.

    The node's ``baseline/swing_amplitude_axes`` is the reference; the payload's
    ``payload/swing_amplitude_axes`` is compared with it (the same estimator), else the
    envelope of the payload's joint of that axis. Empty without a per-axis baseline.
    """
    base = telemetry.amplitude_axes.get('baseline')
    if base is None:
        return {}
    compared = telemetry.amplitude_axes.get('payload')
    out = {}
    for axis, role in (('x', 'payload'), ('y', 'payload_lateral')):
        if compared is not None:
            t, values, name = compared.t, getattr(compared, axis), f'{compared.topic}.{axis}'
        else:
            body = next((b for b in bodies if b.role == role), None)
            if body is None:
                continue
            t, values, name = body.t, body.envelope, f'envelope of {body.source}'
        reduction = _compare(t, values, name, base.t, getattr(base, axis),
                             f'{base.topic}.{axis}', window)
        if reduction is not None:
            out[axis] = reduction
    return out


def _hoist_profile(joint, t, length, velocity):
    keep = np.isfinite(length)
    t, length = t[keep], length[keep]
    if t.size == 0:
        return None
    if velocity is not None and np.any(np.isfinite(velocity[keep])) and np.any(
            velocity[keep] != 0):
        speed = np.nan_to_num(velocity[keep])
    elif t.size > 1:
        speed = np.gradient(length, t)
    else:
        speed = np.zeros(1)
    moving = np.abs(speed) > HOIST_MOVING_SPEED
    dt = np.diff(t) if t.size > 1 else np.zeros(0)
    moving_time = float(np.sum(dt[moving[:-1]])) if t.size > 1 else 0.0
    moves = []
    if np.any(moving):
        edges = np.diff(np.concatenate(([0], moving.astype(np.int8), [0])))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        for a, b in zip(starts.tolist(), ends.tolist()):
            moves.append((float(t[a]), float(t[b]), float(length[a]), float(length[b])))
    return HoistProfile(
        joint=joint, length_start=float(length[0]), length_end=float(length[-1]),
        length_min=float(np.min(length)), length_max=float(np.max(length)),
        travel=float(np.sum(np.abs(np.diff(length)))), max_speed=float(np.max(np.abs(speed))),
        moving_time=moving_time, moves=moves[:HoistProfile.MAX_MOVES],
        moves_total=len(moves), t=t, length=length, speed=speed)


def _amplitude_vs_length(hoist, bodies, bins):
    if hoist is None or hoist.t.size == 0:
        return []
    low, high = hoist.length_min, hoist.length_max
    if high - low < LENGTH_SPAN_MIN:
        edges = np.array([low, high])
    else:
        edges = np.linspace(low, high, bins + 1)
    out = []
    sampled = {}
    for body in bodies:
        sampled[body.name] = np.interp(hoist.t, body.t, body.envelope, left=np.nan,
                                       right=np.nan)
    index = np.clip(np.searchsorted(edges, hoist.length, side='right') - 1, 0,
                    edges.size - 2)
    for k in range(edges.size - 1):
        inside = index == k
        count = int(np.count_nonzero(inside))
        if count == 0:
            continue
        values = {}
        for name, envelope in sampled.items():
            chosen = envelope[inside]
            chosen = chosen[np.isfinite(chosen)]
            values[name] = float(np.mean(chosen)) if chosen.size else math.nan
        out.append(AmplitudeBin(float(edges[k]), float(edges[k + 1]), count, values))
    return out


def analyze(telemetry, window=None, peaks=3, length_bins=20, hoist_joint=HOIST_JOINT):
    """
    Compute the swing metrics of every body of a :class:`Telemetry`.

    Every joint but the hoist is a body; in a bag of the node (a ``payload_swing`` joint) its
    travel joints ``trolley`` and ``bridge`` (m) are not.

    Parameters
    ----------
    telemetry : Telemetry
        What :func:`~crane_absorber.bags.telemetry.load` read from a bag.
    window : float, optional
        Envelope window, s; by default the period of a body's strongest spectral line (at
        least 5 samples, at most the record).
    peaks : int
        Dominant frequencies reported per body.
    length_bins : int
        Cable-length intervals of the amplitude-against-length table.
    hoist_joint : str
        Name of the joint whose position is the cable length, m.

    Returns
    -------
    Analysis

    Raises
    ------
    AnalysisError
        Bad options, or fewer than two samples of every joint.

    """
    if window is not None and not (math.isfinite(window) and window > 0):
        raise AnalysisError(f'window must be a finite number > 0 s, got {window!r}')
    if not (isinstance(peaks, int) and 0 <= peaks <= 50):
        raise AnalysisError(f'peaks must be an integer in [0, 50], got {peaks!r}')
    if not (isinstance(length_bins, int) and 1 <= length_bins <= 10000):
        raise AnalysisError(f'length_bins must be an integer in [1, 10000], got '
                            f'{length_bins!r}')
    joints = telemetry.joints
    bodies = []
    travel = TRAVEL_JOINTS if PAYLOAD_JOINT in joints.names else ()   # the node's bags
    for name in joints.names:
        if name == hoist_joint or name in travel or name not in joints.position:
            continue
        role = JOINT_ROLES.get(name, 'joint')
        recorded = _recorded(telemetry.amplitudes.get(role), window or 0.0)
        body = _body(name, role, f'{joints.topic}[{name}]', joints.t, joints.position[name],
                     window, peaks, recorded)
        if body is not None:
            bodies.append(body)
    baseline = next((b for b in bodies if b.role == 'baseline'), None)
    if baseline is None:
        baseline = _baseline_channel(telemetry.amplitudes.get('baseline'), window)
        if baseline is not None:
            bodies.append(baseline)
    if not bodies:
        raise AnalysisError(f'{joints.topic}: no joint besides {hoist_joint!r} has two '
                            f'finite samples')
    notes = _notes(telemetry, bodies)
    payload = next((b for b in bodies if b.role == 'payload'), None)
    if payload is not None and baseline is not None:
        payload.reduction = _reduction(payload, baseline, telemetry, payload.envelope_window)
    axis_reductions = {}
    if PAYLOAD_LATERAL_JOINT in joints.position:
        axis_reductions = _axis_reductions(telemetry, bodies, payload.envelope_window
                                           if payload is not None else 0.0)
    hoist = None
    if hoist_joint in joints.position:
        hoist = _hoist_profile(hoist_joint, joints.t, joints.position[hoist_joint],
                               joints.velocity.get(hoist_joint))
    sway = None
    if PAYLOAD_JOINT in joints.position and PAYLOAD_LATERAL_JOINT in joints.position:
        sway = orbit(joints.t, joints.position[PAYLOAD_JOINT],
                     joints.position[PAYLOAD_LATERAL_JOINT],
                     joints.position.get(hoist_joint),
                     payload.envelope_window if payload is not None else 0.0)
    return Analysis(
        path=telemetry.path, joint_topic=joints.topic, duration=telemetry.duration,
        time_base=telemetry.time_base, bodies=bodies, hoist=hoist,
        amplitude_vs_length=_amplitude_vs_length(hoist, bodies, length_bins),
        commands=list(telemetry.commands), rejections=list(telemetry.rejections),
        diagnostics=dict(telemetry.diagnostics), notes=notes, orbit=sway,
        axis_reductions=axis_reductions, parameter_changes=list(telemetry.parameter_changes),
        initial_parameters=list(getattr(telemetry, 'initial_parameters', ())),
        time=getattr(telemetry, 'time', None))


def _baseline_channel(series, window):
    """Return the baseline as an amplitude-only body (no angle), or None without samples."""
    if series is None or not series.value.size:
        return None
    keep = np.isfinite(series.value)
    t, value = series.t[keep], series.value[keep]
    if not t.size:
        return None
    stats = _amplitude_stats(t, value, window or 0.0)
    return BodyMetrics(
        name=series.topic, role='baseline', source=series.topic, samples=int(t.size),
        duration=float(t[-1] - t[0]), peak=math.nan, rms=math.nan, mean=math.nan,
        envelope_window=math.nan, envelope_max=stats[0], envelope_mean=stats[1],
        envelope_final=stats[2], recorded_amplitude=_recorded(series, 0.0),
        dominant=[], reduction=None, t=t, angle=None, envelope=value, spectrum=None)


def _notes(telemetry, bodies):
    """Return the telemetry's notes plus recorder drops and too short records."""
    notes = list(telemetry.notes)
    for name, values in telemetry.diagnostics.items():
        if name.endswith('recording') and values.get('dropped', '0') not in ('', '0'):
            notes.append(f'the recorder reported {values["dropped"]} dropped message(s) '
                         f'({name}): the record has gaps')
    for body in bodies:
        if body.spectrum is not None and body.dominant and \
                body.duration * body.dominant[0].frequency < 2.0:
            resolution = body.spectrum.frequency[1] - body.spectrum.frequency[0]
            notes.append(f'{body.name}: the record holds fewer than two periods of its '
                         f'strongest line; its frequencies are coarse (resolution '
                         f'{resolution:.3g} Hz)')
    return notes


def analyze_bag(path, joint_topic=None, time_base='auto', **options):
    """:func:`load` then :func:`analyze`; ``options`` go to :func:`analyze`."""
    return analyze(load(path, joint_topic=joint_topic, time_base=time_base), **options)
