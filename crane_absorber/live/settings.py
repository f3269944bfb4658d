"""
The settings of the live simulation: one table, one check per value, the cross checks.

Every physical and numerical setting is described once in :data:`SETTINGS` (name, default,
unit, range, description); the node declares its ROS parameters from that table. A value is
checked alone by :func:`check_value`; a set of values that must fit together (a crane that can
be built, lengths within the hoist limits, a retune mode for an absorber it can move) by
:func:`check_consistency`. :func:`complete_settings` fills in the defaults of a kind and
:func:`build_crane` turns complete settings into the crane and its side force through
:func:`crane_absorber.cases.from_fields`.
"""

from dataclasses import dataclass
import math
import re

from crane_absorber import cases
from crane_absorber import errors
from crane_absorber import integrate
from crane_absorber import model
from crane_absorber.errors import ParameterError

TUNING_MODES = ('manual', 'den_hartog', 'optimal', 'paper_den_hartog')
"""'manual' keeps the absorber as set; the others retune it from the current cable length."""

TUNING_SOURCES = ('commanded', 'measured')
"""Where a retune mode takes the cable length: the hoist's, or the sway estimator's."""

SWAY_MESSAGES = ('JointState', 'Imu')
"""Message types of the measured sway topic (sensor_msgs)."""

ESTIMATORS = ('peak', 'rms')
"""Amplitude estimators: sliding-window peak of |angle| or sqrt(2) times the window RMS."""

MODEL_PREFIXES = ('payload.', 'absorber.', 'tuning.', 'force.', 'gravity', 'hoist.min_length')
"""Settings that change the crane, its force or its retuning (hoist.min_length is the origin
of the retune grid): a change of one of them rebuilds the model, a change of any other does
not."""

CRANE_PREFIXES = ('payload.', 'absorber.', 'tuning.', 'gravity', 'hoist.min_length')
"""Settings after whose change a retune mode must be checked again (it may fail to tune the
new crane)."""


