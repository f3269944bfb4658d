"""
Design-chart data for pendulum absorbers, and the relative-vs-absolute damping comparison.

The question an engineer brings: *for my payload, my range of cable lengths and the absorber
mass and size I can afford, how much less will the payload swing — with the absorber frozen
(tuned once) and with it retuned as the cable pays out?* :func:`design_point` answers it for
one absorber, :func:`design_chart` over a grid of allowed masses and sizes.

Conventions
-----------
- Payload damping: a damping *ratio* zeta1 of the payload alone at every cable length,
  c1 = 2 zeta1 Omega m l^2 with m the payload mass and Omega = sqrt(g / l) (the same c1 acts
  on the crane with its absorber). The paper's d1 = 0.05 is zeta1 = 0.025 (with m + 3M for
  m; a 10 % difference at mu = 0.05).
- Size: the largest distance of an absorber mass from its bearing — the arm length h1 for the
  tri-pendulum (Case III), the pendulum length L2 for an absorber hung below the payload
  (Case II). Retuning never moves it beyond the size: where the tuning asks for more the
  absorber stays at the size with Den Hartog's damping for that geometry (``size_limited``).
- Tri-pendulum side arms h2 (fixed; only the lower mass moves along its arm): by default the
  largest h2 for which the corrected Den Hartog rule has a root within the size at every
  length of the range (the effective mass ratio grows as (h2 / l)^2, so the largest h2 wins).
- Retuned: :func:`crane_absorber.tuning.retune` at each length (corrected Den Hartog by
  default, closed form; 'optimal' is the H-infinity optimum, a global search of about 0.1-0.3 s a
  length).
- Frozen: the retuned absorber of one design length, moved unchanged to every length; the
  design length is the one of the range (up to :data:`FROZEN_CANDIDATES` tried) that
  maximises the worst peak reduction over the range, unless given.
- Metrics at each length: the harmonic *peak reduction* (largest payload amplitude over the
  band 0.1-5 Omega without / with absorber, :func:`crane_absorber.tuning.performance`) and
  the broadband *RMS reduction* under a gust spectrum (linear, :func:`crane_absorber.
  broadband.spectral_response`), plus the absorber's stroke in its bearing.

All in SI; no rclpy, no matplotlib.

"""

from dataclasses import dataclass
import math

from crane_absorber import execution, model, tuning
from crane_absorber.cases import RETUNED_FIELDS
from crane_absorber.errors import check_choice, check_non_negative, check_positive
from crane_absorber.errors import CraneAbsorberError
from crane_absorber.studies import broadband
import numpy as np

DESIGN_KINDS = ('tri_pendulum', 'below')
"""Absorber kinds of the design chart: Case III (size h1) and Case II (size L2)."""

DEFAULT_DAMPING_RATIO = 0.025
"""Damping ratio of the payload alone (the paper's d1 = 0.05)."""

DEFAULT_GUST = broadband.DavenportGust(15.0, 10.0)
"""Gust spectrum of the RMS metrics: U10 = 15 m/s, Cd A = 10 m^2 (the ratio is scale-free)."""

DESIGN_BAND_FACTORS = (0.1, 5.0)
"""Band of the peak metrics in units of Omega at each length: wide, so that a detuned
absorber that moves a mode out of a narrow band cannot pass for a good one."""

FROZEN_CANDIDATES = 9
"""Largest number of design lengths tried for the frozen absorber."""

DAMPING_MODES = model.DAMPING_MODES


# --------------------------------------------------------------------------------------------
# Building the cranes


def _omega(length, gravity):
    return math.sqrt(gravity / length)


def payload_damping(mass, length, ratio, gravity=model.GRAVITY):
    """c1 = 2 zeta1 Omega m l^2 of a payload of ``mass`` kg on ``length`` m, N m s/rad."""
    return 2.0 * ratio * _omega(length, gravity) * mass * length ** 2


def _damping_unit(crane):
    """Omega J, N m s/rad per unit d2."""
    return broadband.reference_frequency(crane) * crane.reduce().inertia


def _at_length(crane, length, ratio):
    return crane.with_payload(cable_length=float(length),
                              damping=payload_damping(crane.payload.mass, length, ratio,
                                                      crane.gravity))


def _geometry_name(kind):
    """Return the absorber field that is the size: h1 (tri-pendulum) or L2 (below)."""
    return RETUNED_FIELDS[kind]


