"""
Start-up checks and read-only views of the node's parameters.

* :func:`check_undeclared`: an override given to the node (``-p``, a parameters file, the
  ``parameter_overrides`` of the constructor) for a name the node does not declare is an
  error, not silently dropped as rclpy does. An override of a read-only view
  (``tuning.active.*``, as a ``ros2 param dump`` of the node has them) is skipped with one
  INFO line naming them (:func:`skip_views`).
* :class:`ActiveTuning`: read-only ``tuning.active.<field>`` parameters with the absorber
  fields in use now (a retune mode moves them away from the ``absorber.<field>`` values the
  user set), refreshed twice a second from a steady-clock timer.
* :class:`ClockWatch`: with ``use_sim_time`` the loop runs on ``/clock``; while no time
  arrives it warns once a second that it waits for ``/clock`` and keeps the diagnostics going.
"""

import time

from crane_absorber import cases
from crane_absorber.errors import ConfigError, cut, shown
from crane_absorber.ros import overrides as start_overrides
from crane_absorber.ros.diagnostics import diagnostic_array
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter

ACTIVE_PREFIX = 'tuning.active.'
"""Prefix of the read-only parameters holding the absorber fields in use."""

ACTIVE_PERIOD = 0.5
"""Wall-clock period, s, of the refresh of the ``tuning.active.*`` parameters."""

CLOCK_PERIOD = 1.0
"""Wall-clock period, s, of the 'waiting for /clock' check."""

RCLPY_DECLARED = ('use_sim_time', 'start_type_description_service')
"""Parameters rclpy declares itself on every node."""


def check_undeclared(node):
    """
    Raise :class:`ConfigError` for an override of a name the node did not declare.

    Parameters
    ----------
    node : rclpy.node.Node
        The node, after it declared its parameters.

    """
    overrides = getattr(node, '_parameter_overrides', {}) or {}
    unknown = sorted(name for name in overrides
                     if not node.has_parameter(name) and name not in RCLPY_DECLARED
                     and not start_overrides.is_view(name))
    if unknown:
        name = unknown[0]
        kind = node.get_parameter('absorber.kind').value
        raise ConfigError(
            f'parameter {cut(name)}: not a parameter of this node (absorber.kind {kind!r}); '
            f'given {shown(overrides[name].value)}' +
            (f' (and {len(unknown) - 1} more: {", ".join(cut(n) for n in unknown[1:6])})'
             if len(unknown) > 1 else ''))


def skip_views(node):
    """
    Log one INFO line naming the overrides of read-only views the node skips; return them.

    A ``ros2 param dump`` of the node has its ``tuning.active.*`` values: a start from the dump
    (``--params-file``, ``--config``) hands them over, and the node, which sets them itself
    from the simulation (:class:`ActiveTuning` ignores the overrides), skips them.

    Parameters
    ----------
    node : rclpy.node.Node
        The node.

    """
    overrides = getattr(node, '_parameter_overrides', {}) or {}
    skipped = start_overrides.views(overrides)
    if skipped:
        shown_names = ', '.join(cut(name) for name in skipped[:10])
        more = f' and {len(skipped) - 10} more' if len(skipped) > 10 else ''
        node.get_logger().info(
            f'skipped {len(skipped)} read-only value{"s" if len(skipped) > 1 else ""} given at '
            f'start-up (the node sets them itself): {shown_names}{more}')
    return skipped


def _set_read_only(node, parameters, descriptors):
    """Set read-only parameters from the node itself (rclpy skips the read-only check)."""
    node._set_parameters_atomically_common(parameters, descriptors)


class ActiveTuning:
    """
    Read-only ``tuning.active.<field>`` parameters: the absorber fields the simulation uses.

    ``absorber.<field>`` holds what the user set; in a retune mode the simulation moves the
    retuned fields (and the masses move at ``tuning.mass_speed`` after any change), so
    ``ros2 param get <node> tuning.active.arm_length`` answers what is in use.

    Parameters
    ----------
    node : CraneAbsorberNode
        The node (its ``sim`` made).

    """

    def __init__(self, node):
        self.node = node
        kind = node.sim.kind
        self.fields = tuple(cases.ABSORBER_FIELDS.get(kind, ()))
        self._descriptors = {}
        self._last = {}
        for field in self.fields:
            name = ACTIVE_PREFIX + field
            self._descriptors[name] = ParameterDescriptor(
                name=name, read_only=True,
                description=f'In use now: absorber.{field} as the simulation runs it (a retune '
                            'mode or a moving mass makes it differ from absorber.'
                            f'{field}); refreshed every {ACTIVE_PERIOD:g} s; read-only.')
        values = self._values()
        for field, value in values.items():
            name = ACTIVE_PREFIX + field
            node.declare_parameter(name, value, self._descriptors[name], ignore_override=True)
        self._last = values
        self.timer = None
        if self.fields:
            self.timer = node.create_timer(ACTIVE_PERIOD, self.refresh,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _values(self):
        state = self.node.sim.absorber_state
        return {f: state[f] if isinstance(state[f], (str, bool)) else float(state[f])
                for f in self.fields if f in state}

    def refresh(self):
        """Publish the fields in use where they changed; return the names set."""
        values = self._values()
        changed = [Parameter(ACTIVE_PREFIX + f, value=v) for f, v in values.items()
                   if self._last.get(f) != v]
        if changed:
            _set_read_only(self.node, changed, {p.name: self._descriptors[p.name]
                                                for p in changed})
            self._last = values
        return [p.name for p in changed]


class ClockWatch:
    """
    With ``use_sim_time``: warn once a second while ``/clock`` gives no time, keep diagnostics.

    Parameters
    ----------
    node : CraneAbsorberNode
        The node (publishers made).
    publish_diagnostics : callable
        Called without arguments to publish one diagnostics message.

    """

    def __init__(self, node, publish_diagnostics):
        self.node = node
        self.publish_diagnostics = publish_diagnostics
        self._seen = node.get_clock().now().nanoseconds
        self._since = time.monotonic()
        self.warnings = 0
        self.timer = node.create_timer(CLOCK_PERIOD, self.check,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def check(self):
        """Warn and publish diagnostics if the ROS time did not move; return True if so."""
        now = self.node.get_clock().now().nanoseconds
        wall = time.monotonic()
        if now != self._seen:
            self._seen, self._since = now, wall
            return False
        self.warnings += 1
        what = 'no message on /clock yet' if now == 0 else \
            f'/clock stopped at {now * 1e-9:.3f} s'
        self.node.get_logger().warning(
            f'waiting for /clock (use_sim_time is true): {what} for {wall - self._since:.0f} s;'
            ' the simulation advances only with /clock (e.g. ros2 bag play --clock, or replay)')
        try:
            self.publish_diagnostics()
        except Exception:
            if self.node.context.ok():
                raise
        return True


def attach(node):
    """
    Check the overrides and add the parameter views of a node; return them (a dict).

    Called once from :class:`CraneAbsorberNode` after its publishers exist.

    Parameters
    ----------
    node : CraneAbsorberNode
        The node.

    """
    helpers = {'active': ActiveTuning(node)}
    check_undeclared(node)
    skip_views(node)
    if node.get_parameter('use_sim_time').value:
        def publish():
            stamp, stamp_ns = node._stamp()
            node._publish('diagnostics', diagnostic_array(node, stamp), stamp_ns)
        helpers['clock'] = ClockWatch(node, publish)
    return helpers


__all__ = ['ACTIVE_PREFIX', 'ActiveTuning', 'ClockWatch', 'attach', 'check_undeclared',
           'skip_views']