@dataclass(frozen=True)
class Setting:
    """
    One setting of the live simulation (a ROS parameter of the node).

    ``default`` fixes the type (:attr:`value_type`: float, int, bool or str). Numbers must
    lie in the closed range [``low``, ``high``] (an int setting takes integers only); strings
    with ``choices`` must be one of them.
    ``read_only`` settings are fixed at start-up. ``kinds``: the absorber kinds that have the
    setting (None: all).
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
    form: tuple = None
    """Strings: ``(regular expression the whole value matches, its description)``."""

    @property
    def value_type(self):
        """Return the Python type of the value: float, int, bool or str."""
        return type(self.default)

    def allowed(self):
        """Return a human-readable description of the allowed values."""
        if self.value_type is bool:
            return 'true or false'
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.form:
            return self.form[1]
        if self.value_type is str:
            return 'a string'
        if self.value_type is int:
            return f'an integer in [{self.low}, {self.high}]'
        return f'a finite number in [{self.low:g}, {self.high:g}]' + (
            f' {self.unit}' if self.unit else '')


def _s(name, default, unit, description, low=None, high=None, **kw):
    """Shorthand of :class:`Setting` for the table below."""
    return Setting(name, default, unit, description, low, high, **kw)


NODE_NAME_FORM = r'(/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*)?'
NODE_NAME_TEXT = ("'' or a node name: letters, digits and '_', tokens separated by '/' (e.g. "
                  'robot_state_publisher or /crane1/robot_state_publisher)')

_TRI = ('tri_pendulum',)
_MASSIVE = ('cable', 'below')
_WITH = ('cable', 'below', 'tri_pendulum')

SETTINGS = (
    # -- the model ---------------------------------------------------------------------------
    _s('model.spatial', False, '',
       "false: the planar model (swing in the vertical x-z plane only, the paper's); true: "
       'the spatial model (swing in both horizontal axes; docs/ros_interface.md, Spatial '
       'mode).', read_only=True),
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
       choices=cases.KINDS, read_only=True),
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
    _s('absorber.heading', 0.0, 'rad',
       "Case III, spatial model: heading of the tri-pendulum's swing plane, from +x towards "
       '+y (REP 103, counter-clockwise seen from above); the unit protects that plane. 0 '
       'with the planar model.', -2.0 * math.pi, 2.0 * math.pi, kinds=_TRI, read_only=True),
    _s('absorber.second_unit', False, '',
       'Case III, spatial model: a second, identical tri-pendulum unit swinging in the '
       'vertical plane at absorber.heading + 90 deg (its mass adds to the payload). false '
       'with the planar model.', kinds=_TRI, read_only=True),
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
    _s('force.heading', 0.0, 'rad',
       "Spatial model: heading of the side force (the wind's direction), from +x towards +y "
       '(REP 103, counter-clockwise seen from above). 0 with the planar model.',
       -2.0 * math.pi, 2.0 * math.pi),
    # -- hoist -------------------------------------------------------------------------------
    _s('hoist.target_length', 20.0, 'm',
       'Target cable length; the hoist_length topic sets it too. Default: '
       'payload.cable_length.', 0.5, 500.0),
    _s('hoist.min_length', 5.0, 'm', 'Shortest cable length the hoist accepts.', 0.5, 500.0),
    _s('hoist.max_length', 40.0, 'm', 'Longest cable length the hoist accepts.', 0.5, 500.0),
    _s('hoist.max_speed', 0.5, 'm/s', 'Hoist speed limit.', 0.001, 10.0),
    _s('hoist.max_acceleration', 0.3, 'm/s^2', 'Hoist acceleration limit.', 0.001, 10.0),
    # -- trolley and bridge ------------------------------------------------------------------
    _s('trolley.max_speed', 1.0, 'm/s',
       'Trolley speed limit (travel along x, the swing plane); a faster suspension/cmd_vel '
       'command is held to it.', 0.001, 10.0),
    _s('trolley.max_acceleration', 0.5, 'm/s^2', 'Trolley acceleration limit.', 0.001, 10.0),
    _s('bridge.max_speed', 1.0, 'm/s',
       'Bridge speed limit (travel along y, out of the swing plane: the planar model moves '
       'the suspension point but its swing does not feel it).', 0.001, 10.0),
    _s('bridge.max_acceleration', 0.3, 'm/s^2', 'Bridge acceleration limit.', 0.001, 10.0),
    _s('travel.command_timeout', 0.5, 's',
       'A suspension/cmd_vel command holds this long (simulated time); then trolley and '
       'bridge brake to a stop. 0: until the next command.', 0.0, 3600.0),
    # -- tuning ------------------------------------------------------------------------------
    _s('tuning.mode', 'manual', '',
       "'manual': the absorber as set; 'den_hartog' (corrected rule), 'optimal' (H-infinity) "
       "or 'paper_den_hartog' (the paper's Eq 27): retune the absorber from the current cable "
       'length while hoisting (tri_pendulum and below only).', choices=TUNING_MODES),
    _s('tuning.source', 'commanded', '',
       "Where a retune mode takes the cable length: 'commanded' (the hoist's), or "
       "'measured' (the effective length g / omega0^2 of the measured sway, from the "
       'estimator: rigging and hook block included; the commanded length until its first '
       'usable estimate). Needs estimator.enabled.', choices=TUNING_SOURCES),
    _s('tuning.mass_speed', 0.05, 'm/s',
       'Speed at which absorber masses move along their arms (or the absorber length '
       'changes) towards a new geometry.', 1e-4, 10.0),
    _s('tuning.mass_acceleration', 0.5, 'm/s^2',
       'Acceleration limit of the absorber masses along their arms (and of the absorber '
       'length); while they move the model carries the terms of moving masses.', 1e-3, 100.0),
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
    # -- sway estimator ----------------------------------------------------------------------
    _s('estimator.enabled', False, '',
       'Track the frequency, damping and effective length of a measured payload sway '
       '(estimator.topic) and publish them on estimator/estimate (docs/identification.md, '
       'Online estimator).', read_only=True),
    _s('estimator.topic', 'measured/sway', '',
       "Topic of the measured sway (relative names resolve in the node's namespace).",
       read_only=True),
    _s('estimator.message_type', 'JointState', '',
       "'JointState' (the position of estimator.joint, rad) or 'Imu' (the rotation about "
       "the IMU's y axis from its orientation).", choices=SWAY_MESSAGES, read_only=True),
    _s('estimator.joint', 'payload_swing', '',
       'JointState: the joint whose position is the payload swing angle.', read_only=True),
    _s('estimator.sample_period', 0.5, 's',
       'Bins the samples are averaged into before the fit (a tenth of the swing period or '
       'less).', 0.01, 10.0, read_only=True),
    _s('estimator.window', 600.0, 's',
       'Forgetting time constant of the fit (several swing periods; at least 20 bins).',
       1.0, 86400.0, read_only=True),
    _s('estimator.publish_rate', 2.0, 'Hz', 'Rate of estimator/estimate (wall clock).',
       0.1, 100.0, read_only=True),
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
       'from the loop, so every rate is at most loop_rate.', 0.1, 1000.0),
    _s('publish.position_rate', 20.0, 'Hz', 'Rate of payload/position.', 0.1, 1000.0),
    _s('publish.amplitude_rate', 10.0, 'Hz',
       'Rate of payload/, absorber/ and baseline/swing_amplitude (slow envelopes).',
       0.1, 1000.0),
    _s('publish.marker_rate', 10.0, 'Hz', 'Rate of the markers topic (0: off).', 0.0, 100.0),
    _s('publish.diagnostics_rate', 1.0, 'Hz', 'Rate of the diagnostics topic.', 1.0, 100.0),
    _s('publish.status_period', 5.0, 's',
       'Period of the console status line (0: off); at least one tick (1 / loop_rate).',
       0.0, 3600.0),
    _s('publish.frame_id', '', '',
       "Frame of positions and markers, at the suspension point; '' gives "
       "'<namespace>/suspension' ('suspension' in the root namespace)."),
    _s('publish.crane_frame_id', '', '',
       'Frame of suspension/position, fixed to the crane where the suspension point starts; '
       "'' gives '<namespace>/crane' ('crane' in the root namespace)."),
    # -- robot_state_publisher ---------------------------------------------------------------
    _s('description.state_publisher', '', '',
       'Node whose robot_description parameter follows every URDF the node publishes on '
       'robot_description (robot_state_publisher: its TF follows a retune); relative names '
       "are in the node's namespace. '': none. launch/sim.launch.py sets it.",
       read_only=True, form=(NODE_NAME_FORM, NODE_NAME_TEXT)),
    # -- live view in the Foxglove app -------------------------------------------------------
    _s('foxglove.port', 0, '',
       'TCP port of the Foxglove WebSocket server: the crane in 3-D, telemetry, parameters and '
       'commands in the Foxglove app (docs/ros_interface.md, Foxglove). 0: off. Needs the '
       'optional foxglove-sdk.', 0, 65535, read_only=True),
    _s('foxglove.host', '127.0.0.1', '',
       "Address the Foxglove server listens on; '0.0.0.0' for every interface (whoever "
       'reaches it can drive the crane).', read_only=True),
    # -- recording ---------------------------------------------------------------------------
    _s('record.enabled', False, '',
       'Record every published topic and every received command into a bag; the record '
       'service sets it too.'),
    _s('record.directory', '', '',
       "Directory where bags are created; '' gives ./bags under the current directory."),
)
"""Every setting of the live simulation, in declaration order."""

SETTINGS_BY_NAME = {s.name: s for s in SETTINGS}
"""The :class:`Setting` of each name."""


def settings_for_kind(kind):
    """
    Return the :class:`Setting` entries that exist for an absorber kind, in order.

    Raises :class:`ParameterError` for an unknown kind.
    """
    errors.check_choice('absorber.kind', kind, cases.KINDS)
    return tuple(s for s in SETTINGS if s.kinds is None or kind in s.kinds)


MAX_STRING_LENGTH = 1024
"""Longest string setting accepted (``tuning.mode``, ``record.directory``,
``publish.frame_id``...), characters; a longer one is rejected unread."""


def check_value(name, value):
    """
    Return ``value`` converted to the setting's type, or raise :class:`ParameterError`.

    Checks the type, finiteness, the range and the choices of one setting; cross-setting
    rules are checked by :func:`check_consistency`.
    """
    spec = SETTINGS_BY_NAME.get(name)
    if spec is None:
        raise ParameterError(name, value, 'a known setting (this name is not one)')
    if spec.value_type is bool:
        if not isinstance(value, bool):
            raise ParameterError(name, value, spec.allowed())
        return value
    if spec.value_type is str:
        if not isinstance(value, str):
            raise ParameterError(name, value, spec.allowed())
        if len(value) > MAX_STRING_LENGTH:
            raise ParameterError(name, value, f'{spec.allowed()}, at most {MAX_STRING_LENGTH} '
                                              f'characters (got {len(value)})')
        if spec.choices is not None:
            errors.check_choice(name, value, spec.choices)
        if spec.form is not None and not re.fullmatch(spec.form[0], value):
            raise ParameterError(name, value, spec.allowed())
        return value
    if spec.value_type is int:
        if isinstance(value, bool) or not isinstance(value, int) or \
                not spec.low <= value <= spec.high:
            raise ParameterError(name, value, spec.allowed())
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, value, spec.allowed())
    number = float(value)
    if not (math.isfinite(number) and spec.low <= number <= spec.high):
        raise ParameterError(name, value, spec.allowed())
    return number


def default_settings(kind='tri_pendulum'):
    """Return the default settings of an absorber kind, as a dict."""
    return {s.name: s.default for s in settings_for_kind(kind)}


def complete_settings(settings=None, checked=False):
    """
    Return the settings with the defaults of their kind filled in, each value checked.

    ``hoist.target_length`` defaults to ``payload.cable_length``. Settings of another
    absorber kind raise :class:`ParameterError`. ``checked``: the given values were checked
    by :func:`check_value` already (they are taken as they are).
    """
    settings = dict(settings or {})
    kind = check_value('absorber.kind', settings.get('absorber.kind', 'tri_pendulum'))
    names = {s.name for s in settings_for_kind(kind)}
    for name in settings:
        if name not in names:
            if name in SETTINGS_BY_NAME:
                raise ParameterError(name, settings[name],
                                     f'no value: absorber.kind {kind!r} has no such setting')
            check_value(name, settings[name])
    out = {}
    for spec in settings_for_kind(kind):
        if spec.name in settings:
            value = settings[spec.name]
            out[spec.name] = value if checked else check_value(spec.name, value)
        elif spec.name == 'hoist.target_length':
            out[spec.name] = float(settings.get('payload.cable_length',
                                                SETTINGS_BY_NAME['payload.cable_length']
                                                .default))
        else:
            out[spec.name] = spec.default
    return out


def absorber_fields(settings):
    """Return the absorber fields of complete settings (``absorber.<field>`` -> field)."""
    return {f: settings['absorber.' + f]
            for f in cases.ABSORBER_FIELDS[settings['absorber.kind']]}


def build_crane(settings, geometry=None):
    """
    Return the ``(crane, force)`` of complete settings.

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
    fields = absorber_fields(settings)
    fields.update(geometry or {})
    return cases.from_fields(
        settings['absorber.kind'], settings['payload.mass'], settings['payload.cable_length'],
        settings['payload.damping'], gravity=settings['gravity'],
        force_amplitude=settings['force.amplitude'],
        force_frequency=settings['force.frequency'], force_phase=settings['force.phase'],
        force_direction=settings['force.direction'], **fields)


