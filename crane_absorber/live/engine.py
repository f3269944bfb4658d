"""
The live simulation engine that the ROS node drives; no ROS in here.

One :class:`LiveSim` holds a crane with its absorber, a shadow crane without absorber under
exactly the same inputs (the baseline), a hoist controller, amplitude estimators, retuning of
the absorber as the cable pays out, and a queue of validated commands that are applied
*between* sub-steps. A :class:`Pacer` turns elapsed wall-clock (or ROS-clock) time into whole
sub-steps with a cap on catch-up; :class:`RateMeter` measures the real-time factor achieved.

Every physical and numerical setting is described once in :data:`SETTINGS` (name, default,
unit, range, description); the node declares its ROS parameters from that table and validates
every change with :meth:`LiveSim.check`, so a parameter set from the command line and a topic
command go through the same checks::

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
swing plane's +x, the model's positive angle), y left (out of plane, always 0), z up.
"""

from collections import Counter, deque
from dataclasses import dataclass
import heapq
import math
import time
from typing import NamedTuple

from crane_absorber import amplitude
from crane_absorber import dynamics
from crane_absorber import integrate
from crane_absorber import model
from crane_absorber.model import ParameterError

# --------------------------------------------------------------------------------------------
# Settings

OK, WARN, ERROR = 0, 1, 2
"""Diagnostic levels, the values of diagnostic_msgs/DiagnosticStatus."""

ABSORBER_KINDS = ('none', 'cable', 'below', 'tri_pendulum')
"""Absorber kinds the live simulation builds from flat settings."""

ABSORBER_FIELDS = {
    'none': (),
    'cable': ('mass', 'payload_drop', 'damping', 'damping_mode'),
    'below': ('mass', 'length', 'damping', 'damping_mode'),
    'tri_pendulum': ('arm_mass', 'arm_length', 'side_arm_length', 'damping', 'damping_mode'),
}
"""The absorber fields (settings ``absorber.<field>``) of each kind."""

GEOMETRY_FIELDS = {'cable': ('payload_drop',), 'below': ('length',),
                   'tri_pendulum': ('arm_length', 'side_arm_length')}
"""Absorber lengths, m: they move at ``tuning.mass_speed`` towards their target."""

RETUNED_FIELDS = {'below': 'length', 'tri_pendulum': 'arm_length'}
"""The geometry field that retuning moves (Case II: L2; Case III: h1, h2 kept)."""

TUNING_MODES = ('manual', 'den_hartog', 'optimal', 'paper_den_hartog')
"""'manual' keeps the absorber as set; the others retune it from the current cable length."""

ESTIMATORS = ('peak', 'rms')
"""Amplitude estimators: sliding-window peak of |angle| or sqrt(2) times the window RMS."""

GEOMETRY_EVERY = 10
"""Sub-steps between two updates of a moving absorber geometry (the masses move in jumps of
at most GEOMETRY_EVERY * step * tuning.mass_speed)."""

AMPLITUDE_SAMPLE_PERIOD = 0.01
"""The amplitude estimators sample the swing about this often, s (whole sub-steps): 100 Hz
keeps a peak within cos(pi f / 100 Hz) of the true one, 0.2 % for a 2 Hz absorber."""

_EPS_T = 1e-9
_CRANE_PREFIXES = ('payload.', 'absorber.', 'tuning.', 'gravity', 'hoist.min_length')


@dataclass(frozen=True)
class Setting:
    """
    One setting of the live simulation (a ROS parameter of the node).

    ``default`` fixes the type (float, bool or str). Numbers must lie in the closed range
    [``low``, ``high``]; strings with ``choices`` must be one of them. ``read_only`` settings
    are fixed at start-up. ``kinds``: the absorber kinds that have the setting (None: all).
    """

    name: str
    default: object
    unit: str
    description: str
    low: float = None
    high: float = None
    choices: tuple = None
    read_only: bool = False
    kinds: tuple = None

    @property
    def type(self):
        """The Python type of the value: float, bool or str."""
        return type(self.default)

    def allowed(self):
        """Human-readable description of the allowed values."""
        if self.type is bool:
            return 'true or false'
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.type is str:
            return 'a string'
        return f'a finite number in [{self.low:g}, {self.high:g}]' + (
            f' {self.unit}' if self.unit else '')


def _s(name, default, unit, description, low=None, high=None, **kw):
    return Setting(name, default, unit, description, low, high, **kw)


_TRI = ('tri_pendulum',)
_MASSIVE = ('cable', 'below')
_WITH = ('cable', 'below', 'tri_pendulum')

