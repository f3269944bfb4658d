"""
Time integration of the spatial crane: a fixed-step RK4 (one state or a batch) and a reference.

The RK4 is the planar integrator's scheme (:mod:`crane_absorber.integrate`) on the eight state
components: the same stages in the same order, so that in the plane the two agree to rounding.
:func:`integrate_reference` is scipy's DOP853 at tight tolerances, the oracle of the tests.

A non-finite or runaway state raises :class:`~crane_absorber.errors.DivergenceError`. The Cardan
angles are singular where a cable or link is horizontal along the trolley axis (|th| = 90 deg):
in the plane nothing happens there (the out-of-plane rows stay exact zeros), out of it the
out-of-plane rate grows without bound near it and the runaway guard stops the integration.
"""

import math
import struct

from crane_absorber.errors import (
    check_finite, check_positive, DivergenceError, IntegrationError,
    ParameterError,
)
from crane_absorber.integrate import (
    BATCH_CHECK_EVERY, check_batch_span, DEFAULT_STEP, MAX_ANGLE_RATE)
from crane_absorber.rhs import float_failure
from crane_absorber.spatial import dynamics
from crane_absorber.spatial.steps import rk4_floats  # noqa: F401 (the Stepper's step)
import numpy as np


def _check_floats(t, x):
    for v in x:
        if not math.isfinite(v):
            raise DivergenceError(t, x, 'non-finite state')
    if max(abs(x[4]), abs(x[5]), abs(x[6]), abs(x[7])) > MAX_ANGLE_RATE:
        raise DivergenceError(t, x, f'angular rate beyond {MAX_ANGLE_RATE} rad/s')


def _check_batch(t, comps):
    worst = max(float(np.max(np.abs(c))) for c in comps[4:])
    if worst <= MAX_ANGLE_RATE:
        return
    x = np.stack(np.broadcast_arrays(*comps), axis=-1)
    finite = np.isfinite(x).all(axis=-1)
    bad = ~finite | (np.max(np.abs(x[..., 4:]), axis=-1) > MAX_ANGLE_RATE)
    if not np.any(bad):
        return
    where = np.argwhere(bad)
    first = tuple(int(i) for i in where[0])
    reason = 'non-finite state' if not finite[first] else (
        f'angular rate beyond {MAX_ANGLE_RATE} rad/s')
    raise DivergenceError(t, x[first], f'{reason} for crane {first} '
                          f'({len(where)} of {bad.size} in the batch diverged)')


def _check_x(name, x, shape_text='shape (..., 8)'):
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != 8:
        raise ParameterError(name, f'an array of shape {x.shape}',
                             shape_text + ": (th1, ps1, qa, qb, th1', ps1', qa', qb')")
    return x


def rk4_components(t, x, h, p, sin, cos):
    """
    One RK4 step on the eight state components ``x``; floats (math) or arrays (numpy).

    The same stages in the same order as :func:`crane_absorber.integrate.rk4_components`.
    """
    acc = dynamics.accelerations_components
    hh = 0.5 * h
    q, w = x[:4], x[4:]
    k1 = acc(t, *x, p, sin, cos)
    u1 = [wi + hh * ki for wi, ki in zip(w, k1)]
    k2 = acc(t + hh, *(qi + hh * wi for qi, wi in zip(q, w)), *u1, p, sin, cos)
    u2 = [wi + hh * ki for wi, ki in zip(w, k2)]
    k3 = acc(t + hh, *(qi + hh * ui for qi, ui in zip(q, u1)), *u2, p, sin, cos)
    u3 = [wi + h * ki for wi, ki in zip(w, k3)]
    k4 = acc(t + h, *(qi + h * ui for qi, ui in zip(q, u2)), *u3, p, sin, cos)
    sixth = h / 6.0
    return (tuple(qi + sixth * (wi + 2.0 * (a + b) + c)
                  for qi, wi, a, b, c in zip(q, w, u1, u2, u3))
            + tuple(wi + sixth * (a + 2.0 * (b + c) + d)
                    for wi, a, b, c, d in zip(w, k1, k2, k3, k4)))


