"""
Parameter studies over batches of cranes: steady-state amplitudes and parameter grids.

Everything here runs many cranes at once, never one ``solve_ivp`` per point: the compiled
batch kernel (:func:`crane_absorber.kernels.steady_batch`: RK4 and the peak measurement in
one loop per crane, on every core) when numba is there, else :func:`crane_absorber.integrate.
integrate_batch` (one numpy RK4 over the whole batch). Both run the right-hand side
specialised to the batch (:mod:`crane_absorber.rhs`) and agree to rounding.

- :func:`linear_steady_state`: the steady harmonic response of the linearised model, used as
  the initial state so that lightly damped systems need not ring down a start-up transient.
- :func:`steady_amplitudes`: steady-state swing amplitudes of the payload and the absorber,
  max |angle| over the last forcing periods, measured on the fly (no stored history).
- :func:`grid_params`: the one grid builder -- a batch of parameter sets over a grid of two
  inputs of a crane builder (strict, or skipping the points the builder rejects, as the maps
  do); :func:`groups_grid` / :func:`case3_grid` are its strict form over two of the paper's
  nondimensional groups.

Angles are absolute swing angles from the downward vertical (rad); the payload is the hub
(th1) in Cases II and III and the baseline, body 2 (th2) in Case I.
"""

from dataclasses import dataclass
import math

from crane_absorber import amplitude, dynamics, integrate, kernels, model, rhs
# The batch conventions, shared with the spatial engine (re-exported: steady.batch_shape, ...).
from crane_absorber.batch import (  # noqa: F401
    batch_shape, DEFAULT_PERIODS_MEASURE, DEFAULT_PERIODS_SETTLE, DEFAULT_STEPS_PER_PERIOD,
    JACOBIAN_STEP)
from crane_absorber.errors import check_non_negative, check_positive
import numpy as np


def flat_params(params):
    """Return ``(params with every field a 1-D float array, batch shape)`` of a batch."""
    shape = batch_shape(params)
    size = int(np.prod(shape)) if shape else 1
    flat = dynamics.Params(*(np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(size)
                             for v in params))
    return flat, shape


def take_params(params, index):
    """Return the cranes ``index`` (an index or slice of the batch) of a batch, as arrays."""
    shape = batch_shape(params)
    return dynamics.Params(*(np.broadcast_to(np.asarray(v, dtype=float), shape)[index]
                             for v in params))


def _field(params, name, shape):
    return np.broadcast_to(np.asarray(getattr(params, name), dtype=float), shape)


def _check_steady_inputs(params, shape):
    """Reject parameter sets that have no periodic steady state to start from or measure."""
    freq = _field(params, 'force_frequency', shape)
    if not np.all(np.isfinite(freq) & (freq > 0.0)):
        bad = freq[~(np.isfinite(freq) & (freq > 0.0))].flat[0]
        raise model.ParameterError('force_frequency', float(bad),
                                   'a finite number > 0 rad/s for every crane (a steady '
                                   'amplitude needs harmonic forcing)')
    for name in ('length_rate', 'length_accel'):
        value = _field(params, name, shape)
        if np.any(value != 0.0):
            raise model.ParameterError(name, float(value[value != 0.0].flat[0]),
                                       '0 for every crane (no hoisting in a steady state)')
    return freq


def body_roles(params, shape):
    """
    Return ``(on_body2, has_body2)`` masks over ``shape``.

    ``on_body2``: the payload is body 2 (th2; Case I), else the hub (th1); ``has_body2``:
    there is a second body (an absorber, or the payload of Case I).
    """
    on_body2 = _field(params, 'payload_on_body2', shape) != 0.0
    has_body2 = _field(params, 'first_moment', shape) > 0.0
    return on_body2, has_body2


