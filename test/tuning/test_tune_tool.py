"""Tests of the tune command (crane_absorber.tools.tune): table, JSON, inputs."""

import io
import json

from crane_absorber import tuning
from crane_absorber.tools import tune

import pytest


def _run(**options):
    out, err = io.StringIO(), io.StringIO()
    code = tune.command(out=out, err=err, **options)
    return code, out.getvalue(), err.getvalue()


def test_tune_command_default_is_the_papers_case3():
    code, out, err = _run()
    assert code == 0, err
    for name in ('paper', 'corrected', 'numerical', 'optimal', 'critical'):
        assert name in out
    assert '1.3456' in out and '1.3934' in out


def test_tune_command_json_matches_the_library():
    code, out, err = _run(json_output=True, eta=15.0)
    assert code == 0, err
    doc = json.loads(out)
    rows = {row['name']: row for row in doc['tunings']}
    assert set(rows) >= {'paper', 'corrected', 'numerical', 'optimal'}
    expected = tuning.corrected_den_hartog(0.05, 15.0)
    assert rows['corrected']['groups']['gamma'] == pytest.approx(expected.groups['gamma'])
    assert rows['paper']['roots'] == pytest.approx(list(tuning.gamma_roots('paper', 0.05, 15)))
    assert rows['paper']['groups']['d2'] == pytest.approx(tuning.PAPER_D2)
    for row in rows.values():
        perf = row['performance']
        assert perf['absorber_peak'] > perf['payload_peak'] > 0
        assert perf['stroke_ratio'] == pytest.approx(perf['absorber_peak']
                                                     / perf['payload_peak'])
    assert (rows['optimal']['performance']['payload_peak']
            <= rows['corrected']['performance']['payload_peak'])
    assert doc['eta_limit']['paper'] == pytest.approx(tuning.eta_limit(0.05))


def test_tune_command_physical_units_and_case2():
    code, out, err = _run(payload_mass=850.0, cable_length=20.0, arm_mass=50.0,
                          side_arm_length=2.0, payload_damping=14000.0, json_output=True)
    assert code == 0, err
    rows = {row['name']: row for row in json.loads(out)['tunings']}
    assert rows['corrected']['groups']['gamma'] == pytest.approx(
        tuning.gamma_roots('corrected', 0.05, 10.0)[0])
    code, out, err = _run(case=2, mu=0.05, eta=1.0)
    assert code == 0, err
    assert 'Case II' in out and 'given' in out


@pytest.mark.parametrize('options', [
    {'mu': 0.5}, {'eta': -1.0}, {'mu': 0.05, 'payload_mass': 800.0},
    {'payload_mass': 800.0}, {'band': (1.5, 0.5)}, {'case': 1}, {'case': 2, 'gamma': 1.4},
    {'damping_mode': 'sideways'}, {'f1': 0.0}, {'gamma': 0.9},
    {'payload_mass': 850.0, 'cable_length': 20.0, 'arm_mass': 50.0, 'side_arm_length': 2.0,
     'arm_length': 1.0}])
def test_tune_command_bad_input(options):
    code, out, err = _run(**options)
    assert code == 1
    assert err.startswith('ERROR: ')
    assert out == ''


def test_tune_main_parses_arguments(capsys):
    assert tune.main(['--mu', '0.05', '--eta', '12', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['groups']['eta'] == pytest.approx(12.0)
    assert tune.main(['--mu', '0.9']) == 1
    assert capsys.readouterr().err.startswith('ERROR: ')


@pytest.mark.parametrize('number, kind', [(3, 'tri_pendulum'), (2, 'below'), ('3', 'III')])
def test_tune_case_takes_the_kind_names(number, kind):
    # --case keeps taking the paper's numbers and takes the kinds too: the same output.
    options = {'mu': 0.05, 'eta': 1.0} if number == 2 else {'eta': 12.0}
    by_number = _run(case=number, json_output=True, **options)
    by_kind = _run(case=kind, json_output=True, **options)
    assert by_number[0] == by_kind[0] == 0
    assert by_number == by_kind
    assert json.loads(by_kind[1])['case'] == int(number)


def test_tune_main_takes_the_kind_names(capsys):
    assert tune.main(['--case', 'below', '--mu', '0.05', '--eta', '1']) == 0
    text = capsys.readouterr().out
    assert tune.main(['--case', '2', '--mu', '0.05', '--eta', '1']) == 0
    assert capsys.readouterr().out == text
    assert text.startswith('Case II absorber below the payload')
    for bad in ('1', 'cable', 'none', 'sideways'):
        with pytest.raises(SystemExit) as info:
            tune.main(['--case', bad])
        assert info.value.code == 2
        assert '--case' in capsys.readouterr().err


def test_tune_physical_geometry_is_given_or_left_to_the_rules():
    # Without --arm-length / --absorber-length there is no 'given' row and the start is the
    # neutral one (h1 = h2 (1 + sqrt 3), L2 = l), not a tuned default.
    base = {'payload_mass': 850.0, 'cable_length': 20.0, 'payload_damping': 14000.0}
    code, out, err = _run(arm_mass=50.0, side_arm_length=2.0, json_output=True, **base)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['groups']['gamma'] == pytest.approx(1 + 3 ** 0.5)
    assert 'given' not in {row['name'] for row in doc['tunings']}
    code, out, err = _run(case='below', absorber_mass=50.0, json_output=True, **base)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['groups']['eta'] == pytest.approx(1.0)
    code, out, err = _run(case='below', absorber_mass=50.0, absorber_length=19.0, **base)
    assert code == 0 and 'given' in out
    for geometry in ({'arm_length': 0.0, 'arm_mass': 50.0, 'side_arm_length': 2.0},
                     {'case': 2, 'absorber_length': 0.0, 'absorber_mass': 50.0}):
        code, out, err = _run(**geometry, **base)
        assert code == 1 and err.startswith('ERROR: ') and 'length' in err and out == ''
