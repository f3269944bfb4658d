"""Tests of the study commands sweep, map, descent and tune (curves, files) on small grids."""

import argparse
import csv
import io
import json

from crane_absorber import model, progress, tuning
from crane_absorber.studies import continuation
from crane_absorber.studies import maps
from crane_absorber.tools import _common
from crane_absorber.tools import descent as descent_tool
from crane_absorber.tools import map as map_tool
from crane_absorber.tools import sweep as sweep_tool
from crane_absorber.tools import tune as tune_tool
from crane_absorber.tuning import curves as curves_module
import numpy as np
import pytest


def _run(module, **options):
    out, err = io.StringIO(), io.StringIO()
    code = module.command(out=out, err=err, **options)
    return code, out.getvalue(), err.getvalue()


def _read_csv(path):
    with open(path, newline='', encoding='utf-8') as stream:
        rows = list(csv.DictReader(stream))
    return rows


SMALL_SWEEP = {'case': 'none', 'd1': 0.1, 'f1': 0.01, 'n_range': (0.8, 1.2), 'points': 5,
               'settle': 8, 'steps_per_period': 24, 'zone_points': 0}


def test_sweep_writes_csv_png_and_json(tmp_path):
    code, out, err = _run(sweep_tool, out_dir=tmp_path, json_output=True, **SMALL_SWEEP)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['case'] == 'none' and doc['mode'] == 'groups'
    assert (tmp_path / 'sweep.png').stat().st_size > 1000
    rows = _read_csv(tmp_path / 'sweep.csv')
    assert len(rows) == 5
    n = [float(r['n']) for r in rows]
    np.testing.assert_allclose(n, np.linspace(0.8, 1.2, 5))
    up = np.array([float(r['up_payload_rad']) for r in rows])
    lin = np.array([float(r['linear_payload_rad']) for r in rows])
    np.testing.assert_allclose(up, lin, rtol=0.03)        # f1 = 0.01: nearly linear
    peak = doc['curves'][0]['peak']['up_payload']
    assert peak == pytest.approx(up.max())
    # A second run refuses to overwrite, --force replaces.
    code, out, err = _run(sweep_tool, out_dir=tmp_path, **SMALL_SWEEP)
    assert code == 1 and err.startswith('ERROR: ') and 'already' in err and out == ''
    code, out, err = _run(sweep_tool, out_dir=tmp_path, force=True, plot=False,
                          **SMALL_SWEEP)
    assert code == 0, err
    assert 'wrote' in out


def test_sweep_family_with_baseline_in_physical_units(tmp_path):
    code, out, err = _run(sweep_tool, out_dir=tmp_path, json_output=True, case='2',
                          payload_mass=950.0, cable_length=20.0, absorber_mass=50.0,
                          absorber_length=20.0, payload_damping=14000.0,
                          absorber_damping=3000.0, vary=['absorber_length', '18', '22'],
                          baseline=True, omega_range=(0.5, 0.9), points=4, settle=6,
                          steps_per_period=20, plot=False, zone_points=0)
    assert code == 0, err
    doc = json.loads(out)
    labels = [c['label'] for c in doc['curves']]
    assert labels == ['absorber_length = 18', 'absorber_length = 22', 'payload alone']
    rows = _read_csv(tmp_path / 'sweep.csv')
    omega = sorted({float(r['omega_rad_s']) for r in rows})
    np.testing.assert_allclose(omega, np.linspace(0.5, 0.9, 4))
    alone = [r for r in rows if r['label'] == 'payload alone']
    assert all(float(r['up_absorber_rad']) == 0.0 for r in alone)


