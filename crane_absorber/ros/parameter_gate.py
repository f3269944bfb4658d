"""
The node's parameter gate: declaration and the pre-set, on-set and post-set callbacks.

All changes, whether from ``ros2 param set`` (the SetParameters service), a ``tuning/`` or
``hoist_length`` topic, or a service, go through the same path, :meth:`Node.set_parameters`
(:meth:`ParameterGate.change` for the node's own), so that ``ros2 param get`` reports them. The
change is checked once, in the pre-set hook, by :meth:`LiveSim.check` against the settings as
they will be (a rejection is counted and logged there, whoever rejects it); the on-set callback
returns that verdict (and starts or stops a recording for ``record.enabled``) and the post-set
callback records the change as the ParameterEvent rclpy publishes (when recording), queues the
checked values with :meth:`LiveSim.queue` and lets the node refresh what it uses itself. The
simulation applies them at the next sub-step boundary, changing only what they touch.
"""

from crane_absorber.errors import ConfigError, ModelError, shown
from crane_absorber.live import settings as table
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterEvent, SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

PARAMETER_EVENTS = '/parameter_events'
"""The topic on which rclpy publishes every parameter change of the node (recorded too)."""

_ROS_TYPES = {float: Parameter.Type.DOUBLE, bool: Parameter.Type.BOOL,
              str: Parameter.Type.STRING, int: Parameter.Type.INTEGER}
_ROS_TYPE_NAMES = {float: 'DOUBLE, e.g. 5.0 not 5', bool: 'BOOL', str: 'STRING',
                   int: 'INTEGER, e.g. 8765 not 8765.0'}


