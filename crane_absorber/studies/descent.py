"""
The payload swing while the cable pays out: frozen tuning against online retuning.

An absorber tuned at one cable length detunes as the cable pays out (for the tri-pendulum
eta = l / h2 grows; for the absorber below the payload eta = l / L2). The live node can retune
it: on a grid of cable lengths it asks :func:`crane_absorber.tuning.retune` for the geometry
(and, for the Den Hartog and H-infinity modes, the damping), interpolates linearly to the
current length, and moves the masses towards it at a bounded speed. This module runs that
operation offline, for three cranes under exactly the same hoist profile and side force:

- ``baseline``: the payload alone (same mass, cable and damping);
- ``frozen``: the absorber tuned at the start and never touched;
- ``retuned``: the same absorber retuned as the live node does it.

It drives the live node's own engine, :class:`crane_absorber.live.rig.CraneRig` (one for the
frozen absorber, one for the retuned absorber with the baseline), through the same public
``step`` that :class:`crane_absorber.live.engine.LiveSim` calls, with this module's defaults
handed in: a :class:`~crane_absorber.live.hoist.HoistController` plans a bounded-speed,
bounded-acceleration hoist one sub-step at a time and the dynamics get (l, l', l'') of that
step (the 2 l l' th1' Coriolis term included); the retune target
(:class:`~crane_absorber.live.retune.RetuneGrid`, a grid of ``length_step`` metres counted from
``length_origin``) follows the cable every :data:`~crane_absorber.live.rig.GEOMETRY_EVERY`
sub-steps and when the hoist arrives; the absorber geometry (the tri-pendulum's lower mass
along its arm, h1; the hanging absorber's length, L2) moves towards its target at no more than
``mass_speed`` and the rig's acceleration limit
(:data:`~crane_absorber.live.rig.MASS_ACCELERATION`, the live default), with the terms of the
moving masses in the equations, and a retuned damping applies at once. The state (absolute
angles and rates) carries over every change, as in the live node; with the same inputs the two
give bit-identical trajectories.

The side force is one of :data:`FORCINGS`:

- ``'resonant'``: the frequency follows the payload-alone natural frequency sqrt(g / l(t))
  (the worst case for the bare payload; phase continuous);
- ``'fixed'``: a constant frequency (a wave or wind period), the side force as given;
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

from crane_absorber import amplitude
from crane_absorber import cases
from crane_absorber import integrate
from crane_absorber import linear
from crane_absorber import progress as progress_mod
from crane_absorber import tuning
from crane_absorber.errors import (
    check_choice, check_non_negative, check_positive, check_range, DivergenceError,
    ParameterError, TuningError)
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.retune import RETUNE_FAILURES, RetuneGrid
from crane_absorber.live.rig import CraneRig, GEOMETRY_EVERY, rest_state
from crane_absorber.model import Crane, described, SideForce
from crane_absorber.studies import steady
import numpy as np


FORCINGS = ('resonant', 'fixed', 'free')
"""Side-force frequency during the descent (see the module docstring)."""

STARTS = ('steady', 'rest')
"""Initial state: the linear steady state (forced runs) or hanging still, tilted."""

VARIANTS = ('baseline', 'frozen', 'retuned')
"""The three cranes of a descent, in the order of the result's arrays."""

DEFAULT_SPEED = 0.5
"""Hoist speed, m/s (the live node's default hoist.max_speed)."""

DEFAULT_ACCELERATION = 0.3
"""Hoist acceleration limit, m/s^2 (the live node's default hoist.max_acceleration)."""

DEFAULT_MASS_SPEED = 0.05
"""Speed of the absorber masses along their arms, m/s (the default tuning.mass_speed)."""

DEFAULT_LENGTH_STEP = 0.5
"""Spacing of the retuning grid of cable lengths, m (the default tuning.length_step)."""

DEFAULT_LENGTH_ORIGIN = 5.0
"""Where the retuning grid starts, m (the live node's default hoist.min_length)."""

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
        'frozen' and 'retuned_end' (the retuned crane at the end): each a
        :class:`~crane_absorber.model.Crane`.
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