def touches_crane(names):
    """Return True if a change of these setting names can change the crane or its force."""
    return any(n.startswith(MODEL_PREFIXES) for n in names)


def check_consistency(settings, changed=None):
    """
    Raise :class:`ParameterError` if complete settings do not fit together.

    ``changed``: the names that changed since the settings were last found consistent (None:
    check everything). The crane is built only when one of them can change it, so a new hoist
    target is checked against the hoist limits alone. Returns the ``(crane, force)`` it built
    (None when it built none).
    """
    built = None
    if changed is None or touches_crane(changed):
        built = build_crane(settings)
    low, high = settings['hoist.min_length'], settings['hoist.max_length']
    if low >= high:
        raise ParameterError('hoist.min_length', low, f'< hoist.max_length = {high} m')
    for name in ('payload.cable_length', 'hoist.target_length'):
        if not low <= settings[name] <= high:
            raise ParameterError(name, settings[name],
                                 f'a length within the hoist limits [{low}, {high}] m')
    check_model(settings)
    check_periods(settings)
    check_estimator(settings)
    mode = settings['tuning.mode']
    kind = settings['absorber.kind']
    if mode != 'manual' and kind not in cases.RETUNED_FIELDS:
        raise ParameterError('tuning.mode', mode,
                             f"'manual' for absorber.kind {kind!r} (retuning moves the "
                             "absorber of 'tri_pendulum' and 'below' only)")
    return built


