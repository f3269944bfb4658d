"""
Time integration of the crane model: live fixed-step stepper, batch integrator, reference.

- :class:`Stepper`: classical fourth-order Runge-Kutta with a fixed step on Python floats, for
  the live loop (no allocation per step). Its default step comes from the accuracy study in
  ``docs/integration_accuracy.md`` (``bench/accuracy_study.py`` regenerates it).
- :func:`integrate_batch`: the same scheme over numpy arrays of states and parameter sets.
- :func:`integrate_reference`: scipy's adaptive DOP853 at tight tolerances, the oracle.

One RK4 body, :func:`rk4_components`, serves both the stepper (``math`` on floats) and the batch
(numpy on arrays), so the two take the same arithmetic path and agree to rounding of the
trigonometric functions. What runs in the inner loops is that arithmetic specialised to the
inputs present (:mod:`crane_absorber.rhs`: no terms of absent inputs, each sin/cos once):
the batch evaluates the specialised accelerations on arrays, the stepper runs the compiled
kernel of :mod:`crane_absorber.kernels` (numba) or, without numba, one inlined RK4 step in
pure Python.

A non-finite or runaway state raises :class:`DivergenceError`.
"""

import math

from crane_absorber import dynamics, kernels, rhs
from crane_absorber.errors import (  # noqa: F401 (the errors are re-exported)
    check_finite, check_non_negative, check_positive, check_positive_int, DivergenceError,
    IntegrationError, ParameterError,
)
import numpy as np

DEFAULT_STEP = 0.005
"""Live sub-step, s (see docs/integration_accuracy.md)."""

MAX_ANGLE_RATE = 50.0
"""Angular rate above which a state counts as runaway, rad/s."""

BATCH_CHECK_EVERY = 64
"""The batch integrator checks for divergence every this many steps (and at the end)."""


def _check_step(step):
    return check_positive('step', step, ' s')


def _check_state(t, x):
    for v in x:
        if not math.isfinite(v):
            raise DivergenceError(t, x, 'non-finite state')
    if abs(x[2]) > MAX_ANGLE_RATE or abs(x[3]) > MAX_ANGLE_RATE:
        raise DivergenceError(t, x, f'angular rate beyond {MAX_ANGLE_RATE} rad/s')


def rk4_components(t, th1, th2, w1, w2, h, p, sin, cos, acc=dynamics.accelerations):
    """
    One RK4 step on the components of the state; floats (math) or arrays (numpy).

    The stages are ``k1``-``k4`` (angular accelerations) and ``u*`` (rates); the names
    ``c1, c2, d1, d2`` are kept for the paper's damping symbols. ``acc`` is the right-hand
    side: the general :func:`dynamics.accelerations` or one specialised by
    :func:`crane_absorber.rhs.specialise` (same signature).
    """
    hh = 0.5 * h
    k1a, k1b = acc(t, th1, th2, w1, w2, p, sin, cos)
    u1b, u2b = w1 + hh * k1a, w2 + hh * k1b
    k2a, k2b = acc(t + hh, th1 + hh * w1, th2 + hh * w2, u1b, u2b, p, sin, cos)
    u1c, u2c = w1 + hh * k2a, w2 + hh * k2b
    k3a, k3b = acc(t + hh, th1 + hh * u1b, th2 + hh * u2b, u1c, u2c, p, sin, cos)
    u1d, u2d = w1 + h * k3a, w2 + h * k3b
    k4a, k4b = acc(t + h, th1 + h * u1c, th2 + h * u2c, u1d, u2d, p, sin, cos)
    sixth = h / 6.0
    return (th1 + sixth * (w1 + 2.0 * (u1b + u1c) + u1d),
            th2 + sixth * (w2 + 2.0 * (u2b + u2c) + u2d),
            w1 + sixth * (k1a + 2.0 * (k2a + k3a) + k4a),
            w2 + sixth * (k1b + 2.0 * (k2b + k3b) + k4b))


def rk4_step(t, x, h, p):
    """
    One classical RK4 step of size ``h`` (s) from state ``x`` (4 floats).

    Returns
    -------
    tuple of 4 floats
        The state at ``t + h``.

    """
    th1, th2, w1, w2 = x
    return rk4_components(t, th1, th2, w1, w2, h, p, math.sin, math.cos)


