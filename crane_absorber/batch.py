"""
The conventions of a batch of cranes, shared by the planar and the spatial steady engines.

One definition of each, core-level, so that :mod:`crane_absorber.studies.steady` (the planar
engine) and :mod:`crane_absorber.spatial.steady` (its spatial twin) agree without either
importing the other: the shape of a batch of parameter sets, the default forcing periods of
settling and of measurement, the steps per period and the central-difference step of the
linearisation that starts every crane on its steady harmonic response.
"""

import numpy as np

DEFAULT_PERIODS_SETTLE = 30
"""Forcing periods integrated before the measurement by default (see steady_amplitudes)."""

DEFAULT_PERIODS_MEASURE = 3
"""Forcing periods over which the steady amplitude is measured by default."""

DEFAULT_STEPS_PER_PERIOD = 40
"""Steps per (shortest) forcing period when a steady engine chooses the step."""

JACOBIAN_STEP = 1e-6
"""Central-difference step of the linearisation at the hanging rest, rad and rad/s."""


def batch_shape(params):
    """Return the broadcast shape of the fields of a parameter batch (a named tuple)."""
    return np.broadcast_shapes(*(np.shape(v) for v in params))
