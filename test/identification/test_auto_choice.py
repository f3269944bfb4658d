"""
The automatic choice of method: a free swing that barely decays is a free decay, wind is not.

A free oscillation has a smooth envelope; a randomly excited one a fluctuating (Rayleigh-like)
envelope, and a free-decay fit of it leaves a line at the mode in its residual.
"""

import math
from pathlib import Path
import sys

from crane_absorber import dynamics, integrate, linear, model
from crane_absorber.identification import identify, Record
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_identification_methods import decaying, wind_record  # noqa: E402


def test_a_lightly_damped_nonlinear_swing_at_30_degrees_is_a_free_decay():
    # d1 = 0.002 over 200 s: the envelope falls by only ~10 %, yet it is a free swing.
    crane, _ = model.baseline_from_groups(d1=0.002, cable_length=20.0, mass=1000.0)
    params = dynamics.make_params(crane.reduce())
    t = [0.05 * i for i in range(4000)]
    angle = integrate.integrate_reference(params, (math.radians(30.0), 0.0, 0.0, 0.0), t,
                                          rtol=1e-9, atol=1e-11)[:, 0]
    result = identify(Record(t, angle, 'payload_swing', 'rad'))
    assert result.method == 'free_decay', result.reason
    assert 'smooth' in result.reason
    assert len(result.modes) == 1, result.modes
    assert abs(result.cable_length.length / 20.0 - 1) < 0.005, result.cable_length
    assert abs(result.modes[0].damping_ratio / 0.001 - 1) < 0.25, result.modes[0]


def test_wind_whose_envelope_happens_to_fall_is_not_taken_for_a_free_decay():
    # Seed 1 of an hour of wind on a lightly damped payload has an envelope that falls from a
    # peak to 5 % and stays down: the envelope rule alone takes it for a stop; the residual
    # of the free-decay fit still sways at the mode, so 'auto' uses SSI.
    lin = linear.linearize(model.baseline_from_groups(d1=0.004, cable_length=20.0))
    t, y = wind_record(lin, 10.0, 1.0, seed=1)
    result = identify(Record(t, y, 'payload_swing'))
    assert result.method == 'ssi', result.reason
    assert 'SSI instead' in result.reason
    f0 = math.sqrt(9.81 / 20.0) / (2 * math.pi)
    assert abs(result.modes[0].frequency / f0 - 1) < 0.02


def test_two_beating_modes_that_barely_decay_are_a_free_swing():
    # Neither envelope rule holds (the beats are no straight line, nothing falls to half),
    # but two decaying sinusoids fit the record to its noise.
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 600.0, 0.1)
    y = (decaying(t, 0.04, 0.102, 0.0005, 0.2) + decaying(t, 0.01, 0.142, 0.0004, 1.0)
         + 2e-4 * rng.standard_normal(len(t)))
    result = identify(Record(t, y, 'payload_swing'))
    assert result.method == 'free_decay', result.reason
    assert 'beating modes' in result.reason
    found = sorted(m.frequency for m in result.modes)
    assert abs(found[0] / 0.102 - 1) < 0.02 and abs(found[1] / 0.142 - 1) < 0.02
