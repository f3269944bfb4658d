"""
2-D maps of the steady swing amplitudes of the payload and the absorber over two groups.

A map varies two of the paper's nondimensional groups (:data:`AXES`: mu, eta, gamma, n, d1,
d2 and the forcing f1 or lam) of one absorber kind (:data:`crane_absorber.cases.KINDS`: the
payload alone, Case I, II or III) and holds the others; for each point it gives

- the *linear* steady amplitudes: moduli of the linearised model's harmonic response
  (:func:`linear_amplitudes`, vectorised over the whole grid, exact for the linear model);
- the *nonlinear* steady amplitudes: max |angle| over the last forcing periods of the full
  model, the points of a chunk integrated at once by the batch kernel
  (:func:`crane_absorber.studies.steady.steady_amplitudes`, started from the linear steady
  state; every chunk with the same step and simulated time, :func:`pacer_params`);
- the linear amplitude of the payload alone under the same force (``baseline``), for the
  reduction.

A map runs in chunks of points (:func:`stream_map`, through :mod:`crane_absorber.studies.
execution`, here or on a Dask cluster): each chunk builds its own points from the two axes
and computes them, and the chunks' results are handed on in order as they arrive, so that a
caller can write them to a file and hold no whole map; :func:`steady_map` fills them into
the arrays of a :class:`MapResult`.

Any builder ``builder(**groups) -> (crane, force)`` works (see
:func:`crane_absorber.cases.groups_builder` for the paper's cases; the ``map`` command also
builds physical cranes), so an axis may as well be a physical quantity. Points whose builder
rejects the values (e.g. gamma <= 1, or a tuning rule without a real root) are NaN in every
field and False in ``valid``; points whose nonlinear integration diverges (an absorber that
flips over) are NaN in the nonlinear fields and False in ``settled``.

Angles are absolute swing angles from the downward vertical (rad); the payload is the hub
(th1) in Cases II and III and the baseline, body 2 (th2) in Case I. No matplotlib, no rclpy.
"""

from collections.abc import Sequence
import dataclasses
from dataclasses import dataclass, field
import math
import time

from crane_absorber import cases, dynamics, integrate, model
from crane_absorber.errors import check_choice, check_positive, CraneAbsorberError
from crane_absorber.errors import ParameterError
from crane_absorber.studies import execution, steady
import numpy as np

AXES = ('mu', 'eta', 'gamma', 'n', 'd1', 'd2', 'f1', 'lam')
"""Group names a map axis may take (which ones apply depends on the kind: cases.GROUPS)."""

METHODS = ('linear', 'nonlinear', 'both')
"""What :func:`steady_map` computes."""

DEFAULT_CHUNK = 5000
"""Points per call of the batch integrator (a progress report after each; one task on a
cluster). The result does not depend on it. In this process any size runs as fast; on a
cluster each chunk costs the client and the scheduler a few ms of CPU on the cores the
chunks share, so fewer, larger chunks are faster, until too few are left to balance the
workers: a 200 x 200 nonlinear map (a chunk of 5000 points runs about 0.3 s) on 2 local
workers ran fastest in chunks of 2500-5000 points, barely faster than one process in
chunks of 625 and a little slower in chunks of 10000, four for two workers
(bench/bench_distributed.py: the chunk-size rows)."""


# --------------------------------------------------------------------------------------------
# Linear steady amplitudes


def linear_amplitudes(params):
    """
    Linear steady swing amplitudes of the payload and the absorber, vectorised.

    The moduli |X| of the linearised model's steady harmonic response
    (:func:`crane_absorber.studies.steady.linear_steady_state` at two forcing phases a quarter
    period apart give Im and Re of the complex amplitude).

    Parameters
    ----------
    params : dynamics.Params
        Any batch shape; harmonic forcing (``force_frequency > 0``), no hoisting.

    Returns
    -------
    payload, absorber : ndarray
        rad, over the batch shape (absorber 0 without an absorber).

    """
    shape = steady.batch_shape(params)
    amp = steady.linear_complex_amplitude(params)     # one solve for both phases
    freq = np.broadcast_to(np.asarray(params.force_frequency, dtype=float), shape)

    def at(phase):      # the state at t = 0 of linear_steady_state with this forcing phase
        return steady.state_at_phase(amp, freq * 0.0 + np.broadcast_to(
            np.asarray(phase, dtype=float), shape))
    a = at(params.force_phase)
    b = at(np.asarray(params.force_phase) + 0.5 * math.pi)
    th1 = np.hypot(a[..., 0], b[..., 0])
    th2 = np.hypot(a[..., 1], b[..., 1])
    on_body2, has_body2 = steady.body_roles(params, shape)
    payload = np.where(on_body2, th2, th1)
    absorber = np.where(has_body2, np.where(on_body2, th1, th2), 0.0)
    return payload, absorber


# --------------------------------------------------------------------------------------------
# Maps


