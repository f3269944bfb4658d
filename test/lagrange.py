"""
Equations of motion of a test oracle from its energies, by numerical differentiation.

The point-mass oracles (``test_dynamics.PointMasses``, ``spatial.spatial_oracles``) write only
positions, energies and forces; this turns them into generalised accelerations, so that no
equation of the code is written a second time in the tests.
"""

import numpy as np

BIG = 1.0
"""Velocity offset of the central differences in q': T and R are quadratic there (exact)."""


def derivative(fun, h):
    """Return d fun / dh at 0 by fourth-order central differences."""
    return (8.0 * (fun(h) - fun(-h)) - (fun(2.0 * h) - fun(-2.0 * h))) / (12.0 * h)


def accelerations(oracle, q, qd, t, active):
    """
    Return q'' of ``oracle`` from d/dt dL/dq' - dL/dq = Q - dR/dq'; inactive ones get 0.

    ``oracle`` has ``kinetic(q, q', t)``, ``lagrangian(q, q', t)``, ``rayleigh(q, q', t)``
    and ``generalized_force(q, t)``; ``active`` lists the coordinates that move (the
    others are placeholders of a state of fixed size).
    """
    size = len(q)
    eye = np.eye(size)

    def momentum(q_, qd_, t_):
        return np.array([(oracle.kinetic(q_, qd_ + BIG * eye[j], t_)
                          - oracle.kinetic(q_, qd_ - BIG * eye[j], t_)) / (2 * BIG)
                         for j in range(size)])

    mass = np.array([(momentum(q, qd + BIG * eye[k], t) - momentum(q, qd - BIG * eye[k], t))
                     / (2 * BIG) for k in range(size)]).T
    # Rate of change of the momentum at fixed q'': along (q', 0, 1) in (q, q', t).
    drift = derivative(lambda h: momentum(q + h * qd, qd, t + h), 1e-3)
    grad_q = np.array([derivative(lambda h: oracle.lagrangian(q + h * eye[j], qd, t), 1e-3)
                       for j in range(size)])
    damping = np.array([(oracle.rayleigh(q, qd + BIG * eye[j], t)
                         - oracle.rayleigh(q, qd - BIG * eye[j], t)) / (2 * BIG)
                        for j in range(size)])
    rhs = grad_q - drift - damping + oracle.generalized_force(q, t)
    acc = np.zeros(size)
    acc[active] = np.linalg.solve(mass[np.ix_(active, active)], rhs[active])
    return acc