def test_map_command_groups_and_physical_units_agree(tmp_path):
    common = {'case': '3', 'method': 'linear', 'plot': False, 'json_output': True}
    code, out, err = _run(map_tool, out_dir=tmp_path / 'groups', mu=0.05, eta=10.0,
                          gamma=1.4, d1=0.05, d2=0.04, f1=0.002,
                          x=('n', 0.8, 1.2, 3), y=('d2', 0.02, 0.06, 2), **common)
    assert code == 0, err
    groups = json.loads(out)
    # The same crane in SI: m + 3M = 1000 kg, l = 20 m, h2 = 2 m, h1 = 2.8 m.
    omega = (model.GRAVITY / 20.0) ** 0.5
    inertia = 50.0 * (2.8 ** 2 + 2 * 2.0 ** 2)
    code, out, err = _run(map_tool, out_dir=tmp_path / 'si', payload_mass=850.0,
                          cable_length=20.0, arm_mass=50.0, arm_length=2.8,
                          side_arm_length=2.0, payload_damping=0.05 * omega * 1000 * 400,
                          absorber_damping=0.04 * omega * inertia, force_amplitude=19.62,
                          direction='follower', damping_mode='absolute',
                          x=('n', 0.8, 1.2, 3), y=('d2', 0.02, 0.06, 2), **common)
    assert code == 0, err
    si = json.loads(out)
    # A physical crane over group axes is mapped in groups with its scale kept.
    assert (si['input_mode'], si['mode'], groups['input_mode']) == ('physical', 'groups',
                                                                    'groups')
    a = _read_csv(tmp_path / 'groups' / 'map.csv')
    b = _read_csv(tmp_path / 'si' / 'map.csv')
    np.testing.assert_allclose([float(r['linear_payload_rad']) for r in a],
                               [float(r['linear_payload_rad']) for r in b], rtol=1e-9)
    assert groups['ranges']['linear_payload']['max'] == pytest.approx(
        si['ranges']['linear_payload']['max'], rel=1e-9)


def test_map_command_nonlinear_small_grid_with_a_rule(tmp_path):
    code, out, err = _run(map_tool, out_dir=tmp_path, json_output=True, case='3',
                          x=('eta', 4.0, 12.0, 3), y=('mu', 0.05, 0.1, 2),
                          gamma_rule='paper', settle=5, measure=1)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['points'] == 6 and doc['invalid'] == 2        # eta = 4 < eta_lim(0.05, 0.1)
    assert doc['x']['name'] == 'eta' and doc['fixed']['gamma'] == 'paper Den Hartog rule'
    assert (tmp_path / 'map.png').exists()
    rows = _read_csv(tmp_path / 'map.csv')
    assert {'nonlinear_payload_rad', 'linear_absorber_rad', 'valid'} <= set(rows[0])
    assert sum(int(r['valid']) for r in rows) == 4


def test_map_command_physical_axes(tmp_path):
    code, out, err = _run(map_tool, out_dir=tmp_path, json_output=True, case='3',
                          payload_mass=850.0, cable_length=20.0, arm_mass=50.0,
                          side_arm_length=2.0, payload_damping=14000.0,
                          x=('cable_length', 15.0, 30.0, 3), y=('arm_length', 2.5, 3.0, 2),
                          method='linear', plot=False)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['y']['values'] == [2.5, 3.0]
    assert 'arm length h1' in ' '.join(doc['notes'])       # default h1 came from the rule


def test_descent_command(tmp_path):
    code, out, err = _run(descent_tool, out_dir=tmp_path, json_output=True, to_length=22.0,
                          speed=1.0, step=0.02, hold_after=5.0, d1=0.1)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['end_length'] == 22.0 and doc['mode'] == 'den_hartog'
    assert set(doc['variants']) == {'baseline', 'frozen', 'retuned'}
    rows = _read_csv(tmp_path / 'descent.csv')
    assert float(rows[-1]['cable_length_m']) == pytest.approx(22.0, abs=1e-3)
    assert 'retuned_arm_length_m' in rows[0]
    assert len(_read_csv(tmp_path / 'descent_quasi_static.csv')) > 10
    assert (tmp_path / 'descent.png').exists()


def test_descent_to_eta_in_physical_units(tmp_path):
    code, out, err = _run(descent_tool, out_dir=tmp_path, json_output=True, case='3',
                          payload_mass=850.0, cable_length=20.0, arm_mass=50.0,
                          side_arm_length=2.0, payload_damping=28000.0, to_eta=11.0,
                          speed=1.0, step=0.02, hold_after=2.0, forcing='free', plot=False)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['end_length'] == pytest.approx(22.0)
    assert doc['forcing'] == 'free' and 'descent_quasi_static.csv' not in str(doc['files'])