def _steady_state(params, frequency):
    """Linear steady state of a scalar crane at t = 0 (forcing phase as in ``params``)."""
    still = params._replace(length_rate=0.0, length_accel=0.0, force_frequency=frequency)
    return tuple(float(v) for v in steady.linear_steady_state(still, 0.0))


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
        Forcing frequency at each length: the payload-alone natural one, or ``frequency``.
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


def _check_crane(crane):
    """Return the field that retuning moves on ``crane`` (ParameterError if none)."""
    if not isinstance(crane, Crane):
        raise ParameterError('crane', crane, 'a Crane (the (crane, force) pair of a constructor '
                             'goes in as descent(crane, force, ...)), not {}'.format(
                                 described(crane)))
    if crane.kind not in cases.RETUNED_FIELDS:
        raise ParameterError('crane.kind', crane.kind,
                             "'tri_pendulum' (Case III) or 'below' (Case II): the "
                             'absorbers that retuning moves')
    return cases.RETUNED_FIELDS[crane.kind]


class _Drive:
    """
    The side force's frequency while the cable moves (``drive`` of :meth:`CraneRig.step`).

    'resonant': the payload-alone natural frequency at the current length, phase
    continuous; 'fixed': the force's own frequency; 'free': no force (0 rad/s).
    """

    def __init__(self, forcing, force, gravity, lever, length):
        self.forcing, self.gravity, self.lever = forcing, gravity, lever
        self.fixed = force.frequency
        self.omega = self.at(length)
        self.psi = force.phase            # argument of the force's sine at the current time

    def at(self, length):
        """Return the forcing frequency at cable length ``length``, rad/s."""
        if self.forcing == 'resonant':
            return math.sqrt(self.gravity / (length + self.lever))
        if self.forcing == 'fixed':
            return self.fixed
        return 0.0

    def __call__(self, t, length):
        """Return (frequency, phase) of the step from ``t`` at ``length``."""
        # sin(omega t' + phase) = sin(psi + omega (t' - t)): the force stays continuous when
        # its frequency follows the cable length.
        self.omega = omega = self.at(length)
        return omega, self.psi - omega * t

    def advance(self, h):
        """Carry the sine's argument over a step of ``h`` s."""
        self.psi = math.fmod(self.psi + self.omega * h, 2.0 * math.pi)


def _check_inputs(force, o):
    """Check the options of :func:`descent` (a dict); return it with checked values."""
    check_choice('mode', o['mode'], tuning.RETUNE_MODES)
    check_choice('forcing', o['forcing'], FORCINGS)
    check_choice('start', o['start'], STARTS)
    for name in ('start_length', 'end_length', 'speed', 'acceleration', 'mass_speed',
                 'length_step', 'length_origin', 'step'):
        o[name] = check_positive(name, o[name])
    o['hold_before'] = check_non_negative('hold_before', o['hold_before'])
    o['record_every'] = int(check_range('record_every', o['record_every'], 1, 1e6))
    check_range('initial_angle', o['initial_angle'], -1.0, 1.0)
    forcing = o['forcing']
    if forcing == 'fixed' and not force.frequency > 0.0:
        raise ParameterError('force.frequency', force.frequency,
                             "> 0 rad/s for forcing 'fixed'")
    if forcing != 'free' and not force.amplitude > 0.0:
        raise ParameterError('force.amplitude', force.amplitude,
                             f"> 0 N for forcing {forcing!r} (or forcing 'free')")
    if o['start'] == 'steady' and forcing == 'free':
        raise ParameterError('start', o['start'], "'rest' for a free swing (no steady state)")
    return o


def _hoist_steps(o, hold_after):
    """Return the sub-steps of the whole run: holds, cruise and ramps (for progress)."""
    distance = abs(o['end_length'] - o['start_length'])
    speed, acceleration = o['speed'], o['acceleration']
    ramp = speed / acceleration
    t_move = (distance / speed + ramp) if distance > speed * ramp else 2.0 * math.sqrt(
        distance / acceleration)
    return int(math.ceil((o['hold_before'] + t_move + hold_after) / o['step'])) + 1


