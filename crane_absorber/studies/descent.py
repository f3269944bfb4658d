"""
The payload swing while the cable pays out: frozen tuning against online retuning.

An absorber tuned at one cable length detunes as the cable pays out (for the tri-pendulum
eta = l / h2 grows; for the absorber below the payload eta = l / L2). The live node can retune
it: on a grid of cable lengths it asks :func:`crane_absorber.tuning.retune` for the geometry
(and, for the Den Hartog and H-infinity modes, the damping), interpolates linearly to the
current length, and moves
the masses towards it at a bounded speed. This module runs that operation offline, for three
cranes under exactly the same hoist profile and side force:

- ``baseline``: the payload alone (same mass, cable and damping);
- ``frozen``: the absorber tuned at the start and never touched;
- ``retuned``: the same absorber retuned as the live node does it.

It reproduces the live engine's sequence (:class:`crane_absorber.live.engine.LiveSim`): the
same :class:`~crane_absorber.live.engine.HoistController` plans a bounded-speed, bounded-
acceleration hoist one sub-step at a time and the dynamics get (l, l', l'') of that step
(:func:`crane_absorber.dynamics.make_params` ``length``/``length_rate``/``length_accel``, the
2 l l' th1' Coriolis term included); the retune target, interpolated on a grid of
``length_step`` metres counted from ``length_origin``, follows the cable every
:data:`~crane_absorber.live.engine.GEOMETRY_EVERY` sub-steps and when the hoist arrives; the
absorber geometry
moves towards its target every :data:`~crane_absorber.live.engine.GEOMETRY_EVERY` sub-steps by at
most ``mass_speed`` times the elapsed time (the tri-pendulum's lower mass along its arm, h1;
the hanging absorber's length, L2), and a retuned damping applies at once. The state
(absolute angles and rates) carries over every change, as in the live node.

The side force is one of :data:`FORCINGS`:

- ``'resonant'``: the frequency follows the payload-alone natural frequency sqrt(g / l(t))
  (the worst case for the bare payload; phase continuous);
- ``'fixed'``: a constant frequency (a wave or wind period);
- ``'free'``: no force; the swing starts from ``initial_angle``.

With a force the cranes start in their linear steady state at the initial length (no start-up
transient); ``start='rest'`` starts them hanging still, tilted by ``initial_angle``.

A quasi-static reference comes with the result: the linear steady payload amplitude at each
length of a grid for the frozen absorber and for the absorber retuned instantly
(:func:`crane_absorber.tuning.schedule`), at the forcing frequency of that length.

Angles are absolute swing angles from the downward vertical (rad). No matplotlib, no rclpy.
"""

from dataclasses import dataclass, field
import math
import time

import numpy as np

from crane_absorber import amplitude, dynamics, integrate, linear, model, tuning
from crane_absorber.studies import steady as studies
from crane_absorber import progress as progress_mod
from crane_absorber.live import engine as sim_core

FORCINGS = ('resonant', 'fixed', 'free')
"""Side-force frequency during the descent (see the module docstring)."""

STARTS = ('steady', 'rest')
"""Initial state: the linear steady state (forced runs) or hanging still, tilted."""

VARIANTS = ('baseline', 'frozen', 'retuned')
"""The three cranes of a descent, in the order of the result's arrays."""

DEFAULT_SPEED = sim_core.SETTINGS_BY_NAME['hoist.max_speed'].default
"""Hoist speed of the live node, m/s."""

DEFAULT_ACCELERATION = sim_core.SETTINGS_BY_NAME['hoist.max_acceleration'].default
"""Hoist acceleration limit of the live node, m/s^2."""

DEFAULT_MASS_SPEED = sim_core.SETTINGS_BY_NAME['tuning.mass_speed'].default
"""Speed of the absorber masses along their arms, m/s."""

DEFAULT_LENGTH_STEP = sim_core.SETTINGS_BY_NAME['tuning.length_step'].default
"""Spacing of the retuning grid of cable lengths, m."""

DEFAULT_LENGTH_ORIGIN = sim_core.SETTINGS_BY_NAME['hoist.min_length'].default
"""Where the retuning grid starts (the live node's hoist.min_length), m."""


QUASI_STATIC_POINTS = 41
"""Lengths of the quasi-static reference."""