def test_tune_curves_and_table_files(tmp_path):
    code, out, err = _run(tune_tool, curves=True, mus=[0.05], eta_range=(4.0, 10.0), points=2,
                          optimal=False, out_dir=tmp_path, json_output=True)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['gamma']['paper'][0][0] is None            # eta = 4 < eta_lim = 4.96
    assert doc['gamma']['paper'][0][1] == pytest.approx(1.3456, abs=1e-4)
    assert doc['gamma']['corrected'][0][1] == pytest.approx(
        tuning.gamma_roots('corrected', 0.05, 10.0)[0])
    assert doc['gamma']['numerical'][0][0] is not None     # the optimum exists anyway
    assert doc['eta_limit']['paper'][0] == pytest.approx(tuning.eta_limit(0.05))
    rows = _read_csv(tmp_path / 'tune_curves.csv')
    assert len(rows) == 2 and 'absorber_peak_corrected_rad' in rows[0]
    assert (tmp_path / 'tune_curves.png').exists()
    code, out, err = _run(tune_tool, out_dir=tmp_path)
    assert code == 0, err
    rows = _read_csv(tmp_path / 'tune.csv')
    assert [r['rule'] for r in rows][:4] == ['paper', 'corrected', 'numerical', 'optimal']
    assert float(rows[0]['gamma']) == pytest.approx(1.3456, abs=1e-4)
    assert (tmp_path / 'tune.png').exists()
    code, out, err = _run(tune_tool, out_dir=tmp_path)
    assert code == 1 and 'already' in err


@pytest.mark.parametrize('module, options, text', [
    (sweep_tool, {'mu': 0.05, 'payload_mass': 800.0}, 'not both'),
    (sweep_tool, {'case': '2', 'gamma': 1.3}, 'do not apply'),
    (sweep_tool, {'vary': ['zeta', '1']}, 'not an input'),
    (sweep_tool, {'n_range': (1.2, 0.8)}, 'LO < HI'),
    (sweep_tool, {'case': '3', 'payload_mass': 800.0, 'cable_length': 20.0}, 'missing'),
    (sweep_tool, {'case': '3', 'eta': 3.0}, 'eta_lim'),
    (map_tool, {'x': ('zeta', 1, 2, 3)}, 'not an input'),
    (map_tool, {'x': ('eta', 5, 20, 3), 'y': ('eta', 5, 20, 3)}, 'both'),
    (map_tool, {'case': '2', 'gamma_rule': 'paper'}, 'Case III'),
    (map_tool, {'mu': 0.9}, 'mu'),
    (descent_tool, {'case': '2', 'mu': 0.05, 'eta': 1.0, 'to_length': 30.0,
                    'to_eta': 2.0}, 'not both'),
    (descent_tool, {'mode': 'fastest'}, 'mode'),
    (tune_tool, {'curves': True, 'mu': 0.05}, '--curves'),
])
def test_bad_inputs_print_an_error_and_return_1(tmp_path, module, options, text):
    code, out, err = _run(module, out_dir=tmp_path, **options)
    assert code == 1
    assert err.startswith('ERROR: ') and text in err
    assert out == ''
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize('module', [sweep_tool, map_tool, descent_tool, tune_tool])
def test_help(module, capsys):
    with pytest.raises(SystemExit) as info:
        module.main(['--help'])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert '--json' in text and '--out' in text and '--force' in text