def linear_steady_state(params, t=0.0):
    """
    State of the linearised model's steady harmonic response at time ``t``.

    The model is linearised about the hanging equilibrium by central differences of the
    very accelerations that are integrated (as :mod:`crane_absorber.linear` does), so
    ``x' = A x + b F(t)`` with ``F(t) = amplitude sin(frequency t + phase)``. The steady
    response is ``x(t) = Im(X exp(i (frequency t + phase)))`` with
    ``(i frequency - A) X = b amplitude``; horizontal and follower forcing agree here.

    Parameters
    ----------
    params : dynamics.Params
        Fields of any broadcastable shapes (a batch); harmonic forcing with
        ``force_frequency > 0``, no hoisting. Constant extra forces and suspension
        accelerations are ignored (the start is then off the steady state by a constant
        offset that only lengthens settling).
    t : float
        Time, s.

    Returns
    -------
    ndarray, shape (..., 4)
        (th1, th2, th1', th2'), rad and rad/s, over the batch shape of ``params``.

    """
    shape = batch_shape(params)
    freq = _check_steady_inputs(params, shape)
    return state_at_phase(linear_complex_amplitude(params),
                          freq * t + _field(params, 'force_phase', shape))


def state_at_phase(amp, phase):
    """Return the state ``Im(X exp(i phase))`` of complex amplitudes ``X`` at a forcing phase."""
    return np.imag(amp * np.exp(1j * phase)[..., None])


def linear_complex_amplitude(params):
    """
    Return the complex amplitudes ``X`` of :func:`linear_steady_state`, shape (..., 4).

    ``x(t) = Im(X exp(i (frequency t + phase)))``: ``X`` does not depend on the forcing
    phase, so one ``X`` gives the state at any time and phase.
    """
    shape = batch_shape(params)
    freq = _check_steady_inputs(params, shape)
    still = params._replace(force_amplitude=0.0, ext_fx=0.0, ext_fy=0.0, accel_x=0.0,
                            accel_up=0.0)
    zero = np.zeros(shape)
    h = JACOBIAN_STEP

    def acc(state, p):
        a1, a2 = dynamics.accelerations(0.0, *state, p, np.sin, np.cos)
        return np.stack(np.broadcast_arrays(a1, a2, zero), axis=-1)[..., :2]

    system = np.zeros(shape + (4, 4))
    system[..., 0, 2] = system[..., 1, 3] = 1.0
    for j in range(4):
        plus = [zero] * 4
        minus = [zero] * 4
        plus[j], minus[j] = zero + h, zero - h
        system[..., 2:, j] = (acc(plus, still) - acc(minus, still)) / (2.0 * h)
    unit = still._replace(force_amplitude=h, force_frequency=0.0, force_phase=0.5 * math.pi)
    rhs = np.zeros(shape + (4,), dtype=complex)
    rhs[..., 2:] = (acc([zero] * 4, unit) - acc([zero] * 4, still)) / h
    rhs *= _field(params, 'force_amplitude', shape)[..., None]
    # Without body 2, th2 is a placeholder: keep it at rest, out of the solve.
    lone = _field(params, 'first_moment', shape) <= 0.0
    system[lone, 1, :] = system[lone, 3, :] = 0.0
    system[lone, 1, 1] = system[lone, 3, 3] = 1.0
    rhs[lone, 1] = rhs[lone, 3] = 0.0
    dyn = 1j * freq[..., None, None] * np.eye(4) - system
    dyn[lone, 1, :] = dyn[lone, 3, :] = 0.0
    dyn[lone, 1, 1] = dyn[lone, 3, 3] = 1.0
    return np.linalg.solve(dyn, rhs[..., None])[..., 0]


@dataclass(frozen=True)
class SteadyAmplitudes:
    """
    Steady-state swing amplitudes of a batch of cranes.

    Attributes
    ----------
    payload, absorber : ndarray
        max |angle| of the payload's and of the absorber's swing over the measurement, rad,
        over the batch shape (absorber 0 for a payload without absorber).
    period : ndarray
        Forcing period of each crane, s.
    step : float
        Integration step used, s.
    t_end : float
        Simulated time at the end, s.

    """

    payload: np.ndarray
    absorber: np.ndarray
    period: np.ndarray
    step: float
    t_end: float