def _rigs(crane, frozen, force, o, grid, drive):
    """Return the frozen and the retuned :class:`CraneRig` (the latter with the baseline)."""
    side = SideForce(force.amplitude if o['forcing'] != 'free' else 0.0,
                     drive.omega if o['forcing'] != 'free' else 1.0,
                     force.phase if o['forcing'] != 'free' else 0.0, force.direction)
    state = rest_state(o['initial_angle'])
    common = {'step': o['step'], 'state': state, 'mass_speed': o['mass_speed'],
              'length_step': o['length_step'], 'length_origin': o['length_origin']}
    l0 = o['start_length']
    frozen_rig = CraneRig(frozen, side, HoistController(l0, o['speed'], o['acceleration']),
                          baseline=False, **common)
    retuned_rig = CraneRig(crane, side, HoistController(l0, o['speed'], o['acceleration']),
                           mode=o['mode'], grid=grid, snap=o['tune_start'], **common)
    if o['start'] == 'steady':
        omega, phase = drive(0.0, l0)
        steady = [_steady_state(p._replace(force_phase=phase), omega) for p in (
            retuned_rig.baseline_params, frozen_rig.params, retuned_rig.params)]
        retuned_rig.reset(steady[2], (steady[0][0], 0.0, steady[0][2], 0.0))
        frozen_rig.reset(steady[1])
    return frozen_rig, retuned_rig


def _step(rigs, drive, driven):
    """Take one sub-step of both rigs (``driven``: with the force's drive); name divergences."""
    frozen_rig, retuned_rig = rigs
    for name, rig in (('frozen', frozen_rig), ('retuned', retuned_rig)):
        try:
            failure = rig.step(drive if driven else None)
        except DivergenceError as exc:
            raise DivergenceError(exc.t, exc.state, f'{name} crane ran away') from None
        if failure is not None:
            raise DivergenceError(failure.t, failure.state, 'baseline crane ran away')
    drive.advance(frozen_rig.h)


def _run(rigs, drive, o, hold_after, total_steps, progress):
    """Run the hoist profile; return the recorded rows and when the hoist arrived, s."""
    frozen_rig, retuned_rig = rigs
    field_name = cases.RETUNED_FIELDS[retuned_rig.crane.kind]
    hoist = retuned_rig.hoist
    h, hold_before = o['step'], o['hold_before']
    rows = []

    def record(t):
        rows.append((t, hoist.length, hoist.speed, drive.omega,
                     *retuned_rig.baseline_state[:2], *frozen_rig.state[:2],
                     *retuned_rig.state[:2], retuned_rig.geometry[field_name],
                     retuned_rig.target[field_name], retuned_rig.crane.absorber.damping))

    record(0.0)
    t_hoist_end = math.nan
    started = False
    i = 0
    limit = 2 * total_steps + int(math.ceil(60.0 / h))
    while True:
        t = i * h
        if not started and t >= hold_before - 1e-9 * max(1.0, hold_before):
            for rig in rigs:
                rig.hoist.target = o['end_length']
            started = True
        if started and not math.isnan(t_hoist_end) and t >= t_hoist_end + hold_after - 1e-9:
            break
        if i >= limit:
            break
        _step(rigs, drive, o['forcing'] == 'resonant')
        if started and not hoist.moving and math.isnan(t_hoist_end):
            t_hoist_end = t + h
        i += 1
        if i % o['record_every'] == 0:
            record(i * h)
        if progress is not None and i % 2000 == 0:
            progress_mod.report(progress, min(i, total_steps), total_steps)
    progress_mod.report(progress, total_steps, total_steps)
    if math.isnan(t_hoist_end):
        t_hoist_end = i * h
    return np.array(rows), t_hoist_end