class Stepper:
    """
    Fixed-step RK4 integrator for one crane, driven by the live loop.

    Parameters
    ----------
    params : dynamics.Params
        Scalar parameters. The attribute :attr:`params` is public: the live engine assigns a
        new :class:`~crane_absorber.dynamics.Params` between two steps (hoisting, retuning),
        and the next step uses it.
    state : sequence of 4 floats, optional
        Initial (th1, th2, th1', th2'), rad and rad/s.
    step : float
        Sub-step, s.
    t0 : float
        Initial time, s.
    compiled : bool, optional
        Step with the compiled kernel (:func:`crane_absorber.kernels.stepper`, general
        right-hand side; its variant without the moving-mass terms while the absorber masses
        are still) or with the inlined Python RK4 specialised to the parameters
        (:func:`crane_absorber.rhs.rk4_step`). Default: compiled when numba is there. The
        kernel is compiled (or loaded from numba's cache) here, before the first step. Both
        give the same states (libm's sin/cos in both; the tests compare them).

    """

    def __init__(self, params, state=(0.0, 0.0, 0.0, 0.0), step=DEFAULT_STEP, t0=0.0,
                 compiled=None):
        self.params = params
        self.step = _check_step(step)
        self.compiled = kernels.available() if compiled is None else bool(compiled)
        # Two kernels: the moving-mass terms pruned (masses still), and the general one.
        self._kernels = ((kernels.warm_stepper(rhs.STILL), kernels.warm_stepper())
                         if self.compiled else None)
        self._advance = self._kernels[0] if self.compiled else None
        self._spec_of = self._python_step = self._fields_of = self._fields = None
        self.reset(state, t0)

    @property
    def t(self):
        """Return the simulated time, s: t0 + steps * step (no accumulated rounding)."""
        return self._t0 + self.steps * self.step

    def steps_in(self, duration):
        """
        Count the whole sub-steps in ``duration`` seconds (a remainder is not taken).

        A duration within a relative 1e-9 of a whole number of steps counts as that number,
        so that ``advance(k * step)`` takes ``k`` steps despite rounding.
        """
        duration = check_non_negative('duration', duration, ' s')
        ratio = duration / self.step
        return int(math.floor(ratio + 1e-9 * max(1.0, ratio)))

    def advance(self, duration):
        """
        Integrate ``duration`` seconds in whole sub-steps; return the number taken.

        The remainder ``duration - n * step`` is not integrated: the caller carries it over
        to its next call (the live loop does). On a :class:`DivergenceError` the state is
        the last good one and :attr:`steps` counts the steps taken before it.
        """
        n = self.steps_in(duration)
        if self._advance is not None:
            self._run_compiled(n)
            return n
        p, h = self.params, self.step
        step = self._python_rk4()
        th1, th2, w1, w2 = self.state
        for _ in range(n):
            t = self._t0 + self.steps * h
            new = step(t, th1, th2, w1, w2, h, p)
            _check_state(t + h, new)
            th1, th2, w1, w2 = self.state = new
            self.steps += 1
        return n

    def step_once(self):
        """Take one sub-step; raise :class:`DivergenceError` on a runaway state."""
        if self._advance is not None:
            self._run_compiled(1)
            return
        t = self.t
        h = self.step
        new = self._python_rk4()(t, *self.state, h, self.params)
        _check_state(t + h, new)
        self.state = new
        self.steps += 1

    def _python_rk4(self):
        """Return the inlined Python RK4 step specialised to the current parameters."""
        p = self.params
        if p is not self._spec_of:
            self._python_step = rhs.rk4_step(rhs.spec_of(p))
            self._spec_of = p
        return self._python_step

    def _run_compiled(self, n):
        """Take ``n`` steps in the compiled kernel; raise as the Python path does."""
        p = self.params
        if p is not self._fields_of:
            # Floats, always: an int or a numpy scalar would not compile a second variant.
            self._fields = tuple(map(float, p))
            self._fields_of = p
            # Still masses (every moving-mass field 0.0) select the kernel without them.
            self._advance = self._kernels[dynamics.masses_move(p)]
        out = self._advance(n, self._t0, self.steps, self.step, *self.state, self._fields,
                            MAX_ANGLE_RATE)
        taken, status = out[8], out[9]
        self.state = out[:4]
        self.steps += taken
        if status:
            reason = ('non-finite state' if status == 1 else
                      f'angular rate beyond {MAX_ANGLE_RATE} rad/s')
            raise DivergenceError(self.t + self.step, out[4:8], reason)

    def reset(self, state=(0.0, 0.0, 0.0, 0.0), t0=None):
        """Restart from ``state`` at time ``t0`` (default: the current time)."""
        t0 = self.t if t0 is None else float(t0)
        state = tuple(float(v) for v in state)
        if len(state) != 4:
            raise ParameterError('state', state, "4 numbers (th1, th2, th1', th2')")
        _check_state(t0, state)
        self._t0 = t0
        self.steps = 0
        self.state = state


def compact_params(params):
    """
    Return the same :class:`~crane_absorber.dynamics.Params` with uniform fields as floats.

    A field whose values are all equal over the batch becomes one Python float, so that the
    batch integrator does scalar work for it (notably one ``sin`` of the forcing phase per
    stage instead of one per crane when every crane has the same forcing frequency). The
    arithmetic, and so the result, is unchanged.
    """
    fields = []
    for value in params:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            fields.append(float(arr))
        elif arr.size and np.all(arr == arr.flat[0]):
            fields.append(float(arr.flat[0]))
        else:
            fields.append(arr)
    return dynamics.Params(*fields)