@dataclass(frozen=True)
class MapResult:
    """
    Steady amplitudes over a grid of two inputs (arrays of shape (len(y), len(x))).

    Attributes
    ----------
    case : str
        The builder's absorber kind (``builder.case``: 'none', 'cable', 'below',
        'tri_pendulum') or '' for a builder without one.
    x_name, y_name : str
    x, y : ndarray
        Axis values (in the builder's units: groups are nondimensional).
    fixed : dict
        The inputs held (callables shown by name).
    linear_payload, linear_absorber : ndarray or None
        Linear steady amplitudes, rad (None if not computed).
    payload, absorber : ndarray or None
        Nonlinear steady amplitudes, rad (None if not computed).
    baseline : ndarray or None
        Linear steady amplitude of the payload alone under the same force, rad.
    frequency : ndarray
        Forcing frequency of each point, rad/s.
    valid : ndarray of bool
        Points the builder accepted.
    settled : ndarray of bool
        Valid points whose nonlinear integration ran to the end (all valid points for a
        linear map).
    reasons : dict
        Builder error text -> number of rejected points.
    step, t_end : float
        Integration step and simulated time of the nonlinear map, s (NaN if linear).
    periods_settle, periods_measure : float
    elapsed : dict
        Wall time, s, of the 'scan' of a nonlinear map (the builder over every point, for
        the step and the pacer) and of its 'chunks' (build and compute).
    best_known : dict
        ``{nonlinear: (x, y, payload)}`` that :meth:`best` returns instead of searching
        (a preview of a larger map carries the whole map's best points).

    """

    case: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    fixed: dict
    linear_payload: np.ndarray
    linear_absorber: np.ndarray
    payload: np.ndarray
    absorber: np.ndarray
    baseline: np.ndarray
    frequency: np.ndarray
    valid: np.ndarray
    settled: np.ndarray
    reasons: dict = field(default_factory=dict)
    step: float = math.nan
    t_end: float = math.nan
    periods_settle: float = math.nan
    periods_measure: float = math.nan
    elapsed: dict = field(default_factory=dict)
    best_known: dict = field(default_factory=dict)

    @property
    def shape(self):
        """(len(y), len(x))."""
        return self.valid.shape

    def reduction(self, nonlinear=False):
        """Return baseline / payload amplitude (> 1: the absorber helps), over the grid."""
        payload = self.payload if nonlinear else self.linear_payload
        if payload is None or self.baseline is None:
            raise ValueError('this map has no ' + ('nonlinear' if nonlinear else 'linear')
                             + ' payload amplitudes or no baseline')
        with np.errstate(divide='ignore', invalid='ignore'):
            return self.baseline / payload

    def best(self, nonlinear=False):
        """(x, y, payload amplitude rad) of the smallest payload amplitude on the grid."""
        if bool(nonlinear) in self.best_known:
            return self.best_known[bool(nonlinear)]
        payload = self.payload if nonlinear else self.linear_payload
        if payload is None or not np.any(np.isfinite(payload)):
            return (math.nan, math.nan, math.nan)
        i, j = np.unravel_index(np.nanargmin(payload), payload.shape)
        return float(self.x[j]), float(self.y[i]), float(payload[i, j])

    def columns(self):
        """Return the flat columns, name -> 1-D array, one row per grid point, x fastest."""
        yy, xx = np.meshgrid(self.y, self.x, indexing='ij')
        return _columns(self, self.x_name, xx.ravel(), self.y_name, yy.ravel(),
                        lambda value: value.ravel())


COLUMN_LABELS = {'payload': 'nonlinear_payload', 'absorber': 'nonlinear_absorber',
                 'baseline': 'baseline_linear_payload'}
"""CSV column names of the amplitude fields (plus ``_rad``), where not the field's name."""


def _columns(fields, x_name, x, y_name, y, flat):
    """Return the CSV columns of a map or a part of one (``flat``: a field as 1-D)."""
    out = {x_name: x, y_name: y, 'frequency_rad_s': flat(fields.frequency)}
    for name in ('linear_payload', 'linear_absorber', 'payload', 'absorber', 'baseline'):
        value = getattr(fields, name)
        if value is not None:
            out[COLUMN_LABELS.get(name, name) + '_rad'] = flat(value)
    out['valid'] = flat(fields.valid).astype(int)
    out['settled'] = flat(fields.settled).astype(int)
    return out


def _diverged(size):
    """Return the result of a chunk of ``size`` points whose integration diverged."""
    return np.full(size, np.nan), np.full(size, np.nan), np.zeros(size, dtype=bool), math.nan


def pacer_params(flat):
    """
    Return the one-point batch that makes every chunk of a map simulate the same time.

    :func:`crane_absorber.studies.steady.steady_amplitudes` integrates its batch for
    (settle + measure) *longest* forcing periods of the batch; a chunk of short periods
    would stop earlier than the whole map and measure another window. Every chunk carries
    this extra point: the slowest forcing frequency of the whole batch, with every force and
    suspension input zero, so that it rests where it starts and never diverges. Its result
    is dropped.
    """
    slowest = int(np.argmin(np.asarray(flat.force_frequency, dtype=float)))
    point = steady.take_params(flat, slice(slowest, slowest + 1))
    zero = np.zeros(1)
    return point._replace(force_amplitude=zero, ext_fx=zero, ext_fy=zero, accel_x=zero,
                          accel_up=zero)


def _joined(params, pacer):
    """Return the flat batch ``params`` with the pacer point appended."""
    return dynamics.Params(*(np.concatenate([np.asarray(v, dtype=float).ravel(),
                                             np.asarray(q, dtype=float).ravel()])
                             for v, q in zip(params, pacer)))


def nonlinear_chunk(params, h, periods_settle, periods_measure, pacer):
    """
    Return steady amplitudes of one flat chunk of a map (a diverging point is bisected out).

    A pure function of its inputs (it is what travels to a worker): ``params`` the chunk's
    flat batch, ``h`` the map's step, the period counts, and the map's :func:`pacer_params`.
    Returns ``(payload, absorber, settled, t_end)``. An error of the package at one point
    (not a divergence) is raised with ``exc.point``, the point's index in the chunk.
    """
    size = steady.batch_shape(params)[0]
    try:
        res = steady.steady_amplitudes(_joined(params, pacer), periods_settle=periods_settle,
                                       periods_measure=periods_measure, step=h)
        return res.payload[:size], res.absorber[:size], np.ones(size, dtype=bool), res.t_end
    except integrate.DivergenceError:
        if size == 1:
            return _diverged(1)
    except CraneAbsorberError as exc:
        if size == 1:
            exc.point = 0
            raise
    half = size // 2
    parts = []
    for offset, part in ((0, slice(0, half)), (half, slice(half, size))):
        try:
            parts.append(nonlinear_chunk(steady.take_params(params, part), h, periods_settle,
                                         periods_measure, pacer))
        except CraneAbsorberError as exc:
            exc.point = offset + getattr(exc, 'point', 0)
            raise
    t_end = np.nanmax([p[3] for p in parts]) if any(np.isfinite(p[3]) for p in parts) \
        else math.nan
    return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]), t_end)


