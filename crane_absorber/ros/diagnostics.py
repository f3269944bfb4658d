"""
The node's ``diagnostics``: the simulation's statuses, the loop's figures, the recording.

:func:`diagnostic_array` builds the ``diagnostic_msgs/DiagnosticArray`` the node publishes at
``publish.diagnostics_rate``; :func:`loop_figures` is the ``loop`` status (pacing, tick work,
commands, travel), handed to :meth:`crane_absorber.live.engine.LiveSim.diagnostics`.
"""

from crane_absorber.live.rig import ERROR, OK, WARN
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

_LEVELS = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN,
           ERROR: DiagnosticStatus.ERROR}


def loop_figures(node):
    """
    Return the ``loop`` diagnostic's figures of ``node`` (and its level and message).

    The work figures and the overrun count restart with every report.
    """
    s = node.sim.settings
    pacer = node._pacer
    achieved = node._meter.value
    mean = node._work_sum / node._work_ticks if node._work_ticks else 0.0
    figures = {
        'time_source': node._time_mode,
        'real_time_factor': 'as fast as possible' if s['as_fast_as_possible']
        else f"{s['real_time_factor']:g}",
        'real_time_factor_achieved': f'{achieved:.4g}',
        'overruns': str(pacer.overruns),
        'dropped_time': f'{pacer.dropped_time:.6g}',
        'clock_jumps_back': str(pacer.clock_jumps),
        'loop_rate': f"{s['loop_rate']:g}",
        'ticks': str(node._ticks),
        'steps_last_tick': str(node._steps_last_tick),
        'tick_work_mean_ms': f'{mean * 1e3:.4g}',
        'tick_work_max_ms': f'{node._work_max * 1e3:.4g}',
        'commands_taken': str(sum(sub.taken for sub in node._subs.values())),
        'command_inbox': node._subs.mode,
        'trolley': '{:.6g} m, {:.6g} m/s'.format(node.sim.travel.trolley.position,
                                                 node.sim.travel.trolley.speed),
        'bridge': '{:.6g} m, {:.6g} m/s'.format(node.sim.travel.bridge.position,
                                                node.sim.travel.bridge.speed),
        'travel_commands_clamped': str(node.sim.travel_clamped),
        'travel_timeouts': str(node.sim.travel.timeouts),
        'commands_coalesced': str(node._commands.coalesced),
        'retune_queue': str(retune_queue(node.sim)),
    }
    node._work_sum = node._work_max = 0.0
    node._work_ticks = 0
    fresh = pacer.overruns - node._last_overruns
    node._last_overruns = pacer.overruns
    if fresh:
        figures['level'] = WARN
        figures['message'] = f'{fresh} overrun(s) since the last report: the loop could ' \
                             'not keep up and dropped simulated time'
    elif not node._afap and not node._external_clock and \
            achieved < 0.9 * s['real_time_factor']:
        figures['level'] = WARN
        wanted = s['real_time_factor']
        figures['message'] = f'real-time factor {achieved:.3g} below the requested {wanted:g}'
    if node._subs.fallback:
        figures['message'] = '; '.join(
            m for m in (figures.get('message'), node._subs.fallback) if m)
        figures['level'] = WARN
    return figures


def retune_queue(sim):
    """Return the grid lengths the background retune worker of ``sim`` still has to compute."""
    worker = sim.retune_worker
    return 0 if worker is None else worker.queued + int(worker.busy)


def diagnostic_array(node, stamp):
    """Return the DiagnosticArray of ``node``: the simulation's statuses, loop, recording."""
    hardware = node.get_fully_qualified_name()
    array = DiagnosticArray()
    array.header.stamp = stamp
    statuses = node.sim.diagnostics(loop_figures(node))
    statuses.append(node._recording_status())
    for name, level, message, values in statuses:
        array.status.append(DiagnosticStatus(
            level=_LEVELS[level], name=f'{hardware}: {name}', message=message,
            hardware_id=hardware,
            values=[KeyValue(key=k, value=v) for k, v in values]))
    return array


__all__ = ['diagnostic_array', 'loop_figures', 'retune_queue']
