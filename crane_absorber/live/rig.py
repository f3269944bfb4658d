"""
The crane on its hoist, stepped in fixed sub-steps: the one time-domain engine.

A :class:`CraneRig` holds a crane with its absorber and, optionally, the same crane without
absorber (its baseline, the payload alone at the same distance under the same inputs), one
:class:`~crane_absorber.live.hoist.HoistController`, and the absorber geometry moving at a
bounded speed towards its target: the geometry as set, or what a retune mode sets at the
current cable length (:class:`~crane_absorber.live.retune.RetuneGrid`). The live engine
(:class:`crane_absorber.live.engine.LiveSim`) and the offline descent
(:func:`crane_absorber.studies.descent.descent`) drive the same public API::

    rig = CraneRig(crane, force, HoistController(20.0, 0.5, 0.3), step=0.005,
                   mode='den_hartog', grid=RetuneGrid())
    rig.hoist.target = 30.0
    rig.step()                       # one sub-step
    rig.state, rig.crane.absorber    # rad and rad/s; the absorber in use now

The absorber masses move like the cable: each geometry field (:data:`crane_absorber.cases.
GEOMETRY_FIELDS`) has its own drive, a :class:`~crane_absorber.live.hoist.HoistController`
bounded by ``mass_speed`` and ``mass_acceleration``, whose acceleration is constant over a
sub-step. While they move, each sub-step hands the model body 2's S, J and their rates S', S'',
J', J'' at the step's start (:func:`crane_absorber.model.body2_motion`), so the equations carry
the terms of moving masses (docs/model.md, *Moving absorber masses*) and S, J change
continuously, not in jumps.

One sub-step, in this order: the mass drives plan their accelerations for the step; the hoist
plans its own; the crane (then the baseline) takes one RK4 step with the hoist's (l, l', l'')
and the masses' motion of that step; the hoist and the masses move; while hoisting, the retune
target follows the cable every :data:`GEOMETRY_EVERY` sub-steps and when the hoist arrives (a
retuned damping applies at once). When the masses arrive, the model is rebuilt at the new
geometry, still. The state (absolute angles and rates) carries over every change of the
model.

With a background grid (``RetuneGrid(worker=...)``, the live node on the wall clock) a retune
target that is not computed yet never makes a sub-step wait: the absorber keeps the target it
had (its last tuning, still moving towards it) and the rig asks again every
:data:`GEOMETRY_EVERY` sub-steps until the value is ready (:attr:`CraneRig.waiting`); while
hoisting, the grid lengths up to the hoist's target are queued ahead of need.
"""

from dataclasses import replace

from crane_absorber import cases
from crane_absorber import dynamics
from crane_absorber import integrate
from crane_absorber import model
from crane_absorber.errors import DivergenceError, ParameterError
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.retune import RETUNE_FAILURES, RetunePending

GEOMETRY_EVERY = 10
"""Sub-steps between two updates of the retune target while hoisting (and between two
refreshes of :attr:`CraneRig.crane`, the crane object the outputs draw, while masses move;
the dynamics get the masses' motion every sub-step)."""

MASS_ACCELERATION = 0.5
"""Default acceleration limit of the absorber masses along their arms, m/s^2 (at the default
0.05 m/s they reach full speed in 0.1 s, over 2.5 mm)."""

OK, WARN, ERROR = 0, 1, 2
"""Diagnostic levels, the values of diagnostic_msgs/DiagnosticStatus."""


_HOIST_FIELDS = ('length', 'length_rate', 'length_accel', 't_ref')
_HOIST_AT = {}


def with_hoist(p, length, rate, accel, t_ref):
    """
    Return ``p._replace(length=, length_rate=, length_accel=, t_ref=)``, without its cost.

    For the planar and the spatial parameters (the four hoist fields are adjacent in both);
    a sub-step of a moving hoist refreshes them twice, and ``_replace`` of a 26-field tuple
    costs about as much as the compiled RK4 step.
    """
    cls = type(p)
    at = _HOIST_AT.get(cls)
    if at is None:
        at = cls._fields.index(_HOIST_FIELDS[0])
        if cls._fields[at:at + 4] != _HOIST_FIELDS:
            raise TypeError(f'{cls.__name__}: the hoist fields are not adjacent')
        _HOIST_AT[cls] = at
    return cls._make(p[:at] + (length, rate, accel, t_ref) + p[at + 4:])