@dataclass(frozen=True)
class QuasiStatic:
    """
    Linear steady payload amplitudes along the cable length (no hoisting dynamics).

    Attributes
    ----------
    cable_length : ndarray
        m.
    frequency : ndarray
        Forcing frequency at each length, rad/s.
    baseline, frozen, retuned : ndarray
        Payload amplitude, rad, of the payload alone, the frozen absorber and the absorber
        retuned at that very length (NaN where the mode has no solution).
    retuned_absorber : ndarray
        The retuned absorber's own amplitude, rad.

    """

    cable_length: np.ndarray
    frequency: np.ndarray
    baseline: np.ndarray
    frozen: np.ndarray
    retuned: np.ndarray
    retuned_absorber: np.ndarray


@dataclass(frozen=True)
class DescentResult:
    """
    Time histories of a descent (arrays over the recorded samples).

    Attributes
    ----------
    t : ndarray
        s.
    cable_length, hoist_speed : ndarray
        m, m/s.
    frequency : ndarray
        Side-force frequency, rad/s (0 for a free swing).
    payload, absorber : ndarray, shape (3, samples)
        Swing angles of :data:`VARIANTS`, rad (absorber 0 for the baseline).
    payload_envelope, absorber_envelope : ndarray, shape (3, samples)
        Trailing peak envelopes over ``window``, rad.
    geometry : ndarray
        The retuned absorber's tuned field (``geometry_name``) over time, m.
    geometry_target : ndarray
        Its target at each sample, m.
    damping : ndarray
        The retuned absorber's damping c2, N m s/rad.
    frozen_geometry, frozen_damping : float
        The frozen absorber's field (m) and c2.
    geometry_name : str
        'arm_length' (h1, Case III) or 'length' (L2, Case II).
    cranes : dict
        'frozen' and 'retuned_start' / 'retuned_end': the :class:`~crane_absorber.model.Crane`.
    mode, forcing : str
    force_amplitude : float
        N.
    start_length, end_length, speed, acceleration, mass_speed, length_step : float
    t_hoist_end : float
        When the cable reached the end length, s.
    window : float
        Envelope window, s.
    retunes, retune_failures : int
    quasi_static : QuasiStatic or None
    elapsed : float
        Wall time, s.

    """

    t: np.ndarray
    cable_length: np.ndarray
    hoist_speed: np.ndarray
    frequency: np.ndarray
    payload: np.ndarray
    absorber: np.ndarray
    payload_envelope: np.ndarray
    absorber_envelope: np.ndarray
    geometry: np.ndarray
    geometry_target: np.ndarray
    damping: np.ndarray
    frozen_geometry: float
    frozen_damping: float
    geometry_name: str
    cranes: dict
    mode: str
    forcing: str
    force_amplitude: float
    start_length: float
    end_length: float
    speed: float
    acceleration: float
    mass_speed: float
    length_step: float
    t_hoist_end: float
    window: float
    retunes: int
    retune_failures: int
    quasi_static: QuasiStatic = None
    elapsed: float = math.nan
    notes: tuple = field(default_factory=tuple)

    def summary(self):
        """Plain numbers for JSON: peak and final envelopes per variant, geometry travel."""
        during = self.t <= self.t_hoist_end + 1e-9
        final = self.t >= self.t[-1] - self.window
        out = {'mode': self.mode, 'forcing': self.forcing, 'force_amplitude': self.force_amplitude,
               'start_length': self.start_length, 'end_length': self.end_length,
               'speed': self.speed, 'acceleration': self.acceleration,
               'mass_speed': self.mass_speed, 'length_step': self.length_step,
               't_hoist_end': self.t_hoist_end, 't_end': float(self.t[-1]),
               'window': self.window, 'geometry_name': self.geometry_name,
               'frozen_geometry': self.frozen_geometry, 'frozen_damping': self.frozen_damping,
               'retuned_geometry_start': float(self.geometry[0]),
               'retuned_geometry_end': float(self.geometry[-1]),
               'geometry_lag_max': float(np.max(np.abs(self.geometry - self.geometry_target))),
               'retunes': self.retunes, 'retune_failures': self.retune_failures,
               'variants': {}}
        for i, name in enumerate(VARIANTS):
            out['variants'][name] = {
                'payload_peak_during_descent': float(np.max(self.payload_envelope[i][during])),
                'payload_final': float(np.max(np.abs(self.payload[i][final]))),
                'absorber_peak': float(np.max(np.abs(self.absorber[i]))),
                'payload_peak': float(np.max(np.abs(self.payload[i])))}
        base = out['variants']['baseline']['payload_peak_during_descent']
        for name in VARIANTS[1:]:
            peak = out['variants'][name]['payload_peak_during_descent']
            out['variants'][name]['reduction_during_descent'] = base / peak if peak > 0 else None
        return out


