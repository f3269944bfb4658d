"""
The independent reference of the spatial tests: the crane as point masses in space.

Built from the physical description (payload, absorber masses, distances and arm angles), not
from the code's reduced model: every mass sits at its position, written with rotation matrices
(the cable direction is R_x(-ps) R_y(th) z, z down); ``1/2 m v^2`` and ``m g z`` are summed over
the points, and the equations of motion come from numerical differentiation of that Lagrangian
(velocities by complex step, the rest by central differences). Damping comes from the Rayleigh
function of the angular velocities computed from the geometry, the force by virtual work.
"""

import math

import lagrange
import numpy as np
# The cranes of the planar tests (one of every kind, SI units), shared.
from test_dynamics import G, ODD_ARMS, si_cranes, THIRD  # noqa: F401


# (crane name, heading, second unit): the spatial variants the tests run.
VARIANTS = {
    'baseline': ('baseline', 0.0, False),
    'case1': ('case1', 0.0, False),
    'case2': ('case2', 0.0, False),
    'case3': ('case3', 0.0, False),
    'case3_heading': ('case3', 0.7, False),
    'case3_two_units': ('case3', -0.4, True),
    'arms_two_units': ('arms', 1.1, True),
}


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = 1.0 + 0.0 * a, 0.0 * a
    return np.array([[one, zero, zero], [zero, c, -s], [zero, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = 1.0 + 0.0 * a, 0.0 * a
    return np.array([[c, zero, s], [zero, one, zero], [-s, zero, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = 1.0 + 0.0 * a, 0.0 * a
    return np.array([[c, -s, zero], [s, c, zero], [zero, zero, one]])


DOWN = np.array([0.0, 0.0, 1.0])


def cardan(th, ps):
    """Return the attitude R_x(-ps) R_y(th) (complex-safe)."""
    return rot_x(-ps) @ rot_y(th)


class SpatialPointMasses:
    """
    A crane as point masses in space, with hoisting and suspension motion as functions of time.

    q = (th1, ps1, qa, qb): the cable's Cardan angles, then body 2's Cardan angles (Cases I,
    II) or the angles of the unit at ``heading`` and of the second unit at heading + 90 deg.
    """

    def __init__(self, crane, force=None, heading=0.0, second_unit=False, force_heading=0.0,
                 ext_force=(0.0, 0.0, 0.0), suspension_accel=(0.0, 0.0, 0.0),
                 suspension_velocity=(0.0, 0.0, 0.0), length=None, length_rate=0.0,
                 length_accel=0.0, t_ref=0.0, motion=None):
        p, a = crane.payload, crane.absorber
        # Moving masses: {absorber field: h(t)} (complex-safe), as in test_dynamics.PointMasses.
        self.motion = dict(motion or {})
        self.g = crane.gravity
        self.force, self.force_heading = force, force_heading
        self.ext = np.array(ext_force, dtype=float)
        # z points down: an upward acceleration a_up is -a_up along z.
        self.acc = np.array([suspension_accel[0], suspension_accel[1], -suspension_accel[2]])
        self.vel = np.array(suspension_velocity, dtype=float)
        self.hoist = (p.cable_length if length is None else length, length_rate, length_accel,
                      t_ref)
        self.c1, self.c2 = p.damping, a.damping
        self.relative = a.damping_mode == 'relative'
        self.kind = a.kind
        self.heading = heading
        self.spherical = a.kind in ('cable', 'below')
        self.units = (1 + int(second_unit)) if a.kind in ('tri_pendulum', 'arms') else 0
        self.active = [0, 1] + ([2, 3] if self.spherical else list(range(2, 2 + self.units)))
        # Points: (mass, where) with where = ('hub',), ('link', distance) or
        # ('unit', k, distance, angle from the unit's first-moment axis); and the absorber
        # field that sets the point's distance (None: it does not move).
        if a.kind == 'none':
            self.points, self.payload = [(p.mass, ('hub',))], 0
            self.fields = [None]
        elif a.kind == 'cable':
            self.points = [(a.mass, ('hub',)), (p.mass, ('link', a.payload_drop))]
            self.payload = 1
            self.fields = [None, 'payload_drop']
        elif a.kind == 'below':
            self.points, self.payload = [(p.mass, ('hub',)), (a.mass, ('link', a.length))], 0
            self.fields = [None, 'length']
        else:
            if a.kind == 'tri_pendulum':
                arms = [(a.arm_mass, a.arm_length, 0.0),
                        (a.arm_mass, a.side_arm_length, THIRD),
                        (a.arm_mass, a.side_arm_length, -THIRD)]
                names = ['arm_length', 'side_arm_length', 'side_arm_length']
            else:
                arms = [(arm.mass, arm.distance, arm.angle) for arm in a.arms]
                names = [None] * len(arms)
            sx = sum(m * r * math.sin(b) for m, r, b in arms)
            sy = sum(m * r * math.cos(b) for m, r, b in arms)
            offset = math.atan2(sx, sy)
            self.points, self.fields = [(p.mass, ('hub',))], [None]
            for k in range(self.units):
                self.points += [(m, ('unit', k, r, b - offset)) for m, r, b in arms]
                self.fields += names
            self.payload = 0
        self.masses = np.array([pt[0] for pt in self.points])
        assert set(self.motion) <= set(self.fields)

    def length(self, t):
        l0, rate, accel, t_ref = self.hoist
        tau = t - t_ref
        return l0 + rate * tau + 0.5 * accel * tau * tau

    def suspension(self, t):
        return self.vel * t + 0.5 * self.acc * t * t

    def unit_direction(self, k, angle):
        """Arm direction of unit k at ``angle`` in its vertical plane (heading + k 90 deg)."""
        return rot_z(self.heading + 0.5 * math.pi * k) @ rot_y(angle) @ DOWN

    def positions(self, q, t):
        """Positions of the points, (n, 3), z down; complex-safe."""
        th1, ps1, qa, qb = q
        hub = self.suspension(t) + self.length(t) * (cardan(th1, ps1) @ DOWN)
        out = []
        for (_, where), name in zip(self.points, self.fields):
            moved = self.motion[name](t) if name in self.motion else None
            if where[0] == 'hub':
                out.append(hub)
            elif where[0] == 'link':
                r = where[1] if moved is None else moved
                out.append(hub + r * (cardan(qa, qb) @ DOWN))
            else:
                _, k, r, b = where
                r = r if moved is None else moved
                out.append(hub + r * self.unit_direction(k, (qa, qb)[k] + b))
        return out

    def velocities(self, q, qd, t, h=1e-30):
        qc = [q[j] + 1j * h * qd[j] for j in range(4)]
        return [np.imag(r) / h for r in self.positions(qc, t + 1j * h)]

    def kinetic(self, q, qd, t):
        return sum(0.5 * m * float(v @ v) for m, v in zip(self.masses, self.velocities(q, qd, t)))

    def potential(self, q, t):
        return -sum(m * self.g * float(np.real(r[2]))
                    for m, r in zip(self.masses, self.positions(q, t)))

    def lagrangian(self, q, qd, t):
        return self.kinetic(q, qd, t) - self.potential(q, t)

    def energy(self, x, t=0.0):
        return self.kinetic(x[:4], x[4:], t) + self.potential(x[:4], t)

    def angular_momentum_z(self, x, t=0.0):
        """Angular momentum about the vertical through the suspension point, kg m^2/s."""
        q, qd = x[:4], x[4:]
        origin = self.suspension(t)
        return sum(m * float(np.cross(np.real(r) - origin, v)[2]) for m, r, v in
                   zip(self.masses, self.positions(q, t), self.velocities(q, qd, t)))

    def directions(self, q, qd, t, h=1e-30):
        """Cable and link unit vectors and their rates, from the point positions."""
        qc = [q[j] + 1j * h * qd[j] for j in range(4)]
        t = t + 1j * h
        hub = self.suspension(t) + self.length(t) * (cardan(qc[0], qc[1]) @ DOWN)
        cable = (hub - self.suspension(t)) / self.length(t)
        link = cardan(qc[2], qc[3]) @ DOWN
        return np.real(cable), np.imag(cable) / h, np.real(link), np.imag(link) / h

    def rayleigh(self, q, qd, t):
        e1, de1, d2, dd2 = self.directions(q, qd, t)
        omega1 = np.cross(e1, de1)
        rel = 1.0 if self.relative else 0.0
        out = 0.5 * self.c1 * float(de1 @ de1)
        if self.spherical:
            r = np.cross(d2, dd2) - rel * omega1
            out += 0.5 * self.c2 * float(r @ r)
        for k in range(self.units):
            axis = rot_z(self.heading + 0.5 * math.pi * k) @ np.array([0.0, 1.0, 0.0])
            r = qd[2 + k] - rel * float(axis @ omega1)
            out += 0.5 * self.c2 * r * r
        return out

    def applied_force(self, q, t):
        """Force on the payload (Fx, Fy, Fz), N, z down."""
        total = self.ext.copy()
        if self.force is None:
            return total
        f = self.force.amplitude * math.sin(self.force.frequency * t + self.force.phase)
        heading = rot_z(self.force_heading) @ np.array([1.0, 0.0, 0.0])
        if self.force.direction == 'horizontal':
            return total + f * heading
        # Follower: the heading fixed in the frame of the payload's own cable.
        angles = (q[0], q[1]) if self.payload == 0 else (q[2], q[3])
        return total + f * (cardan(*angles) @ heading)

    def generalized_force(self, q, t, h=1e-30):
        force = self.applied_force(q, t)
        out = []
        for j in range(4):
            qc = [complex(v) for v in q]
            qc[j] += 1j * h
            out.append(float(force @ (np.imag(self.positions(qc, t)[self.payload]) / h)))
        return np.array(out)

    def accelerations(self, x, t):
        """Return q'' from d/dt dL/dq' - dL/dq = Q - dR/dq'; placeholders get 0."""
        q, qd = np.array(x[:4], float), np.array(x[4:], float)
        return lagrange.accelerations(self, q, qd, t, self.active)