def descent(crane, force, start_length, end_length, *, mode='den_hartog', forcing='resonant',
            speed=DEFAULT_SPEED, acceleration=DEFAULT_ACCELERATION,
            mass_speed=DEFAULT_MASS_SPEED, length_step=DEFAULT_LENGTH_STEP,
            length_origin=DEFAULT_LENGTH_ORIGIN, hold_before=0.0, hold_after=None,
            step=integrate.DEFAULT_STEP, start='steady', initial_angle=0.05,
            tune_start=True, record_every=GEOMETRY_EVERY, window=None,
            reference=True, retune=None, progress=None):
    """
    Simulate a descent or a lift with the baseline, a frozen and a retuned absorber.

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
        The side force's frequency during the descent (:data:`FORCINGS`).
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
    crane_absorber.errors.ParameterError
        Bad lengths, speeds, mode, forcing or an untunable crane.
    crane_absorber.errors.TuningError
        ``tune_start`` and no solution of the mode at the start length.
    crane_absorber.errors.DivergenceError
        A swing ran away.

    """
    began = time.perf_counter()
    field_name = _check_crane(crane)
    o = _check_inputs(force, {
        'mode': mode, 'forcing': forcing, 'start': start, 'start_length': start_length,
        'end_length': end_length, 'speed': speed, 'acceleration': acceleration,
        'mass_speed': mass_speed, 'length_step': length_step, 'length_origin': length_origin,
        'hold_before': hold_before, 'step': step, 'record_every': record_every,
        'initial_angle': initial_angle, 'tune_start': tune_start})
    l0, l1 = o['start_length'], o['end_length']
    grid = RetuneGrid(None if retune in (None, tuning.retune) else retune)
    crane = given = crane.with_payload(cable_length=l0)
    gravity = crane.gravity
    if tune_start:
        try:
            first = grid.target(given, mode, l0, o['length_step'], o['length_origin'])
        except RETUNE_FAILURES:
            raise TuningError('start_length', l0, grid.errors[-1]) from None
        crane = crane.with_absorber(**first)
    frozen = crane
    lever = crane.reduce().payload_lever if crane.reduce().payload_on_body2 else 0.0
    if hold_after is None:
        hold_after = 3.0 * 2.0 * math.pi * math.sqrt((l1 + lever) / gravity)
    hold_after = check_non_negative('hold_after', hold_after)
    if window is None:
        window = 2.0 * math.pi * math.sqrt((max(l0, l1) + lever) / gravity)
    window = check_positive('window', window)
    drive = _Drive(forcing, force, gravity, lever, l0)
    rigs = _rigs(given, frozen, force, o, grid, drive)
    data, t_hoist_end = _run(rigs, drive, o, hold_after, _hoist_steps(o, hold_after),
                             progress)
    tt = data[:, 0]
    payload_index = 1 if crane.reduce().payload_on_body2 else 0
    payload = np.stack([data[:, 4], data[:, 6 + payload_index], data[:, 8 + payload_index]])
    absorber = np.stack([np.zeros(len(tt)), data[:, 7 - payload_index],
                         data[:, 9 - payload_index]])
    qs = None
    if reference and forcing != 'free':
        lengths = np.linspace(l0, l1, QUASI_STATIC_POINTS)
        qs = quasi_static(crane, frozen, mode, force, lengths, forcing, force.frequency)
    return DescentResult(
        t=tt, cable_length=data[:, 1], hoist_speed=data[:, 2], frequency=data[:, 3],
        payload=payload, absorber=absorber,
        payload_envelope=np.stack([amplitude.peak_envelope(tt, row, window)
                                   for row in payload]),
        absorber_envelope=np.stack([amplitude.peak_envelope(tt, row, window)
                                    for row in absorber]),
        geometry=data[:, 10], geometry_target=data[:, 11], damping=data[:, 12],
        frozen_geometry=float(getattr(frozen.absorber, field_name)),
        frozen_damping=float(frozen.absorber.damping), geometry_name=field_name,
        cranes={'frozen': frozen, 'retuned_end': rigs[1].crane}, mode=mode, forcing=forcing,
        force_amplitude=float(force.amplitude if forcing != 'free' else 0.0),
        start_length=l0, end_length=l1, speed=o['speed'], acceleration=o['acceleration'],
        mass_speed=o['mass_speed'], length_step=o['length_step'],
        t_hoist_end=float(t_hoist_end), window=window, retunes=grid.retunes,
        retune_failures=grid.failures, quasi_static=qs,
        elapsed=time.perf_counter() - began, notes=tuple(grid.errors))


__all__ = ['DEFAULT_ACCELERATION', 'DEFAULT_LENGTH_ORIGIN', 'DEFAULT_LENGTH_STEP',
           'DEFAULT_MASS_SPEED', 'DEFAULT_SPEED', 'DescentResult', 'FORCINGS', 'QuasiStatic',
           'STARTS', 'VARIANTS', 'descent', 'quasi_static']
