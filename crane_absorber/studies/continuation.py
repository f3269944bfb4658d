"""
Quasi-static continuation of the steady swing in the forcing frequency.

Up and down sweeps, jumps and hysteresis.

A nonlinear crane can have several steady swings at one forcing frequency; which one it
shows depends on where it came from. The continuation here does what a slow frequency sweep
does: the forcing frequency is stepped through a grid, each step starts from the state (and
forcing phase) where the previous one ended, the swing settles for ``periods_settle``
forcing periods and its amplitude is measured, period by period, over ``periods_measure``
more. The *up* branch starts at the lowest frequency, the *down* branch at the highest, each
from the linear steady state there (far from resonance the swing is unique and nearly
linear); both branches of every curve run together, so one call costs one pass over the
frequency grid::

    amplitude
       |            down  _
       |              .-'' |  <- jump (down branch)
       |   up ____..-'     |
       |  ___---'   ^      '--..___
       |            |jump (up)     '''---___
       +------------------------------------ frequency
                    [ hysteresis band ]

*Hysteresis band*: the frequencies where the two branches, both steady, differ by more
than ``band_tol`` (relative; a difference at a step that did not settle is a transient).
*Jumps*: where a branch leaves a band, its swing has lost its solution and jumps to the
other one; for the softening pendulum the up branch jumps up at the band's upper edge and
the down branch jumps down at its lower edge.

Every branch steps with its own RK4 step, its forcing period over ``steps_per_period``, so
that each period boundary falls on a step. Backends: many branches (a family of curves)
run together as arrays through the batch integrator's RK4 body
(:func:`crane_absorber.integrate.rk4_components`, with one step per branch); a few branches
run one by one on Python floats (the inlined RK4 step :func:`crane_absorber.rhs.rk4_step`),
which is about ten times faster per branch for a batch of two. Both take the same steps and
measure the same quantity (max |angle| per forcing period, refined between steps with the
cubic Hermite interpolant), so they agree to rounding. Both integrate the right-hand side
specialised to the branches' parameters (:func:`crane_absorber.rhs.specialise`: no terms of
absent inputs, each sin/cos once); ``specialised=False`` runs the general
:func:`crane_absorber.dynamics.accelerations` instead, the same to rounding (the tests
compare the two).

A step is *steady* when its *unsteadiness* is below ``settle_tol``: the larger of the
relative spread of the per-period peaks and the relative change of the state over the last
period (the Poincare-map residual, which also sees a transient in quadrature with the swing
that leaves the amplitude almost unchanged). An unsteady step (e.g. just after a jump, or
a lightly damped resonance) is measured again over ``periods_measure`` more periods, up to
``max_extra`` times; what remains is reported in ``up_spread``/``down_spread``.

Angles are absolute swing angles from the downward vertical (rad); the payload is the hub
(th1) in Cases II and III and the baseline, body 2 (th2) in Case I. No matplotlib, no rclpy.
"""

from dataclasses import dataclass, field, replace
import math
import time

from crane_absorber import dynamics, execution, model
from crane_absorber import progress as progress_mod
from crane_absorber.errors import check_choice, check_non_negative, check_positive, check_range
from crane_absorber.studies import maps, steady
from crane_absorber.studies.sweep_step import _measure_step, peak_spread, poincare_residual
from crane_absorber.studies.sweep_zones import (  # noqa: F401 (the zone names re-exported)
    _count, _merge, _runs, _zone_frequencies, band_zones, fine_linear, LINEAR_POINTS,
    linear_zones, PEAK_SIGNIFICANCE, Zone, ZONE_KINDS)
import numpy as np

DEFAULT_PERIODS_SETTLE = 20
"""Forcing periods of settling at each frequency step."""

DEFAULT_PERIODS_MEASURE = 3
"""Forcing periods measured at each step (one peak per period)."""

DEFAULT_STEPS_PER_PERIOD = 40
"""RK4 steps per forcing period (each branch its own step)."""

