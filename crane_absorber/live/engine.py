"""
The live simulation engine that the ROS node drives; no ROS in here.

One :class:`LiveSim` holds a :class:`~crane_absorber.live.rig.CraneRig` (the crane with its
absorber, the baseline without absorber under exactly the same inputs, the hoist, the
absorber geometry and its retuning as the cable pays out), amplitude estimators, and a queue
of validated commands that are applied *between* sub-steps. The settings are described in
:data:`~crane_absorber.live.settings.SETTINGS`; the node declares its ROS parameters from that
table. A command is checked once, by :meth:`LiveSim.check`, against the settings as they will
be once every queued command has been applied, then queued (:meth:`LiveSim.queue`) and
applied at its sub-step boundary by changing only what it touches::

    sim = LiveSim({'absorber.kind': 'tri_pendulum', 'payload.mass': 5000.0})
    sim.submit({'hoist.target_length': 25.0})      # ParameterError if out of range
    sim.submit_input('external_force', (200.0, 0.0, 0.0))
    sim.run(200)                                   # 200 sub-steps of sim.step seconds
    sim.telemetry().payload_amplitude              # rad

Determinism: the trajectory depends only on the settings, the commands and the simulated
times at which they take effect (a command submitted with ``at=t`` acts at the first sub-step
boundary at or after ``t``; without ``at``, at the next boundary), never on how the sub-steps
are grouped into :meth:`LiveSim.run` calls.

Coordinates of the outputs follow REP 103 relative to the suspension point: x forward (the
swing plane's +x, the model's positive angle), y left (out of plane: always 0 with the planar
model), z up.

``model.spatial`` (read-only) selects the spatial model
(:class:`~crane_absorber.live.spatial_rig.SpatialRig`): the payload and absorber swing in both
horizontal axes; the y components of the external force and of the suspension acceleration,
and the bridge's acceleration, act; the telemetry has the out-of-plane angles, the payload's
y, and the swing radius as the amplitude. Its model axes are x, y, z down, so REP 103's y and
z are the model's -y and -z.

The names of :mod:`~crane_absorber.live.settings`, :mod:`~crane_absorber.live.hoist`,
:mod:`~crane_absorber.live.pacing`, :mod:`~crane_absorber.live.outputs` and
:mod:`~crane_absorber.live.rig` that callers used to import from here are re-exported.
"""

from collections import Counter, deque
import heapq
import math
import time

from crane_absorber import amplitude
from crane_absorber import cases
from crane_absorber import dynamics
from crane_absorber import errors
from crane_absorber.errors import DivergenceError, ParameterError
from crane_absorber.live import outputs
from crane_absorber.live import settings as table
from crane_absorber.live.checks import CommandChecks, REASON_LIMIT  # noqa: F401 (re-exported)
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.outputs import Geometry, Telemetry
from crane_absorber.live.pacing import Pacer, RateMeter
from crane_absorber.live.retune import RetuneGrid, RetuneWorker
from crane_absorber.live.rig import CraneRig, ERROR, GEOMETRY_EVERY, OK, rest_state, WARN
from crane_absorber.live.settings import (
    build_crane, check_consistency, check_stamp, check_value, complete_settings,
    default_settings, ESTIMATORS, Setting, SETTINGS, SETTINGS_BY_NAME, settings_for_kind,
    TUNING_MODES)
from crane_absorber.live.spatial_rig import radius_and_axes, SpatialRig, swing_radius
from crane_absorber.live.travel import Travel
from crane_absorber.spatial import model as spatial_model

AMPLITUDE_SAMPLE_PERIOD = 0.01
"""The amplitude estimators sample the swing about this often, s (whole sub-steps): 100 Hz
keeps a peak within cos(pi f / 100 Hz) of the true one, 0.2 % for a 2 Hz absorber."""

EPS_T = 1e-9
"""Tolerance of a command's time against a sub-step boundary, s."""

INPUT_LIMITS = {'external_force': ('limits.external_force', 'N'),
                'suspension_acceleration': ('limits.suspension_acceleration', 'm/s^2')}