def side_arm_for_size(payload_mass, arm_mass, size, shortest_length):
    """
    Return the largest h2 whose corrected Den Hartog tuning keeps h1 <= ``size``, m.

    At the shortest cable length, and so at every longer one.

    Parameters
    ----------
    payload_mass, arm_mass : float
        kg (the tri-pendulum weighs 3 ``arm_mass``).
    size : float
        Largest allowed h1, m.
    shortest_length : float
        m.

    """
    mu = arm_mass / (payload_mass + 3.0 * arm_mass)
    limit = tuning.corrected_eta_limit(mu)
    high = min(size, shortest_length / limit * (1.0 - 1e-12))

    def h1(h2):
        roots = tuning.gamma_roots('corrected', mu, shortest_length / h2)
        return roots[0] * h2 if roots else math.inf

    if h1(high) <= size:
        return high
    low = size * 1e-6
    for _ in range(100):
        mid = 0.5 * (low + high)
        if h1(mid) <= size:
            low = mid
        else:
            high = mid
    return low


def absorber_crane(kind, payload_mass, length, absorber_mass, size, *, side_arm_length=None,
                   damping_ratio=DEFAULT_DAMPING_RATIO, damping_mode='relative',
                   gravity=model.GRAVITY, shortest_length=None):
    """
    Return an untuned crane of the design problem at one cable length (geometry at the size).

    Parameters
    ----------
    kind : {'tri_pendulum', 'below'}
        The absorber (:data:`DESIGN_KINDS`).
    payload_mass : float
        Payload with cage and hook, without the absorber, kg.
    length : float
        Cable length, m.
    absorber_mass : float
        Total absorber mass (3 M for the tri-pendulum), kg.
    size : float
        h1 (tri-pendulum) or L2 (below) allowed, m.
    side_arm_length : float, optional
        h2, m; default :func:`side_arm_for_size` at ``shortest_length`` (default ``length``).
    damping_ratio : float
        zeta1 of the payload alone.
    damping_mode : {'relative', 'absolute'}
        Absorber damping in the hub bearing or on its absolute angle.
    gravity : float
        m/s^2.
    shortest_length : float, optional
        Shortest cable length of the range, m, for the default side arm.

    """
    check_choice('kind', kind, DESIGN_KINDS)
    payload_mass = check_positive('payload_mass', payload_mass)
    length = check_positive('length', length)
    absorber_mass = check_positive('absorber_mass', absorber_mass)
    size = check_positive('size', size)
    check_non_negative('damping_ratio', damping_ratio)
    payload = model.Payload(payload_mass, length,
                            payload_damping(payload_mass, length, damping_ratio, gravity))
    if kind == 'below':
        absorber = model.HangingAbsorber(absorber_mass, size, 0.0, damping_mode)
    else:
        arm_mass = absorber_mass / 3.0
        if side_arm_length is None:
            side_arm_length = side_arm_for_size(payload_mass, arm_mass, size,
                                                length if shortest_length is None
                                                else shortest_length)
        side_arm_length = check_positive('side_arm_length', side_arm_length)
        if side_arm_length >= size:
            raise model.ParameterError('side_arm_length', side_arm_length,
                                       f'< size = {size} m (h2 < h1)')
        absorber = model.TriPendulum(arm_mass, size, side_arm_length, 0.0, damping_mode)
    crane = model.Crane(payload, absorber, gravity)
    unit = _damping_unit(crane)
    return crane.with_absorber(damping=tuning.den_hartog_d2(
        min(tuning.coupling(crane)[2], 0.5)) * unit)


def tuned_within_size(crane, size, mode='den_hartog'):
    """
    ``crane`` retuned at its cable length with its geometry kept <= ``size``.

    Returns
    -------
    crane : Crane
    size_limited : bool
        True when the tuning wanted a larger absorber (or had no solution): the geometry is
        then the size and the damping Den Hartog's for it.

    """
    name = _geometry_name(crane.kind)
    try:
        tuned = tuning.retune(crane, mode)
        if getattr(tuned.absorber, name) <= size * (1.0 + 1e-12):
            return tuned, False
    except tuning.TuningError:
        pass
    clamped = crane.with_absorber(**{name: size})
    eps = tuning.coupling(clamped)[2]
    return clamped.with_absorber(damping=tuning.den_hartog_d2(eps) * _damping_unit(clamped)), \
        True


# --------------------------------------------------------------------------------------------
# Curves over the cable length