def check_estimator(settings):
    """Raise :class:`ParameterError` for a tuning source or estimator that cannot work."""
    if settings['tuning.source'] == 'measured' and not settings['estimator.enabled']:
        raise ParameterError('tuning.source', 'measured',
                             "'commanded' with estimator.enabled false (the measured length "
                             'comes from the sway estimator: set estimator.enabled true)')
    period, window = settings['estimator.sample_period'], settings['estimator.window']
    if window < 20.0 * period:
        raise ParameterError('estimator.window', window,
                             f'at least 20 estimator.sample_period ({20.0 * period:g} s)')


PUBLISH_RATES = ('publish.rate', 'publish.position_rate', 'publish.amplitude_rate',
                 'publish.marker_rate', 'publish.diagnostics_rate', 'estimator.publish_rate')
"""The output rates (Hz) that the loop's ticks carry: at most ``loop_rate`` each."""


def check_periods(settings):
    """
    Raise :class:`ParameterError` for an output period shorter than one tick of the loop.

    Every output leaves from the timer's tick (``1 / loop_rate``): a topic rate above
    ``loop_rate`` cannot be kept (:data:`PUBLISH_RATES`), and a ``publish.status_period``
    below one tick would print the status line every tick. 0 (off) stays allowed where the
    setting has it.
    """
    loop_rate = settings['loop_rate']
    tick = 1.0 / loop_rate
    for name in PUBLISH_RATES:
        rate = settings[name]
        if rate > loop_rate * (1.0 + 1e-12):
            raise ParameterError(name, rate, f'at most loop_rate = {loop_rate:g} Hz (one '
                                             f'message a tick of {tick:g} s){_off(name)}')
    period = settings['publish.status_period']
    if 0.0 < period < tick * (1.0 - 1e-12):
        raise ParameterError('publish.status_period', period,
                             f'0 (off) or at least one tick of the loop, 1 / loop_rate = '
                             f'{tick:g} s (loop_rate {loop_rate:g} Hz), up to '
                             f"{SETTINGS_BY_NAME['publish.status_period'].high:g} s")