def rk4_step(t, x, h, p):
    """One classical RK4 step of size ``h`` (s) from states ``x`` (shape (..., 8)), arrays."""
    x = np.asarray(x, dtype=float)
    new = rk4_components(t, tuple(x[..., i] for i in range(8)), h, p, np.sin, np.cos)
    return np.stack(np.broadcast_arrays(*new), axis=-1)


def compiled_advance(compiled, which):
    """
    Return the compiled ``advance`` of a live stepper, or None for the Python path.

    ``compiled`` None: compiled when numba is there (:func:`crane_absorber.kernels.available`);
    ``which``: the function of :mod:`crane_absorber.spatial.kernels` that makes it. The
    kernel is compiled (or loaded from numba's cache) here, before the first step.
    """
    from crane_absorber import kernels

    if not (kernels.available() if compiled is None else compiled):
        return None
    from crane_absorber.spatial import kernels as spatial_kernels

    return getattr(spatial_kernels, which)()


def run_compiled(stepper, n):
    """
    Take ``n`` steps of ``stepper`` in its compiled ``advance``; raise as the Python path.

    On a runaway the stepper keeps the last good state and counts the steps before it.
    """
    if stepper.params is not stepper._fields_of:
        stepper._pack()
    good, taken, status = stepper._advance(n, stepper._t0, stepper.steps, stepper.step,
                                           stepper.state, stepper._fields, MAX_ANGLE_RATE,
                                           stepper._bad)
    stepper.state = good
    stepper.steps += taken
    if status:
        raise _divergence(stepper, tuple(stepper._bad.tolist()), status)


def _divergence(stepper, bad, status):
    """Return the DivergenceError of a compiled ``advance`` that stopped with ``status``."""
    reason = ('non-finite state' if status == 1 else
              f'angular rate beyond {MAX_ANGLE_RATE} rad/s')
    return DivergenceError(stepper.t + stepper.step, bad, reason)


class Stepper:
    """
    Fixed-step RK4 for one spatial crane (the spatial twin of the planar ``Stepper``).

    Python floats and ``math`` (no array per step), like the planar stepper, or the same
    step compiled (``compiled``: default when numba is there; the kernel of
    :func:`crane_absorber.spatial.kernels.crane_stepper`, generated from the functions here).

    Parameters
    ----------
    params : SpatialParams
        Scalar parameters; :attr:`params` may be replaced between two steps.
    state : sequence of 8 floats
        Initial (th1, ps1, qa, qb, th1', ps1', qa', qb'), rad and rad/s.
    step : float
        Sub-step, s.
    t0 : float
        Initial time, s.
    compiled : bool, optional
        Step in the compiled kernel (default: when numba is there) or in Python; both give
        the same states (libm's sin/cos in both; the tests compare them).

    """

    KERNEL = 'crane_stepper'
    """The function of :mod:`crane_absorber.spatial.kernels` that makes the compiled step."""

    rk4 = staticmethod(rk4_floats)
    """The Python step ``rk4(t, x, h, p)`` (the compiled kernel is generated from it)."""

    def __init__(self, params, state=(0.0,) * 8, step=DEFAULT_STEP, t0=0.0, compiled=None):
        self.params = params
        self.step = check_positive('step', step, ' s')
        self._advance = compiled_advance(compiled, self.KERNEL)
        # The compiled step's buffers: the parameters as floats (packed when params is
        # replaced, not every step; struct writes 40 floats into the array faster than numpy
        # converts a tuple) and the state a runaway stopped at.
        self._fields = np.zeros(len(params))
        self._pack_into = struct.Struct(f'{len(params)}d').pack_into
        self._bad = np.zeros(8)
        self._fields_of = None
        self.reset(state, t0)

    @property
    def t(self):
        """Return the simulated time, s: t0 + steps * step."""
        return self._t0 + self.steps * self.step

    def advance(self, duration):
        """Integrate ``duration`` seconds in whole sub-steps; return the number taken."""
        duration = check_finite('duration', duration, 'a finite number >= 0 s')
        if duration < 0.0:
            raise ParameterError('duration', duration, 'a finite number >= 0 s')
        ratio = duration / self.step
        n = int(math.floor(ratio + 1e-9 * max(1.0, ratio)))
        self._take(n)
        return n

    def step_once(self):
        """Take one sub-step; raise :class:`DivergenceError` on a runaway state."""
        advance = self._advance
        if advance is None:
            self._take(1)
            return
        # run_compiled(self, 1) written out: the live rig takes one step at a time.
        if self.params is not self._fields_of:
            self._pack()
        good, taken, status = advance(1, self._t0, self.steps, self.step, self.state,
                                      self._fields, MAX_ANGLE_RATE, self._bad)
        self.state = good
        self.steps += taken
        if status:
            raise _divergence(self, tuple(self._bad.tolist()), status)

    def _pack(self):
        """Copy :attr:`params` into the compiled step's array of floats (once per change)."""
        p = self.params
        self._pack_into(self._fields, 0, *p)
        self._fields_of = p

    def _take(self, n):
        """Take ``n`` sub-steps, compiled or in Python."""
        if self._advance is not None:
            run_compiled(self, n)
            return
        p, h, rk4 = self.params, self.step, self.rk4
        for _ in range(n):
            t = self._t0 + self.steps * h
            try:
                new = rk4(t, self.state, h, p)
            except (ArithmeticError, ValueError) as exc:   # math.sin(inf), overflow
                raise float_failure(t, self.state, exc) from None
            _check_floats(t + h, new)
            self.state = new
            self.steps += 1

    def reset(self, state=(0.0,) * 8, t0=None):
        """Restart from ``state`` at time ``t0`` (default: the current time)."""
        t0 = self.t if t0 is None else check_finite('t0', t0)
        array = _check_x('state', state, '8 numbers')
        if array.shape != (8,):
            raise ParameterError('state', f'an array of shape {array.shape}', '8 numbers')
        state = tuple(float(v) for v in array)
        _check_floats(t0, state)
        self._t0 = t0
        self.steps = 0
        self.state = state