@dataclass(frozen=True)
class DesignCurve:
    """
    How one absorber strategy performs over the cable-length range (arrays per length).

    Attributes
    ----------
    strategy : str
        'retuned' or 'frozen'.
    cable_length : ndarray
        m.
    geometry : ndarray
        h1 (tri-pendulum) or L2 (below), m.
    damping : ndarray
        c2, N m s/rad.
    size_limited : ndarray of bool
    peak_reduction : ndarray
        Harmonic band-peak payload amplitude, without / with the absorber.
    rms_reduction : ndarray
        Payload RMS swing under the gust spectrum, without / with.
    payload_peak, baseline_peak : ndarray
        rad at the design force (2 per mille of the suspended weight).
    payload_rms, baseline_rms : ndarray
        rad under the gust spectrum.
    stroke_peak, stroke_rms : ndarray
        Absorber swing relative to the cage (its bearing stroke), peak at the design force
        and RMS under the gust, rad.
    design_length : float
        Frozen: the length it was tuned at, m; retuned: NaN.

    """

    strategy: str
    cable_length: np.ndarray
    geometry: np.ndarray
    damping: np.ndarray
    size_limited: np.ndarray
    peak_reduction: np.ndarray
    rms_reduction: np.ndarray
    payload_peak: np.ndarray
    baseline_peak: np.ndarray
    payload_rms: np.ndarray
    baseline_rms: np.ndarray
    stroke_peak: np.ndarray
    stroke_rms: np.ndarray
    design_length: float

    def worst(self, metric='peak'):
        """Smallest reduction over the range ('peak' or 'rms')."""
        return float(np.min(self.peak_reduction if metric == 'peak' else self.rms_reduction))

    def to_dict(self):
        out = {k: getattr(self, k).tolist() for k in (
            'cable_length', 'geometry', 'damping', 'size_limited', 'peak_reduction',
            'rms_reduction', 'payload_peak', 'baseline_peak', 'payload_rms', 'baseline_rms',
            'stroke_peak', 'stroke_rms')}
        out.update(strategy=self.strategy,
                   design_length=None if math.isnan(self.design_length)
                   else self.design_length)
        return out


def _evaluate(cranes, spectrum):
    rows = []
    for crane in cranes:
        perf = tuning.performance(crane, design_band(crane))
        rms = broadband.spectral_response(crane, spectrum)
        base = broadband.spectral_response(crane.baseline(), spectrum)
        rows.append((perf.reduction, base.payload_rms / rms.payload_rms, perf.payload_peak,
                     perf.baseline_peak, rms.payload_rms, base.payload_rms, perf.relative_peak,
                     rms.relative_rms))
    return [np.array(c) for c in zip(*rows)]


def _curve(strategy, lengths, cranes, limited, spectrum, design_length=math.nan):
    name = _geometry_name(cranes[0].kind)
    metrics = _evaluate(cranes, spectrum)
    return DesignCurve(strategy=strategy, cable_length=np.array(lengths, dtype=float),
                       geometry=np.array([getattr(c.absorber, name) for c in cranes]),
                       damping=np.array([c.absorber.damping for c in cranes]),
                       size_limited=np.array(limited, dtype=bool), peak_reduction=metrics[0],
                       rms_reduction=metrics[1], payload_peak=metrics[2],
                       baseline_peak=metrics[3], payload_rms=metrics[4],
                       baseline_rms=metrics[5], stroke_peak=metrics[6], stroke_rms=metrics[7],
                       design_length=float(design_length))


def design_band(crane):
    """Return :data:`DESIGN_BAND_FACTORS` times the crane's Omega, rad/s."""
    return broadband.band_around(crane, DESIGN_BAND_FACTORS)


def _frozen_peaks(tuned, lengths, ratio):
    out = []
    for length in lengths:
        crane = _at_length(tuned, length, ratio)
        out.append(tuning.performance(crane, design_band(crane)).reduction)
    return np.array(out)


@dataclass(frozen=True)
class DesignPoint:
    """
    One allowed absorber (mass, size) over the cable-length range.

    Attributes
    ----------
    kind : str
    payload_mass, absorber_mass, size : float
        kg, kg, m.
    side_arm_length : float
        h2 of the tri-pendulum, m (NaN for Case II).
    mass_ratio : float
        Absorber mass over payload mass.
    retuned, frozen : DesignCurve

    """

    kind: str
    payload_mass: float
    absorber_mass: float
    size: float
    side_arm_length: float
    mass_ratio: float
    retuned: DesignCurve
    frozen: DesignCurve

    def to_dict(self):
        return {'kind': self.kind, 'payload_mass': self.payload_mass,
                'absorber_mass': self.absorber_mass, 'size': self.size,
                'side_arm_length': (None if math.isnan(self.side_arm_length)
                                    else self.side_arm_length),
                'mass_ratio': self.mass_ratio, 'retuned': self.retuned.to_dict(),
                'frozen': self.frozen.to_dict()}