def test_main_parses_arguments(tmp_path, capsys):
    code = sweep_tool.main(['--case', 'none', '--d1', '0.1', '--f1', '0.01', '--n-range',
                            '0.9', '1.1', '--points', '3', '--settle', '5', '--measure', '1',
                            '--steps-per-period', '20', '--no-plot', '--json', '--out',
                            str(tmp_path)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['groups']['d1'] == pytest.approx(0.1)
    code = map_tool.main(['--case', '2', '--x', 'eta', '0.5', '2', '3', '--y', 'mu', '0.02',
                          '0.1', '2', '--method', 'linear', '--no-plot', '--out',
                          str(tmp_path / 'm')])
    assert code == 0
    assert 'smallest payload amplitude' in capsys.readouterr().out


def test_case_spec_physical_to_groups_round_trip():
    spec = _common.build_case({'case': '3', 'payload_mass': 850.0, 'cable_length': 25.0,
                               'arm_mass': 40.0, 'arm_length': 2.9, 'side_arm_length': 2.1,
                               'payload_damping': 9000.0, 'absorber_damping': 20.0,
                               'force_amplitude': 30.0, 'force_frequency': 0.55})
    groups = spec.as_groups()
    a, b = spec.crane.reduce(), groups.crane.reduce()
    for name in ('hub_mass', 'first_moment', 'inertia', 'cable_length', 'suspension_damping',
                 'joint_damping'):
        assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-12)
    assert groups.force.amplitude == pytest.approx(30.0)
    assert groups.force.frequency == pytest.approx(0.55)
    crane, force = spec.build(n=1.0)
    assert force.frequency == pytest.approx(crane.groups()['omega'])


def test_progress_bar_is_silent_off_a_terminal_and_draws_when_forced():
    quiet = io.StringIO()
    bar = progress.ProgressBar('x', stream=quiet)
    bar(1, 2)
    bar(2, 2)
    bar.close()
    assert quiet.getvalue() == '' and (bar.done, bar.total) == (2, 2)
    loud = io.StringIO()
    clock = iter(range(100)).__next__
    with progress.ProgressBar('map', stream=loud, enabled=True, clock=clock) as bar:
        for i in range(1, 5):
            bar(i, 4)
    text = loud.getvalue()
    assert text.count('\r') == 4 and text.endswith('\n') and '4/4' in text


def test_library_functions_are_importable_for_figures():
    """The figure-regeneration helper calls these directly."""
    assert callable(continuation.sweep) and callable(maps.steady_map)
    assert callable(curves_module.gamma_curves) and callable(sweep_tool.run)
    curves = curves_module.gamma_curves([0.05], [10.0], rules=('paper', 'corrected'))
    assert curves.gamma['paper'][0, 0] == pytest.approx(1.3456, abs=1e-4)
    assert np.isfinite(curves.absorber_peak['corrected'][0, 0])


def test_study_modules_and_commands_do_not_import_matplotlib_or_rclpy():
    """Only drawing a figure loads matplotlib (crane_absorber.plotting.studies, on demand)."""
    import subprocess
    import sys

    code = ('import sys\n'
            'import crane_absorber.studies.maps, crane_absorber.studies.continuation\n'
            'import crane_absorber.studies.descent\n'
            'import crane_absorber.progress, crane_absorber.tools.sweep\n'
            'import crane_absorber.tools.map, crane_absorber.tools.descent\n'
            'import crane_absorber.tools.tune\n'
            'print(sorted(m for m in ("matplotlib", "rclpy") if m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.strip() == '[]'


@pytest.mark.parametrize('number, kind', [('none', 'none'), ('1', 'cable'), ('2', 'below'),
                                          ('3', 'tri_pendulum')])
def test_case_takes_the_paper_number_or_the_kind_and_prints_the_number(
        tmp_path, capsys, number, kind):
    """--case 2 and --case below build the same crane; the JSON keeps the case number."""
    docs = []
    for i, text in enumerate((number, kind)):
        code = map_tool.main(['--case', text, '--method', 'linear', '--no-plot', '--json',
                              '--out', str(tmp_path / str(i))])
        assert code == 0
        docs.append(json.loads(capsys.readouterr().out))
    assert docs[0]['case'] == docs[1]['case'] == number
    assert docs[0]['crane'] == docs[1]['crane']
    assert docs[0]['ranges'] == docs[1]['ranges']
    spec = _common.build_case({'case': kind})
    assert spec.kind == kind and spec.case == number


def test_case_rejects_an_unknown_or_excluded_kind(capsys):
    with pytest.raises(SystemExit) as info:
        map_tool.main(['--case', '4'])
    assert info.value.code == 2
    assert "invalid case '4'" in capsys.readouterr().err
    parser = _common.new_parser('x', 'Summary.\n\nMore.')
    _common.add_case_options(parser, cases=('2', '3'))
    assert parser.parse_args(['--case', 'III']).case == 'tri_pendulum'
    with pytest.raises(SystemExit):
        parser.parse_args(['--case', 'cable'])
    assert '2 or below' in parser.format_help() and '1 or cable' not in parser.format_help()


def test_argparse_types_wrap_the_package_validators():
    assert _common.finite_float('2.5') == 2.5
    assert _common.positive_int('3') == 3
    for bad in ('nan', 'inf', 'x'):
        with pytest.raises(argparse.ArgumentTypeError):
            _common.finite_float(bad)
    for bad in ('0', '-2', '1.5', 'x'):
        with pytest.raises(argparse.ArgumentTypeError):
            _common.positive_int(bad)
    with pytest.raises(_common.InputError, match='--vary'):
        _common.parse_values(['1', 'inf'], 'vary')