def integrate_batch(params, x0, t_end, step, t0=0.0, record_every=None, callback=None,
                    compiled=None, threads=None):
    """
    RK4 with a fixed step over a batch of spatial cranes.

    Parameters
    ----------
    params : SpatialParams
        Fields broadcastable against ``x0[..., 0]`` (see ``spatial.model.stack_params``).
    x0 : array_like, shape (..., 8)
        Initial states.
    t_end, step, t0 : float
        s; ``ceil((t_end - t0) / step)`` equal steps of at most ``step``.
    record_every : int, optional
        Record the state every this many steps.
    callback : callable, optional
        ``callback(t, comps)`` after every step, with the eight state components (arrays of
        the batch shape; not to be modified). It needs the numpy path.
    compiled : bool, optional
        Run the compiled batch kernel (:func:`crane_absorber.spatial.kernels.batch_kernel`):
        default when numba is there and there is no ``callback``. Same results as numpy.
    threads : int, optional
        Threads of the compiled kernel; default :func:`crane_absorber.kernels.default_threads`.

    Returns
    -------
    t : ndarray
    x : ndarray, shape (len(t), ..., 8)

    """
    step = check_positive('step', step, ' s')
    t0, t_end = check_batch_span(t0, t_end, record_every)
    x0 = _check_x('x0', x0)
    shape = np.broadcast_shapes(x0.shape[:-1], *(np.shape(v) for v in params))
    comps = tuple(np.array(np.broadcast_to(x0[..., i], shape)) for i in range(8))
    n = int(math.ceil((t_end - t0) / step - 1e-9)) if t_end > t0 else 0
    h = (t_end - t0) / n if n else 0.0
    if compiled is None:
        from crane_absorber import kernels

        compiled = callback is None and kernels.available()
    elif compiled and callback is not None:
        raise ParameterError('compiled', compiled, 'False (or None) with a callback: the '
                             'compiled batch calls nothing per step')
    if compiled and n:
        return _integrate_compiled(params, comps, shape, t0, h, n, record_every, threads)
    times, states = [t0], [np.stack(comps, axis=-1)]
    with np.errstate(over='ignore', invalid='ignore'):
        for i in range(n):
            comps = rk4_components(t0 + i * h, comps, h, params, np.sin, np.cos)
            if callback is not None:
                callback(t0 + (i + 1) * h, comps)
            if record_every and (i + 1) % record_every == 0:
                times.append(t0 + (i + 1) * h)
                states.append(np.stack(np.broadcast_arrays(*comps), axis=-1))
            if (i + 1) % BATCH_CHECK_EVERY == 0:
                _check_batch(t0 + (i + 1) * h, comps)
    _check_batch(t0 + n * h, comps)
    final = np.stack(np.broadcast_arrays(*comps), axis=-1)
    if not np.all(np.isfinite(final)):
        _raise_non_finite(t0 + n * h, final)
    if not record_every:
        times, states = [t0 + n * h], [final]
    return np.array(times), np.array(states)


