"""
Bags of the project's own sim with known parameters, for the identify tests and the docs.

:func:`write_swing` drives :class:`crane_absorber.live.engine.LiveSim` offline (no ROS graph)
and writes what it does with :class:`crane_absorber.bags.BagWriter` in the node's layout:
``/joint_states`` (``payload_swing``, ``absorber_swing`` when there is one, ``hoist``) with the
simulated time in the header stamps and as the log time, and the same sway as the other
readable types: ``/hook/imu`` (Imu, the orientation a rotation about y by the payload angle),
``/hook/position`` (PointStamped, the payload's x, m), ``/hook/tilt`` (Vector3Stamped, the
angle in y) and ``/hook/angle`` (Float64). A hoist schedule moves the cable between stretches
of constant length.

Run as a script it writes the bag of the worked example of docs/identification.md::

    PYTHONPATH=. .venv/bin/python test/identification/sim_records.py /tmp/swing20
"""

import math
import sys

from builtin_interfaces.msg import Time
from crane_absorber import bags
from crane_absorber.live.engine import LiveSim
from geometry_msgs.msg import PointStamped, Vector3Stamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64

T0_NS = 1_000_000_000_000
PAYLOAD_MASS = 5000.0
LENGTH = 20.0
ZETA = 0.03
GRAVITY = 9.81


def payload_damping(zeta=ZETA, length=LENGTH, mass=PAYLOAD_MASS):
    """Return c1 (N m s/rad) that gives the payload alone the damping ratio ``zeta``."""
    return 2.0 * zeta * math.sqrt(GRAVITY / length) * mass * length ** 2


SWING = {'absorber.kind': 'none', 'payload.mass': PAYLOAD_MASS,
         'payload.cable_length': LENGTH, 'payload.damping': payload_damping(),
         'payload.initial_angle': 0.1, 'force.amplitude': 0.0}
"""The 20 m free swing: payload alone, released from 0.1 rad, damping ratio ZETA."""


def _stamp(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def write_swing(path, settings=None, duration=120.0, rate=20.0, hoist=(), sensors=True):
    """
    Run the sim for ``duration`` s and record it at ``rate`` Hz; return the settings used.

    ``hoist``: ``(time s, target length m)`` commands sent to the hoist.
    """
    settings = dict(SWING if settings is None else settings)
    sim = LiveSim(settings)
    steps = int(round(1.0 / (rate * sim.step)))
    if abs(steps * sim.step * rate - 1.0) > 1e-9:
        raise ValueError(f'rate {rate} Hz is no whole number of sub-steps of {sim.step} s')
    schedule = sorted(hoist)
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/clock', Clock)
        writer.add_topic('/joint_states', JointState)
        if sensors:
            writer.add_topic('/hook/imu', Imu)
            writer.add_topic('/hook/position', PointStamped)
            writer.add_topic('/hook/tilt', Vector3Stamped)
            writer.add_topic('/hook/angle', Float64)
        count = int(round(duration * rate)) + 1
        for i in range(count):
            if i:
                sim.run(steps)
            while schedule and schedule[0][0] <= sim.t + 1e-9:
                sim.submit({'hoist.target_length': float(schedule.pop(0)[1])})
            tel = sim.telemetry()
            ns = T0_NS + int(round(tel.t * 1e9))
            writer.write('/clock', Clock(clock=_stamp(ns)), ns)
            msg = JointState()
            msg.header.stamp = _stamp(ns)
            names = ['payload_swing', 'hoist']
            position = [tel.payload_angle, tel.cable_length]
            velocity = [tel.payload_rate, tel.hoist_speed]
            if settings.get('absorber.kind', 'tri_pendulum') != 'none':
                names.insert(1, 'absorber_swing')
                position.insert(1, tel.absorber_angle)
                velocity.insert(1, tel.absorber_rate)
            msg.name, msg.position, msg.velocity = names, position, velocity
            msg.effort = [0.0] * len(names)
            writer.write('/joint_states', msg, ns)
            if not sensors:
                continue
            imu = Imu()
            imu.header.stamp = _stamp(ns)
            imu.orientation.y = math.sin(0.5 * tel.payload_angle)
            imu.orientation.w = math.cos(0.5 * tel.payload_angle)
            imu.angular_velocity.y = tel.payload_rate
            writer.write('/hook/imu', imu, ns)
            point = PointStamped()
            point.header.stamp = _stamp(ns)
            point.point.x, point.point.z = tel.payload_position
            writer.write('/hook/position', point, ns)
            tilt = Vector3Stamped()
            tilt.header.stamp = _stamp(ns)
            tilt.vector.y = tel.payload_angle
            writer.write('/hook/tilt', tilt, ns)
            writer.write('/hook/angle', Float64(data=tel.payload_angle), ns)
    return settings


if __name__ == '__main__':
    write_swing(sys.argv[1] if len(sys.argv) > 1 else 'swing20')
