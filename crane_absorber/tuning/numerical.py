"""
The numerical tuning of the paper's Fig 11a: least payload amplitude at one frequency.

The absorber damping is held while its geometry moves; the amplitude is the linear FRF's,
evaluated exactly (:class:`~crane_absorber.tuning.spectrum.Spectrum`).
"""

import math

from crane_absorber import linear
from crane_absorber.errors import check_positive
from crane_absorber.tuning.geometry import (
    from_search, geometry_bounds, mover, reference_frequency, to_search, tuned_field)
from crane_absorber.tuning.results import make_tuning
from crane_absorber.tuning.spectrum import (
    design_force, payload_output, Spectrum, tuning_input)

import numpy as np
import scipy.optimize


def numerical_optimum(crane, frequency, *, band=None, force=None, hold='c2'):
    """
    Return the geometry that minimises the payload amplitude at one forcing frequency.

    The damping is kept (``hold``). Case III moves h1 with h2 fixed over the compact branch
    1 < gamma <= 1 + sqrt 3 (an optimum at its end means the arms cannot reach the target);
    Case II searches L2 in [l / 100, 100 l]. This is the paper's Fig 11a (omega = Omega1):
    81 points over the range, then a bounded search between the best one's neighbours.

    Parameters
    ----------
    crane : Crane or (Crane, SideForce)
        Case II ('below') or Case III ('tri_pendulum'); a pair as
        :func:`~crane_absorber.tuning.spectrum.tuning_input` takes it.
    frequency : float
        Forcing frequency, rad/s.
    band, force : see :func:`~crane_absorber.tuning.spectrum.performance` (for the
        reported performance).
    hold : {'c2', 'd2'}
        Keep the damper's c2 (N m s/rad) or the group d2 = c2/(J Omega) while h1 or L2 moves.

    Returns
    -------
    Tuning
        ``objective`` is the payload amplitude at ``frequency`` and the design force, rad.

    """
    crane, force = tuning_input(crane, force)
    frequency = check_positive('frequency', frequency)
    name, _ = tuned_field(crane)
    moved = mover(crane, hold)
    low, high = (to_search(name, v) for v in geometry_bounds(crane))
    w0 = reference_frequency(crane)
    x = (frequency / w0) ** 2
    key = payload_output(crane)

    def objective(u):
        lm = linear.linearize_crane(moved(from_search(name, u)))
        return float(Spectrum(lm, w0).value(key, x))

    grid = np.linspace(low, high, 81)
    values = [objective(u) for u in grid]
    best = int(np.argmin(values))
    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    found = scipy.optimize.minimize_scalar(objective, bounds=(lo, hi), method='bounded',
                                           options={'xatol': 1e-10 * max(1.0, abs(hi))})
    u = found.x if found.fun <= values[best] else grid[best]
    amplitude = design_force(crane, force)
    return make_tuning('numerical', moved(from_search(name, u)), (), band, force,
                       math.sqrt(max(objective(u), 0.0)) * amplitude)
