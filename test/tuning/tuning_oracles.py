"""
Oracles of the tuning tests, independent of the exact peak finder in crane_absorber.tuning.

The linear model's FRF sampled densely, Den Hartog's fixed points, the classical tuned mass
damper, and the cranes the tests tune.
"""

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning

import numpy as np
import scipy.optimize

GROUP_SETS = [(0.05, 10.0), (0.05, 20.0), (0.1, 8.0), (0.2, 15.0)]


def omega_of(crane):
    return crane.groups()['omega']


def amplitude(crane, which='payload'):
    lm = linear.linearize_crane(crane)
    frf = lm.payload_frf if which == 'payload' else lm.absorber_frf
    return lambda w: np.abs(frf(w))


def sampled_maxima(crane, n_low=0.5, n_high=1.5, which='payload', points=20001):
    """Interior local maxima (omega, |H|) of the sampled FRF, each refined by a 1-D search."""
    amp = amplitude(crane, which)
    omega = omega_of(crane)
    w = np.linspace(n_low, n_high, points) * omega
    a = amp(w)
    out = []
    for i in np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1:
        found = scipy.optimize.minimize_scalar(lambda x: -amp(x)[0], bounds=(w[i - 1], w[i + 1]),
                                               method='bounded', options={'xatol': 1e-12})
        out.append((found.x, -found.fun))
    return out


def fixed_points(crane, factors=(0.5, 2.0)):
    """Heights of the payload FRF where curves for two absorber dampings cross (Den Hartog)."""
    omega = omega_of(crane)
    cranes = [crane.with_absorber(damping=f * crane.absorber.damping) for f in factors]
    amps = [amplitude(c) for c in cranes]

    def diff(w):
        return amps[0](w) - amps[1](w)

    w = np.linspace(0.8, 1.2, 4001) * omega
    d = diff(w)
    heights = []
    for i in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:])):
        root = scipy.optimize.brentq(lambda x: diff(x)[0], w[i], w[i + 1], xtol=1e-14)
        heights.append(amps[0](root)[0])
    return heights


def local_peak(crane):
    return max(a for _, a in sampled_maxima(crane))


def tri_pendulum(length=20.0, mode='absolute'):
    return model.Crane(model.Payload(850.0, length, 14000.0),
                       model.TriPendulum(50.0, 3.0, 2.0, 25.0, mode))


def hinf_crane(case, mode):
    """Return a Case III or Case II crane at 20 m, d1 = 0.05 (the paper's scale), to be tuned."""
    if case == 3:
        return tuning.corrected_den_hartog(0.05, 10.0, damping_mode=mode).crane
    crane, _ = model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1, damping_mode=mode)
    return crane


def tri_pendulum_live():
    return model.Crane(model.Payload(5000.0, 20.0, 33000.0),
                       model.TriPendulum(300.0, 2.787, 2.0, 181.0, 'relative'))


def tuned_mass_damper(eps, b, d1, d2, n):
    """
    Return (payload angle, absorber angle) of a classical TMD, per unit force.

    Primary mass 1 - eps, stiffness 1, dashpot d1; absorber mass eps at absolute u, spring
    eps b and dashpot eps d2 on z = u - x1.
    """
    iw = 1j * n
    k2, c2 = eps * b, eps * d2
    matrix = np.array([[(1 - eps) * -n ** 2 + iw * (d1 + c2) + 1 + k2, -(iw * c2 + k2)],
                       [-(iw * c2 + k2), eps * -n ** 2 + iw * c2 + k2]])
    x1, u = np.linalg.solve(matrix, [1.0, 0.0])
    return x1, b * (u - x1)     # payload angle, absorber angle th2 = b z