SETTINGS = (
    # -- the crane ---------------------------------------------------------------------------
    _s('gravity', model.GRAVITY, 'm/s^2', 'Gravitational acceleration.', 1.0, 30.0,
       read_only=True),
    _s('payload.mass', 5000.0, 'kg', 'Payload mass with hook and cage, without the absorber.',
       1.0, 1e6),
    _s('payload.cable_length', 20.0, 'm',
       'Initial cable length from the suspension point to the hub (to the payload; in Case I '
       'to the absorber clamped on the cable). The hoist changes it at run time.',
       0.5, 500.0, read_only=True),
    _s('payload.damping', 33000.0, 'N m s/rad',
       'Viscous damping c1 of the swing about the suspension point.', 0.0, 1e9),
    _s('payload.initial_angle', 0.0, 'rad',
       'Swing angle at start and after a reset (the whole crane tilted rigidly).', -1.0, 1.0),
    _s('absorber.kind', 'tri_pendulum', '',
       "Absorber: 'none' (payload alone), 'cable' (Case I: mass clamped on the cable above "
       "the payload), 'below' (Case II: pendulum hung below the payload), 'tri_pendulum' "
       '(Case III: three masses on rigid arms 120 deg apart on the cage).',
       choices=ABSORBER_KINDS, read_only=True),
    _s('absorber.mass', 500.0, 'kg', 'Absorber mass (Case I: M1; Case II: M2).', 1e-3, 1e6,
       kinds=_MASSIVE),
    _s('absorber.payload_drop', 5.0, 'm',
       'Case I: cable length from the absorber down to the payload (L2).', 0.01, 500.0,
       kinds=('cable',)),
    _s('absorber.length', 20.0, 'm', 'Case II: length of the absorber pendulum (L2).',
       0.01, 500.0, kinds=('below',)),
    _s('absorber.arm_mass', 300.0, 'kg', 'Case III: mass on each of the three arms (M).',
       1e-3, 1e6, kinds=_TRI),
    _s('absorber.arm_length', 2.787, 'm',
       'Case III: distance h1 of the lower mass from the bearing; must exceed '
       'side_arm_length. Retuning moves this mass.', 0.01, 100.0, kinds=_TRI),
    _s('absorber.side_arm_length', 2.0, 'm',
       'Case III: distance h2 of the two upper masses from the bearing.', 0.01, 100.0,
       kinds=_TRI),
    _s('absorber.damping', 181.0, 'N m s/rad', 'Absorber damping c2.', 0.0, 1e9, kinds=_WITH),
    _s('absorber.damping_mode', 'relative', '',
       "'relative': a damper in the hub bearing (on the angle between absorber and hub); "
       "'absolute': on the absorber's absolute angle (the paper's convention).",
       choices=model.DAMPING_MODES, kinds=_WITH),
    _s('absorber.locked', False, '',
       'Lock the absorber rigid to the payload (to compare); the absorber/lock service sets '
       'it too.', kinds=_WITH),
    _s('force.amplitude', 80.0, 'N', 'Amplitude of the harmonic side force on the payload.',
       0.0, 1e7),
    _s('force.frequency', 0.70, 'rad/s', 'Angular frequency of the harmonic side force.',
       0.0, 100.0),
    _s('force.phase', 0.0, 'rad', 'Phase of the harmonic side force.', -2.0 * math.pi,
       2.0 * math.pi),
    _s('force.direction', 'horizontal', '',
       "'horizontal' (wind-like) or 'follower' (perpendicular to the payload's cable, as in "
       'the paper).', choices=model.FORCE_DIRECTIONS),
    # -- hoist -------------------------------------------------------------------------------
    _s('hoist.target_length', 20.0, 'm',
       'Target cable length; the hoist_length topic sets it too. Default: '
       'payload.cable_length.', 0.5, 500.0),
    _s('hoist.min_length', 5.0, 'm', 'Shortest cable length the hoist accepts.', 0.5, 500.0),
    _s('hoist.max_length', 40.0, 'm', 'Longest cable length the hoist accepts.', 0.5, 500.0),
    _s('hoist.max_speed', 0.5, 'm/s', 'Hoist speed limit.', 0.001, 10.0),
    _s('hoist.max_acceleration', 0.3, 'm/s^2', 'Hoist acceleration limit.', 0.001, 10.0),
    # -- tuning ------------------------------------------------------------------------------
    _s('tuning.mode', 'manual', '',
       "'manual': the absorber as set; 'den_hartog' (corrected rule), 'optimal' (H-infinity) "
       "or 'paper_den_hartog' (the paper's Eq 27): retune the absorber from the current cable "
       'length while hoisting (tri_pendulum and below only).', choices=TUNING_MODES),
    _s('tuning.mass_speed', 0.05, 'm/s',
       'Speed at which absorber masses move along their arms (or the absorber length '
       'changes) towards a new geometry.', 1e-4, 10.0),
    _s('tuning.length_step', 0.5, 'm',
       'Grid of retuning: the mode is evaluated at cable lengths hoist.min_length + k '
       'length_step and interpolated linearly in between.', 0.01, 10.0),
    # -- amplitude, limits, inputs -----------------------------------------------------------
    _s('amplitude.estimator', 'peak', '',
       "'peak': largest |angle| in the window; 'rms': sqrt(2) times the RMS over the window.",
       choices=ESTIMATORS),
    _s('amplitude.window', 12.0, 's',
       'Window of the amplitude estimators, simulated time (about one swing period or more).',
       0.1, 600.0),
    _s('limits.payload_amplitude', 0.05, 'rad',
       'Payload swing amplitude above which diagnostics warn.', 1e-4, math.pi),
    _s('limits.absorber_amplitude', 0.6, 'rad',
       'Absorber swing amplitude above which diagnostics warn (its clearance).', 1e-4,
       math.pi),
    _s('limits.max_swing_angle', 1.4, 'rad',
       'Cable angle beyond which the simulation counts as diverged (the rigid-cable model '
       'is invalid near the horizontal) and resets to a safe state.', 0.05, 1.5707),
    _s('limits.external_force', 1e6, 'N',
       'Largest magnitude accepted on the external_force topic.', 0.0, 1e8),
    _s('limits.suspension_acceleration', 20.0, 'm/s^2',
       'Largest magnitude accepted on the suspension/acceleration topic.', 0.0, 100.0),
    _s('limits.future_stamp', 0.5, 's',
       'How far a command stamp may lie in the future before it is rejected.', 0.0, 60.0),
    # -- numerics and loop -------------------------------------------------------------------
    _s('step', integrate.DEFAULT_STEP, 's', 'Fixed integration sub-step (RK4).', 1e-4, 0.05,
       read_only=True),
    _s('loop_rate', 100.0, 'Hz', 'Rate of the steady-clock timer that advances the '
       'simulation (sub-stepping inside each tick).', 1.0, 1000.0, read_only=True),
    _s('real_time_factor', 1.0, '',
       'Simulated seconds per wall-clock second (1.0: live).', 0.01, 1000.0),
    _s('as_fast_as_possible', False, '',
       'Ignore real_time_factor and integrate as much as the loop can (batch runs).'),
    _s('max_catch_up', 0.25, 's',
       'Largest wall-clock interval one tick makes up for; a longer gap (a stall) drops the '
       'excess and counts an overrun.', 0.001, 10.0),
    _s('afap_budget', 0.85, '',
       'as_fast_as_possible: fraction of each tick period spent integrating.', 0.05, 0.95),
    _s('publish_clock', False, '',
       'Publish the simulated time on /clock and stamp messages with it (the sim is the time '
       'source). Not together with use_sim_time.', read_only=True),
    # -- outputs -----------------------------------------------------------------------------
    _s('publish.rate', 100.0, 'Hz',
       'Rate of joint_states (wall clock; ROS time with use_sim_time). Topics are published '
       'from the loop, so rates above loop_rate are capped at it.', 0.1, 1000.0),
    _s('publish.position_rate', 20.0, 'Hz', 'Rate of payload/position.', 0.1, 1000.0),
    _s('publish.amplitude_rate', 10.0, 'Hz',
       'Rate of payload/, absorber/ and baseline/swing_amplitude (slow envelopes).',
       0.1, 1000.0),
    _s('publish.marker_rate', 10.0, 'Hz', 'Rate of the markers topic (0: off).', 0.0, 100.0),
    _s('publish.diagnostics_rate', 1.0, 'Hz', 'Rate of the diagnostics topic.', 1.0, 100.0),
    _s('publish.status_period', 5.0, 's', 'Period of the console status line (0: off).',
       0.0, 3600.0),
    _s('publish.frame_id', '', '',
       "Frame of positions and markers, at the suspension point; '' gives "
       "'<namespace>/suspension' ('suspension' in the root namespace)."),
    # -- recording ---------------------------------------------------------------------------
    _s('record.enabled', False, '',
       'Record every published topic and every received command into a bag; the record '
       'service sets it too.'),
    _s('record.directory', '', '',
       "Directory where bags are created; '' gives ./bags under the current directory."),
)
"""Every setting of the live simulation, in declaration order."""