def descriptor(spec):
    """Return the ParameterDescriptor of a :class:`table.Setting`."""
    unit = f' [{spec.unit}]' if spec.unit else ''
    result = ParameterDescriptor(
        name=spec.name, description=spec.description + unit,
        additional_constraints=spec.allowed(), read_only=spec.read_only)
    if spec.value_type is float:
        result.floating_point_range = [
            FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    elif spec.value_type is int:
        result.integer_range = [IntegerRange(from_value=spec.low, to_value=spec.high, step=1)]
    return result


def _ros_type_matches(spec, parameter):
    """Return True if a Parameter has the ROS type of its :class:`table.Setting`."""
    return parameter.type_ == _ROS_TYPES[spec.value_type]


def _same(first, second):
    """
    Return True if two parameter lists hold the very same Parameter objects.

    rclpy hands the on-set and post-set callbacks a new list of the objects that the pre-set
    hook returned: this is how a callback finds the verdict of the same change.
    """
    return len(first) == len(second) and all(a is b for a, b in zip(first, second))


def settings_changes(parameters):
    """Return {name: value} of the parameters that are settings of the simulation."""
    return {p.name: p.value for p in parameters if p.name in table.SETTINGS_BY_NAME}


class ParameterGate:
    """
    The one path of every parameter change of a :class:`CraneAbsorberNode`.

    Made first thing by the node (it adds the pre-set and on-set callbacks); then
    :meth:`declare_settings` declares the settings (each value checked by the on-set
    callback), and :meth:`start` (once the simulation exists) ends the declaration and adds the
    post-set callback.

    Parameters
    ----------
    node : CraneAbsorberNode
        The node. The gate uses its ``_recorder`` (None when not recording), ``_reject``,
        ``_recording_change``, ``_stamp_ns`` and the rclpy parameter API.

    """

    def __init__(self, node):
        self.node = node
        self.sim = None
        self.declaring = True
        self._external_clock = False
        self._applied = None
        self._source = None
        self._prechecked = ()         # names whose value a topic command checked
        self._verdict = None          # (parameters, (checked, reason)) of the pre-set hook
        self._accepted = None         # (parameters, checked) of the on-set callback
        self._event = None            # (parameters, ParameterEvent) to record after the set
        self._before = None           # (parameters, {name: value before}) of an accepted set
        self.changes = None           # the console's ChangeLog (ros/console.py), or None
        node.add_pre_set_parameters_callback(self.pre_set)
        node.add_on_set_parameters_callback(self.on_set)

    def declare_settings(self):
        """Declare the settings of the chosen ``absorber.kind``; return {name: value}."""
        kind_spec = table.SETTINGS_BY_NAME['absorber.kind']
        kind = self._declare(kind_spec, kind_spec.default)
        values = {}
        for spec in table.settings_for_kind(kind):
            default = spec.default
            if spec.name == 'hoist.target_length':
                default = values['payload.cable_length']
            values[spec.name] = kind if spec is kind_spec else self._declare(spec, default)
        return values

    def _declare(self, spec, default):
        try:
            return self.node.declare_parameter(spec.name, default, descriptor(spec)).value
        except InvalidParameterValueException as exc:
            raise ConfigError(f'parameter {spec.name}: {exc}') from None
        except InvalidParameterTypeException as exc:
            raise ConfigError(f'parameter {spec.name}: {exc}; expected {spec.allowed()} '
                              f'({spec.value_type.__name__})') from None

    def start(self, sim, external_clock, applied):
        """
        End the declaration: from now on changes are checked by ``sim`` and queued to it.

        Parameters
        ----------
        sim : LiveSim
            The simulation made from the declared values.
        external_clock : bool
            The node's ``use_sim_time`` (it cannot change while running).
        applied : callable
            Called with the ``{name: value}`` of every stored change, after the simulation
            queued it: what the node itself uses (loop, schedules, frame ids).

        """
        self.sim = sim
        self._external_clock = external_clock
        self._applied = applied
        self.declaring = False
        self.node.add_post_set_parameters_callback(self.post_set)

    def _validate(self, parameters):
        """
        Check a parameter change once; return ``(checked, reason)``.

        ``checked``: the settings changes converted to their types (as :meth:`LiveSim.check`
        returns them), or None when the change is refused; ``reason``: None, or why.
        """
        for p in parameters:
            spec = table.SETTINGS_BY_NAME.get(p.name)
            if spec is not None and not _ros_type_matches(spec, p):
                expected = _ROS_TYPE_NAMES[spec.value_type]
                return None, (f'{p.name} = {shown(p.value)} ({p.type_.name}) is not allowed: '
                              f'expected {spec.allowed()} ({expected})')
            if p.name == 'use_sim_time' and not self.declaring and \
                    p.value != self._external_clock:
                return None, 'use_sim_time cannot change while running: restart the node'
        changes = settings_changes(parameters)
        try:
            if self.declaring:
                return {name: table.check_value(name, value)
                        for name, value in changes.items()}, None
            return self.sim.check(changes, checked=self._prechecked), None
        except ModelError as exc:
            return None, str(exc)

    def pre_set(self, parameters):
        """
        Pre-set hook: check the change (the one check) and report a rejection.

        Every rejected value is counted and logged here, whoever rejects it later (rclpy's
        descriptor check or the on-set callback); the verdict is kept for the on-set callback,
        which receives the same Parameter objects.
        """
        if not self.declaring:
            verdict = self._validate(parameters)
            self._verdict = (parameters, verdict)
            if verdict[1] is not None:
                self.node._reject(self._source or ', '.join(p.name for p in parameters),
                                  verdict[1])
        return parameters

    def on_set(self, parameters):
        """On-set callback: accept or refuse with the pre-set verdict; start/stop recording."""
        kept, self._verdict = self._verdict, None
        if kept is not None and _same(kept[0], parameters):
            checked, reason = kept[1]
        else:                                # declaration: no pre-set hook ran
            checked, reason = self._validate(parameters)
        if reason is None and not self.declaring:
            reason = self.node._recording_change(settings_changes(parameters))
            if reason is not None:
                self.node._reject(self._source or 'record.enabled', reason)
        if reason is not None:
            return SetParametersResult(successful=False, reason=reason)
        self._accepted = (parameters, checked)
        if self.changes is not None and not self.declaring:
            stored = (self.node.get_parameter_or(p.name) for p in parameters)
            self._before = (parameters, {p.name: p.value for p in stored    # no views
                                         if p.type_ != Parameter.Type.NOT_SET and
                                         p.name in table.SETTINGS_BY_NAME})
        if self.node._recorder is not None:
            self._event = (parameters, self._parameter_event(parameters))
        return SetParametersResult(successful=True)

    def _parameter_event(self, parameters):
        """
        Return the ParameterEvent that rclpy publishes for an accepted change.

        Built as rclpy builds it, from the values stored before the change: a parameter
        without a value is new, one set to no value is deleted, any other is changed.
        """
        node = self.node
        event = ParameterEvent(node=node.get_fully_qualified_name())
        for p in parameters:
            if p.type_ == Parameter.Type.NOT_SET:
                event.deleted_parameters.append(p.to_parameter_msg())
            elif node.get_parameter_or(p.name).type_ == Parameter.Type.NOT_SET:
                event.new_parameters.append(p.to_parameter_msg())
            else:
                event.changed_parameters.append(p.to_parameter_msg())
        return event

    def _record_parameter_event(self, parameters):
        """Record the event of a change just stored (the bag's copy of /parameter_events)."""
        event, self._event = self._event, None
        recorder = self.node._recorder
        if event is None or recorder is None or not _same(event[0], parameters):
            return
        message = event[1]
        message.stamp = self.node.get_clock().now().to_msg()  # rclpy's stamp: the node's clock
        recorder.record(PARAMETER_EVENTS, message, self.node._stamp_ns())

    def record_snapshot(self, recorder):
        """
        Record every current parameter as one ParameterEvent (all ``new_parameters``).

        The first message of a bag, stamped at the recording start: the node's parameters
        as a recording sees them appear when it starts before the node, so the bag holds
        the value each one had before its first recorded change. A recording started by a
        ``record.enabled`` change holds the values before that change, then the change.
        """
        node = self.node
        names = sorted(node.list_parameters([], 0).names)
        event = ParameterEvent(node=node.get_fully_qualified_name(),
                               stamp=node.get_clock().now().to_msg(),
                               new_parameters=[p.to_parameter_msg()
                                               for p in node.get_parameters(names)])
        recorder.record(PARAMETER_EVENTS, event, node._stamp_ns())

    def post_set(self, parameters):
        """Post-set callback: record the change, queue it, refresh the node's, log it."""
        self._record_parameter_event(parameters)
        accepted, self._accepted = self._accepted, None
        if accepted is not None and _same(accepted[0], parameters):
            changes = accepted[1]
            self.sim.queue(changes)
        else:
            changes = self.sim.submit(settings_changes(parameters))
        self._applied(changes)
        before, self._before = self._before, None
        if before is not None and _same(before[0], parameters):   # a new parameter: none
            self.changes.changed(self._source, {p.name: p.value for p in parameters
                                                if p.name in before[1]}, before[1])

    def change(self, source, name, value, checked=False):
        """
        Set one parameter on behalf of a topic or service; return (ok, reason).

        ``checked``: the value alone was already checked (a topic command on arrival), so the
        pre-set check only checks its fit with the other settings.
        """
        self._source = source
        self._prechecked = (name,) if checked else ()
        try:
            result = self.node.set_parameters([Parameter(name, value=value)])[0]
        finally:
            self._source = None
            self._prechecked = ()
        return result.successful, result.reason


__all__ = ['PARAMETER_EVENTS', 'ParameterGate', 'descriptor', 'settings_changes']