DEFAULT_SETTLE_TOL = 2e-3
"""Unsteadiness (peak spread or Poincare residual, relative) below which a step is steady."""

DEFAULT_MAX_EXTRA = 10
"""Extra measurements (of periods_measure periods each) for a step that is not steady."""

DEFAULT_BAND_TOL = 0.05
"""Relative difference of the up and down amplitudes that counts as hysteresis."""

BATCH_MIN_BRANCHES = 16
"""The 'auto' backend uses the batch integrator from this many branches on."""

DEFAULT_ZONE_POINTS = 15
"""Fewest sweep frequencies :func:`refined_continuation` gives every zone (see :class:`Zone`)."""

DEFAULT_REFINE_PASSES = 4
"""Most sweeps :func:`refined_continuation` runs (the first and up to three refinements)."""

BACKENDS = ('auto', 'batch', 'scalar')
DIRECTIONS = ('up', 'down')


@dataclass(frozen=True)
class Jump:
    """
    A jump of one branch between two neighbouring frequencies of the grid.

    Attributes
    ----------
    curve : int
        Index of the curve.
    direction : {'up', 'down'}
        The branch (sweep direction) that jumps.
    frequency_from, frequency_to : float
        The last frequency on the old solution and the first on the new one, rad/s.
    payload_from, payload_to, absorber_from, absorber_to : float
        Amplitudes before and after, rad.

    """

    curve: int
    direction: str
    frequency_from: float
    frequency_to: float
    payload_from: float
    payload_to: float
    absorber_from: float
    absorber_to: float

    def to_dict(self):
        """Plain numbers for JSON."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class Continuation:
    """
    Up and down sweeps of a set of curves (arrays of shape (curves, frequencies)).

    Attributes
    ----------
    frequency : ndarray
        Forcing frequencies, rad/s, ascending along each curve.
    reference_frequency : ndarray, shape (curves,)
        Omega = sqrt(g / payload distance), rad/s.
    up_payload, up_absorber, down_payload, down_absorber : ndarray
        Steady amplitudes of the up and the down branch at each frequency, rad (the down
        branch is stored in ascending frequency order too).
    up_spread, down_spread : ndarray
        Unsteadiness of the last measurement: the larger of the relative spread of the
        per-period peaks (payload, absorber) and the relative change of the state over the
        last period; below ``settle_tol`` the step was steady.
    linear_payload, linear_absorber : ndarray
        Linear steady amplitudes at the same frequencies and force, rad.
    fine_frequency, fine_payload, fine_absorber : ndarray, shape (curves, LINEAR_POINTS)
        The linear FRF on a fine grid over each curve's span (rad/s, rad): what a figure
        draws.
    zones : tuple of Zone
        The two-peak zones (or lone peaks) and hysteresis runs of every curve, with the
        sweep frequencies in each.
    band : ndarray of bool
        Frequencies where both branches were steady and differ by more than ``band_tol``.
    jumps : tuple of Jump
    labels : tuple of str
        One name per curve.
    periods_settle, periods_measure, steps_per_period, settle_tol, band_tol : float
    backend : str
        'batch' or 'scalar'.
    elapsed : float
        Wall time, s.

    """

    frequency: np.ndarray
    reference_frequency: np.ndarray
    up_payload: np.ndarray
    up_absorber: np.ndarray
    down_payload: np.ndarray
    down_absorber: np.ndarray
    up_spread: np.ndarray
    down_spread: np.ndarray
    linear_payload: np.ndarray
    linear_absorber: np.ndarray
    band: np.ndarray
    jumps: tuple
    labels: tuple = ()
    periods_settle: float = DEFAULT_PERIODS_SETTLE
    periods_measure: float = DEFAULT_PERIODS_MEASURE
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD
    settle_tol: float = DEFAULT_SETTLE_TOL
    band_tol: float = DEFAULT_BAND_TOL
    backend: str = 'scalar'
    elapsed: float = math.nan
    extra: dict = field(default_factory=dict)
    fine_frequency: np.ndarray = None
    fine_payload: np.ndarray = None
    fine_absorber: np.ndarray = None
    zones: tuple = ()

    @property
    def n(self):
        """Frequency ratio omega / Omega, same shape as ``frequency``."""
        return self.frequency / self.reference_frequency[:, None]

    @property
    def fine_n(self):
        """Frequency ratio of the fine linear FRF, same shape as ``fine_frequency``."""
        return self.fine_frequency / self.reference_frequency[:, None]

    @property
    def curves(self):
        """Return the number of curves."""
        return self.frequency.shape[0]

    def bands(self, curve=0):
        """Hysteresis bands of a curve as a list of (low, high) frequencies, rad/s."""
        mask = self.band[curve]
        freq = self.frequency[curve]
        out = []
        for i, j in _runs(mask):
            out.append((float(freq[i]), float(freq[j])))
        return out

    def unsteady(self):
        """Count the steps (both branches) whose last measurement was not steady."""
        return int(np.sum(self.up_spread > self.settle_tol)
                   + np.sum(self.down_spread > self.settle_tol))


# --------------------------------------------------------------------------------------------
# Continuation


def _check_inputs(params, frequencies):
    shape = steady.batch_shape(params)
    if len(shape) > 1:
        raise model.ParameterError('params', shape, 'scalar fields or 1-D fields (one per '
                                   'curve)')
    freq = np.asarray(frequencies, dtype=float)
    if freq.ndim == 1:
        freq = freq[None, :]
    if freq.ndim != 2:
        raise model.ParameterError('frequencies', freq.shape, '(points,) or (curves, points)')
    curves = max(shape[0] if shape else 1, freq.shape[0])
    if freq.shape[0] not in (1, curves) or (shape and shape[0] not in (1, curves)):
        raise model.ParameterError('frequencies', freq.shape,
                                   f'one row or one row per curve ({curves} curves)')
    freq = np.broadcast_to(freq, (curves, freq.shape[1])).copy()
    if freq.shape[1] < 2:
        raise model.ParameterError('frequencies', freq.shape[1], 'at least 2 points')
    if not np.all(np.isfinite(freq) & (freq > 0.0)):
        raise model.ParameterError('frequencies', freq[~(freq > 0)].tolist()[:3],
                                   'finite values > 0 rad/s')
    if np.any(np.diff(freq, axis=1) <= 0.0):
        raise model.ParameterError('frequencies', freq[0].tolist()[:5],
                                   'strictly ascending values along each curve')
    flat = dynamics.Params(*(np.broadcast_to(np.asarray(v, dtype=float), (curves,)).copy()
                             for v in params))
    for name in ('length_rate', 'length_accel'):
        value = getattr(flat, name)
        if np.any(value != 0.0):
            raise model.ParameterError(name, float(value[value != 0.0][0]),
                                       '0 (no hoisting in a frequency sweep)')
    return flat, freq


def _reference_frequency(params):
    distance = params.length + params.payload_on_body2 * params.payload_lever
    return np.sqrt(params.gravity / distance)


def jumps_and_band(freq, up_p, down_p, up_a, down_a, band_tol, steady_mask=None):
    """
    Return the hysteresis band mask and the jumps at its edges (see the module docstring).

    ``steady_mask`` (boolean, same shape): steps where both branches were steady; a difference
    at an unsteady step is a transient, not hysteresis, and does not count.
    """
    scale = np.maximum(up_p, down_p)
    with np.errstate(divide='ignore', invalid='ignore'):
        band = np.abs(up_p - down_p) > band_tol * scale
    band &= np.isfinite(up_p) & np.isfinite(down_p)
    if steady_mask is not None:
        band &= steady_mask
    jumps = []
    last = freq.shape[1] - 1
    for c in range(freq.shape[0]):
        for i, j in _runs(band[c]):
            # A branch leaves the band with a jump: the up branch near its top, the down
            # branch near its bottom. The jump is the largest change between neighbours over
            # the band and one point beyond it (a swing still settling after the jump can
            # widen the band by a point).
            lo, hi = max(i - 1, 0), min(j + 1, last)
            branches = (('up', up_p[c], up_a[c]), ('down', down_p[c], down_a[c]))
            for name, amp, absorber in branches:
                change = np.abs(np.diff(amp[lo:hi + 1]))
                if change.size == 0:
                    continue
                k = lo + int(np.argmax(change))
                if change[k - lo] <= band_tol * max(amp[k], amp[k + 1]):
                    continue
                a, b = (k, k + 1) if name == 'up' else (k + 1, k)
                jumps.append(Jump(c, name, float(freq[c, a]), float(freq[c, b]),
                                  float(amp[a]), float(amp[b]), float(absorber[a]),
                                  float(absorber[b])))
    return band, tuple(jumps)


def continuation(params, frequencies, *, periods_settle=DEFAULT_PERIODS_SETTLE,
                 periods_measure=DEFAULT_PERIODS_MEASURE,
                 steps_per_period=DEFAULT_STEPS_PER_PERIOD, settle_tol=DEFAULT_SETTLE_TOL,
                 max_extra=DEFAULT_MAX_EXTRA, band_tol=DEFAULT_BAND_TOL, backend='auto',
                 labels=None, progress=None, executor=None, chunk=None, specialised=True):
    """
    Up and down quasi-static continuation of the steady swing over forcing frequencies.

    Parameters
    ----------
    params : dynamics.Params
        One crane (scalar fields) or one per curve (1-D fields), with the side force's
        amplitude, direction and phase; its frequency is replaced by the grid. No hoisting.
    frequencies : array_like, shape (points,) or (curves, points)
        Forcing frequencies, rad/s, strictly ascending.
    periods_settle : float
        Forcing periods of settling at each step, >= 0.
    periods_measure : int
        Forcing periods measured at each step, >= 1 (one peak per period).
    steps_per_period : int
        RK4 steps per forcing period of each branch, >= 8 (enough for the fastest mode).
    settle_tol : float
        Unsteadiness below which a step counts as steady (see the module docstring).
    max_extra : int
        Extra measurements at a step that is not steady.
    band_tol : float
        Relative up/down difference that counts as hysteresis (and the smallest jump).
    backend : {'auto', 'batch', 'scalar'}
        'auto': the batch integrator from :data:`BATCH_MIN_BRANCHES` branches on.
    labels : sequence of str, optional
        One name per curve.
    progress : callable, optional
        ``progress(done, total)``: in frequency steps when every curve runs here in one
        chunk (the default); else in curves x frequency steps, as chunks complete.
    executor : optional
        Where the chunks of curves run (:mod:`crane_absorber.execution`); default
        here. The curves are independent: the result does not depend on where nor on
        ``chunk`` (bit for bit; the backend is chosen for the whole sweep).
    chunk : int, optional
        Curves per chunk (default: all curves in one chunk here, one curve per chunk on a
        cluster).
    specialised : bool
        Integrate the right-hand side specialised to the parameters (:func:`crane_absorber.
        rhs.specialise`, the default) or the general one (the same to rounding: a check).

    Returns
    -------
    Continuation

    Raises
    ------
    crane_absorber.model.ParameterError
        Bad grid, counts or tolerances, or hoisting in ``params``.
    crane_absorber.integrate.DivergenceError
        A branch ran away (e.g. an absorber flipping over under a strong force).

    """
    begin = time.perf_counter()
    flat, freq = _check_inputs(params, frequencies)
    curves, points = freq.shape
    opts = _check_options(periods_settle, periods_measure, steps_per_period, settle_tol,
                          band_tol, max_extra, backend, 2 * curves)
    opts['specialised'] = bool(specialised)
    labels = _check_labels(labels, curves)
    local = execution.is_local(executor)
    if local and chunk is None:
        amp, spread = _continue(flat, freq, opts, progress)
    else:
        chunk = (curves if local else 1) if chunk is None else chunk
        parts = execution.split(curves, chunk)
        amp = np.full((2, 2, curves, points), np.nan)   # [body, up | down, curve, point]
        spread = np.full((2, curves, points), np.nan)

        def store(index, result):
            part = parts[index]
            a, s = result
            n = part.stop - part.start
            amp[:, :, part] = a.reshape(2, 2, n, points)
            spread[:, part] = s.reshape(2, n, points)

        def where(index, chunk_, point):
            names = ', '.join(labels[chunk_.start:chunk_.start + chunk_.size])
            return f'curves {chunk_.start}..{chunk_.start + chunk_.size - 1} ({names})'

        chunks = [execution.Chunk((dynamics.Params(*(v[part] for v in flat)), freq[part],
                                   opts), part.stop - part.start, part.start)
                  for part in parts]
        execution.run(continue_curves, chunks, executor=executor, label='sweep',
                      on_result=store, where=where,
                      progress=None if progress is None else
                      (lambda done, total: progress(done * points, total * points)))
        amp = amp.reshape(2, 2 * curves, points)
        spread = spread.reshape(2 * curves, points)
    return _assemble(flat, freq, amp, spread, labels, opts, time.perf_counter() - begin)


def continue_curves(flat, freq, opts):
    """
    Return the measured up and down branches of some curves: one chunk of a sweep.

    A pure function of its inputs (what travels to a worker): ``flat`` one parameter set
    per curve (1-D fields), ``freq`` (curves, points) rad/s, ``opts`` the checked options
    of :func:`continuation`. Returns the peaks (2, 2 curves, points) and the unsteadiness
    (2 curves, points), branches up then down.
    """
    return _continue(flat, freq, opts, None)


def _continue(flat, freq, opts, progress):
    """Measure the up and down branches of every curve of ``flat`` step by step."""
    curves, points = freq.shape
    branches = 2 * curves
    # Branch b < curves: up branch of curve b; b >= curves: down branch of curve b - curves.
    both = dynamics.Params(*(np.concatenate([v, v]) for v in flat))
    order = np.arange(points)

    def frequencies_at(k):
        return np.concatenate([freq[:, order[k]], freq[:, order[points - 1 - k]]])

    phase = np.zeros(branches)
    start = both._replace(force_frequency=frequencies_at(0), force_phase=phase)
    x = np.array(steady.linear_steady_state(start))
    amp = np.full((2, branches, points), np.nan)       # [payload | absorber, branch, point]
    spread = np.full((branches, points), np.nan)
    for k in range(points):
        f = frequencies_at(k)
        top, s = _measure_step(both._replace(force_frequency=f), x, phase, f, opts)
        idx = np.concatenate([np.full(curves, order[k]), np.full(curves, order[points - 1 - k])])
        amp[:, np.arange(branches), idx] = top
        spread[np.arange(branches), idx] = s
        progress_mod.report(progress, k + 1, points)
    return amp, spread


def _check_options(periods_settle, periods_measure, steps_per_period, settle_tol, band_tol,
                   max_extra, backend, branches):
    """Check the options of :func:`continuation`; return them as a dict ('auto' resolved)."""
    opts = {
        'periods_settle': check_non_negative('periods_settle', periods_settle),
        'periods_measure': int(check_range('periods_measure', periods_measure, 1, 1000)),
        'steps_per_period': int(check_range('steps_per_period', steps_per_period, 8, 10000)),
        'settle_tol': check_positive('settle_tol', settle_tol),
        'band_tol': check_positive('band_tol', band_tol),
        'max_extra': int(check_range('max_extra', max_extra, 0, 1000))}
    check_choice('backend', backend, BACKENDS)
    if backend == 'auto':
        backend = 'batch' if branches >= BATCH_MIN_BRANCHES else 'scalar'
    opts['backend'] = backend
    return opts


def _check_labels(labels, curves):
    """One name per curve (default 'curve <i>')."""
    if labels is None:
        labels = tuple(f'curve {c}' for c in range(curves))
    labels = tuple(str(v) for v in labels)
    if len(labels) != curves:
        raise model.ParameterError('labels', labels, f'{curves} names (one per curve)')
    return labels


def _assemble(flat, freq, amp, spread, labels, opts, elapsed):
    """Return the :class:`Continuation` of the measured branches (linear FRF, band, jumps)."""
    curves = freq.shape[0]
    has_body2 = flat.first_moment > 0.0
    amp[1, :, :] = np.where(np.concatenate([has_body2, has_body2])[:, None], amp[1], 0.0)
    up_p, down_p = amp[0, :curves], amp[0, curves:]
    up_a, down_a = amp[1, :curves], amp[1, curves:]
    grid = dynamics.Params(*(np.broadcast_to(v[:, None], freq.shape) for v in flat))
    lin_p, lin_a = maps.linear_amplitudes(grid._replace(force_frequency=freq,
                                                        force_phase=np.zeros(freq.shape)))
    up_s, down_s = spread[:curves], spread[curves:]
    steady_steps = (up_s <= opts['settle_tol']) & (down_s <= opts['settle_tol'])
    band, jumps = jumps_and_band(freq, up_p, down_p, up_a, down_a, opts['band_tol'],
                                 steady_steps)
    fine_f, fine_p, fine_a = fine_linear(flat, freq)
    zones = linear_zones(fine_f, fine_p, freq) + band_zones(freq, band)
    return Continuation(
        frequency=freq, reference_frequency=_reference_frequency(flat), up_payload=up_p,
        up_absorber=up_a, down_payload=down_p, down_absorber=down_a,
        up_spread=up_s, down_spread=down_s, linear_payload=lin_p,
        linear_absorber=lin_a, band=band, jumps=jumps, labels=labels,
        periods_settle=opts['periods_settle'], periods_measure=opts['periods_measure'],
        steps_per_period=opts['steps_per_period'], settle_tol=opts['settle_tol'],
        band_tol=opts['band_tol'], backend=opts['backend'], elapsed=elapsed,
        fine_frequency=fine_f, fine_payload=fine_p, fine_absorber=fine_a,
        zones=tuple(sorted(zones, key=lambda z: (z.curve, z.low))))


def refined_continuation(params, grid, scale=None, *, zone_points=DEFAULT_ZONE_POINTS,
                         passes=DEFAULT_REFINE_PASSES, progress=None, **options):
    """
    :func:`continuation` over ``grid`` x ``scale``, refined until every zone is resolved.

    Before the first sweep, each peak zone of the fine linear FRF (:func:`linear_zones`) is
    given ``zone_points`` frequencies; after it, each hysteresis run with fewer is spread
    (:func:`_zone_frequencies`) and the whole grid is swept again, up and down, each point
    continuing from its neighbour as in any sweep, until every zone has ``zone_points`` or
    ``passes`` sweeps ran. The grid is a function of the results only, so the refined
    sweep is the same wherever its chunks run.

    Parameters
    ----------
    params : dynamics.Params
        As :func:`continuation`.
    grid : array_like, shape (points,)
        The starting grid, ascending; curve c sweeps ``grid * scale[c]`` rad/s.
    scale : array_like, shape (curves,), optional
        Per-curve factor (e.g. each curve's Omega for a grid of omega / Omega); default 1.
    zone_points : int
        Fewest frequencies per zone, >= 0 (0: the grid as given, one sweep).
    passes : int
        Most sweeps, >= 1.
    progress : callable, optional
        ``progress(done, total)`` over every sweep run so far.
    **options
        Passed to :func:`continuation`.

    Returns
    -------
    Continuation
        The last sweep; ``extra['passes']`` the sweeps run, ``elapsed`` their total.

    """
    begin = time.perf_counter()
    grid = np.asarray(grid, dtype=float).ravel()
    zone_points = int(check_range('zone_points', zone_points, 0, 10000))
    passes = int(check_range('passes', passes, 1, 100))
    flat, freq = _check_inputs(params, grid if scale is None else
                               np.asarray(scale, dtype=float).reshape(-1, 1) * grid)
    factor = np.ones(freq.shape[0]) if scale is None else \
        np.broadcast_to(np.asarray(scale, dtype=float).ravel(), (freq.shape[0],))
    low, high = grid[0], grid[-1]

    def refine(zones):
        # Zone by zone against the grid as it grows: curves with zones in the same place
        # (a family of similar cranes) share the frequencies added for the first of them.
        new = grid
        for zone in zones:
            rows = new * factor[zone.curve]
            if _count(rows, zone.low, zone.high) >= zone_points:
                continue
            extra = _zone_frequencies(zone, rows, zone_points) / factor[zone.curve]
            new = _merge(new, extra[(extra > low) & (extra < high)])
        return None if new.size == grid.size else new

    if zone_points:
        first = refine(linear_zones(*fine_linear(flat, freq)[:2], freq))
        grid = grid if first is None else first
    offset, last = [0], [0]

    def report(done, total):
        last[0] = total
        progress(offset[0] + done, offset[0] + total)

    for sweep_pass in range(1, passes + 1):
        result = continuation(params, factor[:, None] * grid,
                              progress=None if progress is None else report, **options)
        offset[0] += last[0]
        new = refine(result.zones) if zone_points else None
        if new is None:
            break
        grid = new
    return replace(result, elapsed=time.perf_counter() - begin,
                   extra=dict(result.extra, passes=sweep_pass))


def sweep(cranes, n, *, labels=None, zone_points=None, **options):
    """
    :func:`continuation` of several cranes over one grid of frequency ratios.

    Parameters
    ----------
    cranes : sequence of (Crane, SideForce)
        Each crane with the force that drives it (amplitude, direction, phase; the
        frequency is replaced). A single (crane, force) pair is accepted too.
    n : array_like
        omega / Omega, ascending, with Omega = ``crane.groups()['omega']`` of each crane
        (sqrt(g / l1) for Case III, sqrt(g / L) for Cases I and II): the paper's n.
    labels : sequence of str, optional
        One name per crane.
    zone_points : int, optional
        Refine the grid until every zone holds this many frequencies
        (:func:`refined_continuation`, e.g. :data:`DEFAULT_ZONE_POINTS`); default: ``n`` as
        given, one sweep.
    **options
        Passed to :func:`continuation`.

    Returns
    -------
    Continuation

    """
    if len(cranes) == 2 and isinstance(cranes[0], model.Crane):
        cranes = [cranes]
    n = np.asarray(n, dtype=float).ravel()
    sets, rows = [], []
    for crane, force in cranes:
        sets.append(dynamics.make_params(crane.reduce(), force))
        rows.append(n * crane.groups()['omega'])
    params = dynamics.stack_params(sets)
    if zone_points is not None:
        scale = [crane.groups()['omega'] for crane, _ in cranes]
        return refined_continuation(params, n, scale, zone_points=zone_points,
                                    labels=labels, **options)
    return continuation(params, np.array(rows), labels=labels, **options)


__all__ = ['BACKENDS', 'BATCH_MIN_BRANCHES', 'Continuation', 'DEFAULT_BAND_TOL',
           'DEFAULT_MAX_EXTRA', 'DEFAULT_PERIODS_MEASURE', 'DEFAULT_PERIODS_SETTLE',
           'DEFAULT_REFINE_PASSES', 'DEFAULT_SETTLE_TOL', 'DEFAULT_STEPS_PER_PERIOD',
           'DEFAULT_ZONE_POINTS', 'Jump', 'LINEAR_POINTS', 'Zone', 'band_zones', 'continuation',
           'continue_curves', 'fine_linear', 'jumps_and_band', 'linear_zones', 'peak_spread',
           'poincare_residual', 'refined_continuation', 'sweep']