def nonlinear_amplitudes(params, periods_settle=steady.DEFAULT_PERIODS_SETTLE,
                         periods_measure=steady.DEFAULT_PERIODS_MEASURE,
                         steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD,
                         chunk=DEFAULT_CHUNK, progress=None, executor=None, where=None):
    """
    Nonlinear steady amplitudes of any batch, in chunks through the batch integrator.

    The result does not depend on ``chunk`` nor on ``executor`` (bit for bit): every chunk
    takes the same step and simulates the same time (:func:`pacer_params`).

    Parameters
    ----------
    params : dynamics.Params
        Any batch shape; harmonic forcing, no hoisting.
    periods_settle, periods_measure : float
        As :func:`crane_absorber.studies.steady.steady_amplitudes`.
    steps_per_period : int
        Steps per shortest forcing period of the *whole* batch (one step for every chunk).
    chunk : int
        Points per call of the integrator (and per task on a cluster).
    progress : callable, optional
        ``progress(done, total)`` in points, as chunks complete.
    executor : optional
        Where the chunks run (:mod:`crane_absorber.studies.execution`); default here.
    where : callable, optional
        ``where(index) -> str``: a flat point index in the caller's terms (for the message
        of a point that fails).

    Returns
    -------
    payload, absorber : ndarray
        rad, over the batch shape; NaN where the integration diverged.
    settled : ndarray of bool
        False where it diverged.
    step, t_end : float
        s (t_end: the simulated time, the same for every chunk).

    Raises
    ------
    crane_absorber.errors.ChunkError
        A point raised an error of the package (the message names it).

    """
    steps_per_period = int(check_positive('steps_per_period', steps_per_period))
    chunk = int(check_positive('chunk', chunk))
    flat, shape = steady.flat_params(params)
    size = flat.force_frequency.size
    freq = flat.force_frequency
    if not np.all(np.isfinite(freq) & (freq > 0.0)):
        raise ParameterError('force_frequency', float(freq[~(freq > 0)].flat[0]),
                             'a finite number > 0 rad/s for every point')
    h = float(np.min(2.0 * math.pi / freq)) / steps_per_period
    pacer = pacer_params(flat)
    parts = execution.split(size, chunk)
    chunks = [execution.Chunk((steady.take_params(flat, part), h, periods_settle,
                               periods_measure, pacer), part.stop - part.start, part.start)
              for part in parts]
    payload, absorber = np.empty(size), np.empty(size)
    settled = np.empty(size, dtype=bool)
    t_ends = [0.0]

    def store(index, result):
        part = parts[index]
        payload[part], absorber[part], settled[part], t = result
        if math.isfinite(t):
            t_ends.append(t)

    def name(index, chunk_, point):
        if point is None:
            return f'points {chunk_.start}..{chunk_.start + chunk_.size - 1}'
        flat_index = chunk_.start + int(point)
        return where(flat_index) if where is not None else f'point {flat_index}'

    execution.run(nonlinear_chunk, chunks, executor=executor, label='map', on_result=store,
                  progress=progress, where=name)
    return (payload.reshape(shape), absorber.reshape(shape), settled.reshape(shape), h,
            max(t_ends))


def _describe(value):
    if callable(value):
        return getattr(value, 'description', getattr(value, '__name__', 'rule'))
    return value


# --------------------------------------------------------------------------------------------
# Maps in chunks that build their own points


REJECTED = (model.ModelError, ValueError, ArithmeticError)
"""Builder errors that reject a point (NaN in the map) instead of stopping it."""

REASONS_KEPT = 100
"""Distinct rejection texts a map keeps; further ones are counted under :data:`OTHER_REASONS`."""

OTHER_REASONS = '(other reasons)'


@dataclass(frozen=True)
class MapGrid:
    """
    What every chunk of a map needs to build its own points: the builder, axes, held inputs.

    It travels with each chunk (a few kB: the two axes, not the points); point ``index`` of
    the map is row ``index // len(x)``, column ``index % len(x)`` (x fastest).
    """

    builder: object
    x_name: str
    x: np.ndarray
    y_name: str
    y: np.ndarray
    fixed: dict
    baseline: bool = True

    @property
    def shape(self):
        """(len(y), len(x))."""
        return (self.y.size, self.x.size)

    @property
    def size(self):
        """Points of the map."""
        return self.y.size * self.x.size

    def point(self, index):
        """Return the axis values of flat point ``index``, ``{x_name: x, y_name: y}``."""
        row, col = divmod(int(index), self.x.size)
        return {self.x_name: float(self.x[col]), self.y_name: float(self.y[row])}

    def describe(self, index):
        """Return ``'x = .., y = ..'`` of flat point ``index`` (for messages)."""
        row, col = divmod(int(index), self.x.size)
        return (f'{self.x_name} = {self.x[col]:.6g}, {self.y_name} = {self.y[row]:.6g}')

    def build(self, index):
        """Return ``builder(**inputs)`` at flat point ``index`` (``(crane, force)``)."""
        return self.builder(**steady._point_inputs(self.fixed, self.point(index)))

    def axis_values(self, start, stop):
        """Return the x and y values of the flat points ``start .. stop - 1``."""
        rows, cols = np.divmod(np.arange(start, stop), self.x.size)
        return self.x[cols], self.y[rows]