def _check_crane(crane):
    if crane.kind not in sim_core.RETUNED_FIELDS:
        raise model.ParameterError('crane.kind', crane.kind,
                                   "'tri_pendulum' (Case III) or 'below' (Case II): the "
                                   'absorbers that retuning moves')
    return sim_core.RETUNED_FIELDS[crane.kind]


class _Retuner:
    """Targets of the retune mode on a cable-length grid, cached, interpolated as live."""

    def __init__(self, crane, mode, step, origin, retune):
        self.crane, self.mode, self.step, self.origin = crane, mode, step, origin
        self.retune = retune
        self.cache = {}
        self.field = sim_core.RETUNED_FIELDS[crane.kind]
        self.retunes = 0
        self.failures = 0
        self.errors = []

    def _at(self, index):
        """
        Tuned fields at grid length ``index`` (None when the mode has no solution there).

        'optimal' with the default retune starts from the optimum at index - 1, else
        index + 1, when known, as the live engine does
        (:meth:`crane_absorber.live.engine.LiveSim._tuned_at`)."""
        length = self.origin + index * self.step
        if length in self.cache:
            return self.cache[length]
        start = None
        if self.mode == 'optimal' and self.retune is tuning.retune:
            for near in (index - 1, index + 1):
                known = self.cache.get(self.origin + near * self.step)
                if known is not None:
                    start = self.crane.with_payload(cable_length=self.origin + near * self.step)
                    start = start.with_absorber(**known)
                    break
        try:
            if start is not None:
                tuned = self.retune(self.crane, self.mode, length, start=start).absorber
            else:
                tuned = self.retune(self.crane, self.mode, length).absorber
        except (model.ModelError, ValueError, ArithmeticError) as exc:
            self.failures += 1
            if len(self.errors) < 5:
                self.errors.append(f'retune ({self.mode}) at l = {length:.3f} m failed: {exc}')
            self.cache[length] = None
            return None
        fields = {self.field: float(getattr(tuned, self.field))}
        if self.mode in ('den_hartog', 'optimal'):
            fields['damping'] = float(tuned.damping)
        self.retunes += 1
        self.cache[length] = fields
        return fields

    def target(self, length):
        """
        Tuned fields at ``length``: the grid values interpolated linearly, as the live
        engine does (:meth:`crane_absorber.live.engine.LiveSim._tuned_geometry`); None when
        the mode has no solution at a neighbouring grid length."""
        position = max(0.0, (length - self.origin) / self.step)
        index = math.floor(position + 1e-9)
        weight = position - index
        below = self._at(index)
        if below is None or weight < 1e-9:
            return None if below is None else dict(below)
        above = self._at(index + 1)
        if above is None:
            return None
        return {k: below[k] + weight * (above[k] - below[k]) for k in below}


def _steady_state(params, frequency):
    """Linear steady state of a scalar crane at t = 0 (forcing phase as in ``params``)."""
    still = params._replace(length_rate=0.0, length_accel=0.0, force_frequency=frequency)
    return tuple(float(v) for v in studies.linear_steady_state(still, 0.0))


def quasi_static(crane, frozen, mode, force, lengths, forcing, frequency=None):
    """
    Linear steady payload amplitudes along the cable length (see :class:`QuasiStatic`).

    Parameters
    ----------
    crane : Crane
        The crane whose absorber :func:`crane_absorber.tuning.schedule` retunes.
    frozen : Crane
        The frozen crane (its cable length is replaced by each length).
    mode : str
        A :data:`crane_absorber.tuning.RETUNE_MODES` mode.
    force : SideForce
        Amplitude and direction.
    lengths : array_like
        m.
    forcing : {'resonant', 'fixed'}
    frequency : float, optional
        rad/s, for 'fixed'.

    """
    lengths = np.asarray(lengths, dtype=float)
    sched = tuning.schedule(crane, mode, lengths)
    lever = crane.reduce().payload_lever if crane.reduce().payload_on_body2 else 0.0
    freq = (np.sqrt(crane.gravity / (lengths + lever)) if forcing == 'resonant'
            else np.full(lengths.shape, float(frequency)))
    out = {k: np.full(lengths.shape, np.nan) for k in ('baseline', 'frozen', 'retuned',
                                                       'retuned_absorber')}
    amp = force.amplitude
    for i, length in enumerate(lengths):
        w = freq[i]
        here = frozen.with_payload(cable_length=float(length))
        lm = linear.linearize_crane(here, force)
        out['frozen'][i] = abs(lm.payload_frf(w)[0]) * amp
        base = linear.linearize_crane(here.baseline(), force)
        out['baseline'][i] = abs(base.payload_frf(w)[0]) * amp
        tuned = sched.cranes[i]
        if tuned is not None:
            lt = linear.linearize_crane(tuned, force)
            out['retuned'][i] = abs(lt.payload_frf(w)[0]) * amp
            out['retuned_absorber'][i] = abs(lt.absorber_frf(w)[0]) * amp
    return QuasiStatic(cable_length=lengths, frequency=freq, **out)


