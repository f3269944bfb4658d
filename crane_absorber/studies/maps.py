"""
2-D maps of the steady swing amplitudes of the payload and the absorber over two groups.

A map varies two of the paper's nondimensional groups (:data:`AXES`: mu, eta, gamma, n, d1,
d2 and the forcing f1 or lam) of one case (:data:`CASES`: the payload alone, Case I, II or III)
and holds the others; for each point it gives

- the *linear* steady amplitudes: moduli of the linearised model's harmonic response
  (:func:`linear_amplitudes`, vectorised over the whole grid, exact for the linear model);
- the *nonlinear* steady amplitudes: max |angle| over the last forcing periods of the full
  model, all points integrated at once by the batch RK4
  (:func:`crane_absorber.studies.steady.steady_amplitudes`, started from the linear steady state,
  in chunks of rows so that a progress bar can follow);
- the linear amplitude of the payload alone under the same force (``baseline``), for the
  reduction.

Any builder ``builder(**groups) -> (crane, force)`` works (see :func:`groups_builder` for the
paper's cases; the ``map`` command also builds physical cranes), so an axis may as well be
a physical quantity. Points whose builder rejects the values (e.g. gamma <= 1, or a tuning
rule without a real root) are NaN in every field and False in ``valid``; points whose
nonlinear integration diverges (an absorber that flips over) are NaN in the nonlinear fields
and False in ``settled``.

Angles are absolute swing angles from the downward vertical (rad); the payload is the hub
(th1) in Cases II and III and the baseline, body 2 (th2) in Case I. No matplotlib, no rclpy.
"""

from dataclasses import dataclass, field
import math
import time

import numpy as np

from crane_absorber import dynamics, integrate, model, progress as progress_mod
from crane_absorber.studies import steady as studies

AXES = ('mu', 'eta', 'gamma', 'n', 'd1', 'd2', 'f1', 'lam')
"""Group names a map axis may take (which ones apply depends on the case)."""

CASES = ('none', '1', '2', '3')
"""'none': the payload alone; '1': absorber on the cable; '2': below; '3': tri-pendulum."""

CASE_GROUPS = {
    'none': ('n', 'd1', 'f1'),
    '1': ('mu', 'eta', 'n', 'd1', 'd2', 'f1', 'lam'),
    '2': ('mu', 'eta', 'n', 'd1', 'd2', 'f1', 'lam'),
    '3': ('mu', 'gamma', 'eta', 'n', 'd1', 'd2', 'f1'),
}
"""The groups of each case. Cases I and II take the force either as the paper's lam
(F = lam M2 L Omega^2) or as f1 = F / (m_t g), the side force as a fraction of the suspended
weight (lam = f1 / mu)."""

METHODS = ('linear', 'nonlinear', 'both')
"""What :func:`steady_map` computes."""

DEFAULT_CHUNK = 2500
"""Points per call of the batch integrator (a progress report after each)."""


def check_case(case):
    """The case as one of :data:`CASES` ('none', '1', '2', '3'); ints 1-3 are accepted."""
    text = str(case).strip().lower()
    if text in ('0', 'baseline'):
        text = 'none'
    return model.check_choice('case', text, CASES)


def groups_builder(case):
    """
    A builder ``builder(**groups) -> (crane, force)`` of a paper case.

    Parameters
    ----------
    case : {'none', '1', '2', '3'} or int
        The payload alone (:func:`model.baseline_from_groups`), Case I, II or III
        (:func:`model.case1_from_groups` ...).

    Returns
    -------
    callable
        Takes the case's groups (:data:`CASE_GROUPS`) and the scale ``length`` (m) and
        ``total_mass`` (kg, m_t), plus ``damping_mode`` and ``direction``. Cases I and II
        accept ``f1`` in place of ``lam``; the payload alone takes ``length``/``total_mass``
        as its cable length and mass and ignores mu, eta, gamma and d2 (so that a map of a
        case and of its baseline can share one set of groups).

    """
    case = check_case(case)

    def build(**groups):
        g = dict(groups)
        if case == 'none':
            return model.baseline_from_groups(
                d1=g.get('d1', 0.0), f1=g.get('f1', 0.0), n=g.get('n', 1.0),
                cable_length=g.get('length', 20.0), mass=g.get('total_mass', 1000.0),
                gravity=g.get('gravity', model.GRAVITY),
                direction=g.get('direction', 'follower'))
        if case in ('1', '2'):
            if g.get('f1') is not None:
                if g.get('lam') is not None:
                    raise model.ParameterError('f1', g['f1'], 'either f1 or lam, not both')
                mu = model.check_range('mu', g.get('mu'), 0.0, 1.0, True, True)
                g['lam'] = model.check_non_negative('f1', g['f1']) / mu
            g.pop('f1', None)
            g.pop('gamma', None)
            maker = model.case1_from_groups if case == '1' else model.case2_from_groups
            return maker(**g)
        g.pop('lam', None)
        return model.case3_from_groups(**g)
    build.case = case
    return build