SETTINGS_BY_NAME = {s.name: s for s in SETTINGS}


def settings_for_kind(kind):
    """The :class:`Setting` entries that exist for an absorber kind, in order."""
    model.check_choice('absorber.kind', kind, ABSORBER_KINDS)
    return tuple(s for s in SETTINGS if s.kinds is None or kind in s.kinds)


def check_value(name, value):
    """
    Return ``value`` converted to the setting's type, or raise :class:`ParameterError`.

    Checks the type, finiteness, the range and the choices of one setting; cross-setting
    rules are checked by :func:`build_crane` and :meth:`LiveSim.check`.
    """
    spec = SETTINGS_BY_NAME.get(name)
    if spec is None:
        raise ParameterError(name, value, 'a known setting (this name is not one)')
    if spec.type is bool:
        if not isinstance(value, bool):
            raise ParameterError(name, value, spec.allowed())
        return value
    if spec.type is str:
        if not isinstance(value, str):
            raise ParameterError(name, value, spec.allowed())
        if spec.choices is not None:
            model.check_choice(name, value, spec.choices)
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, value, spec.allowed())
    number = float(value)
    if not (math.isfinite(number) and spec.low <= number <= spec.high):
        raise ParameterError(name, value, spec.allowed())
    return number


def default_settings(kind='tri_pendulum'):
    """The default settings of an absorber kind, as a dict."""
    return {s.name: s.default for s in settings_for_kind(kind)}


def complete_settings(settings=None):
    """
    Settings with defaults filled in for the kind, each value checked.

    ``hoist.target_length`` defaults to ``payload.cable_length``. Settings of another
    absorber kind raise :class:`ParameterError`.
    """
    settings = dict(settings or {})
    kind = check_value('absorber.kind', settings.get('absorber.kind', 'tri_pendulum'))
    names = {s.name for s in settings_for_kind(kind)}
    for name in settings:
        if name not in names:
            if name in SETTINGS_BY_NAME:
                raise ParameterError(name, settings[name],
                                     f"no value: absorber.kind {kind!r} has no such setting")
            check_value(name, settings[name])
    out = {}
    for spec in settings_for_kind(kind):
        if spec.name in settings:
            out[spec.name] = check_value(spec.name, settings[spec.name])
        elif spec.name == 'hoist.target_length':
            out[spec.name] = float(settings.get('payload.cable_length',
                                                SETTINGS_BY_NAME['payload.cable_length']
                                                .default))
        else:
            out[spec.name] = spec.default
    return out


def build_crane(settings, geometry=None):
    """
    The :class:`~crane_absorber.model.Crane` and :class:`~crane_absorber.model.SideForce`
    of complete settings.

    Parameters
    ----------
    settings : dict
        Complete settings (see :func:`complete_settings`).
    geometry : dict, optional
        Absorber fields overriding the settings (the current, possibly moving, geometry).

    Raises
    ------
    ParameterError
        Inconsistent settings (e.g. a tri-pendulum with arm_length <= side_arm_length).

    """
    kind = settings['absorber.kind']
    payload = model.Payload(settings['payload.mass'], settings['payload.cable_length'],
                            settings['payload.damping'])
    fields = {f: settings['absorber.' + f] for f in ABSORBER_FIELDS[kind]}
    fields.update(geometry or {})
    absorber = model.absorber_from_fields(kind, **fields)
    crane = model.Crane(payload, absorber, settings['gravity'])
    force = model.SideForce(settings['force.amplitude'], settings['force.frequency'],
                            settings['force.phase'], settings['force.direction'])
    return crane, force


def check_consistency(settings):
    """Raise :class:`ParameterError` if complete settings do not fit together."""
    build_crane(settings)
    low, high = settings['hoist.min_length'], settings['hoist.max_length']
    if low >= high:
        raise ParameterError('hoist.min_length', low, f'< hoist.max_length = {high} m')
    for name in ('payload.cable_length', 'hoist.target_length'):
        if not low <= settings[name] <= high:
            raise ParameterError(name, settings[name],
                                 f'a length within the hoist limits [{low}, {high}] m')
    mode = settings['tuning.mode']
    kind = settings['absorber.kind']
    if mode != 'manual' and kind not in RETUNED_FIELDS:
        raise ParameterError('tuning.mode', mode,
                             f"'manual' for absorber.kind {kind!r} (retuning moves the "
                             "absorber of 'tri_pendulum' and 'below' only)")


def check_stamp(name, stamp, now, tolerance):
    """
    Raise :class:`ParameterError` if a command stamp (s) lies more than ``tolerance`` (s)
    after ``now`` (s). A zero stamp means 'unstamped' and passes."""
    if stamp == 0.0:
        return
    if not math.isfinite(stamp) or stamp > now + tolerance:
        raise ParameterError(name, stamp, f'a stamp not later than now + {tolerance} s '
                                          f'(now = {now:.3f} s): it lies in the future')


# --------------------------------------------------------------------------------------------
# Hoist, pacing, rate