class _PeakTracker:
    """
    Callback for :func:`integrate.integrate_batch`: running max |angle| per crane.

    Each crane is measured from its own start time on; between two steps the peak of the
    cubic Hermite interpolant is taken wherever the angular rate changes sign.
    """

    def __init__(self, start, index, shape, h):
        self.start = start
        self.index = index                      # 0: th1, 1: th2 (per crane)
        self.peak = np.zeros(shape)
        self.h = h
        self.prev = None

    def __call__(self, t, x):
        theta = np.where(self.index == 0, x[..., 0], x[..., 1])
        rate = np.where(self.index == 0, x[..., 2], x[..., 3])
        active = t >= self.start - 1e-9 * max(1.0, abs(t))
        np.maximum(self.peak, np.where(active, np.abs(theta), 0.0), out=self.peak)
        if self.prev is not None:
            theta_a, rate_a, active_a = self.prev
            turn = active_a & (rate_a * rate <= 0.0)
            if np.any(turn):
                inner = amplitude.hermite_peak(theta_a[turn], rate_a[turn], theta[turn],
                                               rate[turn], self.h)
                self.peak[turn] = np.maximum(self.peak[turn], inner)
        self.prev = theta, rate, active


def steady_amplitudes(params_batch, x0=None, periods_settle=DEFAULT_PERIODS_SETTLE,
                      periods_measure=DEFAULT_PERIODS_MEASURE, step=None, *, compiled=None,
                      threads=None):
    """
    Steady-state swing amplitudes of the payload and the absorber for a batch of cranes.

    Every crane is integrated with :func:`integrate.integrate_batch` for
    ``periods_settle + periods_measure`` of the *longest* forcing period of the batch; the
    amplitude of each crane is max |angle| over its own last ``periods_measure`` forcing
    periods, tracked on the fly (between steps, the peak of the cubic Hermite interpolant
    of angle and rate), so no history is stored.

    Parameters
    ----------
    params_batch : dynamics.Params
        Fields of broadcastable shapes (e.g. from :func:`groups_grid` or
        :func:`dynamics.stack_params`), each crane with harmonic forcing
        (``force_frequency > 0``) and no hoisting.
    x0 : array_like, shape (..., 4), optional
        Initial states. Default: the steady state of the linearised model
        (:func:`linear_steady_state`). That start changes nothing but the settling time:
        the steady state of the nonlinear model does not depend on where it started (for
        the weakly nonlinear, damped swings studied here; a system with coexisting
        solutions may pick another branch), but in a lightly damped crane a start from rest
        rings for hundreds of periods, from the linear solution only the small nonlinear
        difference rings down.
    periods_settle, periods_measure : int or float
        Forcing periods before and during the measurement, > 0.
    step : float, optional
        Integration step, s. Default: the shortest forcing period of the batch divided by
        :data:`DEFAULT_STEPS_PER_PERIOD`.
    compiled : bool, optional
        Run the compiled batch kernel (default: when numba is there) or the numpy batch.
    threads : int, optional
        Threads of the compiled kernel (default :func:`crane_absorber.kernels.
        default_threads`); the result does not depend on it.

    Returns
    -------
    SteadyAmplitudes
        Amplitudes in rad over the batch shape.

    Raises
    ------
    crane_absorber.model.ParameterError
        For a crane without harmonic forcing, with hoisting, or bad period counts.
    crane_absorber.integrate.DivergenceError
        If any crane's integration diverges.

    """
    periods_settle = check_non_negative('periods_settle', periods_settle)
    periods_measure = check_positive('periods_measure', periods_measure)
    shape = batch_shape(params_batch)
    if x0 is not None:
        shape = np.broadcast_shapes(shape, np.shape(x0)[:-1])
    freq = np.broadcast_to(_check_steady_inputs(params_batch, shape), shape)
    period = 2.0 * math.pi / freq
    if step is None:
        step = float(np.min(period)) / DEFAULT_STEPS_PER_PERIOD
    step = check_positive('step', step)
    t_end = (periods_settle + periods_measure) * float(np.max(period))
    if x0 is None:
        x0 = linear_steady_state(params_batch, 0.0)
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), shape + (4,))
    n = int(math.ceil(t_end / step - 1e-9))
    h = t_end / n
    on_body2, has_body2 = body_roles(params_batch, shape)
    start = t_end - periods_measure * period
    # Begin tracking one step early so that the first measured step has a predecessor.
    first = int(math.floor(float(np.min(start)) / h)) - 1
    if kernels.available() if compiled is None else compiled:
        payload, absorber = _compiled_peaks(params_batch, x0, shape, start, on_body2,
                                            max(0, first), n, h, threads)
        return SteadyAmplitudes(payload=payload, absorber=np.where(has_body2, absorber, 0.0),
                                period=period, step=h, t_end=t_end)
    payload_index = np.where(on_body2, 1, 0)
    absorber_index = 1 - payload_index
    payload = _PeakTracker(start, payload_index, shape, h)
    absorber = _PeakTracker(start, absorber_index, shape, h)

    def track(t, x):
        payload(t, x)
        absorber(t, x)

    t_first = max(0, first) * h
    if t_first > 0.0:
        _, x_first = integrate.integrate_batch(params_batch, x0, t_first, h)
        x0 = x_first[-1]
    integrate.integrate_batch(params_batch, x0, t_end, h, t0=t_first, callback=track)
    return SteadyAmplitudes(payload=payload.peak,
                            absorber=np.where(has_body2, absorber.peak, 0.0),
                            period=period, step=h, t_end=t_end)