def _off(name):
    """Return the note of a rate whose 0 turns its output off."""
    return ', or 0 (off)' if SETTINGS_BY_NAME[name].low == 0.0 else ''


SPATIAL_ONLY = ('force.heading', 'absorber.heading', 'absorber.second_unit')
"""Settings that only the spatial model has (the planar model needs their defaults)."""


def check_model(settings):
    """
    Raise :class:`ParameterError` for a setting the chosen model (``model.spatial``) lacks.

    The planar model swings in the x-z plane only: no heading of the force or of the unit,
    no second unit. The spatial model has no locked absorber.
    """
    if settings['model.spatial']:
        if settings.get('absorber.locked', False):
            raise ParameterError('absorber.locked', True,
                                 'false with model.spatial true (the spatial model has no '
                                 'locked absorber)')
        return
    for name in SPATIAL_ONLY:
        value = settings.get(name)
        if value is not None and value != SETTINGS_BY_NAME[name].default:
            raise ParameterError(name, value,
                                 f'{SETTINGS_BY_NAME[name].default!r} with model.spatial false '
                                 '(the planar model swings in the x-z plane only; set '
                                 'model.spatial: true in the parameters file)')


def controlled_by(kind, mode):
    """Return the ``absorber.*`` settings a retune ``mode`` sets for ``kind`` (a set)."""
    if mode == 'manual':
        return set()
    field = cases.RETUNED_FIELDS.get(kind)
    names = {'absorber.' + field} if field else set()
    if mode in ('den_hartog', 'optimal'):
        names.add('absorber.damping')
    return names


def check_stamp(name, stamp, now, tolerance):
    """
    Raise :class:`ParameterError` if a command stamp lies too far in the future.

    ``stamp``, ``now`` and ``tolerance`` in s; a stamp later than ``now + tolerance`` is
    rejected. A zero stamp means 'unstamped' and passes.
    """
    if stamp == 0.0:
        return
    if not math.isfinite(stamp) or stamp > now + tolerance:
        raise ParameterError(name, stamp, f'a stamp not later than now + {tolerance} s '
                                          f'(now = {now:.3f} s): it lies in the future')