def _check_lengths(lengths):
    values = np.atleast_1d(np.asarray(lengths, dtype=float))
    if values.ndim != 1 or values.size < 2 or not np.all(np.isfinite(values)) or \
            np.any(values <= 0) or np.any(np.diff(values) <= 0):
        raise model.ParameterError('lengths', lengths,
                                   'at least two increasing cable lengths > 0 m')
    return values


def design_point(payload_mass, lengths, absorber_mass, size, *, kind='tri_pendulum',
                 side_arm_length=None, damping_ratio=DEFAULT_DAMPING_RATIO,
                 damping_mode='relative', mode='den_hartog', spectrum=DEFAULT_GUST,
                 design_length=None, gravity=model.GRAVITY):
    """
    Frozen and retuned performance of one absorber over a cable-length range.

    Parameters
    ----------
    payload_mass : float
        kg, without the absorber.
    lengths : array_like
        Increasing cable lengths, m.
    absorber_mass : float
        Total absorber mass, kg.
    size : float
        Largest h1 (tri-pendulum) or L2 (below), m.
    kind : {'tri_pendulum', 'below'}
        The absorber (:data:`DESIGN_KINDS`).
    side_arm_length : float, optional
        h2, m (tri-pendulum); default :func:`side_arm_for_size` at the shortest length.
    damping_ratio : float
        zeta1 of the payload alone.
    damping_mode : {'relative', 'absolute'}
        Absorber damping in the hub bearing or on its absolute angle.
    mode : {'den_hartog', 'optimal', 'paper_den_hartog'}
        Tuning rule of the retuned absorber (and of the frozen one at its design length).
    spectrum : object
        Broadband input of the RMS metrics (:mod:`crane_absorber.studies.broadband`).
    design_length : float, optional
        Tuning length of the frozen absorber, m; default the best of the range.
    gravity : float
        m/s^2.

    Returns
    -------
    DesignPoint

    """
    lengths = _check_lengths(lengths)
    check_choice('damping_mode', damping_mode, DAMPING_MODES)
    check_choice('mode', mode, tuning.RETUNE_MODES)
    start = absorber_crane(kind, payload_mass, lengths[0], absorber_mass, size,
                           side_arm_length=side_arm_length, damping_ratio=damping_ratio,
                           damping_mode=damping_mode, gravity=gravity,
                           shortest_length=lengths[0])
    h2 = start.absorber.side_arm_length if kind == 'tri_pendulum' else math.nan
    retuned, limited = [], []
    for length in lengths:
        crane, flag = tuned_within_size(_at_length(start, length, damping_ratio), size, mode)
        retuned.append(crane)
        limited.append(flag)
    retuned_curve = _curve('retuned', lengths, retuned, limited, spectrum)
    if design_length is None:
        count = min(FROZEN_CANDIDATES, lengths.size)
        picks = np.unique(np.round(np.linspace(0, lengths.size - 1, count)).astype(int))
        scores = [np.min(_frozen_peaks(retuned[i], lengths, damping_ratio)) for i in picks]
        best = int(picks[int(np.argmax(scores))])
        design_length, frozen_tuned, frozen_flag = lengths[best], retuned[best], limited[best]
    else:
        design_length = check_positive('design_length', design_length)
        frozen_tuned, frozen_flag = tuned_within_size(
            _at_length(start, design_length, damping_ratio), size, mode)
    frozen = [_at_length(frozen_tuned, length, damping_ratio) for length in lengths]
    frozen_curve = _curve('frozen', lengths, frozen, [frozen_flag] * lengths.size, spectrum,
                          design_length)
    return DesignPoint(kind=kind, payload_mass=float(payload_mass),
                       absorber_mass=float(absorber_mass), size=float(size),
                       side_arm_length=float(h2),
                       mass_ratio=float(absorber_mass) / float(payload_mass),
                       retuned=retuned_curve, frozen=frozen_curve)