# --------------------------------------------------------------------------------------------
# Linear steady amplitudes


def _roles(params, shape):
    on_body2 = np.broadcast_to(np.asarray(params.payload_on_body2, dtype=float), shape) != 0.0
    has_body2 = np.broadcast_to(np.asarray(params.first_moment, dtype=float), shape) > 0.0
    return on_body2, has_body2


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
    shape = np.broadcast_shapes(*(np.shape(v) for v in params))
    a = studies.linear_steady_state(params, 0.0)
    quarter = params._replace(force_phase=np.asarray(params.force_phase) + 0.5 * math.pi)
    b = studies.linear_steady_state(quarter, 0.0)
    th1 = np.hypot(a[..., 0], b[..., 0])
    th2 = np.hypot(a[..., 1], b[..., 1])
    on_body2, has_body2 = _roles(params, shape)
    payload = np.where(on_body2, th2, th1)
    absorber = np.where(has_body2, np.where(on_body2, th1, th2), 0.0)
    return payload, absorber


# --------------------------------------------------------------------------------------------
# Grids


def _axis(name, values):
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        raise model.ParameterError(name, values.tolist(), 'at least one value')
    if not np.all(np.isfinite(values)):
        raise model.ParameterError(name, values.tolist(), 'finite values')
    return values


def build_grid(builder, x, y, fixed=None, baseline=True):
    """
    Parameter sets over a grid of two inputs of a builder, tolerating invalid points.

    Parameters
    ----------
    builder : callable
        ``builder(**kwargs) -> (crane, force)``.
    x, y : (str, array_like)
        Name and values along the columns and the rows.
    fixed : dict, optional
        The other inputs; a callable value is called with the dict of the point's x and y
        values and returns the input (e.g. a tuning rule for gamma).
    baseline : bool
        Also build the payload-alone parameter sets (same force).

    Returns
    -------
    params : dynamics.Params
        Fields of shape (len(y), len(x)); an invalid point holds a copy of a valid one.
    baseline_params : dynamics.Params or None
    valid : ndarray of bool, shape (len(y), len(x))
    reasons : dict
        Error text -> number of points it rejected.

    Raises
    ------
    crane_absorber.model.ParameterError
        Same name on both axes, empty axes, or no valid point at all.

    """
    (x_name, x_values), (y_name, y_values) = x, y
    if x_name == y_name:
        raise model.ParameterError('y', y_name, f'a different input from x = {x_name!r}')
    x_values, y_values = _axis(x_name, x_values), _axis(y_name, y_values)
    fixed = dict(fixed or {})
    for name in (x_name, y_name):
        fixed.pop(name, None)
    sets, base_sets, valid, reasons = [], [], [], {}
    for yv in y_values:
        for xv in x_values:
            point = {x_name: float(xv), y_name: float(yv)}
            try:
                kwargs = {k: (v(dict(point)) if callable(v) else v) for k, v in fixed.items()}
                kwargs.update(point)
                crane, force = builder(**kwargs)
            except (model.ModelError, ValueError, ArithmeticError) as exc:
                text = str(exc)
                reasons[text] = reasons.get(text, 0) + 1
                sets.append(None)
                base_sets.append(None)
                valid.append(False)
                continue
            sets.append(dynamics.make_params(crane.reduce(), force))
            if baseline:
                base_sets.append(dynamics.make_params(crane.baseline().reduce(), force))
            valid.append(True)
    if not any(valid):
        first = next(iter(reasons)) if reasons else 'no points'
        raise model.ParameterError(f'{x_name} x {y_name}', 'grid',
                                   f'at least one point the case accepts (every point was '
                                   f'rejected, e.g. {first})')
    filler = next(p for p in sets if p is not None)
    shape = (y_values.size, x_values.size)

    def stack(items, fill):
        items = [fill if p is None else p for p in items]
        stacked = dynamics.stack_params(items)
        return dynamics.Params(*(f.reshape(shape) for f in stacked))

    params = stack(sets, filler)
    base = None
    if baseline:
        base = stack(base_sets, next(p for p in base_sets if p is not None))
    return params, base, np.array(valid, dtype=bool).reshape(shape), reasons


# --------------------------------------------------------------------------------------------
# Maps


