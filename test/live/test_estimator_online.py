"""
Acceptance of the online estimator: a retune by measurement on a crane the model gets wrong.

The "real" crane (a :class:`LiveSim` of its own) carries 6000 kg on an effective 22 m (a 20 m
cable and 2 m of rigging and hook block); the model that tunes its absorber (the node's
:class:`LiveSim`, ``tuning.mode: den_hartog``) believes 5000 kg on 20 m. Of the two errors the
length is what detunes: the absorber's frequency is set from the cable length, and 10 % of
length is 5 % of frequency, beyond the modes' split (about 2 sqrt(kappa) ~ 9 %, half of it
each side); the mass error changes the mass ratio, so the optimal frequency ratio and damping,
by a fraction of a percent. The real crane is driven by random gusts and measured with noise;
the estimator (two modes: the absorber's own frequency from the geometry the model set) feeds
its length to the model, whose retuned geometry the real crane takes.

The reduction of each tuning is that of the payload's RMS swing under a broadband force,
1 - RMS(with absorber) / RMS(without), from the real crane's linear frequency response: an
RMS from a random record of a 1 %-damped pendulum would need some 1e5 s to be known within
1 %, and the three tunings differ by less than that over the length of this test.
"""

import math

from crane_absorber.linear import linearize
from crane_absorber.live import estimator
from crane_absorber.live import settings as table
from crane_absorber.live.engine import LiveSim
from crane_absorber.tuning import retune
import numpy as np
import pytest

REAL = {'payload.mass': 6000.0, 'payload.cable_length': 22.0, 'hoist.target_length': 22.0,
        'force.amplitude': 0.0, 'tuning.mode': 'manual'}
MODEL = {'payload.mass': 5000.0, 'payload.cable_length': 20.0, 'force.amplitude': 0.0,
         'tuning.mode': 'den_hartog', 'tuning.source': 'measured', 'estimator.enabled': True,
         'estimator.window': 1200.0}
GUST = 600.0          # N, standard deviation of a gust held for 0.1 s
NOISE = 2e-4          # rad, the inclinometer's white noise at 100 Hz
DURATION = 3600.0     # s: three windows of the fit
TRAPEZOID = getattr(np, 'trapezoid', None) or np.trapz     # numpy 2 / numpy 1.26


def tuned(settings, length):
    """Return the corrected Den Hartog geometry and damping of ``settings`` at ``length``."""
    crane, _ = table.build_crane(table.complete_settings(settings))
    absorber = retune(crane, 'den_hartog', length).absorber
    return {'absorber.arm_length': absorber.arm_length, 'absorber.damping': absorber.damping}


def rms_reduction(absorber):
    """Return 1 - RMS ratio of the real crane's payload swing with ``absorber``, white force."""
    omega = np.linspace(0.3, 1.2, 90001)

    def rms(settings):
        crane, _ = table.build_crane(table.complete_settings(settings))
        return math.sqrt(TRAPEZOID(np.abs(linearize(crane).payload_frf(omega)) ** 2, omega))

    return 1.0 - rms(dict(REAL, **absorber)) / rms(dict(REAL, **{'absorber.kind': 'none'}))


@pytest.mark.slow
def test_a_retune_by_measurement_recovers_the_reduction_that_the_cable_length_loses():
    ideal = tuned(REAL, 22.0)
    commanded = tuned(MODEL, 20.0)
    model = LiveSim(MODEL)
    assert model.target_geometry['arm_length'] == pytest.approx(
        commanded['absorber.arm_length'])
    real = LiveSim(dict(REAL, **commanded))
    settings = table.complete_settings(MODEL)
    est = estimator.for_settings(settings, settings['absorber.kind'])
    rng = np.random.default_rng(7)
    lengths = []
    for tenth in range(int(DURATION * 10)):
        real.submit_input('external_force', (rng.normal(0.0, GUST), 0.0, 0.0))
        for _ in range(10):                     # 100 Hz samples, two sub-steps each
            real.run(2)
            assert est.add(real.t, real.state[0] + rng.normal(0.0, NOISE)) == ''
        if tenth % 5:
            continue
        est.set_absorber(*estimator.absorber_coupling(model.rig.crane))   # what the model set
        length = estimator.usable_length(est.estimate(), est.h)
        if length is None:
            continue
        lengths.append(length)
        model.set_measured_length(length)
        model.run(1)
        real.submit({'absorber.arm_length': model.target_geometry['arm_length'],
                     'absorber.damping': model.rig.crane.absorber.damping})
    final = {'absorber.arm_length': real.target_geometry['arm_length'],
             'absorber.damping': real.absorber_state['damping']}
    last = np.array(lengths[-len(lengths) // 3:])
    assert len(lengths) > 1000
    assert last.mean() == pytest.approx(22.0, rel=0.03)          # the rigging found
    best, by_length, by_measurement = (rms_reduction(g) for g in (ideal, commanded, final))
    assert by_length < 0.8 * best                     # the cable length detunes
    assert by_measurement >= 0.9 * best               # the measurement recovers