@dataclass(frozen=True)
class DesignChart:
    """
    :func:`design_point` over a grid of allowed absorber masses and sizes.

    Attributes
    ----------
    kind : str
    payload_mass : float
        kg.
    cable_length : ndarray
        m.
    absorber_masses, sizes : ndarray
        kg, m.
    points : tuple of tuple of DesignPoint
        ``points[i][j]`` for ``absorber_masses[i]`` and ``sizes[j]``.
    settings : dict
        damping ratio, damping mode, tuning mode, spectrum.

    """

    kind: str
    payload_mass: float
    cable_length: np.ndarray
    absorber_masses: np.ndarray
    sizes: np.ndarray
    points: tuple
    settings: dict

    def worst(self, strategy='retuned', metric='peak'):
        """Smallest reduction over the cable range, shape (masses, sizes)."""
        check_choice('strategy', strategy, ('retuned', 'frozen'))
        check_choice('metric', metric, ('peak', 'rms'))
        return np.array([[getattr(p, strategy).worst(metric) for p in row]
                         for row in self.points])

    def to_dict(self):
        return {'kind': self.kind, 'payload_mass': self.payload_mass,
                'cable_length': self.cable_length.tolist(),
                'absorber_masses': self.absorber_masses.tolist(), 'sizes': self.sizes.tolist(),
                'settings': self.settings,
                'points': [[p.to_dict() for p in row] for row in self.points]}


def design_chart(payload_mass, lengths, absorber_masses, sizes, *, kind='tri_pendulum',
                 damping_ratio=DEFAULT_DAMPING_RATIO, damping_mode='relative',
                 mode='den_hartog', spectrum=DEFAULT_GUST, gravity=model.GRAVITY,
                 executor=None, chunk=None, progress=None):
    """
    Design-chart data: :func:`design_point` for every allowed (mass, size).

    Parameters as :func:`design_point`; ``absorber_masses`` (kg) and ``sizes`` (m) are 1-D.
    The side arm of each tri-pendulum is the default of :func:`side_arm_for_size`.
    ``executor`` (:mod:`crane_absorber.execution`) runs chunks of ``chunk``
    (mass, size) points (default: all here, one per chunk on a cluster); each point is
    independent, so the chart is the same wherever it runs. ``progress(done, total)``
    counts points.

    Returns
    -------
    DesignChart

    """
    lengths = _check_lengths(lengths)
    masses = np.atleast_1d(np.asarray(absorber_masses, dtype=float))
    sizes = np.atleast_1d(np.asarray(sizes, dtype=float))
    options = {'kind': kind, 'damping_ratio': damping_ratio, 'damping_mode': damping_mode,
               'mode': mode, 'spectrum': spectrum, 'gravity': gravity}
    pairs = [(float(m), float(s)) for m in masses for s in sizes]
    if chunk is None:
        chunk = len(pairs) if execution.is_local(executor) else 1
    parts = execution.split(len(pairs), chunk)
    flat = [None] * len(pairs)

    def store(index, result):
        flat[parts[index]] = result

    def where(index, chunk_, point):
        first = chunk_.start + (point or 0)
        m, s = pairs[first]
        return f'absorber mass {m:g} kg, size {s:g} m' + ('' if point is not None or
                                                          chunk_.size == 1 else ' ...')

    execution.run(design_points, [execution.Chunk((payload_mass, lengths, pairs[part],
                                                   options), part.stop - part.start,
                                                  part.start) for part in parts],
                  executor=executor, label='design_chart', on_result=store,
                  progress=progress, where=where)
    points = tuple(tuple(flat[i * sizes.size:(i + 1) * sizes.size]) for i in range(masses.size))
    settings = {'damping_ratio': damping_ratio, 'damping_mode': damping_mode, 'mode': mode,
                'spectrum': spectrum.describe() if hasattr(spectrum, 'describe') else None}
    return DesignChart(kind=kind, payload_mass=float(payload_mass), cable_length=lengths,
                       absorber_masses=masses, sizes=sizes, points=points, settings=settings)


def design_points(payload_mass, lengths, pairs, options):
    """
    Return :func:`design_point` of each (absorber mass kg, size m): one design-chart chunk.

    A pure function of its inputs (what travels to a worker). An error of the package at a
    pair is raised with ``exc.point``, the pair's index in ``pairs``.
    """
    out = []
    for index, (mass, size) in enumerate(pairs):
        try:
            out.append(design_point(payload_mass, lengths, mass, size, **options))
        except CraneAbsorberError as exc:
            exc.point = index
            raise
    return out


# --------------------------------------------------------------------------------------------
# Relative against absolute absorber damping