@dataclass(frozen=True)
class MapResult:
    """
    Steady amplitudes over a grid of two inputs (arrays of shape (len(y), len(x))).

    Attributes
    ----------
    case : str
        The builder's case ('none', '1', '2', '3') or '' for another builder.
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
        """baseline / payload amplitude (> 1: the absorber helps), over the grid."""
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
        """Flat columns (name -> 1-D array), one row per grid point, x fastest."""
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


def _nonlinear_chunk(params, h, periods_settle, periods_measure):
    """steady_amplitudes of a flat batch; a diverging point is isolated by bisection."""
    try:
        res = studies.steady_amplitudes(params, periods_settle=periods_settle,
                                        periods_measure=periods_measure, step=h)
        size = np.broadcast_shapes(*(np.shape(v) for v in params))[0]
        return res.payload, res.absorber, np.ones(size, dtype=bool), res.t_end
    except integrate.DivergenceError:
        size = np.broadcast_shapes(*(np.shape(v) for v in params))[0]
        if size == 1:
            return np.full(1, np.nan), np.full(1, np.nan), np.zeros(1, dtype=bool), math.nan
        half = size // 2
        parts = [_nonlinear_chunk(_take(params, slice(0, half)), h, periods_settle,
                                  periods_measure),
                 _nonlinear_chunk(_take(params, slice(half, size)), h, periods_settle,
                                  periods_measure)]
        t_end = np.nanmax([p[3] for p in parts]) if any(np.isfinite(p[3]) for p in parts) \
            else math.nan
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
                np.concatenate([p[2] for p in parts]), t_end)


def _take(params, index):
    size = np.broadcast_shapes(*(np.shape(v) for v in params))
    return dynamics.Params(*(np.broadcast_to(np.asarray(v, dtype=float), size)[index]
                             for v in params))


def nonlinear_amplitudes(params, periods_settle=studies.DEFAULT_PERIODS_SETTLE,
                         periods_measure=studies.DEFAULT_PERIODS_MEASURE,
                         steps_per_period=studies.DEFAULT_STEPS_PER_PERIOD,
                         chunk=DEFAULT_CHUNK, progress=None):
    """
    Nonlinear steady amplitudes of any batch, in chunks through the batch integrator.

    Parameters
    ----------
    params : dynamics.Params
        Any batch shape; harmonic forcing, no hoisting.
    periods_settle, periods_measure : float
        As :func:`crane_absorber.studies.steady.steady_amplitudes`.
    steps_per_period : int
        Steps per shortest forcing period of the *whole* batch (one step for every chunk,
        so that the result does not depend on the chunking).
    chunk : int
        Points per call of the integrator.
    progress : callable, optional
        ``progress(done, total)`` in points.

    Returns
    -------
    payload, absorber : ndarray
        rad, over the batch shape; NaN where the integration diverged.
    settled : ndarray of bool
        False where it diverged.
    step, t_end : float
        s (t_end: the longest simulated time of a chunk).

    """
    steps_per_period = int(model.check_positive('steps_per_period', steps_per_period))
    chunk = int(model.check_positive('chunk', chunk))
    shape = np.broadcast_shapes(*(np.shape(v) for v in params))
    size = int(np.prod(shape)) if shape else 1
    flat = dynamics.Params(*(np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(size)
                             for v in params))
    freq = np.asarray(flat.force_frequency, dtype=float)
    if not np.all(np.isfinite(freq) & (freq > 0.0)):
        raise model.ParameterError('force_frequency', float(freq[~(freq > 0)].flat[0]),
                                   'a finite number > 0 rad/s for every point')
    h = float(np.min(2.0 * math.pi / freq)) / steps_per_period
    payload, absorber = np.empty(size), np.empty(size)
    settled = np.empty(size, dtype=bool)
    t_end = 0.0
    for start in range(0, size, chunk):
        part = slice(start, min(size, start + chunk))
        p, a, ok, t = _nonlinear_chunk(_take(flat, part), h, periods_settle, periods_measure)
        payload[part], absorber[part], settled[part] = p, a, ok
        if math.isfinite(t):
            t_end = max(t_end, t)
        progress_mod.report(progress, part.stop, size)
    return (payload.reshape(shape), absorber.reshape(shape), settled.reshape(shape), h,
            t_end)


def _describe(value):
    if callable(value):
        return getattr(value, 'description', getattr(value, '__name__', 'rule'))
    return value


def steady_map(builder, x, y, fixed=None, *, method='both', baseline=True,
               periods_settle=studies.DEFAULT_PERIODS_SETTLE,
               periods_measure=studies.DEFAULT_PERIODS_MEASURE,
               steps_per_period=studies.DEFAULT_STEPS_PER_PERIOD, chunk=DEFAULT_CHUNK,
               progress=None):
    """
    Steady swing amplitudes of the payload and the absorber over a grid of two inputs.

    Parameters
    ----------
    builder : callable or str
        ``builder(**inputs) -> (crane, force)``, or a case name for :func:`groups_builder`.
    x, y : (str, array_like)
        Name and values along the columns and the rows (e.g. ``('eta', etas)``).
    fixed : dict, optional
        The other inputs (callables: functions of the point's x and y values).
    method : {'linear', 'nonlinear', 'both'}
    baseline : bool
        Also compute the linear amplitude of the payload alone.
    periods_settle, periods_measure, steps_per_period, chunk :
        Of the nonlinear map, see :func:`nonlinear_amplitudes`.
    progress : callable, optional
        ``progress(done, total)``, points of the nonlinear map.

    Returns
    -------
    MapResult

    Raises
    ------
    crane_absorber.model.ParameterError
        Bad method, axes, or a grid without any valid point.

    Example
    -------
    The paper's Fig 8a/b (Case II at resonance)::

        steady_map('2', ('eta', np.linspace(0.5, 2, 40)), ('mu', np.linspace(0.01, 0.3, 30)),
                   {'n': 1.0, 'd1': 0.0, 'd2': 0.1, 'lam': 0.05})

    """
    model.check_choice('method', method, METHODS)
    if isinstance(builder, (str, int)):
        builder = groups_builder(builder)
    case = getattr(builder, 'case', '')
    elapsed = {}
    begin = time.perf_counter()
    params, base, valid, reasons = build_grid(builder, x, y, fixed, baseline)
    elapsed['build'] = time.perf_counter() - begin
    nan = np.full(valid.shape, np.nan)
    linear_payload = linear_absorber = base_amp = payload = absorber = None
    if method in ('linear', 'both') or baseline:
        begin = time.perf_counter()
        if method in ('linear', 'both'):
            lp, la = linear_amplitudes(params)
            linear_payload, linear_absorber = np.where(valid, lp, nan), np.where(valid, la, nan)
        if baseline:
            base_amp = np.where(valid, linear_amplitudes(base)[0], nan)
        elapsed['linear'] = time.perf_counter() - begin
    settled = valid.copy()
    step = t_end = math.nan
    if method in ('nonlinear', 'both'):
        begin = time.perf_counter()
        p, a, ok, step, t_end = nonlinear_amplitudes(params, periods_settle, periods_measure,
                                                     steps_per_period, chunk, progress)
        payload, absorber = np.where(valid, p, nan), np.where(valid, a, nan)
        settled = valid & ok
        elapsed['nonlinear'] = time.perf_counter() - begin
    (x_name, x_values), (y_name, y_values) = x, y
    shown = {k: _describe(v) for k, v in (fixed or {}).items() if k not in (x_name, y_name)}
    return MapResult(case=case, x_name=x_name, y_name=y_name,
                     x=np.asarray(x_values, dtype=float).ravel(),
                     y=np.asarray(y_values, dtype=float).ravel(), fixed=shown,
                     linear_payload=linear_payload, linear_absorber=linear_absorber,
                     payload=payload, absorber=absorber, baseline=base_amp,
                     frequency=np.where(valid, np.asarray(params.force_frequency), np.nan),
                     valid=valid, settled=settled, reasons=reasons, step=step, t_end=t_end,
                     periods_settle=float(periods_settle), periods_measure=float(
                         periods_measure), elapsed=elapsed)


def gamma_rule(rule):
    """
    A ``fixed`` value for gamma that follows a Den Hartog rule at each point (Case III).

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

    model.check_choice('rule', rule, tuning.RULES)

    def gamma(point):
        roots = tuning.gamma_roots(rule, point['mu'], point['eta'])
        if not roots:
            limit = (tuning.eta_limit(point['mu']) if rule == 'paper'
                     else tuning.corrected_eta_limit(point['mu']))
            raise model.ParameterError('eta', point['eta'], f'>= eta_lim = {limit:.4g} for '
                                       f'the {rule} rule at mu = {point["mu"]}')
        return roots[0]
    gamma.description = f'{rule} Den Hartog rule'
    gamma.needs = ('mu', 'eta')
    return gamma


def with_fixed(fixed):
    """
    ``fixed`` with callables that need held inputs (``needs``) given them too.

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


__all__ = ['AXES', 'CASES', 'CASE_GROUPS', 'DEFAULT_CHUNK', 'METHODS', 'MapResult',
           'build_grid', 'check_case', 'gamma_rule', 'groups_builder', 'linear_amplitudes',
           'nonlinear_amplitudes', 'steady_map', 'with_fixed']