def _compiled_peaks(params, x0, shape, start, on_body2, first, steps, h, threads):
    """Payload and absorber peaks by the compiled batch kernel; raise as the numpy path."""
    p = integrate.compact_params(params)
    spec = rhs.spec_of(p)
    size = int(np.prod(shape)) if shape else 1
    fields = np.empty((len(spec.variables), size))
    for row, name in enumerate(spec.variables):
        fields[row] = np.broadcast_to(np.asarray(getattr(p, name), dtype=float),
                                      shape).reshape(size)
    peak, state, bad = kernels.steady_batch(
        spec, np.ascontiguousarray(x0.reshape(size, 4)), fields,
        np.ascontiguousarray(np.broadcast_to(start, shape).reshape(size)),
        np.ascontiguousarray(np.broadcast_to(on_body2, shape).reshape(size)), first, steps, h,
        integrate.BATCH_CHECK_EVERY, integrate.MAX_ANGLE_RATE, threads)
    if np.any(bad >= 0):
        when = int(np.min(bad[bad >= 0]))
        state = np.where((bad == when)[:, None], state, 0.0).reshape(shape + (4,))
        integrate.batch_divergence(when * h, tuple(state[..., i] for i in range(4)),
                                   every_point=True)
    return peak[:, 0].reshape(shape), peak[:, 1].reshape(shape)


@dataclass(frozen=True)
class Grid:
    """
    Parameter sets over a grid of two builder inputs (:func:`grid_params`).

    Attributes
    ----------
    params : dynamics.Params
        Fields of shape (len(y), len(x)); a rejected point holds a copy of a valid one.
    baseline : dynamics.Params or None
        The payload alone under the same force at every point (when asked for).
    valid : ndarray of bool, shape (len(y), len(x))
        Points the builder accepted.
    reasons : dict
        Builder error text -> number of points it rejected.
    x, y : ndarray
        The axis values.

    """

    params: object
    baseline: object
    valid: np.ndarray
    reasons: dict
    x: np.ndarray
    y: np.ndarray


def grid_axis(name, values):
    """Return the values of a grid axis as a 1-D float array: at least one, all finite."""
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        raise model.ParameterError(name, values.tolist(), 'at least one value')
    if not np.all(np.isfinite(values)):
        raise model.ParameterError(name, values.tolist(), 'finite values')
    return values


def _point_inputs(fixed, point):
    """Return the builder's inputs at one point: ``fixed`` (rules called on it) and the point."""
    kwargs = {k: (v(dict(point)) if callable(v) else v) for k, v in fixed.items()}
    kwargs.update(point)
    return kwargs