def map_grid(builder, x, y, fixed=None, baseline=True):
    """Return the :class:`MapGrid` of a map (axes checked as :func:`steady.grid_params`)."""
    if isinstance(builder, (str, int)):
        builder = cases.groups_builder(builder)
    (x_name, x_values), (y_name, y_values) = x, y
    if x_name == y_name:
        raise ParameterError('y', y_name, f'two different inputs on x and y (x is '
                             f'{x_name!r} too)')
    x_values = steady.grid_axis(x_name, x_values)
    y_values = steady.grid_axis(y_name, y_values)
    fixed = {k: v for k, v in (fixed or {}).items() if k not in (x_name, y_name)}
    return MapGrid(builder, x_name, x_values, y_name, y_values, fixed, bool(baseline))


def _count(reasons, text, count=1):
    """Add ``count`` rejections of ``text`` to ``reasons`` (at most REASONS_KEPT texts)."""
    if text not in reasons and len(reasons) >= REASONS_KEPT:
        text = OTHER_REASONS
    reasons[text] = reasons.get(text, 0) + count


@dataclass(frozen=True)
class GridScan:
    """
    What the nonlinear map needs to know of a chunk's points before it integrates any.

    Attributes
    ----------
    valid : int
        Points the builder accepted.
    reason : str
        The first rejection text ('' if none).
    shortest : float
        Shortest forcing period of its valid points, s (inf if none).
    slowest : float
        Lowest forcing frequency of its valid points, rad/s (inf if none).
    slowest_index : int
        Flat index of the first valid point at that frequency (-1 if none).
    bad : tuple or None
        ``(index, frequency)`` of the first valid point without a positive finite frequency.

    """

    valid: int
    reason: str
    shortest: float
    slowest: float
    slowest_index: int
    bad: object = None


def _batch(grid, start, stop):
    """
    Return ``(params, baseline, ok)`` of the points from the builder's ``batch``, or None.

    A builder may have ``batch(inputs, size)`` (:func:`crane_absorber.cases.
    batch_from_groups`: the paper's cases) and a rule of ``fixed`` ``batch(point, size)``
    (:func:`gamma_rule`): the same numbers for many points at once, with the mask of the
    points they surely accept; the others are built one by one (for their error text).
    """
    batch = getattr(grid.builder, 'batch', None)
    if batch is None:
        return None
    size = stop - start
    xs, ys = grid.axis_values(start, stop)
    point = {grid.x_name: xs, grid.y_name: ys}
    inputs, ok = {}, np.ones(size, dtype=bool)
    for name, value in grid.fixed.items():
        if callable(value):
            rule = getattr(value, 'batch', None)
            got = None if rule is None else rule(dict(point), size)
            if got is None:
                return None
            value, accepted = got
            ok &= accepted
        inputs[name] = value
    inputs.update(point)
    built = batch(inputs, size)
    if built is None:
        return None
    params, baseline, accepted = built
    return params, baseline, ok & accepted


def build_points(grid, start, stop, params=True):
    """
    Build the points ``start .. stop - 1`` of a map (what a chunk computes).

    Each point as ``builder(**inputs)`` and ``dynamics.make_params(crane.reduce(), force)``
    (and of ``crane.baseline()``), many at once through the builder's ``batch`` where it
    has one (:func:`_batch`, the same numbers), else one by one.

    Returns
    -------
    valid : ndarray of bool
        The points the builder accepted.
    reasons : dict
        Rejection text -> count, in the order of the points.
    frequency : ndarray
        Forcing frequency of the valid points, rad/s.
    params, baseline : dynamics.Params or None
        1-D over the valid points (None without ``params``; baseline None without
        ``grid.baseline``).

    """
    size = stop - start
    valid = np.zeros(size, dtype=bool)
    reasons, singles = {}, []
    built = _batch(grid, start, stop)
    if built is not None:
        valid[:] = built[2]
    for k in (range(size) if built is None else np.flatnonzero(~valid).tolist()):
        try:
            crane, force = grid.build(start + k)
        except REJECTED as exc:
            _count(reasons, str(exc))
            continue
        valid[k] = True
        if params:
            base = (dynamics.make_params(crane.baseline().reduce(), force) if grid.baseline
                    else None)
            singles.append((k, dynamics.make_params(crane.reduce(), force), base))
        else:
            singles.append((k, float(force.frequency), None))
    if built is None:
        if not params:
            return valid, reasons, np.array([f for _, f, _ in singles], dtype=float), None, None
        out = dynamics.stack_params([p for _, p, _ in singles]) if singles else None
        base = (dynamics.stack_params([b for _, _, b in singles]) if singles and grid.baseline
                else None)
        return valid, reasons, (out.force_frequency if out else np.empty(0)), out, base
    at = np.array([k for k, _, _ in singles], dtype=int)
    if params and not np.any(valid):
        return valid, reasons, np.empty(0), None, None
    if not params:
        frequency = np.array(built[0].force_frequency, dtype=float)
        frequency[at] = [f for _, f, _ in singles]
        return valid, reasons, frequency[valid], None, None
    out = _scatter(built[0], at, [p for _, p, _ in singles])[valid]
    base = (_scatter(built[1], at, [b for _, _, b in singles])[valid] if grid.baseline
            else None)
    return valid, reasons, out.force_frequency, out, base


def _scatter(batch, at, singles):
    """Return the fields of ``batch`` with the points ``at`` replaced by ``singles``."""
    fields = np.array(batch, dtype=float)           # (fields, points), a copy
    if singles:
        fields[:, at] = np.array(dynamics.stack_params(singles), dtype=float)
    return _Fields(fields)


class _Fields:
    """The fields of a batch as rows; ``[mask]`` gives a :class:`dynamics.Params`."""

    def __init__(self, fields):
        self.fields = fields

    def __getitem__(self, mask):
        return dynamics.Params(*np.ascontiguousarray(self.fields[:, mask]))


