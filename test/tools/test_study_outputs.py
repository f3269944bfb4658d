"""The study commands check every argument first, replace their own outputs and flag results."""

import io
import json
import os

from crane_absorber import execution, model, progress
from crane_absorber.report import cli as report_cli
from crane_absorber.tools import _common
from crane_absorber.tools import descent as descent_tool
from crane_absorber.tools import map as map_tool
from crane_absorber.tools import sweep as sweep_tool
from crane_absorber.tools import tune as tune_tool
import pytest


def _run(module, **options):
    out, err = io.StringIO(), io.StringIO()
    code = module.command(out=out, err=err, **options)
    return code, out.getvalue(), err.getvalue()


SMALL = {
    map_tool: {'x': ('eta', 6.0, 12.0, 3), 'y': ('mu', 0.02, 0.06, 2), 'method': 'linear'},
    sweep_tool: {'case': 'none', 'd1': 0.1, 'f1': 0.01, 'n_range': (0.8, 1.2), 'points': 4,
                 'settle': 4, 'steps_per_period': 24},
    descent_tool: {'to_length': 21.0, 'speed': 1.0, 'step': 0.05, 'hold_after': 1.0,
                   'd1': 0.1, 'plot': False},
}
PHYSICAL = {'case': '3', 'payload_mass': 850.0, 'cable_length': 20.0, 'arm_mass': 50.0,
            'side_arm_length': 2.0, 'payload_damping': 14000.0}


