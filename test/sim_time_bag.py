"""
Synthetic recordings of a run at real_time_factor 5, for the time-base tests.

The simulation advances RTF seconds per second of log time (the wall clock); the payload
swings at ``synthetic_bag.PAYLOAD_FREQUENCY`` in simulated time. Each bag carries the
simulated time in one way (``/clock``, the JointState header stamps, the ``simulation``
diagnostics) or not at all (:func:`write_run`).
"""

from crane_absorber import bags
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
import synthetic_bag as syn

RTF = 5.0
SIM_DURATION = 60.0          # s of simulated time: 15 payload periods
WALL0_NS = 1_700_000_000_000_000_000     # the log (wall) time of the first message
SIM0_NS = 3_000_000_000      # the simulated time at the first message: 3 s into the run
RATE = 20.0                  # JointState samples per simulated second
COMMAND_AT = 30.0            # simulated s of the one hoist_length command


def wall_ns(t):
    """Log time, ns, at simulated time ``t`` s after the first message."""
    return WALL0_NS + int(round(t / RTF * 1e9))


def sim_ns(t):
    return SIM0_NS + int(round(t * 1e9))


def write_run(path, clock=False, header='wall', diagnostics=False, rtf_value=None):
    """
    Write the RTF-5 run; ``header`` is what the JointState stamps carry: 'wall', 'sim', 'zero'.

    ``diagnostics``: the node's simulation status once per log second with ``sim_time`` (and
    ``real_time_factor`` = ``rtf_value`` when given); ``'rtf only'``: the status without
    ``sim_time``.
    """
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        writer.add_topic('/payload/swing_amplitude', Float64)
        writer.add_topic('/hoist_length', Float64)
        if clock:
            writer.add_topic('/clock', Clock)
        if diagnostics:
            writer.add_topic('/diagnostics', DiagnosticArray)
        count = int(SIM_DURATION * RATE) + 1
        next_report = 0.0
        for i in range(count):
            t = i / RATE
            log = wall_ns(t)
            if t == COMMAND_AT:
                writer.write('/hoist_length', Float64(data=12.0), log)
            stamp = {'wall': log, 'sim': sim_ns(t), 'zero': 0}[header]
            writer.write('/joint_states', syn.joint_state(t, stamp), log)
            writer.write('/payload/swing_amplitude', Float64(data=syn.PAYLOAD_AMPLITUDE), log)
            if clock:
                writer.write('/clock', Clock(clock=syn.stamp(sim_ns(t))), log)
            if diagnostics and t / RTF >= next_report:
                next_report += 1.0
                values = [] if diagnostics == 'rtf only' else [
                    KeyValue(key='sim_time', value=f'{sim_ns(t) / 1e9:.6f}')]
                if rtf_value is not None:
                    values.append(KeyValue(key='real_time_factor', value=rtf_value))
                message = DiagnosticArray(status=[DiagnosticStatus(
                    name='/crane_absorber: simulation', message='running', values=values)])
                message.header.stamp = syn.stamp(log)
                writer.write('/diagnostics', message, log)
    return path
