"""
tune --identified: the absorber designed from what identify measured, end to end.

The sim's 20 m payload is recorded, identified, and a tri-pendulum designed for it from the
identify.json; the tuned crane is then run in the sim (LiveSim, the harmonic side force at
the design force swept over the band's middle) and its reduction of the payload swing against
the payload alone compared with the one tune predicted.
"""

import copy
import json
import math
from pathlib import Path
import sys

from crane_absorber.live.engine import LiveSim
from crane_absorber.tools import identify, tune
from crane_absorber.tuning.identified import measured
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sim_records  # noqa: E402

ABSORBER = ['--arm-mass', '300', '--side-arm-length', '2']


@pytest.fixture(scope='module')
def identified(tmp_path_factory):
    folder = tmp_path_factory.mktemp('tune_identified')
    bag = folder / 'swing'
    sim_records.write_swing(bag, duration=120.0, rate=10.0, sensors=False)
    assert identify.main([str(bag), '--out', str(folder / 'id')]) == 0
    return folder / 'id' / 'identify.json'


def run(capsys, *argv):
    status = tune.main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def design(capsys, path, *extra):
    status, out, err = run(capsys, '--identified', path, '--payload-mass', 5000, *ABSORBER,
                           '--json', *extra)
    assert status == 0, err
    return json.loads(out)


def _simulated_peak(settings, frequency, duration=300.0, periods=3):
    sim = LiveSim(dict(settings, **{'force.frequency': frequency}))
    period = 2 * math.pi / frequency
    sim.run_for(duration - periods * period)
    payload = 0.0
    for _ in range(int(periods * period / sim.step)):
        sim.run(1)
        tel = sim.telemetry()
        payload = max(payload, abs(tel.payload_angle))
    return payload, tel.baseline_amplitude


def test_the_design_predicts_the_reduction_the_tuned_crane_gives_in_the_sim(identified,
                                                                            capsys):
    doc = design(capsys, identified)
    measured_doc = doc['identified']
    assert abs(measured_doc['cable_length'] / sim_records.LENGTH - 1) < 0.03
    assert abs(measured_doc['payload_damping'] / sim_records.payload_damping() - 1) < 0.05
    optimal = next(t for t in doc['tunings'] if t['name'] == 'optimal')
    spread = measured_doc['uncertainty']
    assert spread['value'] == pytest.approx(optimal['value'])
    assert spread['reduction'] == pytest.approx(optimal['performance']['reduction'])
    assert 'linearised' in spread['method']['tuning']
    assert 'Monte Carlo' in spread['method']['reduction']
    assert spread['value_sigma'] > 0 and spread['damping_sigma'] > 0
    settings = {'absorber.kind': 'tri_pendulum', 'payload.mass': 5000.0,
                'payload.cable_length': sim_records.LENGTH,
                'payload.damping': sim_records.payload_damping(),
                'absorber.arm_mass': 300.0, 'absorber.side_arm_length': 2.0,
                'absorber.arm_length': optimal['value'], 'absorber.damping': optimal['damping'],
                'absorber.damping_mode': doc['damping_mode'], 'force.amplitude': doc['force'],
                'tuning.mode': 'manual'}
    omega = doc['groups']['omega']
    peaks = [_simulated_peak(settings, f)[0] for f in np.linspace(0.94, 1.06, 7) * omega]
    baseline = _simulated_peak(settings, omega, duration=400.0)[1]
    simulated = baseline / max(peaks)
    predicted = optimal['performance']['reduction']
    assert abs(simulated / predicted - 1) < 0.05, (simulated, predicted)


def test_wider_intervals_widen_the_uncertainty_in_proportion(identified, capsys, tmp_path):
    doc = json.loads(identified.read_text())
    wide = copy.deepcopy(doc)
    for ci_key, value_key, owner in (('cable_length_ci', 'cable_length', wide),
                                     ('damping_ci', 'damping_ratio', wide['modes'][0])):
        value, (lo, hi) = owner[value_key], owner[ci_key]
        owner[ci_key] = [value - 10 * (value - lo), value + 10 * (hi - value)]
    path = tmp_path / 'wide.json'
    path.write_text(json.dumps(wide))
    narrow = design(capsys, identified)['identified']['uncertainty']
    spread = design(capsys, path)['identified']['uncertainty']
    assert spread['value_sigma'] / narrow['value_sigma'] == pytest.approx(10.0, rel=0.3)
    band = spread['reduction_of_the_design']
    assert band['low'] < spread['reduction'] < band['high']
    assert band['high'] - band['low'] > \
        narrow['reduction_of_the_design']['high'] - narrow['reduction_of_the_design']['low']


def test_the_payload_mass_of_case_2_from_the_two_mode_estimate():
    doc = {'modes': [{'frequency': 0.1, 'damping_ratio': 0.01, 'damping_ci': [0.0, 0.02]}] * 2,
           'two_mode': {'cable_length': 20.0, 'cable_length_ci': [19.0, 21.0],
                        'mass_ratio': 0.1, 'mass_ratio_ci': [0.08, 0.12]},
           'cable_length_detail': {'gravity': 9.81}}
    m = measured(doc, 'below', absorber_mass=500.0)
    assert m.payload_mass == pytest.approx(500.0 * 0.9 / 0.1)
    assert m.mass_sigma == pytest.approx(500.0 * (0.02 / 1.959964) / 0.01)
    assert m.zeta is None and m.length == 20.0
    with pytest.raises(Exception, match='--payload-mass is needed'):
        measured(doc, 'tri_pendulum')


def test_bad_identified_inputs_are_one_error_line(identified, capsys, tmp_path):
    garbage = tmp_path / 'garbage.json'
    garbage.write_text('{"modes": ')
    cases = [
        (['--identified', identified] + ABSORBER, '--payload-mass is needed'),
        (['--identified', garbage, '--payload-mass', 5000] + ABSORBER, 'not JSON'),
        (['--identified', tmp_path / 'none.json', '--payload-mass', 5000] + ABSORBER,
         'none.json'),
        (['--identified', identified, '--payload-mass', 5000, '--cable-length', 20]
         + ABSORBER, 'not with --cable-length'),
        (['--identified', identified, '--curves'], '--curves'),
    ]
    for argv, words in cases:
        status, out, err = run(capsys, *argv)
        lines = err.strip().splitlines()
        assert status == 1 and len(lines) == 1 and lines[0].startswith('ERROR: '), err
        assert words in lines[0], lines[0]
