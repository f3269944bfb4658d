"""
Identification from a measured sway record: modes, damping, cable length, the absorber pair.

The core of the ``identify`` command (numpy and scipy only, no ROS, no plotting)::

    from crane_absorber.identification import Record, identify
    result = identify(Record(time, angle, name='payload_swing', units='rad'))
    result.modes[0].frequency, result.modes[0].damping_ratio, result.cable_length.length

Methods (docs/identification.md): a free-decay fit (:mod:`.free_decay`) and output-only
covariance-driven SSI (:mod:`.ssi`), chosen automatically; the checks of a record
(:mod:`.record`), forced harmonics (:mod:`.harmonics`), the cable length and the two-mode
estimate (:mod:`.pendulum`).
"""

from crane_absorber.errors import IdentificationError
from crane_absorber.identification.harmonics import Harmonic
from crane_absorber.identification.pipeline import identify, METHODS
from crane_absorber.identification.record import prepare, Prepared, Record
from crane_absorber.identification.results import CableLength, Identification, Mode, TwoMode

__all__ = ['CableLength', 'Harmonic', 'Identification', 'IdentificationError', 'METHODS',
           'Mode', 'Prepared', 'Record', 'TwoMode', 'identify', 'prepare']
