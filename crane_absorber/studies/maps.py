"""
2-D maps of the steady swing amplitudes of the payload and the absorber over two groups.

A map varies two of the paper's nondimensional groups (:data:`AXES`: mu, eta, gamma, n, d1,
d2 and the forcing f1 or lam) of one absorber kind (:data:`crane_absorber.cases.KINDS`: the
payload alone, Case I, II or III) and holds the others; for each point it gives

- the *linear* steady amplitudes: moduli of the linearised model's harmonic response
  (:func:`linear_amplitudes`, vectorised over the whole grid, exact for the linear model);
- the *nonlinear* steady amplitudes: max |angle| over the last forcing periods of the full
  model, all points integrated at once by the batch RK4
  (:func:`crane_absorber.studies.steady.steady_amplitudes`, started from the linear steady state,
  in chunks of rows so that a progress bar can follow);
- the linear amplitude of the payload alone under the same force (``baseline``), for the
  reduction.

Any builder ``builder(**groups) -> (crane, force)`` works (see
:func:`crane_absorber.cases.groups_builder` for the paper's cases; the ``map`` command also
builds physical cranes), so an axis may as well be a physical quantity. Points whose builder
rejects the values (e.g. gamma <= 1, or a tuning rule without a real root) are NaN in every
field and False in ``valid``; points whose nonlinear integration diverges (an absorber that
flips over) are NaN in the nonlinear fields and False in ``settled``.

Angles are absolute swing angles from the downward vertical (rad); the payload is the hub
(th1) in Cases II and III and the baseline, body 2 (th2) in Case I. No matplotlib, no rclpy.
"""

from dataclasses import dataclass, field
import math
import time

from crane_absorber import cases, dynamics, integrate
from crane_absorber.errors import check_choice, check_positive, CraneAbsorberError
from crane_absorber.errors import ParameterError
from crane_absorber.studies import execution, steady
import numpy as np

AXES = ('mu', 'eta', 'gamma', 'n', 'd1', 'd2', 'f1', 'lam')
"""Group names a map axis may take (which ones apply depends on the kind: cases.GROUPS)."""

METHODS = ('linear', 'nonlinear', 'both')
"""What :func:`steady_map` computes."""

DEFAULT_CHUNK = 2500
"""Points per call of the batch integrator (a progress report after each)."""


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
    a = steady.linear_steady_state(params, 0.0)
    quarter = params._replace(force_phase=np.asarray(params.force_phase) + 0.5 * math.pi)
    b = steady.linear_steady_state(quarter, 0.0)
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
        Wall time, s, of 'build', 'linear' and 'nonlinear'.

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
        payload = self.payload if nonlinear else self.linear_payload
        if payload is None or not np.any(np.isfinite(payload)):
            return (math.nan, math.nan, math.nan)
        i, j = np.unravel_index(np.nanargmin(payload), payload.shape)
        return float(self.x[j]), float(self.y[i]), float(payload[i, j])

    def columns(self):
        """Return the flat columns, name -> 1-D array, one row per grid point, x fastest."""
        yy, xx = np.meshgrid(self.y, self.x, indexing='ij')
        out = {self.x_name: xx.ravel(), self.y_name: yy.ravel(),
               'frequency_rad_s': self.frequency.ravel()}
        for name in ('linear_payload', 'linear_absorber', 'payload', 'absorber', 'baseline'):
            value = getattr(self, name)
            if value is not None:
                label = {'payload': 'nonlinear_payload', 'absorber': 'nonlinear_absorber',
                         'baseline': 'baseline_linear_payload'}.get(name, name)
                out[label + '_rad'] = value.ravel()
        out['valid'] = self.valid.ravel().astype(int)
        out['settled'] = self.settled.ravel().astype(int)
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