def rest_state(angle):
    """Return the state hanging still, the whole crane tilted rigidly by ``angle`` (rad)."""
    return (angle, angle, 0.0, 0.0)


class CraneRig:
    """
    A crane with absorber (and its baseline) on one hoist, advanced in fixed sub-steps.

    Parameters
    ----------
    crane : Crane
        The crane as set: its absorber geometry is the target in mode 'manual' and the crane
        a retune mode retunes.
    force : SideForce
        The harmonic side force on the payload.
    hoist : HoistController
        The hoist (its length is the cable length; the crane's own is not used).
    step : float
        RK4 sub-step, s.
    mode : str
        'manual' or a retune mode of :func:`crane_absorber.tuning.retune`.
    grid : RetuneGrid, optional
        Where a retune mode gets its targets (needed unless ``mode`` is 'manual').
    length_step, length_origin : float
        The retune grid, m.
    mass_speed : float
        Speed limit of the absorber geometry towards its target, m/s.
    mass_acceleration : float
        Acceleration limit of the absorber geometry, m/s^2.
    state : tuple
        Initial state of the crane and of the baseline, rad and rad/s.
    baseline : bool
        Step the baseline too.
    locked : bool
        The absorber locked rigid to the payload.
    snap : bool
        True: start with the geometry on its target; False: start with the crane's own and
        move towards the target (a retuned damping applies at once either way).
    events : list or deque, optional
        Where (level, message) events go: a retune failure, a geometry that is not valid.
    source : {'commanded', 'measured'}
        The cable length a retune mode tunes for: the hoist's, or :attr:`measured_length`
        (the effective length of a measured sway; the hoist's while it is None).

    Raises
    ------
    ParameterError
        The crane with its target geometry is not a valid crane.

    """

    ZERO_INPUT = (0.0, 0.0)
    """No extra force and no suspension acceleration, in the model's components."""

    def __init__(self, crane, force, hoist, *, step=integrate.DEFAULT_STEP, mode='manual',
                 grid=None, length_step=0.5, length_origin=5.0, mass_speed=0.05,
                 mass_acceleration=MASS_ACCELERATION, state=(0.0, 0.0, 0.0, 0.0),
                 baseline=True, locked=False, snap=True, events=None, source='commanded'):
        """Build the model at the hoist's length and time 0."""
        self.events = [] if events is None else events
        self.source = source
        self.measured_length = None
        self.grid = grid
        self.retune_failures = 0
        self.last_retune_error = ''
        self.geometry_stalls = 0
        self.waiting = False
        self._prefetched = None
        self.reference = crane
        self.force = force
        self.mode = mode
        self.length_step = length_step
        self.length_origin = length_origin
        self.mass_speed = mass_speed
        self.mass_acceleration = mass_acceleration
        self.locked = bool(locked)
        self.hoist = hoist
        self.ext_force = self.ZERO_INPUT
        self.suspension_accel = self.ZERO_INPUT
        self.crane = None
        self._main = self._base = None
        self.geometry = {}
        self.target = {}
        self.extra = {}
        self._drives = {}
        self._motion = None
        self._lever_motion = (0.0, 0.0)
        self._until_geometry = 0
        self.h = step
        self.set_crane(crane, force, snap=snap)
        self._main = self._new_stepper(self._p_main, state, step)
        self._base = self._new_baseline_stepper(self._p_base, state, step) if baseline else None
        self.h = self._main.step

    # -- the model ---------------------------------------------------------------------------

    @staticmethod
    def _new_stepper(params, state, step):
        """Return the integrator of one model (the planar RK4 stepper)."""
        return integrate.Stepper(params, state, step, 0.0)

    def _new_baseline_stepper(self, params, state, step):
        """Return the integrator of the baseline (the payload alone): the crane's kind."""
        return self._new_stepper(params, state, step)

    @staticmethod
    def rest_state(angle):
        """Return this model's state at rest, tilted rigidly by ``angle`` (rad)."""
        return rest_state(angle)

    def set_crane(self, crane, force=None, snap=False):
        """
        Take a new crane as set (and force): new target, rebuilt model, state kept.

        The geometry moves from where it is towards the new target (``snap``: jumps there).
        """
        self.reference = crane
        if force is not None:
            self.force = force
        fields = cases.GEOMETRY_FIELDS.get(crane.kind, ())
        held, held_extra = self.target, self.extra
        self.target = {f: getattr(crane.absorber, f) for f in fields}
        self.extra = {}
        if self.mode != 'manual' and not self.retune(rebuild=False):
            # No answer for the new crane here: hold the absorber where it was going.
            self.target.update({k: v for k, v in held.items() if k in self.target})
            self.extra = held_extra
        if snap:
            self.geometry = dict(self.target)
            self._motion = None
            self._lever_motion = (0.0, 0.0)
        elif set(self.geometry) != set(fields):
            self.geometry = {f: getattr(crane.absorber, f) for f in fields}
        self._sync_drives(keep_speed=not snap)
        self.rebuild()

    def retune(self, rebuild=True):
        """
        Set the target to what the retune mode sets at the current cable length.

        A retuned damping applies at once (the model is rebuilt when it changed). When the
        mode has no answer here the absorber is held where it is going, the failure counted
        (:attr:`retune_failures`, :attr:`last_retune_error`) and reported once as an event.
        Return True on success, False on a failure or while a background grid computes the
        value (:attr:`waiting`: the target is kept and asked for again later).
        """
        length = self.tuning_length()
        grid = self.grid
        if grid.background:
            self._prefetch()
        try:
            tuned = grid.target(self.reference, self.mode, length, self.length_step,
                                self.length_origin)
        except RetunePending:
            self.waiting = True
            return False
        except RETUNE_FAILURES as exc:
            self.waiting = False
            self.retune_failures += 1
            message = f'retune ({self.mode}) at l = {length:.3f} m failed: {exc}'
            if message != self.last_retune_error:
                self.events.append((WARN, message + '; absorber held'))
            self.last_retune_error = message
            return False
        self.waiting = False
        self.last_retune_error = ''
        target = {k: v for k, v in tuned.items() if k in self.target}
        extra = {k: v for k, v in tuned.items() if k not in self.target}
        self.target.update(target)
        if extra != self.extra:
            self.extra = extra
            if rebuild:
                self.rebuild()
        return True

    def tuning_length(self):
        """Return the cable length a retune mode tunes for now (see ``source``), m."""
        measured = self.measured_length
        if self.source == 'measured' and measured is not None:
            return measured
        return self.hoist.length

    def set_measured_length(self, length):
        """Take a measured effective cable length (m); retune from it when that is the source."""
        self.measured_length = float(length)
        if self.source == 'measured' and self.mode != 'manual':
            self.retune()

    def _prefetch(self):
        """Queue the grid lengths from here to the hoist's target, once per target."""
        hoist = self.hoist
        key = (self.reference, self.mode, hoist.target, self.length_step, self.length_origin)
        if key != self._prefetched:
            self._prefetched = key
            self.grid.prefetch(self.reference, self.mode, hoist.length, hoist.target,
                               self.length_step, self.length_origin)

    def rebuild(self):
        """
        Build the crane and its baseline from the crane as set and the current geometry.

        A geometry in motion that is not a valid absorber (e.g. h1 passing h2) is held
        where the last valid one was, counted in :attr:`geometry_stalls`.
        """
        fields = dict(self.geometry, **self.extra)
        reference = self.reference.absorber
        try:
            if all(getattr(reference, k) == v for k, v in fields.items()):
                crane = self.reference           # the crane as set (and validated)
            else:
                crane = self.reference.with_absorber(**fields)
        except ParameterError as exc:
            if self.crane is None:
                raise
            self._stall(fields, exc, {f: getattr(self.crane.absorber, f) for f in self.geometry})
            crane = self.reference.with_absorber(**dict(self.geometry, **self.extra))
        self._set_view(crane)
        self._masses = model.moving_masses(crane)
        self._dirty = True
        self.refresh(0.0 if self._main is None else self._main.t)

    def _set_view(self, crane):
        """Take ``crane`` as the crane in use (its reduced models and the payload's lever)."""
        self.crane = crane
        self.two_body = crane.reduce()
        self._base_two_body = crane.baseline().reduce()
        self.lever = self.two_body.payload_lever if self.two_body.payload_on_body2 else 0.0

    def _stall(self, fields, exc, held):
        """Hold the geometry at ``held``, the last valid one (a move made it invalid)."""
        self.geometry_stalls += 1
        self.events.append((WARN, f'absorber geometry {fields} is not valid, held: {exc}'))
        self.geometry = dict(held)
        self.target = dict(self.geometry)
        self._motion = None
        self._sync_drives(keep_speed=False)

    def _sync_drives(self, keep_speed=True):
        """One drive per geometry field, at the geometry (moving on at its speed, or still)."""
        drives = {}
        for name, value in self.geometry.items():
            old = self._drives.get(name)
            drive = HoistController(value, self.mass_speed, self.mass_acceleration)
            if keep_speed and old is not None and old.length == value:
                drive.speed = old.speed
            drives[name] = drive
        self._drives = drives

    def set_inputs(self, ext_force=None, suspension_accel=None):
        """Set the extra force (Fx, Fy down) N and the suspension acceleration (ax, aup)."""
        if ext_force is not None:
            self.ext_force = ext_force
        if suspension_accel is not None:
            self.suspension_accel = suspension_accel
        self._dirty = True

    def set_locked(self, locked):
        """Lock the absorber rigid to the payload (or free it), from the next sub-step."""
        self.locked = bool(locked)
        self._dirty = True
        self.refresh(self._main.t)

    def _make_params(self, t, length, rate, accel):
        """Return the (crane, baseline) parameters of the model for a step from ``t``."""
        main = dynamics.make_params(
            self.two_body, self.force, ext_force=self.ext_force,
            suspension_accel=self.suspension_accel, length=length, length_rate=rate,
            length_accel=accel, t_ref=t, locked=self.locked)
        base = dynamics.make_params(
            self._base_two_body, self.force, ext_force=self.ext_force,
            suspension_accel=self.suspension_accel, length=length + self.lever,
            length_rate=rate, length_accel=accel, t_ref=t)
        return main, base

    @staticmethod
    def _with_motion(p, motion, lever):
        """Return the crane's parameters ``p`` with body 2's motion and the payload's lever."""
        return dynamics.with_motion(p, motion)._replace(payload_lever=lever)

    def refresh(self, t):
        """Refresh both models' parameters for the step starting at ``t`` (s)."""
        hoist = self.hoist
        length, rate, accel = hoist.length, hoist.speed, hoist.acceleration
        motion = self._motion
        if self._dirty:
            self._p_main, self._p_base = self._make_params(t, length, rate, accel)
            self._dirty = False
        elif motion is None:
            self._p_main = with_hoist(self._p_main, length, rate, accel, t)
            self._p_base = with_hoist(self._p_base, length + self.lever, rate, accel, t)
        if motion is not None:
            # Masses moving: S, J and their rates of this step; in Case I the payload (body 2's
            # moving mass) is also the baseline's, at l + L2(t) below the suspension point.
            lever = self.lever
            lever_rate, lever_accel = self._lever_motion
            self._p_main = self._with_motion(with_hoist(self._p_main, length, rate, accel, t),
                                             motion, lever)
            self._p_base = with_hoist(self._p_base, length + lever, rate + lever_rate,
                                      accel + lever_accel, t)
        if self._main is not None:
            self._main.params = self._p_main
            if self._base is not None:
                self._base.params = self._p_base

    # -- stepping ----------------------------------------------------------------------------

    @property
    def t(self):
        """Return the simulated time, s."""
        return self._main.t

    @property
    def state(self):
        """Return the crane's state: th1, th2 (rad) and their rates (rad/s)."""
        return self._main.state

    @property
    def baseline_state(self):
        """Return the baseline's state (its th1 and th1' matter)."""
        return self._base.state

    @property
    def params(self):
        """Return the crane's :class:`~crane_absorber.dynamics.Params` of the current step."""
        return self._p_main

    @property
    def baseline_params(self):
        """Return the baseline's :class:`~crane_absorber.dynamics.Params` of the step."""
        return self._p_base

    @property
    def geometry_moving(self):
        """Return True while the absorber geometry moves towards its target."""
        return self.geometry != self.target or self._motion is not None

    def reset(self, state, baseline_state=None, t=None):
        """Restart the crane (and the baseline, default the same state) at time ``t``."""
        self._main.reset(state, t)
        if self._base is not None:
            self._base.reset(state if baseline_state is None else baseline_state, t)

    def reset_baseline(self, state):
        """Restart the baseline alone from ``state`` at the current time."""
        self._base.reset(state)

    def set_state(self, state):
        """Replace the crane's state (the baseline's is kept)."""
        self._main.state = state

    def step(self, drive=None):
        """
        Advance by one sub-step, in the order the module docstring gives.

        Parameters
        ----------
        drive : callable, optional
            Called as ``drive(t, cable_length)`` after the hoist has planned the step; it
            returns ``(force_frequency, force_phase)`` of the side force for this step (a
            force whose frequency follows the cable). Default: the side force as set.

        Returns
        -------
        DivergenceError or None
            The baseline's divergence (it was reset to rest), else None.

        Raises
        ------
        DivergenceError
            The crane's state ran away (it keeps the last good state; the hoist did not move).

        """
        # A new target sets the masses going at the next of every GEOMETRY_EVERY sub-steps (no
        # dictionary comparison per sub-step while they are still); once going they are
        # planned every sub-step.
        if self._until_geometry <= 0:
            self._until_geometry = GEOMETRY_EVERY
            moving = self._motion is not None or self.geometry != self.target
        else:
            moving = self._motion is not None
        self._until_geometry -= 1
        if moving:
            moving = self._plan_masses()
        hoist = self.hoist
        hoisting = hoist.moving
        main, base = self._main, self._base
        if hoisting:
            hoist.plan(self.h)
            self.refresh(main.t)
        elif self._dirty or moving:
            self.refresh(main.t)
        if drive is not None:
            frequency, phase = drive(main.t, hoist.length)
            main.params = self._p_main._replace(force_frequency=frequency, force_phase=phase)
            if base is not None:
                base.params = self._p_base._replace(force_frequency=frequency,
                                                    force_phase=phase)
        main.step_once()
        failure = None
        if base is not None:
            try:
                base.step_once()
            except DivergenceError as exc:
                base.reset(self.rest_state(0.0))
                failure = exc
        if moving:
            self._advance_masses()
        if hoisting:
            hoist.advance(self.h)
            if (self._until_geometry == 0 or not hoist.moving) and self.mode != 'manual':
                self.retune()            # the retune target follows the cable
        elif self.waiting and self._until_geometry == 0 and self.mode != 'manual':
            self.retune()                # a background value may be ready now
        return failure

    def _plan_masses(self):
        """
        Plan the mass drives for the next sub-step; return True while the masses move.

        Sets the body-2 motion of the step (S, J and their rates at its start) that
        :meth:`refresh` hands to the model. A move that would make the absorber invalid (e.g.
        h1 passing h2) stops the masses where they are (:attr:`geometry_stalls`).
        """
        h = self.h
        distance, rate, accel, end = {}, {}, {}, {}
        for name, drive in self._drives.items():
            drive.target = self.target[name]
            drive.max_speed = self.mass_speed
            drive.max_acceleration = self.mass_acceleration
            if drive.moving:
                drive.plan(h)
            else:
                drive.acceleration = 0.0
            distance[name], rate[name], accel[name] = drive.length, drive.speed, drive.acceleration
            # Where HoistController.advance puts it (the same arithmetic).
            end[name] = drive.length + (drive.speed * h + 0.5 * drive.acceleration * h * h)
        self.geometry = distance
        if not any(rate.values()) and not any(accel.values()):
            self._arrive()
            return False
        try:
            replace(self.reference.absorber, **end)   # the geometry at the step's end is valid
        except ParameterError as exc:
            self._stall(end, exc, distance)
            self.rebuild()
            return False
        self._motion = model.body2_motion(self._masses, distance, rate, accel)
        if self.two_body.payload_on_body2:       # Case I: the payload's drop is what moves
            self.lever = distance['payload_drop']
            self._lever_motion = (rate['payload_drop'], accel['payload_drop'])
        return True

    def _advance_masses(self):
        """Move the masses along the planned step; rebuild the still model when they arrive."""
        h = self.h
        for drive in self._drives.values():
            drive.advance(h)
        self.geometry = {name: drive.length for name, drive in self._drives.items()}
        if not any(drive.moving for drive in self._drives.values()):
            self._arrive()
        elif self._until_geometry == 0:
            # The crane object the outputs draw and report, every GEOMETRY_EVERY sub-steps.
            self._set_view(self.reference.with_absorber(**dict(self.geometry, **self.extra)))

    def _arrive(self):
        """Stop the masses: the model rebuilt at the geometry, without rates."""
        self._motion = None
        self._lever_motion = (0.0, 0.0)
        self.rebuild()

    def lock_rates(self):
        """Give both bodies the rigid rate with the same angular momentum (on locking)."""
        x = self._main.state
        if not self.two_body.has_body2:
            return
        m = dynamics.mass_matrix(x, self._p_main, self.t)
        momentum = (m[0, 0] + m[0, 1]) * x[2] + (m[1, 0] + m[1, 1]) * x[3]
        rate = momentum / (m[0, 0] + 2.0 * m[0, 1] + m[1, 1])
        self._main.state = (x[0], x[1], float(rate), float(rate))