def _stack_grid(items, shape):
    """Stack parameter sets (None: a copy of the first valid one) into a grid of ``shape``."""
    filler = next(p for p in items if p is not None)
    stacked = dynamics.stack_params([filler if p is None else p for p in items])
    return dynamics.Params(*(f.reshape(shape) for f in stacked))


def grid_params(builder, x, y, fixed=None, *, baseline=False, skip_invalid=False):
    """
    Build the parameter sets over a grid of two inputs of a crane builder.

    The one grid builder of the studies (:func:`groups_grid`, and the maps of
    :mod:`crane_absorber.studies.maps`).

    Parameters
    ----------
    builder : callable
        ``builder(**inputs) -> (crane, force)``, e.g. :func:`crane_absorber.cases.
        groups_builder` of a kind, or one of ``model.case*_from_groups``.
    x, y : (str, array_like)
        Name and values along the columns and the rows.
    fixed : dict, optional
        The other inputs; a callable value is called with the dict of the point's x and y
        values and returns the input (e.g. a tuning rule for gamma).
    baseline : bool
        Also build the payload-alone parameter sets (same force).
    skip_invalid : bool
        Record a point the builder rejects (a model error) as invalid instead of raising.

    Returns
    -------
    Grid

    Raises
    ------
    crane_absorber.errors.ParameterError
        Same name on both axes, empty or non-finite axes, no valid point at all, or (without
        ``skip_invalid``) a point the builder rejects.

    """
    (x_name, x_values), (y_name, y_values) = x, y
    if x_name == y_name:
        raise model.ParameterError('y', y_name, f'two different inputs on x and y (x is '
                                   f'{x_name!r} too)')
    x_values, y_values = grid_axis(x_name, x_values), grid_axis(y_name, y_values)
    fixed = {k: v for k, v in (fixed or {}).items() if k not in (x_name, y_name)}
    sets, base_sets, valid, reasons = [], [], [], {}
    for yv in y_values:
        for xv in x_values:
            point = {x_name: float(xv), y_name: float(yv)}
            try:
                crane, force = builder(**_point_inputs(fixed, point))
            except (model.ModelError, ValueError, ArithmeticError) as exc:
                if not skip_invalid:
                    raise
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
    shape = (y_values.size, x_values.size)
    return Grid(params=_stack_grid(sets, shape),
                baseline=_stack_grid(base_sets, shape) if baseline else None,
                valid=np.array(valid, dtype=bool).reshape(shape), reasons=reasons,
                x=x_values, y=y_values)


def groups_grid(builder, x, y, **groups):
    """
    Parameter sets over a grid of two nondimensional groups of a paper case.

    The strict :func:`grid_params`: a point the builder rejects raises.

    Parameters
    ----------
    builder : callable
        One of :func:`model.case1_from_groups`, :func:`model.case2_from_groups`,
        :func:`model.case3_from_groups`, :func:`model.baseline_from_groups` (or any callable
        of keyword groups returning ``(crane, force)``).
    x, y : (str, array_like)
        Name and values of the group along the grid's columns (``x``) and rows (``y``).
    **groups
        The other groups, fixed; a callable value is called with the dict of the point's
        ``x`` and ``y`` groups and returns the value (e.g. a tuning rule
        ``gamma=lambda g: rule(g['mu'], g['eta'])``).

    Returns
    -------
    params : dynamics.Params
        Fields of shape (len(y values), len(x values)).
    x_values, y_values : ndarray

    """
    grid = grid_params(builder, x, y, groups)
    return grid.params, grid.x, grid.y


def case3_grid(x, y, **groups):
    """
    :func:`groups_grid` for the tri-pendulum (:func:`model.case3_from_groups`).

    Example: ``case3_grid(('eta', etas), ('mu', mus), gamma=1.39, f1=0.002, d1=0.05,
    d2=0.04)`` gives parameter sets of shape (len(mus), len(etas)).
    """
    return groups_grid(model.case3_from_groups, x, y, **groups)