def scan_chunk(grid, start, stop):
    """Return the :class:`GridScan` of the points ``start .. stop - 1`` (a chunk function)."""
    valid, reasons, frequency, _, _ = build_points(grid, start, stop, params=False)
    index = start + np.flatnonzero(valid)
    good = np.isfinite(frequency) & (frequency > 0.0)
    bad = None if np.all(good) else (int(index[~good][0]), float(frequency[~good][0]))
    shortest, slowest, slowest_index = math.inf, math.inf, -1
    if np.any(good):
        shortest = float(np.min(2.0 * math.pi / frequency[good]))
        at = int(np.argmin(frequency[good]))
        slowest, slowest_index = float(frequency[good][at]), int(index[good][at])
    return GridScan(int(np.count_nonzero(valid)), next(iter(reasons), ''), shortest, slowest,
                    slowest_index, bad)


@dataclass(frozen=True)
class MapSettings:
    """How a chunk of a map computes its points (the same for every chunk)."""

    linear: bool
    nonlinear: bool
    step: float = math.nan
    periods_settle: float = math.nan
    periods_measure: float = math.nan
    pacer: object = None


@dataclass(frozen=True)
class MapPart:
    """
    The results of one chunk of a map: flat points ``start .. stop - 1`` (x fastest).

    The fields are those of :class:`MapResult`, 1-D over the chunk's points (None where not
    computed); ``reasons`` counts the chunk's rejections; ``t_end`` is its simulated time
    (NaN without a nonlinear point).
    """

    start: int
    stop: int
    valid: np.ndarray
    settled: np.ndarray
    frequency: np.ndarray
    linear_payload: object
    linear_absorber: object
    payload: object
    absorber: object
    baseline: object
    reasons: dict
    t_end: float = math.nan

    FIELDS = ('linear_payload', 'linear_absorber', 'payload', 'absorber', 'baseline')


def map_chunk(grid, settings, start, stop):
    """
    Build the points ``start .. stop - 1`` of a map and compute them: a :class:`MapPart`.

    A pure function of its inputs (a chunk function: it runs where the chunk is sent). Only
    the points the builder accepts are computed (the others are NaN and not valid); an
    error of the package at one of them is raised with ``exc.point``, its index in the chunk.
    """
    size = stop - start
    valid, reasons, _, params, base = build_points(grid, start, stop)

    def blank():
        return np.full(size, np.nan)

    out = dict.fromkeys(MapPart.FIELDS)
    frequency, settled, t_end = blank(), valid.copy(), math.nan
    if settings.linear:
        out.update(linear_payload=blank(), linear_absorber=blank())
    if grid.baseline:
        out['baseline'] = blank()
    if settings.nonlinear:
        out.update(payload=blank(), absorber=blank())
    if params is not None:
        frequency[valid] = params.force_frequency
        if settings.linear:
            out['linear_payload'][valid], out['linear_absorber'][valid] = \
                linear_amplitudes(params)
        if grid.baseline:
            out['baseline'][valid] = linear_amplitudes(base)[0]
        if settings.nonlinear:
            try:
                p, a, ok, t_end = nonlinear_chunk(params, settings.step,
                                                  settings.periods_settle,
                                                  settings.periods_measure, settings.pacer)
            except CraneAbsorberError as exc:
                if getattr(exc, 'point', None) is not None:
                    exc.point = int(np.flatnonzero(valid)[exc.point])
                raise
            out['payload'][valid], out['absorber'][valid] = p, a
            settled[valid] = ok
    return MapPart(start, stop, valid, settled, frequency, reasons=reasons, t_end=t_end,
                   **out)


@dataclass(frozen=True)
class MapInfo:
    """
    Everything of a map but its arrays (what :func:`stream_map` returns).

    Attributes are those of :class:`MapResult` of the same names; ``points`` and
    ``valid_points`` count the grid's points and the accepted ones.
    """

    case: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    fixed: dict
    method: str
    baseline: bool
    reasons: dict
    points: int
    valid_points: int
    step: float = math.nan
    t_end: float = math.nan
    periods_settle: float = math.nan
    periods_measure: float = math.nan
    elapsed: dict = field(default_factory=dict)

    @property
    def shape(self):
        """(len(y), len(x))."""
        return (self.y.size, self.x.size)