def _foreign(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('not written by the command\n', encoding='utf-8')


@pytest.mark.parametrize('module, options, text', [
    (map_tool, {'x': ('foo', '1', '2', '3')}, 'axis foo: not an input'),
    (map_tool, {'x': ('eta', '1', '2', 'x')}, 'expected NAME LO HI COUNT'),
    (map_tool, {'x': ('eta', 6.0, 12.0, 3), 'gamma_rule': 'paper', 'case': '2'},
     '--gamma-rule applies to Case III'),
    (map_tool, {'x': ('eta', 6.0, 12.0, 3), 'settle': -1.0}, 'periods_settle'),
    (map_tool, {'x': ('eta', 6.0, 12.0, 3), 'workers': 2, 'scheduler': 'tcp://h:1'},
     'give one'),
    (sweep_tool, {'points': 1}, '--points 1'),
    (sweep_tool, {'vary': ['bogus', '1']}, '--vary bogus'),
    (sweep_tool, {'steps_per_period': 2}, 'steps_per_period'),
    (descent_tool, {'speed': -1.0}, 'speed'),
    (descent_tool, {'case': '1'}, 'a descent retunes'),
    (descent_tool, {'to_length': 30.0, 'to_eta': 12.0}, 'not both'),
])
def test_argument_errors_come_before_output_errors(tmp_path, monkeypatch, module, options,
                                                   text):
    monkeypatch.chdir(tmp_path)
    for name in ('map.csv', 'sweep.csv', 'descent.csv'):
        _foreign(tmp_path / 'out' / module.NAME / name)
    code, out, err = _run(module, **options)
    assert code == 1 and out == ''
    assert err.startswith('ERROR: ') and text in err and 'already' not in err, err
    # The same options without the mistake reach the output check.
    code, out, err = _run(module, **SMALL[module])
    assert code == 1 and 'exists already' in err


def test_map_with_a_bad_axis_names_it_not_the_existing_map(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _foreign(tmp_path / 'out' / 'map' / 'map.csv')
    assert map_tool.main(['--x', 'foo', '1', '2', '3']) == 1
    err = capsys.readouterr().err
    assert 'foo' in err and 'exists' not in err


def test_tune_checks_the_crane_before_the_output(tmp_path):
    _foreign(tmp_path / 'tune.csv')
    code, out, err = _run(tune_tool, gamma=0.9, out_dir=tmp_path)
    assert code == 1 and 'gamma' in err and 'already' not in err
    _foreign(tmp_path / 'curves' / 'tune_curves.csv')
    code, out, err = _run(tune_tool, curves=True, points=1, out_dir=tmp_path / 'curves')
    assert code == 1 and '--points 1' in err and 'already' not in err


@pytest.mark.parametrize('module', [map_tool, sweep_tool, descent_tool])
def test_each_study_runs_twice_with_its_default_output_directory(tmp_path, monkeypatch,
                                                                 module):
    monkeypatch.chdir(tmp_path)
    for attempt in range(2):
        code, out, err = _run(module, **SMALL[module])
        assert code == 0, (attempt, err)
        assert f'wrote out/{module.NAME}/{module.NAME}.csv' in out
    manifest = json.loads((tmp_path / 'out' / module.NAME / _common.MANIFEST).read_text())
    assert f'{module.NAME}.csv' in manifest[module.NAME]
    # A file changed since the command wrote it is no longer the command's own.
    table = tmp_path / 'out' / module.NAME / f'{module.NAME}.csv'
    with open(table, 'a', encoding='utf-8') as stream:
        stream.write('# edited by hand\n')
    code, out, err = _run(module, **SMALL[module])
    assert code == 1 and 'changed since' in err and str(table.relative_to(tmp_path)) in err
    code, out, err = _run(module, force=True, **SMALL[module])
    assert code == 0, err


def test_tune_curves_run_twice_in_the_default_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    options = {'curves': True, 'mus': [0.05], 'eta_range': (8.0, 10.0), 'points': 2,
               'optimal': False}
    for attempt in range(2):
        code, out, err = _run(tune_tool, **options)
        assert code == 0, (attempt, err)
    # Another command's file of the same name is not tune's own.
    manifest = tmp_path / 'out' / 'tune' / _common.MANIFEST
    doc = json.loads(manifest.read_text())
    manifest.write_text(json.dumps({'map': doc['tune']}))
    code, out, err = _run(tune_tool, **options)
    assert code == 1 and 'not written by tune here' in err


def test_an_explicit_out_holding_another_file_still_needs_force(tmp_path):
    target = tmp_path / 'results'
    _foreign(target / 'map.csv')
    code, out, err = _run(map_tool, out_dir=target, plot=False, **SMALL[map_tool])
    assert code == 1 and 'exists already: use --force' in err
    assert (target / 'map.csv').read_text() == 'not written by the command\n'
    code, out, err = _run(map_tool, out_dir=target, plot=False, force=True, **SMALL[map_tool])
    assert code == 0, err
    # An explicit directory keeps no record: its outputs are only replaced with --force.
    assert not (target / _common.MANIFEST).exists()
    code, out, err = _run(map_tool, out_dir=target, plot=False, **SMALL[map_tool])
    assert code == 1 and 'already' in err


def test_a_default_directory_record_that_does_not_match_is_ignored(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    directory = tmp_path / 'out' / 'map'
    _foreign(directory / 'map.csv')
    (directory / _common.MANIFEST).write_text('{"map": {"map.csv": {"size": 1}}}')
    code, out, err = _run(map_tool, plot=False, **SMALL[map_tool])
    assert code == 1 and 'not written by map here' in err
    (directory / _common.MANIFEST).write_text('not json')
    code, out, err = _run(map_tool, plot=False, **SMALL[map_tool])
    assert code == 1 and 'already' in err


@pytest.mark.parametrize('module, extra', [
    (map_tool, {'x': ('n', 0.9, 1.1, 3), 'y': ('d2', 0.02, 0.06, 2), 'method': 'linear'}),
    (sweep_tool, {'n_range': (0.9, 1.1), 'points': 3, 'settle': 2, 'measure': 1,
                  'steps_per_period': 20}),
])
def test_the_damping_default_follows_the_unit_system(tmp_path, module, extra):
    physical = dict(PHYSICAL, **extra)
    code, out, err = _run(module, out_dir=tmp_path / 'si', plot=False, json_output=True,
                          **physical)
    assert code == 0, err
    doc = json.loads(out)
    assert (doc['damping_mode'], doc['damping_default']) == ('relative', True)
    assert 'damping relative (hub bearing), the default with physical units' in doc['crane']
    code, out, err = _run(module, out_dir=tmp_path / 'si_text', plot=False, **physical)
    assert 'damping relative (hub bearing), the default with physical units' in \
        out.splitlines()[0]
    code, out, err = _run(module, out_dir=tmp_path / 'si_abs', plot=False, json_output=True,
                          damping_mode='absolute', **physical)
    doc = json.loads(out)
    assert (doc['damping_mode'], doc['damping_default']) == ('absolute', False)
    assert "damping absolute (the paper's))" in doc['crane']
    groups = dict({'case': '3'}, **extra)
    code, out, err = _run(module, out_dir=tmp_path / 'groups', plot=False, json_output=True,
                          **groups)
    doc = json.loads(out)
    assert (doc['damping_mode'], doc['damping_default']) == ('absolute', True)
    assert "damping absolute (the paper's), the default with paper groups" in doc['crane']


def test_the_built_crane_carries_the_default_damping_mode():
    si = _common.build_case(dict(PHYSICAL))
    assert si.crane.absorber.damping_mode == 'relative' and si.damping_default
    groups = _common.build_case({'case': '2'})
    assert groups.crane.absorber.damping_mode == 'absolute' and groups.damping_default
    chosen = _common.build_case(dict(PHYSICAL, damping_mode='absolute'))
    assert chosen.crane.absorber.damping_mode == 'absolute' and not chosen.damping_default


def test_tune_header_and_json_say_which_damping(tmp_path):
    code, out, err = _run(tune_tool, **{k: v for k, v in PHYSICAL.items() if k != 'case'})
    assert code == 0, err
    assert 'damping relative (hub bearing), the default with physical units' in out
    code, out, err = _run(tune_tool, json_output=True)
    doc = json.loads(out)
    assert (doc['damping_mode'], doc['damping_default']) == ('absolute', True)
    assert doc['warnings'] == []      # the paper's section 5 point: nothing to flag


def test_tune_flags_an_arm_at_its_search_bound_and_taller_than_the_cable(tmp_path):
    code, out, err = _run(tune_tool, eta=3.0, json_output=True)
    assert code == 0, err
    doc = json.loads(out)
    flags = {t['name']: t.get('flags') for t in doc['tunings']}
    assert set(flags['numerical']) == {'bound', 'height'} == set(flags['optimal'])
    text = ' '.join(doc['warnings'])
    assert 'upper bound of its search' in text and 'taller than its cable' in text
    assert 'h1 + h2/2 = 21.55 m' in text and 'l = 20 m' in text
    code, out, err = _run(tune_tool, eta=3.0, out_dir=tmp_path)
    rows = [line for line in out.splitlines() if line.startswith('numerical')]
    assert rows[0].endswith('bound,height')
    assert sum(line.startswith('WARNING: ') for line in out.splitlines()) == 4
    table = (tmp_path / 'tune.csv').read_text().splitlines()
    assert table[0].endswith(',flags') and any(r.endswith(',"bound,height"') for r in table)


def test_absorber_fit_of_the_tri_pendulum():
    def crane(h1, h2, length=20.0):
        return model.Crane(model.Payload(850.0, length), model.TriPendulum(50.0, h1, h2))
    assert _common.absorber_fit(crane(2.8, 2.0)) == []
    assert _common.absorber_fit(crane(18.0, 4.0)) == []               # 20 m exactly fits
    assert 'taller than its cable' in _common.absorber_fit(crane(18.5, 4.0))[0]
    assert 'cannot hang there' in _common.absorber_fit(crane(45.0, 40.0))[0]
    below = model.Crane(model.Payload(850.0, 20.0), model.HangingAbsorber(50.0, 30.0))
    assert _common.absorber_fit(below) == []


def test_a_map_minimum_on_the_edge_of_the_grid_is_flagged(tmp_path):
    # The payload swings less the heavier the absorber: the minimum is at the largest mu.
    code, out, err = _run(map_tool, out_dir=tmp_path, plot=False, json_output=True,
                          x=('eta', 8.0, 12.0, 3), y=('mu', 0.02, 0.1, 3), method='linear')
    assert code == 0, err
    doc = json.loads(out)
    assert doc['best_linear']['mu'] == pytest.approx(0.1)
    assert any('edge of the grid' in w and 'mu = 0.1 (highest of its axis)' in w
               for w in doc['warnings'])
    code, out, err = _run(map_tool, out_dir=tmp_path, plot=False, force=True,
                          x=('eta', 8.0, 12.0, 3), y=('mu', 0.02, 0.1, 3), method='linear')
    assert 'WARNING: the smallest linear payload amplitude is on the edge' in out


def test_edge_warnings_spare_an_inner_minimum_and_short_axes():
    class Info:
        x_name, y_name, x, y = 'eta', 'mu', [1.0, 2.0, 3.0], [0.1, 0.2]

    class Stats:
        best = {False: (2.0, 0.2, 0.01), True: (3.0, 0.1, 0.01)}
    warnings = map_tool.edge_warnings(Info, Stats)
    # The linear minimum is inside along eta; mu has two values only: not flagged.
    assert len(warnings) == 1 and 'nonlinear' in warnings[0] and 'eta = 3' in warnings[0]


def test_unsteady_steps_are_flagged_with_the_remedy(tmp_path):
    # No settling and one measured period on a lightly damped payload: steps stay unsteady.
    code, out, err = _run(sweep_tool, out_dir=tmp_path, plot=False, json_output=True,
                          case='none', d1=0.01, f1=0.002, n_range=(0.9, 1.1), points=5,
                          settle=0.0, measure=1, steps_per_period=20)
    assert code == 0, err
    doc = json.loads(out)
    assert doc['unsteady_steps'] > 0
    text = [w for w in doc['warnings'] if 'unsteady steps' in w]
    assert text and '--settle' in text[0] and f"{doc['unsteady_steps']} unsteady" in text[0]
    assert _common.unsteady_warning(0, 20, 3) is None


def test_the_progress_bar_shows_the_time_left():
    stream = io.StringIO()
    clock = iter([0.0, 10.0, 20.0, 30.0, 40.0]).__next__
    with progress.ProgressBar('map', stream=stream, enabled=True, clock=clock) as bar:
        bar(1, 4)
        bar(2, 4)
        bar(4, 4)
    frames = stream.getvalue().split('\r')[1:]
    assert frames[0].rstrip().endswith('10.0 s, 30 s left')
    assert frames[1].rstrip().endswith('20.0 s, 20 s left')
    assert 'left' not in frames[2]                   # done: no time left shown
    assert progress.format_seconds(125) == '2 min 5 s'
    assert progress.format_seconds(7300) == '2 h 1 min'
    assert progress.time_left(5.0, 0, 10) is None


def _square(value):
    return value * value


def test_reproduce_draws_the_studies_inside_its_sections():
    stream = io.StringIO()
    bars = report_cli.SectionProgress(stream=stream, enabled=True)
    runner = bars.watch(execution.InProcess())
    assert execution.is_local(runner)          # the studies still see the in-process runner
    bars.start('fig08', 2, 5)
    chunks = [execution.Chunk((v,)) for v in range(3)]
    assert execution.run(_square, chunks, executor=runner, label='map') == [0, 1, 4]
    text = stream.getvalue()
    assert '[2/5] fig08 map 1 [' in text and '3/3' in text and text.endswith('\n')
    quiet = report_cli.SectionProgress(stream=io.StringIO(), enabled=None)
    execution.run(_square, chunks, executor=quiet.watch(execution.InProcess()))
    assert quiet.stream.getvalue() == ''


def test_paths_are_relative_to_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    paths = _common.output_paths(None, 'map', ['map.csv'], False)
    assert paths.managed and str(paths['map.csv']) == os.path.join('out', 'map', 'map.csv')
