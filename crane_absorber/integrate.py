"""Time integration of the crane model: live fixed-step stepper, batch integrator, reference.

- :class:`Stepper`: classical fourth-order Runge-Kutta with a fixed step on Python floats, for
  the live loop (no allocation per step). Its default step comes from the accuracy study in
  ``docs/integration_accuracy.md`` (``bench/accuracy_study.py`` regenerates it).
- :func:`integrate_batch`: the same scheme over numpy arrays of states and parameter sets.
- :func:`integrate_reference`: scipy's adaptive DOP853 at tight tolerances, the oracle.

A non-finite or runaway state raises :class:`DivergenceError`.
"""

import math

import numpy as np

from crane_absorber import dynamics

DEFAULT_STEP = 0.005
"""Live sub-step, s (see docs/integration_accuracy.md)."""

MAX_ANGLE_RATE = 50.0
"""Angular rate above which a state counts as runaway, rad/s."""


class IntegrationError(RuntimeError):
    """Base class of integration failures."""


class DivergenceError(IntegrationError):
    """The state became non-finite or ran away (|rate| > :data:`MAX_ANGLE_RATE`)."""

    def __init__(self, t, state, reason):
        self.t = t
        self.state = tuple(state)
        super().__init__(f'integration diverged at t = {t:.6g} s: {reason}; '
                         f'state = {tuple(float(v) for v in state)}')


def _check_state(t, x):
    for v in x:
        if not math.isfinite(v):
            raise DivergenceError(t, x, 'non-finite state')
    if abs(x[2]) > MAX_ANGLE_RATE or abs(x[3]) > MAX_ANGLE_RATE:
        raise DivergenceError(t, x, f'angular rate beyond {MAX_ANGLE_RATE} rad/s')


def rk4_step(t, x, h, p):
    """One classical RK4 step of size ``h`` (s) from state ``x`` (4 floats)."""
    f = dynamics.dynamics
    k1 = f(t, x, p)
    x2 = tuple(xi + 0.5 * h * ki for xi, ki in zip(x, k1))
    k2 = f(t + 0.5 * h, x2, p)
    x3 = tuple(xi + 0.5 * h * ki for xi, ki in zip(x, k2))
    k3 = f(t + 0.5 * h, x3, p)
    x4 = tuple(xi + h * ki for xi, ki in zip(x, k3))
    k4 = f(t + h, x4, p)
    return tuple(xi + h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
                 for xi, a, b, c, d in zip(x, k1, k2, k3, k4))


class Stepper:
    """Fixed-step RK4 integrator for one crane, driven by the live loop.

    Parameters
    ----------
    params : dynamics.Params
        Scalar parameters; replace them between steps with :meth:`set_params`.
    state : sequence of 4 floats, optional
        Initial (th1, th2, th1', th2'), rad and rad/s.
    step : float
        Sub-step, s.
    t0 : float
        Initial time, s.
    """

    def __init__(self, params, state=(0.0, 0.0, 0.0, 0.0), step=DEFAULT_STEP, t0=0.0):
        if not (math.isfinite(step) and step > 0.0):
            raise ValueError(f'step = {step!r} is not allowed: expected a finite number > 0 s')
        self.params = params
        self.step = float(step)
        self.reset(state, t0)

    @property
    def t(self):
        """Simulated time, s: t0 + steps * step (no accumulated rounding)."""
        return self._t0 + self.steps * self.step

    def set_params(self, params):
        """Replace the parameters (applied from the next step on)."""
        self.params = params

    def advance(self, duration):
        """Integrate ``duration`` seconds in whole sub-steps; return the number taken."""
        n = int(math.floor((duration + 1e-12) / self.step))
        for _ in range(n):
            self.step_once()
        return n

    def step_once(self):
        """Take one sub-step; raise :class:`DivergenceError` on a runaway state."""
        t = self.t
        new = rk4_step(t, self.state, self.step, self.params)
        _check_state(t + self.step, new)
        self.state = new
        self.steps += 1

    def reset(self, state=(0.0, 0.0, 0.0, 0.0), t0=None):
        """Restart from ``state`` at time ``t0`` (default: the current time)."""
        t0 = self.t if t0 is None else float(t0)
        state = tuple(float(v) for v in state)
        _check_state(t0, state)
        self._t0 = t0
        self.steps = 0
        self.state = state


def integrate_batch(params, x0, t_end, step, t0=0.0, record_every=None, callback=None):
    """RK4 with a fixed step over a batch of cranes.

    Parameters
    ----------
    params : dynamics.Params
        Fields broadcastable against ``x0[..., 0]`` (see :func:`dynamics.stack_params`).
    x0 : array_like, shape (..., 4)
    t_end, step, t0 : float
        s. The final time is reached in ``ceil((t_end - t0) / step)`` equal steps.
    record_every : int, optional
        Record the state every this many steps.
    callback : callable, optional
        ``callback(t, x)`` after every step (e.g. to accumulate amplitudes), on the array.

    Returns
    -------
    t : ndarray
        Recorded times (only the final one without ``record_every``).
    x : ndarray, shape (len(t), ..., 4)
    """
    x = np.array(x0, dtype=float)
    n = max(1, int(math.ceil((t_end - t0) / step - 1e-9)))
    h = (t_end - t0) / n
    f = dynamics.dynamics_batch
    times, states = [], []
    if record_every:
        times.append(t0)
        states.append(x.copy())
    for i in range(n):
        t = t0 + i * h
        k1 = f(t, x, params)
        k2 = f(t + 0.5 * h, x + (0.5 * h) * k1, params)
        k3 = f(t + 0.5 * h, x + (0.5 * h) * k2, params)
        k4 = f(t + h, x + h * k3, params)
        x = x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        if callback is not None:
            callback(t + h, x)
        if record_every and (i + 1) % record_every == 0:
            times.append(t + h)
            states.append(x.copy())
    if not np.all(np.isfinite(x)):
        bad = np.argwhere(~np.isfinite(x).all(axis=-1))
        raise DivergenceError(t_end, np.ravel(x[tuple(bad[0])]),
                              f'{len(bad)} of the batch became non-finite')
    if not record_every:
        times, states = [t0 + n * h], [x]
    return np.array(times), np.array(states)


def integrate_reference(params, x0, t_eval, rtol=1e-10, atol=1e-12, method='DOP853'):
    """Adaptive reference solution with scipy's ``solve_ivp`` (scalar parameters).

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