class MapChunks(Sequence):
    """
    The chunks of a map, made when indexed (nothing held per chunk).

    Chunk ``i`` holds the points ``i * size .. (i + 1) * size - 1`` (the last one fewer);
    its arguments are ``(start, stop)``, after the grid and the settings (``shared`` of
    :func:`execution.run`: sent to each worker once, not with every chunk).
    """

    def __init__(self, grid, size):
        self.grid, self.size = grid, int(size)

    def __len__(self):
        return -(-self.grid.size // self.size)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        if not 0 <= index < len(self):
            raise IndexError(index)
        start = index * self.size
        stop = min(self.grid.size, start + self.size)
        return execution.Chunk((start, stop), stop - start, start)


def _where(grid):
    """Return the ``where`` of :func:`execution.run` that names a map's failed point."""
    def where(index, chunk, point):
        if point is None:
            return f'points {chunk.start}..{chunk.start + chunk.size - 1}'
        return grid.describe(chunk.start + int(point))
    return where


def _no_valid_point(grid, reason):
    return ParameterError(f'{grid.x_name} x {grid.y_name}', 'grid',
                          f'at least one point the case accepts (every point was rejected, '
                          f'e.g. {reason or "no points"})')


def _scan(grid, chunk, steps_per_period, executor):
    """Return the map's step and pacer from a scan of its chunks (the builder only)."""
    seen = {'valid': 0, 'reason': '', 'bad': None, 'shortest': math.inf,
            'slowest': (math.inf, -1)}

    def take(index, scan):          # in chunk order: the first of a tie wins
        seen['valid'] += scan.valid
        seen['reason'] = seen['reason'] or scan.reason
        seen['bad'] = seen['bad'] or scan.bad
        seen['shortest'] = min(seen['shortest'], scan.shortest)
        if scan.valid and scan.slowest < seen['slowest'][0]:
            seen['slowest'] = (scan.slowest, scan.slowest_index)

    # A builder that builds many points at once scans a chunk in a few ms: less than a
    # round trip to a cluster and back, so it scans here (and the map's chunks start after).
    here = _batch(grid, 0, 1) is not None
    execution.run(scan_chunk, MapChunks(grid, chunk), executor=None if here else executor,
                  label='map grid', on_result=take, ordered=True, where=_where(grid),
                  shared=(grid,))
    if not seen['valid']:
        raise _no_valid_point(grid, seen['reason'])
    if seen['bad'] is not None:
        index, value = seen['bad']
        raise ParameterError('force_frequency', value, f'a finite number > 0 rad/s for '
                             f'every point (at {grid.describe(index)})')
    shortest, index = seen['shortest'], seen['slowest'][1]
    crane, force = grid.build(index)
    pacer = pacer_params(dynamics.stack_params([dynamics.make_params(crane.reduce(), force)]))
    return shortest / steps_per_period, pacer


def stream_map(builder, x, y, fixed=None, *, on_part, method='both', baseline=True,
               periods_settle=steady.DEFAULT_PERIODS_SETTLE,
               periods_measure=steady.DEFAULT_PERIODS_MEASURE,
               steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=DEFAULT_CHUNK,
               progress=None, executor=None):
    """
    Compute a map chunk by chunk and hand each chunk's :class:`MapPart` on, in order.

    Nothing of the size of the map is held here: each chunk builds its own points from the
    axes (on the worker that runs it), and its results are handed to ``on_part`` in chunk
    order as they arrive and then dropped, so memory is bounded by the chunk size times the
    chunks in flight. A nonlinear map first scans its points (each chunk runs the builder
    only) for the step and the pacer (:func:`pacer_params`) that every chunk shares: the
    builder runs twice for each point, the price of not holding the grid. A builder that
    builds many points at once (``batch``: the paper's cases) scans in this process, a few
    ms a chunk; any other scans in chunks where the map runs.

    Parameters are those of :func:`steady_map`, and ``on_part(part)``.

    Returns
    -------
    MapInfo

    """
    check_choice('method', method, METHODS)
    steps_per_period = int(check_positive('steps_per_period', steps_per_period))
    chunk = int(check_positive('chunk', chunk))
    grid = map_grid(builder, x, y, fixed, baseline)
    nonlinear = method in ('nonlinear', 'both')
    elapsed = {}
    settings = MapSettings(linear=method in ('linear', 'both'), nonlinear=nonlinear)
    if nonlinear:
        begin = time.perf_counter()
        step, pacer = _scan(grid, chunk, steps_per_period, executor)
        settings = MapSettings(method == 'both', True, step,
                               periods_settle, periods_measure, pacer)
        elapsed['scan'] = time.perf_counter() - begin
    reasons, counts = {}, {'valid': 0, 't_end': 0.0}

    def store(index, part):
        for text, count in part.reasons.items():
            _count(reasons, text, count)
        if math.isfinite(part.t_end):
            counts['t_end'] = max(counts['t_end'], part.t_end)
        counts['valid'] += int(np.count_nonzero(part.valid))
        on_part(part)

    begin = time.perf_counter()
    execution.run(map_chunk, MapChunks(grid, chunk), executor=executor, label='map',
                  on_result=store, progress=progress, ordered=True, where=_where(grid),
                  shared=(grid, settings))
    elapsed['chunks'] = time.perf_counter() - begin
    if not counts['valid']:
        raise _no_valid_point(grid, next(iter(reasons), ''))
    shown = {k: _describe(v) for k, v in grid.fixed.items()}
    return MapInfo(case=getattr(grid.builder, 'case', ''), x_name=grid.x_name,
                   y_name=grid.y_name, x=grid.x, y=grid.y, fixed=shown, method=method,
                   baseline=grid.baseline, reasons=reasons, points=grid.size,
                   valid_points=counts['valid'],
                   step=settings.step if nonlinear else math.nan,
                   t_end=counts['t_end'] if nonlinear else math.nan,
                   periods_settle=float(periods_settle),
                   periods_measure=float(periods_measure), elapsed=elapsed)


class MapArrays:
    """
    An ``on_part`` of :func:`stream_map` that fills the map's arrays (for a :class:`MapResult`).

    Holds the whole map: use it for maps that fit in memory (every map of the paper); a
    command that writes a large map streams it to its file instead.
    """

    def __init__(self, shape):
        self.shape = tuple(shape)
        size = self.shape[0] * self.shape[1]
        self.arrays = {'valid': np.zeros(size, dtype=bool),
                       'settled': np.zeros(size, dtype=bool),
                       'frequency': np.full(size, np.nan)}

    def __call__(self, part):
        """Write a :class:`MapPart` into the arrays."""
        where = slice(part.start, part.stop)
        for name in ('valid', 'settled', 'frequency') + MapPart.FIELDS:
            value = getattr(part, name)
            if value is None:
                continue
            if name not in self.arrays:
                self.arrays[name] = np.full(self.shape[0] * self.shape[1], np.nan)
            self.arrays[name][where] = value

    def result(self, info):
        """Return the :class:`MapResult` of the map ``info`` (a :class:`MapInfo`)."""
        fields = {name: (self.arrays[name].reshape(self.shape) if name in self.arrays
                         else None) for name in ('valid', 'settled', 'frequency')
                  + MapPart.FIELDS}
        # MapInfo.baseline is the flag, MapResult.baseline the array: the arrays win.
        shared = {f.name: getattr(info, f.name) for f in dataclasses.fields(MapResult)
                  if hasattr(info, f.name) and f.name not in fields}
        return MapResult(**shared, **fields)


def part_columns(part, x, y):
    """
    Return the CSV columns of a :class:`MapPart` (:meth:`MapResult.columns` of its rows).

    ``x`` and ``y`` are the map's ``(name, values)`` axes.
    """
    rows, cols = np.divmod(np.arange(part.start, part.stop), np.size(x[1]))
    return _columns(part, x[0], np.asarray(x[1], dtype=float)[cols], y[0],
                    np.asarray(y[1], dtype=float)[rows], np.asarray)


class MapStats:
    """
    An ``on_part`` of :func:`stream_map` that keeps what a map's summary needs, not the map.

    Attributes
    ----------
    ranges : dict
        Field name -> [min, max] of its finite values.
    best : dict
        ``{nonlinear: (x, y, payload)}``, the smallest payload amplitude (the first point
        of the smallest, as :meth:`MapResult.best`).
    invalid, diverged, over_the_top : int
        Rejected points, valid points whose integration diverged, amplitudes > pi.
    ratio : list or None
        [min, max] of the nonlinear / linear payload amplitude.

    """

    def __init__(self, x, y):
        self.x = np.asarray(x[1], dtype=float)
        self.y = np.asarray(y[1], dtype=float)
        self.ranges, self.best, self.ratio = {}, {}, None
        self.invalid = self.diverged = self.over_the_top = 0

    @staticmethod
    def _widen(span, values):
        values = values[np.isfinite(values)]
        if values.size == 0:
            return span
        low, high = float(values.min()), float(values.max())
        return [low, high] if span is None else [min(span[0], low), max(span[1], high)]

    def __call__(self, part):
        """Take in a :class:`MapPart` (in chunk order)."""
        self.invalid += int(np.count_nonzero(~part.valid))
        self.diverged += int(np.count_nonzero(part.valid & ~part.settled))
        for name in MapPart.FIELDS:
            value = getattr(part, name)
            if value is None:
                continue
            self.ranges[name] = self._widen(self.ranges.get(name), value)
            if name in ('payload', 'absorber'):
                self.over_the_top += int(np.count_nonzero(value > np.pi))
        for nonlinear, value in ((False, part.linear_payload), (True, part.payload)):
            if value is None:
                continue
            self.best.setdefault(nonlinear, (math.nan, math.nan, math.nan))
            if np.any(np.isfinite(value)):
                at = int(np.nanargmin(value))
                if not value[at] >= self.best[nonlinear][2]:    # NaN: none yet
                    row, col = divmod(part.start + at, self.x.size)
                    self.best[nonlinear] = (float(self.x[col]), float(self.y[row]),
                                            float(value[at]))
        if part.payload is not None and part.linear_payload is not None:
            with np.errstate(invalid='ignore', divide='ignore'):
                self.ratio = self._widen(self.ratio, part.payload / part.linear_payload)


class MapPreview(MapArrays):
    """
    An ``on_part`` of :func:`stream_map` that keeps every k-th row and column of a map.

    At most ``cells`` rows and columns (a map of up to that many per axis is kept whole):
    what a figure of the map can show, whatever the map's size.
    """

    def __init__(self, x, y, cells=500):
        self.nx, ny = np.size(x[1]), np.size(y[1])
        self.kx, self.ky = -(-self.nx // cells), -(-ny // cells)
        self.x = np.asarray(x[1], dtype=float)[::self.kx]
        self.y = np.asarray(y[1], dtype=float)[::self.ky]
        super().__init__((self.y.size, self.x.size))

    @property
    def whole(self):
        """Return True when the preview is the whole map."""
        return self.kx == self.ky == 1

    def __call__(self, part):
        """Keep the points of a :class:`MapPart` on the kept rows and columns."""
        rows, cols = np.divmod(np.arange(part.start, part.stop), self.nx)
        keep = (rows % self.ky == 0) & (cols % self.kx == 0)
        if not np.any(keep):
            return
        where = (rows[keep] // self.ky) * self.x.size + cols[keep] // self.kx
        for name in ('valid', 'settled', 'frequency') + MapPart.FIELDS:
            value = getattr(part, name)
            if value is None:
                continue
            if name not in self.arrays:
                self.arrays[name] = np.full(self.shape[0] * self.shape[1], np.nan)
            self.arrays[name][where] = value[keep]

    def result(self, info, best=None):
        """Return the preview as a :class:`MapResult` (``best``: the whole map's best)."""
        result = super().result(info)
        return dataclasses.replace(result, x=self.x, y=self.y, best_known=dict(best or {}))


def steady_map(builder, x, y, fixed=None, *, method='both', baseline=True,
               periods_settle=steady.DEFAULT_PERIODS_SETTLE,
               periods_measure=steady.DEFAULT_PERIODS_MEASURE,
               steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=DEFAULT_CHUNK,
               progress=None, executor=None):
    """
    Steady swing amplitudes of the payload and the absorber over a grid of two inputs.

    :func:`stream_map` into arrays (:class:`MapArrays`).

    Parameters
    ----------
    builder : callable or str
        ``builder(**inputs) -> (crane, force)``, or a kind (or one of the paper's case
        numbers) for :func:`crane_absorber.cases.groups_builder`. With a cluster it
        travels to the workers (pickled), with the axes and ``fixed``.
    x, y : (str, array_like)
        Name and values along the columns and the rows (e.g. ``('eta', etas)``).
    fixed : dict, optional
        The other inputs (callables: functions of the point's x and y values).
    method : {'linear', 'nonlinear', 'both'}
        Which amplitudes to compute (:data:`METHODS`).
    baseline : bool
        Also compute the linear amplitude of the payload alone.
    periods_settle, periods_measure, steps_per_period, chunk :
        Of the nonlinear map, see :func:`nonlinear_amplitudes`; ``chunk`` points are built
        and computed per task.
    progress : callable, optional
        ``progress(done, total)``, points of the map, as chunks complete.
    executor : optional
        Where the chunks run (:mod:`crane_absorber.studies.execution`: in this process by
        default, or a Dask cluster); the result is the same bit for bit, whatever ``chunk``.

    Returns
    -------
    MapResult

    Raises
    ------
    crane_absorber.errors.ParameterError
        Bad method, axes, or a grid without any valid point.

    Example
    -------
    The paper's Fig 8a/b (Case II at resonance)::

        steady_map('below', ('eta', np.linspace(0.5, 2, 40)),
                   ('mu', np.linspace(0.01, 0.3, 30)),
                   {'n': 1.0, 'd1': 0.0, 'd2': 0.1, 'lam': 0.05})

    """
    check_choice('method', method, METHODS)
    grid = map_grid(builder, x, y, fixed, baseline)
    sink = MapArrays(grid.shape)
    info = stream_map(grid.builder, (grid.x_name, grid.x), (grid.y_name, grid.y), grid.fixed,
                      on_part=sink, method=method, baseline=baseline,
                      periods_settle=periods_settle, periods_measure=periods_measure,
                      steps_per_period=steps_per_period, chunk=chunk, progress=progress,
                      executor=executor)
    return sink.result(info)


def gamma_rule(rule):
    """
    Return a ``fixed`` value for gamma that follows a Den Hartog rule at each point.

    Case III only.

    Parameters
    ----------
    rule : {'paper', 'corrected'}
        :func:`crane_absorber.tuning.gamma_roots`; the smaller (compact) root is used, and a
        point without a real root is rejected (NaN in the map).

    Returns
    -------
    callable
        ``rule(point) -> gamma``; the point's mu and eta come from the point or, when the map
        does not vary them, from ``fixed`` (pass them with :func:`with_fixed`).

    """
    from crane_absorber import tuning   # scipy: only when a rule is asked for

    check_choice('rule', rule, tuning.RULES)

    def gamma(point):
        roots = tuning.gamma_roots(rule, point['mu'], point['eta'])
        if not roots:
            limit = (tuning.eta_limit(point['mu']) if rule == 'paper'
                     else tuning.corrected_eta_limit(point['mu']))
            raise ParameterError('eta', point['eta'], f'>= eta_lim = {limit:.4g} for '
                                 f'the {rule} rule at mu = {point["mu"]}')
        return roots[0]

    def batch(point, size):
        return _gamma_batch(rule, point, size)
    gamma.description = f'{rule} Den Hartog rule'
    gamma.needs = ('mu', 'eta')
    gamma.batch = batch
    return gamma


def _gamma_batch(rule, point, size):
    """
    Return ``(gamma, ok)`` of :func:`gamma_rule` at ``size`` points at once, or None.

    The numbers of :func:`crane_absorber.tuning.gamma_roots` (its smaller root), bit for bit;
    ``ok``: the points that have one (the others are built one by one, for their error).
    """
    if 'mu' not in point or 'eta' not in point:
        return None
    mu, eta = cases._points(point['mu'], size), cases._points(point['eta'], size)
    if mu is None or eta is None:
        return None
    with np.errstate(all='ignore'):
        if rule == 'paper':
            k = eta * cases._squared(1.0 + mu)
            a2, a1, a0 = 1.0, -k, k + 2.0
        else:
            a2, a1, a0 = 1.0 - mu, 2.0 * mu - eta, 2.0 - mu + eta
        disc = a1 * a1 - 4.0 * a2 * a0
        q = -0.5 * (a1 + np.copysign(np.sqrt(disc), a1))
        first, second = q / a2, a0 / q
        gamma = np.where(second < first, second, first)   # sorted((first, second))[0]
    ok = (np.isfinite(mu) & np.isfinite(eta) & (mu > 0.0) & (mu < 1.0 / 3.0) & (eta > 0.0)
          & (disc >= 0.0) & np.isfinite(first) & np.isfinite(second))
    return gamma, ok


def with_fixed(fixed):
    """
    Return ``fixed`` with the callables that need held inputs (``needs``) given them too.

    A rule such as :func:`gamma_rule` reads mu and eta from the point; when the map holds one
    of them, this wraps the rule so that the held value is passed along.
    """
    fixed = dict(fixed)
    held = {k: v for k, v in fixed.items() if not callable(v)}
    out = {}
    for name, value in fixed.items():
        if callable(value) and getattr(value, 'needs', None):
            def wrapped(point, rule=value):
                return rule(dict(held, **point))
            wrapped.description = _describe(value)
            if getattr(value, 'batch', None) is not None:
                def batch(point, size, rule=value):
                    return rule.batch(dict(held, **point), size)
                wrapped.batch = batch
            out[name] = wrapped
        else:
            out[name] = value
    return out


__all__ = ['AXES', 'COLUMN_LABELS', 'DEFAULT_CHUNK', 'GridScan', 'METHODS', 'MapArrays',
           'MapChunks', 'MapGrid', 'MapInfo', 'MapPart', 'MapPreview', 'MapResult',
           'MapSettings', 'MapStats', 'OTHER_REASONS', 'REASONS_KEPT', 'REJECTED', 'gamma_rule',
           'linear_amplitudes', 'map_chunk', 'map_grid', 'nonlinear_amplitudes',
           'nonlinear_chunk', 'pacer_params', 'part_columns', 'scan_chunk', 'steady_map',
           'stream_map', 'with_fixed']