class HoistController:
    """
    Moves the cable length to a target at bounded speed and acceleration.

    The acceleration is constant over each sub-step, so the length is exactly quadratic in
    time within a step: the dynamics get consistent (l, l', l'') through
    :func:`~crane_absorber.dynamics.make_params`.

    Parameters
    ----------
    length : float
        Initial cable length, m.
    max_speed, max_acceleration : float
        m/s, m/s^2.

    """

    SNAP_LENGTH = 1e-6
    """Smallest snap distance, m: within max(SNAP_LENGTH, a_max h^2 / 2) of the target, at a
    speed one step of max_acceleration can take away, the hoist stops on the target."""

    def __init__(self, length, max_speed, max_acceleration):
        self.length = float(length)
        self.speed = 0.0
        self.acceleration = 0.0
        self.target = self.length
        self.max_speed = float(max_speed)
        self.max_acceleration = float(max_acceleration)

    @property
    def moving(self):
        """True while the cable moves or has not reached its target."""
        return self.speed != 0.0 or self.length != self.target

    def stop(self):
        """Stop where the cable is (target := current length, speed 0)."""
        self.target = self.length
        self.speed = 0.0
        self.acceleration = 0.0

    def plan(self, h):
        """Choose the acceleration for the next step of ``h`` s; return it, m/s^2."""
        error = self.target - self.length
        # Within what one step of full braking covers, at a speed one step can take away,
        # stop on the target. A tighter tolerance leaves the discrete controller in a limit
        # cycle micrometres short of the target for steps >= 0.01 s.
        snap = max(self.SNAP_LENGTH, 0.5 * self.max_acceleration * h * h)
        if abs(error) <= snap and abs(self.speed) <= self.max_acceleration * h:
            self.length, self.speed, self.acceleration = self.target, 0.0, 0.0
            return 0.0
        a_max = self.max_acceleration
        direction = 1.0 if error > 0.0 else -1.0
        distance, speed = abs(error), self.speed * direction
        # The speed at the end of this step from which the hoist can still stop exactly on
        # the target (braking at a_max), capped at max_speed. Constant acceleration a over the
        # step covers (speed + end) h / 2; braking from `end` covers end^2 / (2 a_max).
        room = distance - 0.5 * speed * h
        end = 0.5 * (-a_max * h + math.sqrt(max(a_max * a_max * h * h + 8.0 * a_max * room,
                                                0.0)))
        end = min(self.max_speed, end, 2.0 * distance / h - speed)
        accel = min(a_max, max(-a_max, (end - speed) / h))
        self.acceleration = accel * direction
        return self.acceleration

    def advance(self, h):
        """Move along the planned step of ``h`` s."""
        a = self.acceleration
        self.length += self.speed * h + 0.5 * a * h * h
        self.speed += a * h


class Pacer:
    """
    Converts elapsed time into whole sub-steps: the real-time loop's bookkeeping.

    Each call of :meth:`steps_due` with the current time (s, a monotonic clock or the ROS
    clock) integrates the elapsed interval times the real-time factor into a debt of
    simulated time and returns the whole sub-steps it covers. An interval longer than
    ``max_catch_up`` (a stall, a suspended process) is cut to it: the excess is dropped
    (``dropped_time``) and counted in ``overruns``, so the loop never spirals trying to catch
    up. A clock that goes backwards counts in ``clock_jumps`` and adds nothing.
    """

    def __init__(self, step, real_time_factor=1.0, max_catch_up=0.25):
        self.step = float(step)
        self.real_time_factor = float(real_time_factor)
        self.max_catch_up = float(max_catch_up)
        self.overruns = 0
        self.clock_jumps = 0
        self.dropped_time = 0.0
        self._last = None
        self._debt = 0.0

    def restart(self, now):
        """Start counting from time ``now`` (s) with no debt."""
        self._last = float(now)
        self._debt = 0.0

    def steps_due(self, now):
        """Whole sub-steps due at time ``now`` (s)."""
        if self._last is None:
            self.restart(now)
            return 0
        elapsed = now - self._last
        self._last = now
        if elapsed < 0.0:
            self.clock_jumps += 1
            return 0
        if elapsed > self.max_catch_up:
            self.overruns += 1
            self.dropped_time += elapsed - self.max_catch_up
            elapsed = self.max_catch_up
        self._debt += elapsed * self.real_time_factor
        n = int(math.floor(self._debt / self.step + 1e-9))
        self._debt -= n * self.step
        return n


class RateMeter:
    """Simulated seconds per wall-clock second over a sliding window of ``window`` s."""

    def __init__(self, window=2.0):
        self.window = float(window)
        self._samples = deque()

    def reset(self):
        self._samples.clear()

    def add(self, wall, sim_time):
        """Record a (wall-clock s, simulated s) pair; times must not decrease."""
        samples = self._samples
        samples.append((wall, sim_time))
        while len(samples) > 2 and samples[-1][0] - samples[1][0] >= self.window:
            samples.popleft()

    @property
    def value(self):
        """The real-time factor achieved over the window (nan before two samples)."""
        if len(self._samples) < 2:
            return math.nan
        (w0, s0), (w1, s1) = self._samples[0], self._samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else math.nan


# --------------------------------------------------------------------------------------------
# Outputs


class Telemetry(NamedTuple):
    """
    A snapshot of the live simulation (SI units, REP 103 coordinates: x forward, z up).

    Angles are absolute, from the downward vertical.
    """

    t: float                    # simulated time, s
    payload_angle: float        # rad
    payload_rate: float         # rad/s
    absorber_angle: float       # rad (0 without absorber)
    absorber_rate: float        # rad/s
    cable_length: float         # suspension point to hub, m
    hoist_speed: float          # m/s
    payload_position: tuple     # (x, z), m
    payload_amplitude: float    # rad (nan until the estimator has a sample)
    absorber_amplitude: float   # rad
    baseline_amplitude: float   # rad, the payload alone under the same inputs


class Geometry(NamedTuple):
    """Points of the crane for markers, (x, z) in m relative to the suspension point."""

    cable: tuple                # polyline from the suspension point along the cable
    hub: tuple
    payload: tuple
    absorber_masses: tuple      # the absorber's point masses
    absorber_links: tuple       # (start, end) segments: arms or the absorber's cable


# --------------------------------------------------------------------------------------------
# The engine


def _default_retune(crane, mode, cable_length):
    """:func:`crane_absorber.tuning.retune`, imported on first use (it pulls in scipy)."""
    from crane_absorber import tuning
    return tuning.retune(crane, mode, cable_length)


def _estimator(kind, window):
    if kind == 'rms':
        return amplitude.RmsEnvelope(window)
    return amplitude.PeakEnvelope(window)


def _rest_state(angle):
    return (angle, angle, 0.0, 0.0)