def steady_map(builder, x, y, fixed=None, *, method='both', baseline=True,
               periods_settle=steady.DEFAULT_PERIODS_SETTLE,
               periods_measure=steady.DEFAULT_PERIODS_MEASURE,
               steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=DEFAULT_CHUNK,
               progress=None, executor=None):
    """
    Steady swing amplitudes of the payload and the absorber over a grid of two inputs.

    Parameters
    ----------
    builder : callable or str
        ``builder(**inputs) -> (crane, force)``, or a kind (or one of the paper's case
        numbers) for :func:`crane_absorber.cases.groups_builder`.
    x, y : (str, array_like)
        Name and values along the columns and the rows (e.g. ``('eta', etas)``).
    fixed : dict, optional
        The other inputs (callables: functions of the point's x and y values).
    method : {'linear', 'nonlinear', 'both'}
        Which amplitudes to compute (:data:`METHODS`).
    baseline : bool
        Also compute the linear amplitude of the payload alone.
    periods_settle, periods_measure, steps_per_period, chunk :
        Of the nonlinear map, see :func:`nonlinear_amplitudes`.
    progress : callable, optional
        ``progress(done, total)``, points of the nonlinear map.
    executor : optional
        Where the nonlinear chunks run (:mod:`crane_absorber.studies.execution`: in this
        process by default, or a Dask cluster); the result is the same.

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
    if isinstance(builder, (str, int)):
        builder = cases.groups_builder(builder)
    elapsed = {}
    begin = time.perf_counter()
    grid = steady.grid_params(builder, x, y, fixed, baseline=baseline, skip_invalid=True)
    elapsed['build'] = time.perf_counter() - begin
    valid = grid.valid
    linear = _linear_fields(grid, method, baseline, elapsed)
    nonlinear = {'payload': None, 'absorber': None, 'settled': valid.copy(),
                 'step': math.nan, 't_end': math.nan}
    if method in ('nonlinear', 'both'):
        begin = time.perf_counter()
        x_values, y_values = (np.asarray(axis[1], dtype=float).ravel() for axis in (x, y))

        def where(index):
            row, col = divmod(index, x_values.size)
            return f'{x[0]} = {x_values[col]:.6g}, {y[0]} = {y_values[row]:.6g}'

        p, a, ok, step, t_end = nonlinear_amplitudes(grid.params, periods_settle,
                                                     periods_measure, steps_per_period, chunk,
                                                     progress, executor, where)
        nonlinear = {'payload': _masked(valid, p), 'absorber': _masked(valid, a),
                     'settled': valid & ok, 'step': step, 't_end': t_end}
        elapsed['nonlinear'] = time.perf_counter() - begin
    (x_name, x_values), (y_name, y_values) = x, y
    shown = {k: _describe(v) for k, v in (fixed or {}).items() if k not in (x_name, y_name)}
    return MapResult(case=getattr(builder, 'case', ''), x_name=x_name, y_name=y_name,
                     x=np.asarray(x_values, dtype=float).ravel(),
                     y=np.asarray(y_values, dtype=float).ravel(), fixed=shown,
                     frequency=_masked(valid, np.asarray(grid.params.force_frequency)),
                     valid=valid, reasons=grid.reasons, periods_settle=float(periods_settle),
                     periods_measure=float(periods_measure), elapsed=elapsed, **linear,
                     **nonlinear)


def _masked(valid, values):
    """``values`` where the point is valid, NaN elsewhere."""
    return np.where(valid, values, np.full(valid.shape, np.nan))


def _linear_fields(grid, method, baseline, elapsed):
    """Compute the linear fields of a :class:`MapResult` (None where not asked for), timed."""
    out = {'linear_payload': None, 'linear_absorber': None, 'baseline': None}
    if method in ('linear', 'both') or baseline:
        begin = time.perf_counter()
        if method in ('linear', 'both'):
            lp, la = linear_amplitudes(grid.params)
            out.update(linear_payload=_masked(grid.valid, lp),
                       linear_absorber=_masked(grid.valid, la))
        if baseline:
            out['baseline'] = _masked(grid.valid, linear_amplitudes(grid.baseline)[0])
        elapsed['linear'] = time.perf_counter() - begin
    return out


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
    gamma.description = f'{rule} Den Hartog rule'
    gamma.needs = ('mu', 'eta')
    return gamma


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
            out[name] = wrapped
        else:
            out[name] = value
    return out


__all__ = ['AXES', 'DEFAULT_CHUNK', 'METHODS', 'MapResult', 'gamma_rule',
           'linear_amplitudes', 'nonlinear_amplitudes', 'nonlinear_chunk', 'pacer_params',
           'steady_map', 'with_fixed']