def batch_divergence(t, comps, every_point=False):
    """Raise :class:`DivergenceError` if any crane of the batch is non-finite or runaway."""
    th1, th2, w1, w2 = comps
    worst = max(float(np.max(np.abs(w1))), float(np.max(np.abs(w2))))
    if worst <= MAX_ANGLE_RATE and not every_point:
        return
    state = np.stack(np.broadcast_arrays(th1, th2, w1, w2), axis=-1)
    finite = np.isfinite(state).all(axis=-1)
    bad = ~finite | (np.abs(state[..., 2]) > MAX_ANGLE_RATE) | (
        np.abs(state[..., 3]) > MAX_ANGLE_RATE)
    if not np.any(bad):
        return
    where = np.argwhere(bad)
    first = tuple(int(i) for i in where[0])
    reason = ('non-finite state' if not finite[first] else
              f'angular rate beyond {MAX_ANGLE_RATE} rad/s')
    raise DivergenceError(t, state[first], f'{reason} for crane {first} '
                          f'({len(where)} of {bad.size} in the batch diverged)')


def check_batch_span(t0, t_end, record_every=None):
    """Return ``(t0, t_end)`` as floats, with t_end >= t0; check ``record_every`` (> 0 int)."""
    t0 = check_finite('t0', t0)
    t_end = check_finite('t_end', t_end, f'a finite time >= t0 = {t0!r} s')
    if t_end < t0:
        raise ParameterError('t_end', t_end, f'a finite time >= t0 = {t0!r} s')
    if record_every is not None:
        check_positive_int('record_every', record_every)
    return t0, t_end


def integrate_batch(params, x0, t_end, step, t0=0.0, record_every=None, callback=None):
    """
    RK4 with a fixed step over a batch of cranes.

    Parameters
    ----------
    params : dynamics.Params
        Fields broadcastable against ``x0[..., 0]`` (see :func:`dynamics.stack_params`).
    x0 : array_like, shape (..., 4)
        Initial states (th1, th2, th1', th2'), rad and rad/s; broadcast against the fields
        of ``params`` (one state of shape (4,) starts every crane from the same state).
    t_end, step, t0 : float
        s. The final time is reached in ``ceil((t_end - t0) / step)`` equal steps of at
        most ``step`` (no step when ``t_end == t0``).
    record_every : int, optional
        Record the state every this many steps.
    callback : callable, optional
        ``callback(t, x)`` after every step (e.g. to accumulate amplitudes), with a fresh
        array ``x`` of shape (..., 4) each call.

    Returns
    -------
    t : ndarray
        Recorded times (only the final one without ``record_every``).
    x : ndarray, shape (len(t), ..., 4)

    Raises
    ------
    DivergenceError
        If any crane's state becomes non-finite or its angular rate exceeds
        :data:`MAX_ANGLE_RATE`; checked every :data:`BATCH_CHECK_EVERY` steps and at the end.

    """
    step = _check_step(step)
    t0, t_end = check_batch_span(t0, t_end, record_every)
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim == 0 or x0.shape[-1] != 4:
        raise ParameterError('x0', f'an array of shape {x0.shape}', 'shape (..., 4)')
    p = compact_params(params)
    acc = rhs.specialise(rhs.spec_of(p))
    shape = np.broadcast_shapes(x0.shape[:-1], *(np.shape(v) for v in p))
    comps = tuple(np.array(np.broadcast_to(x0[..., i], shape)) for i in range(4))
    n = int(math.ceil((t_end - t0) / step - 1e-9)) if t_end > t0 else 0
    h = (t_end - t0) / n if n else 0.0
    times, states = [], []
    if record_every:
        times.append(t0)
        states.append(np.stack(comps, axis=-1))
    with np.errstate(over='ignore', invalid='ignore'):
        for i in range(n):
            t = t0 + i * h
            comps = rk4_components(t, *comps, h, p, np.sin, np.cos, acc)
            if callback is not None:
                callback(t + h, np.stack(comps, axis=-1))
            if record_every and (i + 1) % record_every == 0:
                times.append(t + h)
                states.append(np.stack(comps, axis=-1))
            if (i + 1) % BATCH_CHECK_EVERY == 0:
                batch_divergence(t + h, comps)
    batch_divergence(t0 + n * h, comps, every_point=True)
    if not record_every:
        times, states = [t0 + n * h], [np.stack(comps, axis=-1)]
    return np.array(times), np.array(states)


def integrate_reference(params, x0, t_eval, rtol=1e-10, atol=1e-12, method='DOP853'):
    """
    Adaptive reference solution with scipy's ``solve_ivp`` (scalar parameters).

    Parameters
    ----------
    params : dynamics.Params
        Scalar parameters.
    x0 : sequence of 4 floats
        State at ``t_eval[0]``.
    t_eval : array_like
        Increasing output times, s.
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    method : str
        A ``solve_ivp`` method.

    Returns
    -------
    ndarray, shape (len(t_eval), 4)

    """
    from scipy.integrate import solve_ivp

    t_eval = np.asarray(t_eval, dtype=float)
    sol = solve_ivp(lambda t, x: dynamics.dynamics(t, x, params), (t_eval[0], t_eval[-1]),
                    np.asarray(x0, dtype=float), method=method, t_eval=t_eval, rtol=rtol,
                    atol=atol)
    if not sol.success:
        raise IntegrationError(f'reference integration failed: {sol.message}')
    return sol.y.T