def _integrate_compiled(params, comps, shape, t0, h, n, record_every, threads):
    """Run the compiled path of :func:`integrate_batch` (its arguments checked there)."""
    from crane_absorber import kernels
    from crane_absorber.spatial import kernels as spatial_kernels

    kernel = spatial_kernels.batch_kernel()
    size = int(np.prod(shape, dtype=int))
    x0 = np.ascontiguousarray(np.stack(comps, axis=-1).reshape(size, 8))
    fields = np.ascontiguousarray(np.stack(
        [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(size) for v in params],
        axis=-1))
    every = int(record_every or 0)
    out = np.empty(((n // every if every else 0) + 1, size, 8))
    if every:
        out[0] = x0
    bad_step = np.full(size, -1, dtype=np.int64)
    bad_state = np.zeros((size, 8))
    args = (x0, fields, float(t0), float(h), int(n), every, BATCH_CHECK_EVERY,
            float(MAX_ANGLE_RATE), out, bad_step, bad_state)
    threads = kernels.default_threads() if threads is None else int(threads)
    # Each crane is integrated on its own (scalar code): any split gives the same result, so
    # small tiles, four a thread, keep both cores busy on small batches too.
    kernels.run_tiles(kernel, size, args, threads, tile=max(1, -(-size // (4 * threads))))
    raise_diverged(bad_step, bad_state, shape, t0, h)
    if every:
        times = t0 + (every * np.arange(out.shape[0])) * h
        return times, out.reshape((out.shape[0],) + tuple(shape) + (8,))
    return np.array([t0 + n * h]), out.reshape((1,) + tuple(shape) + (8,))


def raise_diverged(bad_step, bad_state, shape, t0, h):
    """
    Raise the numpy batch's DivergenceError from a compiled batch's checks, if any failed.

    ``bad_step`` (flat, -1 where none) and ``bad_state`` are what the compiled kernels write:
    the numpy batch stops at the first check that finds a bad crane, so this reports the
    first crane of that check, its state and the time, as the numpy path does.
    """
    if not np.any(bad_step >= 0):
        return
    when = int(np.min(bad_step[bad_step >= 0]))
    bad = np.flatnonzero(bad_step == when)
    first = tuple(int(i) for i in np.unravel_index(int(bad[0]), shape))
    state = bad_state[bad[0]]
    reason = 'non-finite state' if not np.all(np.isfinite(state)) else (
        f'angular rate beyond {MAX_ANGLE_RATE} rad/s')
    raise DivergenceError(t0 + when * h, state,
                          f'{reason} for crane {first} '
                          f'({len(bad)} of {bad_step.size} in the batch diverged)')


def _raise_non_finite(t, x):
    first = tuple(int(i) for i in np.argwhere(~np.isfinite(x).all(axis=-1))[0])
    raise DivergenceError(t, x[first], f'non-finite state for crane {first}')


def integrate_reference(params, x0, t_eval, rtol=1e-10, atol=1e-12, method='DOP853'):
    """
    Adaptive reference solution with scipy's ``solve_ivp`` (scalar parameters).

    Returns
    -------
    ndarray, shape (len(t_eval), 8)

    """
    from scipy.integrate import solve_ivp

    t_eval = np.asarray(t_eval, dtype=float)
    x0 = _check_x('x0', x0, '8 numbers')
    acc, sin, cos = dynamics.accelerations_components, math.sin, math.cos

    def rhs(t, x):
        x = x.tolist()
        return x[4:] + list(acc(t, *x, params, sin, cos))

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), x0, method=method, t_eval=t_eval, rtol=rtol,
                    atol=atol)
    if not sol.success:
        raise IntegrationError(f'reference integration failed: {sol.message}')
    return sol.y.T