"""The inputs of :meth:`LiveSim.submit_input` with the setting that bounds each, and unit."""

HOIST_LIMITS = ('hoist.max_speed', 'hoist.max_acceleration')
"""Settings applied to the hoist controller as they are."""

TRAVEL_LIMITS = ('trolley.max_speed', 'trolley.max_acceleration', 'bridge.max_speed',
                 'bridge.max_acceleration', 'travel.command_timeout')
"""Settings applied to the trolley and bridge as they are."""

_RADIUS_MARGIN = 1.0 - 1e-9
"""Below ``limits.max_swing_angle`` times this, |th1| + |ps1| clears the swing radius."""


def _estimator(kind, window):
    """Return a fresh amplitude estimator of ``kind`` ('peak' or 'rms') over ``window`` s."""
    if kind == 'rms':
        return amplitude.RmsEnvelope(window)
    return amplitude.PeakEnvelope(window)


class LiveSim(CommandChecks):
    """
    A crane with absorber, its baseline and their inputs, advanced in fixed sub-steps.

    Parameters
    ----------
    settings : dict, optional
        Settings by name (see :data:`~crane_absorber.live.settings.SETTINGS`); missing ones
        take their defaults.
    retune : callable, optional
        ``retune(crane, mode, cable_length) -> Crane`` (default
        :func:`crane_absorber.tuning.retune`); tests inject their own.
    clock : callable, optional
        Monotonic wall clock for diagnostics hold times (default :func:`time.monotonic`);
        it never affects the trajectory.
    checked : bool
        Every given value was checked by :func:`~crane_absorber.live.settings.check_value`
        already (the node checks each parameter as it declares it); the cross checks run.
    background : bool
        False (default): a retune value is computed when it is needed and the caller waits
        (deterministic: the trajectory depends only on the simulated times). True (the node
        on the wall clock): after the start, which still waits for its first tuning, retune
        values are computed on a worker thread; meanwhile the absorber keeps its last tuning
        and :meth:`check` refuses a retune mode only for a failure it already knows (one
        found later holds the absorber and is reported as a retune failure). Call
        :meth:`close` to end the worker.

    Raises
    ------
    ParameterError
        Invalid or inconsistent settings.

    """

    DIVERGENCE_HOLD = 10.0
    """Wall-clock seconds during which diagnostics report ERROR after a divergence."""

    def __init__(self, settings=None, retune=None, clock=time.monotonic, checked=False,
                 background=False):
        """Check the settings and build the model at rest, t = 0."""
        settings = complete_settings(settings, checked)
        built = check_consistency(settings)
        self.settings = settings
        self.pending = dict(settings)
        self.kind = settings['absorber.kind']
        self._grid = RetuneGrid(retune)
        self._clock = clock
        self.rejected = Counter()
        self.last_reasons = {}
        self.last_rejection = ''
        self.divergences = 0
        self.baseline_divergences = 0
        self.last_divergence = ''
        self._divergence_wall = -math.inf
        self.events = deque(maxlen=100)
        self.changed_by_sim = {}
        self._queue = []
        self._seq = 0
        self._diag_rejected = 0
        self._rig = None
        self.steps = 0
        self.spatial = settings['model.spatial']
        self._suspension_input = (0.0, 0.0, 0.0) if self.spatial else (0.0, 0.0)
        self._force_input = (0.0, 0.0, 0.0)
        self._travel = Travel(*self._travel_limits(settings))
        self.travel_clamped = 0
        self._restart(built)
        if background:
            self._grid.worker = RetuneWorker()
            self._grid.background = True

    def close(self):
        """End the background retune worker, if any (the simulation itself goes on)."""
        if self._grid.worker is not None:
            self._grid.worker.close()

    @property
    def retune_worker(self):
        """Return the :class:`~crane_absorber.live.retune.RetuneWorker` (None: none)."""
        return self._grid.worker

    # -- commands ----------------------------------------------------------------------------

    def _push(self, at, kind, data):
        """Queue a command of ``kind`` for the boundary at ``at`` (s; None: the next one)."""
        at = self.t if at is None else float(at)
        heapq.heappush(self._queue, (at, self._seq, kind, data))
        self._seq += 1

    def submit(self, changes, at=None):
        """
        Validate setting changes and queue them for the step boundary at ``at`` (s).

        Returns the converted changes; raises :class:`ParameterError` (nothing queued).
        Setting changes take effect at the first sub-step boundary at or after ``at``
        (default: the next one); the :attr:`settings` dict shows them from then on.
        """
        checked = self.check(changes)
        self.queue(checked, at)
        return checked

    def queue(self, checked, at=None):
        """
        Queue changes that :meth:`check` returned, without checking them again.

        Nothing else may be queued between the check and this call (the check was against
        :attr:`pending`, which this call updates).
        """
        if checked:
            self._push(at, 'settings', checked)
            self.pending.update(checked)

    def submit_input(self, name, vector, at=None):
        """
        Queue an input on the payload or of the suspension point.

        ``'external_force'`` (Fx, Fy, Fz) N on the payload or ``'suspension_acceleration'``
        (ax, ay, az) m/s^2 of the suspension point, REP 103 axes (z up); y is out of the
        swing plane: ignored by the planar model, acting in the spatial one. Raises
        :class:`ParameterError` for non-finite components or a magnitude above
        ``limits.<name>``.
        """
        if name not in INPUT_LIMITS:
            raise ParameterError('input', name, 'one of ' + ', '.join(map(repr, INPUT_LIMITS)))
        try:
            x, y, z = (float(v) for v in vector)
        except (TypeError, ValueError):
            raise ParameterError(name, vector, 'three numbers (x, y, z)') from None
        for axis, value in zip('xyz', (x, y, z)):
            if not math.isfinite(value):
                raise ParameterError(f'{name}.{axis}', value, 'a finite number')
        limit_name, unit = INPUT_LIMITS[name]
        limit = self.settings[limit_name]
        magnitude = math.hypot(x, y, z)       # no overflow: 1e300 N is 1e300 N
        if magnitude > limit:
            raise ParameterError(name, (x, y, z), f'a magnitude <= {limit_name} = {limit:g} '
                                                  f'{unit} (got {magnitude:.6g} {unit})')
        self._push(at, name, (x, y, z) if self.spatial else (x, z))

    def submit_travel(self, vx, vy, at=None):
        """
        Queue a velocity command of the trolley (``vx``, along x) and bridge (``vy``), m/s.

        Raises :class:`ParameterError` for a non-finite component. A speed beyond
        ``trolley.max_speed`` / ``bridge.max_speed`` is held to the limit (counted in
        :attr:`travel_clamped`). The command holds for ``travel.command_timeout`` s.
        """
        speeds = []
        for name, value in (('suspension/cmd_vel.linear.x', vx),
                            ('suspension/cmd_vel.linear.y', vy)):
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(name, value, 'a finite speed, m/s') from None
            if not math.isfinite(value):
                raise ParameterError(name, value, 'a finite speed, m/s')
            speeds.append(value)
        s = self.settings
        if abs(speeds[0]) > s['trolley.max_speed'] or abs(speeds[1]) > s['bridge.max_speed']:
            self.travel_clamped += 1
        self._push(at, 'travel', tuple(speeds))

    def set_measured_length(self, length, at=None):
        """
        Queue a measured effective cable length (m), the source of ``tuning.source: measured``.

        Raises :class:`ParameterError` for a length that is not finite and positive.
        """
        self._push(at, 'measured_length', errors.check_positive('measured length', length,
                                                                'm'))

    @property
    def measured_length(self):
        """Return the measured effective cable length in use, m (None: none yet)."""
        return self._rig.measured_length

    def reset(self, at=None):
        """Queue a restart from the initial state (t = 0, settings kept)."""
        self._push(at, 'reset', None)

    def _apply_due(self):
        """Apply every queued command due at the current boundary, in order."""
        t = self.t
        queue = self._queue
        rig = self._rig
        while queue and queue[0][0] <= t + EPS_T:
            _, _, kind, data = heapq.heappop(queue)
            if kind == 'settings':
                self._apply_settings(data)
            elif kind == 'external_force' and self.spatial:
                self._force_input = data
                rig.set_inputs(ext_force=(data[0], -data[1], -data[2]))   # model: y, z down
            elif kind == 'external_force':
                rig.set_inputs(ext_force=(data[0], -data[1]))    # y of the model points down
            elif kind == 'suspension_acceleration':
                self._suspension_input = data           # (a_x, a_up) or (a_x, a_y, a_up)
                rig.set_inputs(suspension_accel=self._suspension_total())
            elif kind == 'travel':
                self._travel.command(data[0], data[1], t)
            elif kind == 'measured_length':
                rig.set_measured_length(data)
            elif kind == 'reset':
                self._restart()
                return

    def _apply_settings(self, changes):
        """Apply checked setting changes, touching only what they change."""
        old = self.settings
        self.settings = s = dict(old, **changes)
        hoist = self._rig.hoist
        if 'hoist.target_length' in changes:
            hoist.target = s['hoist.target_length']
        if any(n in changes for n in HOIST_LIMITS):
            hoist.max_speed = s['hoist.max_speed']
            hoist.max_acceleration = s['hoist.max_acceleration']
        if any(n in changes for n in TRAVEL_LIMITS):
            self._travel.set_limits(*self._travel_limits(s))
        if any(n in changes for n in ('amplitude.window', 'amplitude.estimator')):
            self._new_estimators()
        if 'limits.max_swing_angle' in changes:
            self._max_swing = s['limits.max_swing_angle']
        if table.touches_crane(n for n in changes if n != 'absorber.locked'):
            self._configure_rig()
            self._rig.set_crane(*table.build_crane(s))
        if 'absorber.locked' in changes and changes['absorber.locked'] != self._rig.locked:
            self._rig.set_locked(changes['absorber.locked'])
            if changes['absorber.locked']:
                self._rig.lock_rates()

    # -- model -------------------------------------------------------------------------------

    def _configure_rig(self):
        """Hand the retune mode, its grid and the mass speed of the settings to the rig."""
        s, rig = self.settings, self._rig
        rig.mode = s['tuning.mode']
        rig.source = s['tuning.source']
        rig.length_step = s['tuning.length_step']
        rig.length_origin = s['hoist.min_length']
        rig.mass_speed = s['tuning.mass_speed']
        rig.mass_acceleration = s['tuning.mass_acceleration']
        if self.spatial:
            rig.force_heading = -s['force.heading']      # REP 103 (towards +y) to the model

    @staticmethod
    def _travel_limits(s):
        return ((s['trolley.max_speed'], s['trolley.max_acceleration']),
                (s['bridge.max_speed'], s['bridge.max_acceleration']),
                s['travel.command_timeout'])

    def _suspension_total(self):
        """Return the suspension acceleration the model feels: the input plus the travel's."""
        if self.spatial:                 # the bridge too; the model's y is REP 103's -y
            ax, ay, aup = self._suspension_input
            return (ax + self._travel.trolley.acceleration,
                    -(ay + self._travel.bridge.acceleration), aup)
        ax, aup = self._suspension_input
        return (ax + self._travel.trolley.acceleration, aup)

    def _restart(self, built=None):
        """
        Build the model from the settings at rest, t = 0; re-time the queued commands.

        ``built``: the ``(crane, force)`` of the settings, when the caller has it. The
        trolley and bridge stand still at the origin again.
        """
        s = self.settings
        self._travel.reset()
        hoist = HoistController(s['payload.cable_length'], s['hoist.max_speed'],
                                s['hoist.max_acceleration'])
        hoist.target = s['hoist.target_length']
        crane, force = built or table.build_crane(s)
        old = self._rig
        common = {'step': s['step'], 'mode': s['tuning.mode'], 'grid': self._grid,
                  'length_step': s['tuning.length_step'],
                  'length_origin': s['hoist.min_length'],
                  'mass_speed': s['tuning.mass_speed'],
                  'mass_acceleration': s['tuning.mass_acceleration'], 'events': self.events,
                  'source': s['tuning.source']}
        if self.spatial:                 # headings: REP 103 (towards +y) to the model's
            self._rig = SpatialRig(
                crane, force, hoist, heading=-s.get('absorber.heading', 0.0),
                second_unit=s.get('absorber.second_unit', False),
                force_heading=-s['force.heading'],
                state=SpatialRig.rest_state(s['payload.initial_angle']), **common)
        else:
            self._rig = CraneRig(
                crane, force, hoist, state=rest_state(s['payload.initial_angle']),
                locked=s.get('absorber.locked', False), **common)
        self._rig.set_inputs(suspension_accel=self._suspension_total())
        if old is not None and old.measured_length is not None:   # a measurement outlives
            self._rig.set_measured_length(old.measured_length)       # a reset
        if old is not None:          # the counts run over restarts
            self._rig.retune_failures += old.retune_failures
            self._rig.geometry_stalls += old.geometry_stalls
        self._h = self._rig.h
        self._max_swing = s['limits.max_swing_angle']
        self._sample_every = max(1, int(round(AMPLITUDE_SAMPLE_PERIOD / self._h)))
        self._until_sample = self._sample_every
        self._new_estimators()
        self.max_angle_rate = 0.0
        # Commands queued before the restart act at once in the new timeline.
        self._queue = [(0.0, seq, kind, data) for _, seq, kind, data in self._queue]
        heapq.heapify(self._queue)

    def _new_estimators(self):
        """Start the amplitude estimators afresh (three, and four per-axis ones in space)."""
        kind, window = self.settings['amplitude.estimator'], self.settings['amplitude.window']
        self._est_payload = _estimator(kind, window)
        self._est_absorber = _estimator(kind, window)
        self._est_baseline = _estimator(kind, window)
        if self.spatial:
            self._est_axes = tuple(_estimator(kind, window) for _ in range(4))

    # -- stepping ----------------------------------------------------------------------------

    @property
    def t(self):
        """Return the simulated time, s."""
        return self._rig.t

    @property
    def step(self):
        """Return the fixed sub-step, s."""
        return self._h

    @property
    def rig(self):
        """Return the :class:`~crane_absorber.live.rig.CraneRig` this simulation steps."""
        return self._rig

    def run(self, n):
        """Take ``n`` sub-steps, applying due commands between them; return ``n``."""
        for _ in range(int(n)):
            self._step_once()
        return int(n)

    def run_for(self, duration):
        """Take the whole sub-steps that fit in ``duration`` simulated seconds."""
        return self.run(int(math.floor(duration / self._h + 1e-9)))

    def run_budget(self, budget, timer=time.perf_counter, chunk=20):
        """Take sub-steps in chunks until ``budget`` seconds of ``timer`` have passed."""
        deadline = timer() + budget
        done = 0
        while True:
            done += self.run(chunk)
            if timer() >= deadline:
                return done

    def _step_once(self):
        """Take one sub-step between two rounds of due commands; sample the amplitudes."""
        queue = self._queue
        if queue and queue[0][0] <= self._rig.t + EPS_T:
            self._apply_due()
        rig = self._rig
        travel = self._travel
        moving = not travel.idle
        if moving:
            before = travel.acceleration
            travel.plan(self._h, rig.t)
            if travel.acceleration != before:
                rig.set_inputs(suspension_accel=self._suspension_total())
        try:
            failure = rig.step()
        except DivergenceError as exc:
            self._diverged(str(exc))
            return
        if moving:
            travel.advance(self._h)
        if failure is not None:
            self.baseline_divergences += 1
            self.events.append((WARN, f'baseline (no absorber) diverged, reset: {failure}'))
            self._est_baseline.reset()
        self.steps += 1
        t = rig.t
        if queue and queue[0][0] <= t + EPS_T:
            self._apply_due()
            rig = self._rig
            t = rig.t
        x = rig.state
        if self.spatial:
            # The swing radius is at most |th1| + |ps1| (two rotations): computed only near
            # the limit (the margin keeps the verdict of the exact radius, rounding and all).
            if abs(x[0]) + abs(x[1]) > self._max_swing * _RADIUS_MARGIN:
                th1 = swing_radius(x[0], x[1])
            else:
                th1 = 0.0
            rate = max(abs(x[4]), abs(x[5]), abs(x[6]), abs(x[7]))
        else:
            th1 = x[0]
            rate = abs(x[2]) if abs(x[2]) > abs(x[3]) else abs(x[3])
        if abs(th1) > self._max_swing:
            self._diverged(f'cable angle {th1:.4g} rad beyond limits.max_swing_angle = '
                           f'{self._max_swing} rad at t = {t:.6g} s')
            return
        if rate > self.max_angle_rate:
            self.max_angle_rate = rate
        self._until_sample -= 1
        if self._until_sample > 0:
            return
        self._until_sample = self._sample_every
        self._sample(t, x)

    def _sample(self, t, x):
        """Feed the amplitude estimators with the swing angles at time ``t``."""
        if self.spatial:
            self._sample_spatial(t, x)
            return
        tb = self._rig.two_body
        if tb.payload_on_body2:
            self._est_payload.update(t, x[1])
            self._est_absorber.update(t, x[0])
        else:
            self._est_payload.update(t, x[0])
            if tb.has_body2:
                self._est_absorber.update(t, x[1])
        self._est_baseline.update(t, self._rig.baseline_state[0])

    def _sample_spatial(self, t, x):
        """Feed the estimators: swing radii, and the payload's and baseline's axis angles."""
        rig = self._rig
        tb = rig.two_body
        if tb.payload_on_body2:                    # Case I: the payload hangs on body 2
            payload = (x[2], x[3])
            self._est_absorber.update(t, swing_radius(x[0], x[1]))
        else:
            payload = (x[0], x[1])
            if tb.has_body2:
                if rig.crane.kind == 'tri_pendulum':   # a unit's angle in its plane
                    self._est_absorber.update(
                        t, max(abs(x[2]), abs(x[3])) if rig.second_unit else abs(x[2]))
                else:
                    self._est_absorber.update(t, swing_radius(x[2], x[3]))
        radius, ax, ay = radius_and_axes(*payload)
        self._est_payload.update(t, radius)
        base = rig.baseline_state
        radius, bx, by = radius_and_axes(base[0], base[1])
        self._est_baseline.update(t, radius)
        est = self._est_axes
        est[0].update(t, ax)
        est[1].update(t, -ay)                      # REP 103's y
        est[2].update(t, bx)
        est[3].update(t, -by)

    def _diverged(self, reason):
        """Back to a safe state: at rest, hoist stopped, inputs cleared, ERROR reported."""
        rig = self._rig
        hoist = rig.hoist
        self.divergences += 1
        self._divergence_wall = self._clock()
        t = rig.t
        self.last_divergence = f'at t = {t:.6g} s: {reason}'
        self.events.append((ERROR, f'simulation diverged {self.last_divergence}; reset to rest '
                                   f'at cable length {hoist.length:.3f} m, external '
                                   'force and suspension acceleration cleared, hoist, '
                                   'trolley and bridge stopped'))
        hoist.stop()
        self.settings = dict(self.settings, **{'hoist.target_length': hoist.length})
        self.pending['hoist.target_length'] = hoist.length
        self.changed_by_sim['hoist.target_length'] = hoist.length
        self._suspension_input = (0.0, 0.0, 0.0) if self.spatial else (0.0, 0.0)
        self._force_input = (0.0, 0.0, 0.0)
        self._travel.stop()
        rig.set_inputs(rig.ZERO_INPUT, rig.ZERO_INPUT)
        rig.refresh(t)
        rig.reset(rig.rest_state(0.0), t=t)
        self._new_estimators()

    # -- outputs -----------------------------------------------------------------------------

    def telemetry(self):
        """Return the current :class:`Telemetry`."""
        if self.spatial:
            return self._spatial_telemetry()
        rig = self._rig
        x = rig.state
        tb = rig.two_body
        if tb.payload_on_body2:
            payload, absorber = (x[1], x[3]), (x[0], x[2])
        else:
            payload = (x[0], x[2])
            absorber = (x[1], x[3]) if tb.has_body2 else (0.0, 0.0)
        hoist = rig.hoist
        px, py = dynamics.payload_position(x, tb, hoist.length)
        amplitude, base = self._est_payload.value, self._est_baseline.value
        return Telemetry(rig.t, payload[0], payload[1], absorber[0], absorber[1],
                         hoist.length, hoist.speed, (px, -py),
                         amplitude, self._est_absorber.value, base,
                         payload_axes=(amplitude, 0.0 * amplitude),   # the plane is x-z
                         baseline_axes=(base, 0.0 * base))

    def _spatial_telemetry(self):
        """Return the :class:`Telemetry` of the spatial model (REP 103 signs)."""
        rig = self._rig
        x = rig.state
        tb = rig.two_body
        if tb.payload_on_body2:
            payload, absorber = (2, 3), (0, 1)
        else:
            payload, absorber = (0, 1), (2, 3)
        hoist = rig.hoist
        length = hoist.length
        e1 = spatial_model.cable_direction(x[0], x[1])
        position = (length * e1[0], length * e1[1], length * e1[2])
        if tb.payload_on_body2:
            e2 = spatial_model.cable_direction(x[2], x[3])
            lever = rig.lever
            position = (position[0] + lever * e2[0], position[1] + lever * e2[1],
                        position[2] + lever * e2[2])
        i, j = payload
        if tb.has_body2:
            a, b = absorber
            absorber_values = (x[a], x[a + 4], 0.0 - x[b], 0.0 - x[b + 4])
        else:
            absorber_values = (0.0, 0.0, 0.0, 0.0)
        est = self._est_axes
        return Telemetry(rig.t, x[i], x[i + 4], absorber_values[0], absorber_values[1],
                         length, hoist.speed, (position[0], -position[2]),
                         self._est_payload.value, self._est_absorber.value,
                         self._est_baseline.value, 0.0 - x[j], 0.0 - x[j + 4],
                         absorber_values[2], absorber_values[3], 0.0 - position[1],
                         (est[0].value, est[1].value),
                         (est[2].value, est[3].value))

    def geometry(self):
        """Return the current :class:`Geometry` (REP 103 points: (x, z) m, in space (x, y, z))."""
        rig = self._rig
        if self.spatial:
            return outputs.spatial_points(rig.crane, rig.two_body, rig.state,
                                          rig.hoist.length, rig.params)
        return outputs.crane_points(rig.crane, rig.two_body, rig.state, rig.hoist.length)

    @property
    def absorber_state(self):
        """Return the absorber fields in use now (geometry possibly moving), as a dict."""
        rig = self._rig
        a = rig.crane.absorber
        out = {f: getattr(a, f) for f in cases.ABSORBER_FIELDS[self.kind]}
        out.update(rig.geometry)          # where the masses are this sub-step
        return out

    @property
    def target_geometry(self):
        """Return the absorber geometry the masses move towards, as a dict (m)."""
        return self._rig.target

    @property
    def geometry_moving(self):
        """Return True while absorber masses move towards a new geometry."""
        return self._rig.geometry_moving

    @property
    def hoist(self):
        """Return the :class:`HoistController` (command it with ``hoist.target_length``)."""
        return self._rig.hoist

    @property
    def locked(self):
        """Return True while the absorber is locked rigid to the payload."""
        return self._rig.locked

    @property
    def retunes(self):
        """Return how many grid values of the retune mode were computed so far."""
        return self._grid.retunes

    @property
    def retune_waiting(self):
        """Return True while the absorber keeps its tuning until a background value is ready."""
        return self._rig.waiting and self.settings['tuning.mode'] != 'manual'

    @property
    def retune_failures(self):
        """Return how many retune updates found no answer (the absorber was held)."""
        return self._rig.retune_failures

    @property
    def last_retune_error(self):
        """Return why the last retune update failed ('' after a success)."""
        return self._rig.last_retune_error

    @property
    def geometry_stalls(self):
        """Return how many geometry moves were held because the geometry was not valid."""
        return self._rig.geometry_stalls

    @property
    def inputs(self):
        """Return the external force (Fx, Fz) N and suspension acceleration (ax, az) m/s^2."""
        rig = self._rig
        if self.spatial:
            return {'external_force': self._force_input,
                    'suspension_acceleration': self._suspension_input}
        return {'external_force': (rig.ext_force[0], 0.0 - rig.ext_force[1]),
                'suspension_acceleration': self._suspension_input}

    @property
    def travel(self):
        """Return the :class:`~crane_absorber.live.travel.Travel` (trolley and bridge)."""
        return self._travel

    @property
    def state(self):
        """Return the main model's state: th1, th2 (rad) and their rates (rad/s)."""
        return self._rig.state

    @property
    def baseline_state(self):
        """Return the baseline model's state (its th1 and th1' matter)."""
        return self._rig.baseline_state

    def reduction(self):
        """Return 1 - payload amplitude / baseline amplitude (nan until both are known)."""
        tel = self.telemetry()
        if not (tel.baseline_amplitude > 0.0):
            return math.nan
        return 1.0 - tel.payload_amplitude / tel.baseline_amplitude

    def status_line(self, achieved_rtf=math.nan):
        """
        Return one line for the console: amplitudes, reduction, cable, real-time factor.

        Then the tuning mode and the absorber's tuning in use, and, while the baseline
        still builds up (:func:`.outputs.baseline_note`), a note saying so.
        """
        tel = self.telemetry()
        deg = 180.0 / math.pi
        reduction = self.reduction()
        s = self.settings
        parts = [f't = {tel.t:8.1f} s | payload swing {tel.payload_amplitude * deg:6.2f} deg '
                 f'(no absorber {tel.baseline_amplitude * deg:6.2f} deg, reduction '
                 f'{reduction * 100.0:5.1f} %) | absorber {tel.absorber_amplitude * deg:6.2f} '
                 f'deg | cable {tel.cable_length:6.2f} m | RTF {achieved_rtf:6.2f}']
        if self.kind != 'none':
            parts.append(outputs.tuning_text(s['tuning.mode'], self.absorber_state))
        parts.append(outputs.baseline_note(
            outputs.baseline_time_constant(self._rig.crane), tel.t,
            s['force.amplitude'] > 0.0 and s['force.frequency'] > 0.0,
            s['real_time_factor']))
        return ' | '.join(p for p in parts if p)

    def diagnostics(self, loop=None):
        """
        Return the diagnostic statuses as (name, level, message, [(key, value), ...]).

        Parameters
        ----------
        loop : dict, optional
            Loop figures the driver measures (real-time factor achieved, overruns, tick
            times...), reported in the 'simulation' status; the keys 'level' and 'message',
            if present, set that status's level and message.

        """
        tel = self.telemetry()
        total = sum(self.rejected.values())
        fresh = total - self._diag_rejected
        self._diag_rejected = total
        recent = self._clock() - self._divergence_wall < self.DIVERGENCE_HOLD
        return [outputs.simulation_status(self, tel, loop),
                outputs.inputs_status(self, tel, fresh),
                outputs.amplitude_status(self, tel),
                outputs.numerics_status(self, recent),
                outputs.tuning_status(self)]


__all__ = ['AMPLITUDE_SAMPLE_PERIOD', 'build_crane', 'check_consistency', 'check_stamp',
           'check_value', 'complete_settings', 'CraneRig', 'default_settings', 'ERROR',
           'ESTIMATORS', 'GEOMETRY_EVERY', 'Geometry', 'HoistController', 'LiveSim', 'OK',
           'Pacer', 'RateMeter', 'Setting', 'SETTINGS', 'SETTINGS_BY_NAME',
           'settings_for_kind', 'Telemetry', 'TUNING_MODES', 'WARN']
