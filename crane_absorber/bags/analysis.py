"""
Offline analysis of recorded crane runs: bag -> numpy arrays -> swing metrics -> CSV.

The one import for the analysis, as the ``analyze`` tool and the plots use it:

1. :func:`load` (:mod:`crane_absorber.bags.telemetry`) reads the JointState topic, the node's
   swing-amplitude topics, the commands it received and its diagnostics into a
   :class:`Telemetry` on one time axis;
2. :func:`analyze` (:mod:`crane_absorber.bags.metrics`) reduces it to an :class:`Analysis`:
   per body the peak and RMS swing, the envelope, the dominant frequencies, the reduction of
   the payload swing against the baseline, the hoist profile, the amplitude against the
   cable length and the commands received and rejected; :func:`analyze_bag` does both;
3. :func:`write_csv` (:mod:`crane_absorber.bags.export`) writes the CSV files.

Plotting lives in :mod:`crane_absorber.plotting.telemetry`; this module needs numpy, mcap and
the bag layer only.  Reading speed: see :mod:`crane_absorber.bags.fast_reader`.
"""

from crane_absorber.bags.cdr import parse_joint_state
from crane_absorber.bags.export import CSV_FILES, write_csv
from crane_absorber.bags.metrics import (
    AmplitudeBin, Analysis, analyze, analyze_bag, BodyMetrics, dominant_frequencies,
    FINAL_SHARE, FrequencyPeak, HOIST_MOVING_SPEED, HoistProfile, LENGTH_SPAN_MIN, Orbit,
    orbit, Reduction, Spectrum, spectrum,
)
from crane_absorber.bags.telemetry import (
    ABSORBER_JOINT, AMPLITUDE_TOPICS, BASELINE_JOINT, Command, COMMAND_TOPICS,
    DIAGNOSTICS_TYPE, FLOAT64_TYPE, HOIST_JOINT, JOINT_ROLES, JOINT_STATE_TYPE, JointSeries,
    load, PARAMETER_EVENTS_TOPIC, ParameterChange, PAYLOAD_JOINT, PAYLOAD_LATERAL_JOINT,
    Rejection, ScalarSeries, Telemetry,
)
from crane_absorber.errors import AnalysisError, NoJointStateError

__all__ = [
    'ABSORBER_JOINT', 'AMPLITUDE_TOPICS', 'AmplitudeBin', 'Analysis', 'AnalysisError',
    'BASELINE_JOINT', 'BodyMetrics', 'COMMAND_TOPICS', 'CSV_FILES', 'Command',
    'DIAGNOSTICS_TYPE', 'FINAL_SHARE', 'FLOAT64_TYPE', 'FrequencyPeak', 'HOIST_JOINT',
    'HOIST_MOVING_SPEED', 'HoistProfile', 'JOINT_ROLES', 'JOINT_STATE_TYPE', 'JointSeries',
    'LENGTH_SPAN_MIN', 'NoJointStateError', 'Orbit', 'PARAMETER_EVENTS_TOPIC',
    'ParameterChange', 'PAYLOAD_JOINT', 'PAYLOAD_LATERAL_JOINT', 'Reduction', 'Rejection', 'orbit',
    'ScalarSeries', 'Spectrum', 'Telemetry', 'analyze', 'analyze_bag', 'dominant_frequencies',
    'load', 'parse_joint_state', 'spectrum', 'write_csv',
]