@dataclass(frozen=True)
class ConventionResult:
    """
    One damping convention of :func:`damping_conventions` (rates in units of Omega).

    Attributes
    ----------
    mode : str
        'absolute' or 'relative'.
    den_hartog : tuning.Tuning
        Corrected Den Hartog (its d2 formula is exact for 'absolute' only).
    optimal : tuning.Tuning
        H-infinity optimum (geometry and damping jointly).
    critical_d2 : float
        d2 where the payload FRF turns from two peaks to one, at the Den Hartog geometry
        (NaN if the band never holds two peaks).
    d2 : ndarray
        Swept absorber damping d2 = c2 / (J Omega), at the Den Hartog geometry.
    payload_peak : ndarray
        Band-peak payload amplitude at each swept d2, rad at the design force.
    stroke_peak : ndarray
        Band-peak absorber stroke relative to the cage at each swept d2, rad.
    rms_optimal : broadband.SpectralResult
        Gust response at the H-infinity optimum.

    """

    mode: str
    den_hartog: object
    optimal: object
    critical_d2: float
    d2: np.ndarray
    payload_peak: np.ndarray
    stroke_peak: np.ndarray
    rms_optimal: object


@dataclass(frozen=True)
class ConventionComparison:
    """
    Relative against absolute absorber damping for one crane.

    Attributes
    ----------
    crane : Crane
        As given (its damping mode is replaced by each convention).
    baseline_peak : float
        Band-peak amplitude of the payload alone, rad at the design force.
    baseline_rms : float
        RMS of the payload alone under the gust spectrum, rad.
    results : dict
        mode -> :class:`ConventionResult`.

    """

    crane: object
    baseline_peak: float
    baseline_rms: float
    results: dict


def damping_conventions(crane, *, d2_values=None, spectrum=DEFAULT_GUST, band=None):
    """
    Compare the paper's absolute absorber damping with a damper in the hub bearing.

    For each convention: corrected Den Hartog and H-infinity tunings, the critical damping,
    and the band-peak payload amplitude and absorber stroke as d2 is swept at the Den Hartog
    geometry.

    Parameters
    ----------
    crane : Crane
        Case II ('below') or Case III ('tri_pendulum').
    d2_values : array_like, optional
        d2 = c2 / (J Omega) values of the sweep; default 40 values from 0.005 to 1.
    spectrum : object
        Broadband input for the RMS at the optimum.
    band : (float, float), optional
        rad/s, default 0.5-1.5 Omega.

    Returns
    -------
    ConventionComparison

    """
    if crane.kind not in tuning.TUNABLE_KINDS:
        raise model.ParameterError('crane.kind', crane.kind, ', '.join(tuning.TUNABLE_KINDS))
    d2_values = (np.geomspace(0.005, 1.0, 40) if d2_values is None
                 else np.atleast_1d(np.asarray(d2_values, dtype=float)))
    results = {}
    # The payload alone at the crane's own design force (2 per mille of the *crane's* weight).
    baseline_peak = tuning.performance(crane, band).baseline_peak
    base_rms = broadband.spectral_response(crane.baseline(), spectrum).payload_rms
    for mode in DAMPING_MODES:
        variant = crane.with_absorber(damping_mode=mode)
        dh = tuning.den_hartog_tuning(variant, 'corrected', band=band)
        opt = tuning.hinf_optimum(variant, band)
        try:
            critical = tuning.critical_damping(dh.crane, band).groups['d2']
        except tuning.TuningError:
            critical = math.nan
        unit = _damping_unit(dh.crane)
        peaks, strokes = [], []
        for d2 in d2_values:
            perf = tuning.performance(dh.crane.with_absorber(damping=d2 * unit), band)
            peaks.append(perf.payload_peak)
            strokes.append(perf.relative_peak)
        results[mode] = ConventionResult(
            mode=mode, den_hartog=dh, optimal=opt, critical_d2=float(critical),
            d2=d2_values, payload_peak=np.array(peaks), stroke_peak=np.array(strokes),
            rms_optimal=broadband.spectral_response(opt.crane, spectrum))
    return ConventionComparison(crane=crane, baseline_peak=baseline_peak,
                                baseline_rms=base_rms, results=results)


__all__ = ['ConventionComparison', 'ConventionResult', 'DEFAULT_DAMPING_RATIO',
           'DEFAULT_GUST', 'DESIGN_KINDS', 'DesignChart', 'DesignCurve', 'DesignPoint',
           'FROZEN_CANDIDATES', 'absorber_crane', 'damping_conventions', 'design_chart',
           'design_point', 'design_points', 'payload_damping', 'side_arm_for_size',
           'tuned_within_size']