def descent(crane, force, start_length, end_length, *, mode='den_hartog', forcing='resonant',
            speed=DEFAULT_SPEED, acceleration=DEFAULT_ACCELERATION,
            mass_speed=DEFAULT_MASS_SPEED, length_step=DEFAULT_LENGTH_STEP,
            length_origin=DEFAULT_LENGTH_ORIGIN, hold_before=0.0, hold_after=None,
            step=integrate.DEFAULT_STEP, start='steady', initial_angle=0.05,
            tune_start=True, record_every=sim_core.GEOMETRY_EVERY, window=None,
            reference=True, retune=None, progress=None):
    """
    Run a descent (or a lift) with the baseline, a frozen and a retuned absorber.

    Parameters
    ----------
    crane : Crane
        Case II ('below') or Case III ('tri_pendulum'); its cable length is replaced by
        ``start_length``.
    force : SideForce
        Side-force amplitude (N), direction and phase; its frequency is used for
        ``forcing='fixed'``.
    start_length, end_length : float
        Cable length at the start and at the end, m (a lift when end < start).
    mode : {'den_hartog', 'optimal', 'paper_den_hartog'}
        The retune mode (:func:`crane_absorber.tuning.retune`).
    forcing : {'resonant', 'fixed', 'free'}
    speed, acceleration : float
        Hoist limits, m/s and m/s^2.
    mass_speed : float
        Speed of the absorber's moving field, m/s.
    length_step, length_origin : float
        Spacing of the retuning grid, m.
    hold_before, hold_after : float
        Seconds at the start length before the hoist starts and at the end length after
        it stops; ``hold_after`` defaults to three swing periods at the end length.
    step : float
        RK4 sub-step, s (the live node's default).
    start : {'steady', 'rest'}
        Initial state ('steady' needs a force).
    initial_angle : float
        Tilt of the 'rest' start, rad.
    tune_start : bool
        True: both absorbers start tuned by ``mode`` at the start length (as the live node
        snaps to its target); False: both start as given and the retuned one moves to its
        target at ``mass_speed``.
    record_every : int
        Record every this many sub-steps.
    window : float, optional
        Envelope window, s; default the longest swing period of the descent.
    reference : bool
        Compute the quasi-static reference (:func:`quasi_static`).
    retune : callable, optional
        ``retune(crane, mode, cable_length) -> Crane``; default
        :func:`crane_absorber.tuning.retune` (as the live node).
    progress : callable, optional
        ``progress(done, total)`` in sub-steps.

    Returns
    -------
    DescentResult

    Raises
    ------
    crane_absorber.model.ParameterError
        Bad lengths, speeds, mode, forcing or an untunable crane.
    crane_absorber.tuning.TuningError
        ``tune_start`` and no solution of the mode at the start length.
    crane_absorber.integrate.DivergenceError
        A swing ran away.

    """
    began = time.perf_counter()
    field_name = _check_crane(crane)
    model.check_choice('mode', mode, tuning.RETUNE_MODES)
    model.check_choice('forcing', forcing, FORCINGS)
    model.check_choice('start', start, STARTS)
    l0 = model.check_positive('start_length', start_length)
    l1 = model.check_positive('end_length', end_length)
    speed = model.check_positive('speed', speed)
    acceleration = model.check_positive('acceleration', acceleration)
    mass_speed = model.check_positive('mass_speed', mass_speed)
    length_step = model.check_positive('length_step', length_step)
    length_origin = model.check_positive('length_origin', length_origin)
    hold_before = model.check_non_negative('hold_before', hold_before)
    h = model.check_positive('step', step)
    record_every = int(model.check_range('record_every', record_every, 1, 1e6))
    model.check_range('initial_angle', initial_angle, -1.0, 1.0)
    if forcing == 'fixed' and not force.frequency > 0.0:
        raise model.ParameterError('force.frequency', force.frequency,
                                   "> 0 rad/s for forcing 'fixed'")
    if forcing != 'free' and not force.amplitude > 0.0:
        raise model.ParameterError('force.amplitude', force.amplitude,
                                   f"> 0 N for forcing {forcing!r} (or forcing 'free')")
    if start == 'steady' and forcing == 'free':
        raise model.ParameterError('start', start, "'rest' for a free swing (no steady state)")
    retune_fn = tuning.retune if retune is None else retune
    crane = crane.with_payload(cable_length=l0)
    gravity = crane.gravity
    retuner = _Retuner(crane, mode, length_step, length_origin, retune_fn)
    if tune_start:
        first = retuner.target(l0)
        if first is None:
            raise tuning.TuningError('start_length', l0, retuner.errors[-1])
        crane = crane.with_absorber(**first)
    frozen = crane
    lever = crane.reduce().payload_lever if crane.reduce().payload_on_body2 else 0.0
    if hold_after is None:
        hold_after = 3.0 * 2.0 * math.pi * math.sqrt((l1 + lever) / gravity)
    hold_after = model.check_non_negative('hold_after', hold_after)
    if window is None:
        window = 2.0 * math.pi * math.sqrt((max(l0, l1) + lever) / gravity)
    window = model.check_positive('window', window)

    hoist = sim_core.HoistController(l0, speed, acceleration)
    # Time to hoist: cruise plus the acceleration ramps, and a margin for the final approach.
    distance = abs(l1 - l0)
    ramp = speed / acceleration
    t_move = (distance / speed + ramp) if distance > speed * ramp else 2.0 * math.sqrt(
        distance / acceleration)
    total_steps = int(math.ceil((hold_before + t_move + hold_after) / h)) + 1

    geometry = {field_name: getattr(crane.absorber, field_name)}
    target = dict(geometry)
    extra = {}
    if not tune_start:
        wanted = retuner.target(l0)
        if wanted is not None:
            target = {field_name: wanted[field_name]}
            extra = {k: v for k, v in wanted.items() if k != field_name}
    retuned = crane.with_absorber(**dict(geometry, **extra))

    def omega_at(length):
        if forcing == 'resonant':
            return math.sqrt(gravity / (length + lever))
        if forcing == 'fixed':
            return force.frequency
        return 0.0

    amp = force.amplitude if forcing != 'free' else 0.0
    cranes = [frozen.baseline(), frozen, retuned]
    base_params = [None, None, None]

    def rebuild(i):
        base_params[i] = dynamics.make_params(
            cranes[i].reduce(), model.SideForce(amp, 1.0, 0.0, force.direction))

    for i in range(3):
        rebuild(i)
    offsets = (lever, 0.0, 0.0)    # the baseline hangs at the payload's distance

    def params_at(i, t, psi, omega):
        # sin(omega t' + phase) = sin(psi + omega (t' - t)): the force stays continuous when
        # its frequency follows the cable length.
        return base_params[i]._replace(
            force_frequency=omega, force_phase=psi - omega * t,
            length=hoist.length + offsets[i], length_rate=hoist.speed,
            length_accel=hoist.acceleration, t_ref=t)

    omega = omega_at(l0)
    psi = force.phase                   # argument of the force's sine at the current time
    if start == 'steady':
        states = [_steady_state(params_at(i, 0.0, psi, omega), omega) for i in range(3)]
        states[0] = (states[0][0], 0.0, states[0][2], 0.0)
    else:
        states = [(initial_angle, initial_angle, 0.0, 0.0)] * 3

    rows = []

    def record(t):
        rows.append((t, hoist.length, hoist.speed, omega, *states[0][:2], *states[1][:2],
                     *states[2][:2], geometry[field_name], target[field_name],
                     cranes[2].absorber.damping))

    record(0.0)
    t_hoist_end = math.nan
    until_geometry = 0
    started = False
    reach = mass_speed * h * sim_core.GEOMETRY_EVERY
    i = 0
    limit = 2 * total_steps + int(math.ceil(60.0 / h))
    while True:
        t = i * h
        if not started and t >= hold_before - 1e-9 * max(1.0, hold_before):
            hoist.target = l1
            started = True
        if started and not math.isnan(t_hoist_end) and t >= t_hoist_end + hold_after - 1e-9:
            break
        if i >= limit:
            break
        # The live node's order: move the geometry, plan the hoist, step, advance, retune.
        if until_geometry <= 0:
            until_geometry = sim_core.GEOMETRY_EVERY
            if geometry != target:
                moved = {}
                for name, goal in target.items():
                    delta = goal - geometry[name]
                    moved[name] = goal if abs(delta) <= reach else (
                        geometry[name] + math.copysign(reach, delta))
                try:
                    cranes[2] = crane.with_absorber(**dict(moved, **extra))
                    geometry = moved
                except model.ParameterError:
                    target = dict(geometry)        # not a valid absorber on the way: hold
                rebuild(2)
        until_geometry -= 1
        hoisting = hoist.moving
        if hoisting:
            hoist.plan(h)
        omega = omega_at(hoist.length)
        new_states = []
        for k in range(3):
            x = integrate.rk4_step(t, states[k], h, params_at(k, t, psi, omega))
            if not (all(math.isfinite(v) for v in x)
                    and max(abs(x[2]), abs(x[3])) <= integrate.MAX_ANGLE_RATE):
                raise integrate.DivergenceError(t + h, x, f'{VARIANTS[k]} crane ran away')
            new_states.append(x)
        states = new_states
        psi = math.fmod(psi + omega * h, 2.0 * math.pi)
        if hoisting:
            hoist.advance(h)
            # The live engine's order: the retune target follows the cable every
            # GEOMETRY_EVERY steps and once more when the hoist arrives.
            if until_geometry == 0 or not hoist.moving:
                wanted = retuner.target(hoist.length)
                if wanted is not None:
                    target = {field_name: wanted[field_name]}
                    new_extra = {k: v for k, v in wanted.items() if k != field_name}
                    if new_extra != extra:
                        extra = new_extra
                        cranes[2] = crane.with_absorber(**dict(geometry, **extra))
                        rebuild(2)
        if started and not hoist.moving and math.isnan(t_hoist_end):
            t_hoist_end = t + h
        i += 1
        if i % record_every == 0:
            record(i * h)
        if progress is not None and i % 2000 == 0:
            progress_mod.report(progress, min(i, total_steps), total_steps)
    progress_mod.report(progress, total_steps, total_steps)
    if math.isnan(t_hoist_end):
        t_hoist_end = i * h
    data = np.array(rows)
    tt = data[:, 0]
    payload_index = 1 if crane.reduce().payload_on_body2 else 0
    payload = np.stack([data[:, 4], data[:, 6 + payload_index], data[:, 8 + payload_index]])
    absorber = np.stack([np.zeros(len(tt)), data[:, 7 - payload_index],
                         data[:, 9 - payload_index]])
    env_p = np.stack([amplitude.peak_envelope(tt, row, window) for row in payload])
    env_a = np.stack([amplitude.peak_envelope(tt, row, window) for row in absorber])
    qs = None
    if reference and forcing != 'free':
        lengths = np.linspace(l0, l1, QUASI_STATIC_POINTS)
        qs = quasi_static(crane, frozen, mode, force, lengths, forcing, force.frequency)
    notes = tuple(retuner.errors)
    return DescentResult(
        t=tt, cable_length=data[:, 1], hoist_speed=data[:, 2], frequency=data[:, 3],
        payload=payload, absorber=absorber, payload_envelope=env_p, absorber_envelope=env_a,
        geometry=data[:, 10], geometry_target=data[:, 11], damping=data[:, 12],
        frozen_geometry=float(getattr(frozen.absorber, field_name)),
        frozen_damping=float(frozen.absorber.damping), geometry_name=field_name,
        cranes={'frozen': frozen, 'retuned_end': cranes[2]}, mode=mode, forcing=forcing,
        force_amplitude=float(amp), start_length=l0, end_length=l1, speed=speed,
        acceleration=acceleration, mass_speed=mass_speed, length_step=length_step,
        t_hoist_end=float(t_hoist_end), window=window, retunes=retuner.retunes,
        retune_failures=retuner.failures, quasi_static=qs,
        elapsed=time.perf_counter() - began, notes=notes)


__all__ = ['DEFAULT_ACCELERATION', 'DEFAULT_LENGTH_ORIGIN', 'DEFAULT_LENGTH_STEP',
           'DEFAULT_MASS_SPEED', 'DEFAULT_SPEED', 'DescentResult', 'FORCINGS', 'QuasiStatic',
           'STARTS', 'VARIANTS', 'descent', 'quasi_static']