class LiveSim:
    """
    A crane with absorber, its baseline and their inputs, advanced in fixed sub-steps.

    Parameters
    ----------
    settings : dict, optional
        Settings by name (see :data:`SETTINGS`); missing ones take their defaults.
    retune : callable, optional
        ``retune(crane, mode, cable_length) -> Crane`` (default
        :func:`crane_absorber.tuning.retune`); tests inject their own.
    clock : callable, optional
        Monotonic wall clock for diagnostics hold times (default :func:`time.monotonic`);
        it never affects the trajectory.

    Raises
    ------
    ParameterError
        Invalid or inconsistent settings.

    """

    DIVERGENCE_HOLD = 10.0
    """Wall-clock seconds during which diagnostics report ERROR after a divergence."""

    def __init__(self, settings=None, retune=None, clock=time.monotonic):
        self._main = self._base = None
        settings = complete_settings(settings)
        check_consistency(settings)
        self.settings = settings
        self.pending = dict(settings)
        self.kind = settings['absorber.kind']
        self._retune_fn = retune if retune is not None else _default_retune
        self._clock = clock
        self.rejected = Counter()
        self.last_reasons = {}
        self.last_rejection = ''
        self.divergences = 0
        self.baseline_divergences = 0
        self.last_divergence = ''
        self._divergence_wall = -math.inf
        self.retunes = 0
        self.retune_failures = 0
        self.last_retune_error = ''
        self.geometry_stalls = 0
        self.events = deque(maxlen=100)
        self.changed_by_sim = {}
        self._extra = {}
        self._queue = []
        self._seq = 0
        self._retune_cache = {}
        self._diag_rejected = 0
        self.steps = 0
        self._restart()

    # -- validation --------------------------------------------------------------------------

    def check(self, changes):
        """
        Validate a dict of setting changes against the settings as they will be once
        every queued change has been applied (:attr:`pending`).

        Returns the changes with values converted to their types; raises
        :class:`ParameterError` naming the first offending value. Nothing changes.
        """
        out = {}
        for name, value in changes.items():
            spec = SETTINGS_BY_NAME.get(name)
            if spec is None or name not in self.pending:
                raise ParameterError(name, value,
                                     f'a setting of absorber.kind {self.kind!r} '
                                     '(this name is not one)')
            value = check_value(name, value)
            if spec.read_only and value != self.pending[name]:
                raise ParameterError(name, value,
                                     f'{self.pending[name]!r}: it is read-only (set it in '
                                     'the parameters file and restart)')
            out[name] = value
        merged = dict(self.pending, **out)
        try:
            check_consistency(merged)
        except ParameterError as exc:
            if exc.name in out or not out:
                raise
            name = next(iter(out))
            raise ParameterError(name, out[name], f'a value that fits the other settings, '
                                                  f'but then {exc}') from None
        mode = merged['tuning.mode']
        if mode != 'manual':
            for name in out:
                if name in self._controlled(mode) and out[name] != self.pending[name]:
                    raise ParameterError(name, out[name],
                                         f'no change while tuning.mode is {mode!r}, which '
                                         'sets it; set tuning.mode to manual first')
            if any(n.startswith(_CRANE_PREFIXES) for n in out):
                crane = build_crane(merged)[0]
                try:
                    self._tuned_geometry(crane, mode, self._hoist.length)
                except ParameterError:
                    raise
                except (model.ModelError, ValueError, ArithmeticError) as exc:
                    raise ParameterError('tuning.mode', mode,
                                         f'a mode that can tune this absorber at cable length '
                                         f'{self._hoist.length:.3f} m ({exc})') from None
        return out

    def _controlled(self, mode):
        field = RETUNED_FIELDS.get(self.kind)
        names = {'absorber.' + field} if field else set()
        if mode in ('den_hartog', 'optimal'):
            names.add('absorber.damping')
        return names

    def note_rejection(self, source, reason):
        """Count a rejected command or parameter from ``source`` (a topic or parameter)."""
        self.rejected[source] += 1
        self.last_reasons[source] = reason
        self.last_rejection = f'{source}: {reason}'

    # -- commands ----------------------------------------------------------------------------

    def _push(self, at, kind, data):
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
        if checked:
            self._push(at, 'settings', checked)
            self.pending.update(checked)
        return checked

    def submit_input(self, name, vector, at=None):
        """
        Queue an input: ``'external_force'`` (Fx, Fy, Fz) N on the payload or
        ``'suspension_acceleration'`` (ax, ay, az) m/s^2 of the suspension point.

        REP 103 axes (z up); y is out of the swing plane and ignored. Raises
        :class:`ParameterError` for non-finite components or a magnitude above
        ``limits.<name>``.
        """
        limits = {'external_force': ('limits.external_force', 'N'),
                  'suspension_acceleration': ('limits.suspension_acceleration', 'm/s^2')}
        if name not in limits:
            raise ParameterError('input', name, 'one of ' + ', '.join(map(repr, limits)))
        try:
            x, y, z = (float(v) for v in vector)
        except (TypeError, ValueError):
            raise ParameterError(name, vector, 'three numbers (x, y, z)') from None
        for axis, value in zip('xyz', (x, y, z)):
            if not math.isfinite(value):
                raise ParameterError(f'{name}.{axis}', value, 'a finite number')
        limit_name, unit = limits[name]
        limit = self.settings[limit_name]
        magnitude = math.sqrt(x * x + y * y + z * z)
        if magnitude > limit:
            raise ParameterError(name, (x, y, z), f'a magnitude <= {limit_name} = {limit:g} '
                                                  f'{unit} (got {magnitude:.6g} {unit})')
        self._push(at, name, (x, z))

    def reset(self, at=None):
        """Queue a restart from the initial state (t = 0, settings kept)."""
        self._push(at, 'reset', None)

    def _apply_due(self):
        t = self.t
        queue = self._queue
        while queue and queue[0][0] <= t + _EPS_T:
            _, _, kind, data = heapq.heappop(queue)
            if kind == 'settings':
                self._apply_settings(data)
            elif kind == 'external_force':
                self._ext_force = (data[0], -data[1])          # y of the model points down
                self._dirty = True
            elif kind == 'suspension_acceleration':
                self._susp_accel = data                          # (a_x, a_up)
                self._dirty = True
            elif kind == 'reset':
                self._restart()
                return

    def _apply_settings(self, changes):
        old = self.settings
        self.settings = dict(old, **changes)
        s = self.settings
        if 'hoist.target_length' in changes:
            self._hoist.target = s['hoist.target_length']
        self._hoist.max_speed = s['hoist.max_speed']
        self._hoist.max_acceleration = s['hoist.max_acceleration']
        if any(n in changes for n in ('amplitude.window', 'amplitude.estimator')):
            self._new_estimators()
        self._update_model()
        if changes.get('absorber.locked') and not old.get('absorber.locked'):
            self._lock_rates()

    # -- model -------------------------------------------------------------------------------

    def _restart(self):
        s = self.settings
        self._hoist = HoistController(s['payload.cable_length'], s['hoist.max_speed'],
                                      s['hoist.max_acceleration'])
        self._hoist.target = s['hoist.target_length']
        self._ext_force = (0.0, 0.0)
        self._susp_accel = (0.0, 0.0)
        self._crane = None
        self._main = self._base = None
        self._geometry = {}
        self._target_geometry = {}
        self._until_geometry = 0
        self._update_model(snap=True)
        x0 = _rest_state(s['payload.initial_angle'])
        self._main = integrate.Stepper(self._p_main, x0, s['step'], 0.0)
        self._base = integrate.Stepper(self._p_base, x0, s['step'], 0.0)
        self._h = self._main.step
        self._sample_every = max(1, int(round(AMPLITUDE_SAMPLE_PERIOD / self._h)))
        self._until_sample = self._sample_every
        self._new_estimators()
        self._max_rate = 0.0
        # Commands queued before the restart act at once in the new timeline.
        self._queue = [(0.0, seq, kind, data) for _, seq, kind, data in self._queue]
        heapq.heapify(self._queue)

    def _new_estimators(self):
        kind, window = self.settings['amplitude.estimator'], self.settings['amplitude.window']
        self._est_payload = _estimator(kind, window)
        self._est_absorber = _estimator(kind, window)
        self._est_baseline = _estimator(kind, window)

    def _manual_geometry(self):
        return {f: self.settings['absorber.' + f] for f in GEOMETRY_FIELDS.get(self.kind, ())}

    def _tuned_at(self, crane, mode, index):
        """
        Absorber fields that a retune mode sets at grid length ``index`` (cached).

        'optimal' with the default retune starts its local search from the cached optimum
        at grid index - 1, else index + 1 (the global search when neither is cached): what
        the start is depends only on which grid lengths were computed before, never on time.
        """
        step = self.settings['tuning.length_step']
        low = self.settings['hoist.min_length']
        length = low + index * step
        key = (mode, length, crane)
        cached = self._retune_cache.get(key)
        if cached is not None:
            return cached
        start = None
        if mode == 'optimal' and self._retune_fn is _default_retune:
            for near in (index - 1, index + 1):
                known = self._retune_cache.get((mode, low + near * step, crane))
                if known is not None:
                    start = crane.with_payload(cable_length=low + near * step)
                    start = start.with_absorber(**known)
                    break
        if start is not None:
            from crane_absorber import tuning
            tuned = tuning.retune(crane, mode, length, start=start).absorber
        else:
            tuned = self._retune_fn(crane, mode, length).absorber
        fields = {RETUNED_FIELDS[self.kind]: float(getattr(tuned, RETUNED_FIELDS[self.kind]))}
        if mode in ('den_hartog', 'optimal'):
            fields['damping'] = float(tuned.damping)
        if len(self._retune_cache) > 1000:
            self._retune_cache.clear()
        self._retune_cache[key] = fields
        self.retunes += 1
        return fields

    def _tuned_geometry(self, crane, mode, length):
        """
        Target absorber fields of a retune mode at a cable length.

        The mode is evaluated on a grid of ``tuning.length_step`` from ``hoist.min_length``
        (each grid length once: 'optimal' costs a fraction of a second for the first length,
        a few milliseconds for each next one, warm-started from its neighbour) and
        interpolated linearly in between, so the target moves continuously with the cable.
        """
        step = self.settings['tuning.length_step']
        low = self.settings['hoist.min_length']
        position = max(0.0, (length - low) / step)
        index = math.floor(position + 1e-9)
        weight = position - index
        below = self._tuned_at(crane, mode, index)
        if weight < 1e-9:
            return dict(below)
        above = self._tuned_at(crane, mode, index + 1)
        return {k: below[k] + weight * (above[k] - below[k]) for k in below}

    def _update_model(self, snap=False):
        """Rebuild the crane from the settings and the current geometry; set the targets."""
        s = self.settings
        manual = build_crane(s)[0]
        target = self._manual_geometry()
        extra = {}
        mode = s['tuning.mode']
        if mode != 'manual':
            try:
                tuned = self._tuned_geometry(manual, mode, self._hoist.length)
                self.last_retune_error = ''
            except (model.ModelError, ValueError, ArithmeticError) as exc:
                self.retune_failures += 1
                message = f'retune ({mode}) at l = {self._hoist.length:.3f} m failed: {exc}'
                if message != self.last_retune_error:
                    self.events.append((WARN, message + '; absorber held'))
                self.last_retune_error = message
                tuned = dict(self._target_geometry, **self._extra)
            extra = {k: v for k, v in tuned.items() if k not in target}
            target.update({k: v for k, v in tuned.items() if k in target})
        self._target_geometry = target
        if snap or not self._geometry:
            self._geometry = dict(target)
        self._extra = extra
        self._rebuild()

    def _rebuild(self):
        """Build the crane and its baseline from the settings and the current geometry."""
        s = self.settings
        fields = dict(self._geometry, **self._extra)
        try:
            self._crane, self._force = build_crane(s, fields)
        except ParameterError as exc:
            if self._crane is None:
                raise
            # A geometry in motion that is not a valid absorber (e.g. h1 passing h2): hold.
            self.geometry_stalls += 1
            self.events.append((WARN, f'absorber geometry {fields} is not valid, held: {exc}'))
            self._geometry = {f: getattr(self._crane.absorber, f) for f in self._geometry}
            self._target_geometry = dict(self._geometry)
            self._crane, self._force = build_crane(s, dict(self._geometry, **self._extra))
        self._two_body = self._crane.reduce()
        self._base_two_body = self._crane.baseline().reduce()
        self._lever = self._two_body.payload_lever if self._two_body.payload_on_body2 else 0.0
        self._locked = bool(s.get('absorber.locked', False))
        self._max_swing = s['limits.max_swing_angle']
        self._dirty = True
        self._params(0.0 if self._main is None else self._main.t)

    def _params(self, t):
        """Refresh both models' dynamics parameters for the step starting at ``t`` (s)."""
        hoist = self._hoist
        length, rate, accel = hoist.length, hoist.speed, hoist.acceleration
        if self._dirty:
            self._p_main = dynamics.make_params(
                self._two_body, self._force, ext_force=self._ext_force,
                suspension_accel=self._susp_accel, length=length, length_rate=rate,
                length_accel=accel, t_ref=t, locked=self._locked)
            self._p_base = dynamics.make_params(
                self._base_two_body, self._force, ext_force=self._ext_force,
                suspension_accel=self._susp_accel, length=length + self._lever,
                length_rate=rate, length_accel=accel, t_ref=t)
            self._dirty = False
        else:
            self._p_main = self._p_main._replace(
                length=length, length_rate=rate, length_accel=accel, t_ref=t)
            self._p_base = self._p_base._replace(
                length=length + self._lever, length_rate=rate, length_accel=accel, t_ref=t)
        if self._main is not None:
            self._main.params = self._p_main
            self._base.params = self._p_base

    def _lock_rates(self):
        """On locking, give both bodies the rigid rate with the same angular momentum."""
        x = self._main.state
        if not self._two_body.has_body2:
            return
        m = dynamics.mass_matrix(x, self._p_main, self.t)
        momentum = (m[0, 0] + m[0, 1]) * x[2] + (m[1, 0] + m[1, 1]) * x[3]
        rate = momentum / (m[0, 0] + 2.0 * m[0, 1] + m[1, 1])
        self._main.state = (x[0], x[1], float(rate), float(rate))

    def _move_geometry(self):
        """Move the absorber geometry towards its target by at most the allowed distance."""
        reach = self.settings['tuning.mass_speed'] * self._h * GEOMETRY_EVERY
        moved = False
        for name, target in self._target_geometry.items():
            current = self._geometry[name]
            if current != target:
                delta = target - current
                self._geometry[name] = target if abs(delta) <= reach else \
                    current + math.copysign(reach, delta)
                moved = True
        if moved:
            self._rebuild()

    # -- stepping ----------------------------------------------------------------------------

    @property
    def t(self):
        """Simulated time, s."""
        return self._main.t

    @property
    def step(self):
        """The fixed sub-step, s."""
        return self._h

    @property
    def geometry_moving(self):
        """True while absorber masses move towards a new geometry."""
        return self._geometry != self._target_geometry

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
        if self._queue and self._queue[0][0] <= self._main.t + _EPS_T:
            self._apply_due()
        if self._until_geometry <= 0:
            self._until_geometry = GEOMETRY_EVERY
            if self._geometry != self._target_geometry:
                self._move_geometry()
        self._until_geometry -= 1
        hoist = self._hoist
        hoisting = hoist.moving
        if hoisting:
            hoist.plan(self._h)
            self._params(self._main.t)
        elif self._dirty:
            self._params(self._main.t)
        main, base = self._main, self._base
        try:
            main.step_once()
        except integrate.DivergenceError as exc:
            self._diverged(str(exc))
            return
        try:
            base.step_once()
        except integrate.DivergenceError as exc:
            self.baseline_divergences += 1
            self.events.append((WARN, f'baseline (no absorber) diverged, reset: {exc}'))
            base.reset(_rest_state(0.0))
            self._est_baseline.reset()
        self.steps += 1
        if hoisting:
            hoist.advance(self._h)
            arrived = not hoist.moving
            if ((self._until_geometry == 0 or arrived)
                    and self.settings['tuning.mode'] != 'manual'):
                self._update_model()         # the retune target follows the cable
        if self._queue and self._queue[0][0] <= main.t + _EPS_T:
            self._apply_due()
        x = main.state
        th1 = x[0]
        if abs(th1) > self._max_swing:
            self._diverged(f'cable angle {th1:.4g} rad beyond limits.max_swing_angle = '
                           f'{self._max_swing} rad at t = {main.t:.6g} s')
            return
        rate = abs(x[2]) if abs(x[2]) > abs(x[3]) else abs(x[3])
        if rate > self._max_rate:
            self._max_rate = rate
        self._until_sample -= 1
        if self._until_sample > 0:
            return
        self._until_sample = self._sample_every
        t = main.t
        tb = self._two_body
        if tb.payload_on_body2:
            self._est_payload.update(t, x[1])
            self._est_absorber.update(t, x[0])
        else:
            self._est_payload.update(t, x[0])
            if tb.has_body2:
                self._est_absorber.update(t, x[1])
        self._est_baseline.update(t, base.state[0])

    def _diverged(self, reason):
        """Back to a safe state: at rest, hoist stopped, inputs cleared, ERROR reported."""
        self.divergences += 1
        self._divergence_wall = self._clock()
        t = self._main.t
        self.last_divergence = f'at t = {t:.6g} s: {reason}'
        self.events.append((ERROR, f'simulation diverged {self.last_divergence}; reset to rest '
                                   f'at cable length {self._hoist.length:.3f} m, external '
                                   'force and suspension acceleration cleared, hoist '
                                   'stopped'))
        self._hoist.stop()
        self.settings = dict(self.settings, **{'hoist.target_length': self._hoist.length})
        self.pending['hoist.target_length'] = self._hoist.length
        self.changed_by_sim['hoist.target_length'] = self._hoist.length
        self._ext_force = (0.0, 0.0)
        self._susp_accel = (0.0, 0.0)
        self._dirty = True
        self._params(t)
        self._main.reset(_rest_state(0.0), t)
        self._base.reset(_rest_state(0.0), t)
        self._new_estimators()

    # -- outputs -----------------------------------------------------------------------------

    def telemetry(self):
        """The current :class:`Telemetry`."""
        x = self._main.state
        tb = self._two_body
        if tb.payload_on_body2:
            payload, absorber = (x[1], x[3]), (x[0], x[2])
        else:
            payload = (x[0], x[2])
            absorber = (x[1], x[3]) if tb.has_body2 else (0.0, 0.0)
        px, py = dynamics.payload_position(x, tb, self._hoist.length)
        return Telemetry(self.t, payload[0], payload[1], absorber[0], absorber[1],
                         self._hoist.length, self._hoist.speed, (px, -py),
                         self._est_payload.value, self._est_absorber.value,
                         self._est_baseline.value)

    def geometry(self):
        """The current :class:`Geometry` (points in REP 103 x, z, m)."""
        x = self._main.state
        th1, th2 = x[0], x[1]
        length = self._hoist.length
        hub = (length * math.sin(th1), -length * math.cos(th1))

        def along(origin, angle, distance):
            return (origin[0] + distance * math.sin(angle),
                    origin[1] - distance * math.cos(angle))

        absorber = self._crane.absorber
        kind = self.kind
        if kind == 'cable':
            payload = along(hub, th2, absorber.payload_drop)
            return Geometry(((0.0, 0.0), hub, payload), hub, payload, (hub,), ())
        if kind == 'below':
            mass = along(hub, th2, absorber.length)
            return Geometry(((0.0, 0.0), hub), hub, hub, (mass,), ((hub, mass),))
        if kind == 'tri_pendulum':
            offset = self._two_body.offset
            masses = tuple(along(hub, th2 - offset + arm.angle, arm.distance)
                           for arm in absorber.arms())
            return Geometry(((0.0, 0.0), hub), hub, hub, masses,
                            tuple((hub, m) for m in masses))
        return Geometry(((0.0, 0.0), hub), hub, hub, (), ())

    @property
    def absorber_state(self):
        """The absorber fields in use now (geometry possibly moving), as a dict."""
        a = self._crane.absorber
        return {f: getattr(a, f) for f in ABSORBER_FIELDS[self.kind]}

    @property
    def hoist(self):
        """The :class:`HoistController` (read it; command it with ``hoist.target_length``)."""
        return self._hoist

    @property
    def inputs(self):
        """Current external force (Fx, Fz) N and suspension acceleration (ax, az) m/s^2."""
        return {'external_force': (self._ext_force[0], 0.0 - self._ext_force[1]),
                'suspension_acceleration': self._susp_accel}

    @property
    def state(self):
        """The main model's state (th1, th2, th1', th2'), rad and rad/s."""
        return self._main.state

    @property
    def baseline_state(self):
        """The baseline model's state (th1, -, th1', -)."""
        return self._base.state

    def reduction(self):
        """1 - payload amplitude / baseline amplitude (nan until both are known)."""
        tel = self.telemetry()
        if not (tel.baseline_amplitude > 0.0):
            return math.nan
        return 1.0 - tel.payload_amplitude / tel.baseline_amplitude

    def status_line(self, achieved_rtf=math.nan):
        """One line for the console: amplitudes, reduction, cable length, real-time factor."""
        tel = self.telemetry()
        deg = 180.0 / math.pi
        reduction = self.reduction()
        return (f't = {tel.t:8.1f} s | payload swing {tel.payload_amplitude * deg:6.2f} deg '
                f'(no absorber {tel.baseline_amplitude * deg:6.2f} deg, reduction '
                f'{reduction * 100.0:5.1f} %) | absorber {tel.absorber_amplitude * deg:6.2f} '
                f'deg | cable {tel.cable_length:6.2f} m | RTF {achieved_rtf:6.2f}')

    def diagnostics(self, loop=None):
        """
        Diagnostic statuses as (name, level, message, [(key, value), ...]) tuples.

        Parameters
        ----------
        loop : dict, optional
            Loop figures the driver measures (real-time factor achieved, overruns, tick
            times...), reported in the 'simulation' status; the keys 'level' and 'message',
            if present, set that status's level and message.

        """
        s = self.settings
        tel = self.telemetry()
        out = []
        loop = dict(loop or {})
        level = loop.pop('level', OK)
        message = loop.pop('message', 'running')
        values = [('sim_time', f'{tel.t:.6f}'), ('steps', str(self.steps)),
                  ('step', f"{s['step']:g}"), ('absorber_kind', self.kind)]
        values += [(k, str(v)) for k, v in loop.items()]
        out.append(('simulation', level, message, values))

        total = sum(self.rejected.values())
        fresh = total - self._diag_rejected
        self._diag_rejected = total
        values = [('rejected_commands', str(total))]
        values += [(f'rejected.{k}', str(v)) for k, v in sorted(self.rejected.items())]
        values += [('last_rejection', self.last_rejection),
                   ('external_force', '{:.6g} {:.6g}'.format(*self.inputs['external_force'])),
                   ('suspension_acceleration',
                    '{:.6g} {:.6g}'.format(*self.inputs['suspension_acceleration'])),
                   ('hoist_target', f'{self._hoist.target:.4f}'),
                   ('cable_length', f'{tel.cable_length:.4f}'),
                   ('hoist_speed', f'{tel.hoist_speed:.4f}')]
        out.append(('inputs', WARN if fresh else OK,
                    f'{fresh} command(s) rejected since the last report' if fresh else
                    'inputs accepted', values))

        limits = []
        if tel.payload_amplitude > s['limits.payload_amplitude']:
            limits.append('payload amplitude {:.4f} rad above limit {:.4f} rad'.format(
                tel.payload_amplitude, s['limits.payload_amplitude']))
        if tel.absorber_amplitude > s['limits.absorber_amplitude']:
            limits.append('absorber amplitude {:.4f} rad above limit {:.4f} rad'.format(
                tel.absorber_amplitude, s['limits.absorber_amplitude']))
        values = [('payload_amplitude', f'{tel.payload_amplitude:.6f}'),
                  ('absorber_amplitude', f'{tel.absorber_amplitude:.6f}'),
                  ('baseline_amplitude', f'{tel.baseline_amplitude:.6f}'),
                  ('reduction', f'{self.reduction():.4f}'),
                  ('limit.payload_amplitude', f"{s['limits.payload_amplitude']:g}"),
                  ('limit.absorber_amplitude', f"{s['limits.absorber_amplitude']:g}")]
        out.append(('amplitude', WARN if limits else OK,
                    '; '.join(limits) if limits else 'within limits', values))

        recent = self._clock() - self._divergence_wall < self.DIVERGENCE_HOLD
        values = [('divergences', str(self.divergences)),
                  ('baseline_divergences', str(self.baseline_divergences)),
                  ('last_divergence', self.last_divergence),
                  ('max_angle_rate', f'{self._max_rate:.6g}'),
                  ('state_finite', str(all(math.isfinite(v) for v in self.state)))]
        out.append(('numerics', ERROR if recent else OK,
                    f'diverged {self.last_divergence}; reset to rest' if recent else 'healthy',
                    values))

        values = [('mode', s['tuning.mode']), ('locked', str(self._locked)),
                  ('moving', str(self.geometry_moving)), ('retunes', str(self.retunes)),
                  ('retune_failures', str(self.retune_failures)),
                  ('last_retune_error', self.last_retune_error)]
        values += [(f'absorber.{k}', f'{v:.6g}' if isinstance(v, float) else str(v))
                   for k, v in self.absorber_state.items()]
        values += [(f'target.{k}', f'{v:.6g}') for k, v in self._target_geometry.items()]
        tuning_level = WARN if self.last_retune_error and s['tuning.mode'] != 'manual' else OK
        out.append(('tuning', tuning_level,
                    self.last_retune_error if tuning_level else f"mode {s['tuning.mode']}",
                    values))
        return out
