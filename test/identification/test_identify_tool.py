"""
The identify command on records of the project's own sim and on CSV files, bad input included.

The sim records (``sim_records``) are a 20 m payload released from 0.1 rad with a damping
ratio of 0.03, recorded as every topic type the command reads, and a hoisting record (20 m,
then 12 m). Every bad record goes through the command: one ERROR line, or a note.
"""

import json
import math
from pathlib import Path
import sys

from crane_absorber import bags
from crane_absorber.tools import identify
import numpy as np
import pytest
from std_msgs.msg import Float64

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sim_records  # noqa: E402,I100

F0 = math.sqrt(9.81 / sim_records.LENGTH) / (2 * math.pi)


@pytest.fixture(scope='module')
def swing_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('swing') / 'swing20'
    sim_records.write_swing(path, duration=120.0, rate=20.0)
    return path


@pytest.fixture(scope='module')
def hoist_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('hoist') / 'hoist'
    sim_records.write_swing(path, duration=220.0, rate=20.0, hoist=[(100.0, 12.0)],
                            sensors=False)
    return path


def run(capsys, *argv):
    status = identify.main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def run_json(capsys, tmp_path, *argv):
    status, out, err = run(capsys, *argv, '--json', '--out', tmp_path / 'out', '--force')
    assert status == 0, err
    return json.loads(out)


def one_error(capsys, *argv):
    status, out, err = run(capsys, *argv)
    assert status == 1, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('ERROR: '), err
    return lines[0]


def test_a_20_m_sim_gives_its_cable_length_frequency_and_damping(swing_bag, capsys, tmp_path):
    status, out, err = run(capsys, swing_bag, '--out', tmp_path / 'out')
    assert status == 0, err
    assert 'effective pendulum length' in out and 'free_decay' in out
    for name in identify.FILES:
        assert (tmp_path / 'out' / name).is_file(), name
    doc = json.loads((tmp_path / 'out' / 'identify.json').read_text())
    assert abs(doc['cable_length'] / sim_records.LENGTH - 1) < 0.03, doc['cable_length']
    lo, hi = doc['cable_length_ci']
    assert lo <= doc['cable_length'] <= hi
    mode = doc['modes'][0]
    assert abs(mode['frequency'] / F0 - 1) < 0.02, mode
    assert abs(mode['damping_ratio'] / sim_records.ZETA - 1) < 0.25, mode
    assert doc['commanded_length'] == pytest.approx(sim_records.LENGTH)
    assert doc['time_base'].startswith('simulated')
    rows = (tmp_path / 'out' / 'identify.csv').read_text().splitlines()
    assert rows[0].startswith('segment,start,end,commanded_length,kind,frequency')
    kinds = [r.split(',')[4] for r in rows[1:]]
    assert kinds == ['mode', 'cable_length']
    # The same outputs in an explicit folder are only replaced with --force.
    line = one_error(capsys, swing_bag, '--out', tmp_path / 'out')
    assert 'already' in line and '--force' in line


@pytest.mark.parametrize('topic, field, units', [
    ('/hook/imu', None, 'rad'), ('/hook/imu', 'angular_velocity.y', 'rad/s'),
    ('/hook/position', 'x', 'm'), ('/hook/tilt', 'y', 'rad'), ('/hook/angle', None, 'rad'),
    ('/joint_states', 'velocity', 'rad/s')])
def test_every_topic_type_gives_the_same_mode(swing_bag, capsys, tmp_path, topic, field, units):
    argv = [swing_bag, '--topic', topic] + (['--field', field] if field else [])
    doc = run_json(capsys, tmp_path, *argv)
    assert doc['units'] == units
    assert abs(doc['modes'][0]['frequency'] / F0 - 1) < 0.02, doc['modes']
    assert abs(doc['cable_length'] / sim_records.LENGTH - 1) < 0.03
    if units == 'rad':      # an angle: corrected for its amplitude
        assert doc['cable_length_detail']['amplitude'] > 0.0
    else:
        assert doc['cable_length_detail']['amplitude'] is None


def test_the_hoisting_record_is_identified_per_stretch_of_constant_length(hoist_bag, capsys,
                                                                          tmp_path):
    status, out, err = run(capsys, hoist_bag, '--out', tmp_path / 'out')
    assert status == 0, err
    assert 'Stretches of constant cable length' in out
    doc = json.loads((tmp_path / 'out' / 'identify.json').read_text())
    stretches = doc['segments']
    assert [round(s['commanded_length'], 6) for s in stretches] == [20.0, 12.0]
    first, second = stretches
    assert first['start'] == pytest.approx(0.0) and first['end'] <= 100.0 + 0.05
    assert second['start'] > 100.0 + 12.0       # the move, 8 m at 0.5 m/s, left out
    for s in stretches:
        assert abs(s['cable_length'] / s['commanded_length'] - 1) < 0.03, s
        f = math.sqrt(9.81 / s['commanded_length']) / (2 * math.pi)
        assert abs(s['modes'][0]['frequency'] / f - 1) < 0.02, s
    longest = max(stretches, key=lambda s: s['end'] - s['start'])
    assert doc['segment']['start'] == longest['start']     # the longest stretch on top
    assert doc['modes'] == longest['modes']
    assert any('hoisting moves' in n for n in doc['notes'])
    # Whole, the record mixes the two lengths: --no-segments says nothing of stretches.
    whole = run_json(capsys, tmp_path, hoist_bag, '--no-segments')
    assert 'segments' not in whole


def test_a_payload_with_a_hanging_absorber_gives_two_modes_and_the_pair(capsys, tmp_path):
    # Case II in the sim: 500 kg hung 16 m below a 5000 kg payload on 20 m; the absorber's
    # own frequency (from its length) is the known value of the two-mode estimate.
    bag = tmp_path / 'below'
    sim_records.write_swing(bag, settings={
        'absorber.kind': 'below', 'payload.mass': 5000.0, 'payload.cable_length': 20.0,
        'payload.damping': 2000.0, 'absorber.mass': 500.0, 'absorber.length': 16.0,
        'absorber.damping': 20.0, 'absorber.damping_mode': 'absolute',
        'payload.initial_angle': 0.05, 'force.amplitude': 0.0}, duration=600.0, rate=10.0,
        sensors=False)
    absorber = math.sqrt(9.81 / 16.0) / (2 * math.pi)
    doc = run_json(capsys, tmp_path, bag, '--absorber-frequency', absorber)
    assert doc['method'] == 'free_decay', doc['reason']
    assert len(doc['modes']) == 2
    pair = doc['two_mode']
    assert abs(pair['mass_ratio'] / (500.0 / 5500.0) - 1) < 0.1, pair
    assert abs(pair['cable_length'] / 20.0 - 1) < 0.03, pair
    assert abs(pair['payload_frequency'] / F0 - 1) < 0.02, pair


def test_a_window_of_the_hoisting_record_holds_one_length(hoist_bag, capsys, tmp_path):
    doc = run_json(capsys, tmp_path, hoist_bag, '--start', 120, '--end', 220)
    assert 'segments' not in doc
    assert abs(doc['cable_length'] / 12.0 - 1) < 0.03
    assert doc['commanded_length'] == pytest.approx(12.0)


def decay(t, amplitude=0.1, frequency=0.1, zeta=0.02):
    w = 2 * math.pi * frequency
    return amplitude * np.exp(-zeta * w * t) * np.cos(w * t)


def write_csv(path, t, y, header='time,angle'):
    lines = ([header] if header else []) + [f'{float(a)!r},{float(b)!r}' for a, b in zip(t, y)]
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_a_csv_source_by_column_name_and_index(capsys, tmp_path):
    t = np.arange(0.0, 300.0, 0.1)
    path = tmp_path / 'sway.csv'
    path.write_text('time,other,angle_deg\n' + ''.join(
        f'{float(a)!r},1.0,{math.degrees(b)!r}\n' for a, b in zip(t, decay(t))))
    doc = run_json(capsys, tmp_path, path, '--column', 'angle_deg', '--units', 'deg')
    assert abs(doc['modes'][0]['frequency'] / 0.1 - 1) < 0.02
    assert abs(doc['modes'][0]['damping_ratio'] / 0.02 - 1) < 0.25
    assert doc['cable_length'] == pytest.approx(9.81 / (2 * math.pi * 0.1) ** 2, rel=0.03)
    by_index = run_json(capsys, tmp_path, path, '--column', 2, '--units', 'deg')
    assert by_index['modes'] == doc['modes']
    line = one_error(capsys, write_csv(tmp_path / 'two.csv', t, decay(t)), '--column', 5,
                     '--out', tmp_path / 'o')
    assert "--column '5'" in line and '2 column(s)' in line
    line = one_error(capsys, path, '--column', 'nope', '--out', tmp_path / 'o2')
    assert "'nope'" in line and 'angle_deg' in line


def test_non_uniform_sampling_is_resampled_with_a_note(capsys, tmp_path):
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 300.0, 0.1) + rng.uniform(-0.02, 0.02, 3000)
    doc = run_json(capsys, tmp_path, write_csv(tmp_path / 'jitter.csv', t, decay(t)))
    assert any(n.startswith('resampled') for n in doc['notes']), doc['notes']
    assert abs(doc['modes'][0]['frequency'] / 0.1 - 1) < 0.02


def _bad_records():
    t = np.arange(0.0, 300.0, 0.1)
    rng = np.random.default_rng(2)
    nan = decay(t)
    nan[500] = math.nan
    gap = np.ones(len(t), dtype=bool)
    gap[1000:1100] = False
    return {
        'short': (t[:200], decay(t[:200]), 'periods'),
        'nan': (t, nan, 'not finite'),
        'gap': (t[gap], decay(t)[gap], 'gap'),
        'clipped': (t, np.clip(decay(t, zeta=0.002), -0.06, 0.06), 'clipped'),
        'no oscillation': (t, rng.standard_normal(len(t)), 'no oscillation'),
        'harmonic only': (t, 0.05 * np.sin(2 * math.pi * 0.2 * t)
                          + 1e-4 * rng.standard_normal(len(t)), 'only a forced harmonic'),
    }


@pytest.mark.parametrize('name', list(_bad_records()))
def test_every_bad_record_is_one_error_line(capsys, tmp_path, name):
    t, y, words = _bad_records()[name]
    path = write_csv(tmp_path / f'{name.replace(" ", "_")}.csv', t, y)
    line = one_error(capsys, path, '--out', tmp_path / 'out')
    assert words in line, line
    assert 'would do' in line, line


def test_a_csv_with_text_names_the_line_and_the_cell(capsys, tmp_path):
    t = np.arange(0.0, 300.0, 0.1)
    path = write_csv(tmp_path / 'text.csv', t, decay(t))
    lines = path.read_text().splitlines()
    lines[7] = '0.6,abc'
    path.write_text('\n'.join(lines) + '\n')
    line = one_error(capsys, path, '--out', tmp_path / 'out')
    assert 'line 8' in line and "'abc'" in line and 'not a number' in line


def test_a_bag_without_the_topic_and_a_bag_without_joint_states(swing_bag, capsys, tmp_path):
    line = one_error(capsys, swing_bag, '--topic', '/wind', '--out', tmp_path / 'out')
    assert "'/wind'" in line and '/hook/imu' in line
    line = one_error(capsys, swing_bag, '--topic', '/clock', '--out', tmp_path / 'out')
    assert 'Clock' in line and 'would do' in line
    line = one_error(capsys, swing_bag, '--topic', '/hook/imu', '--field', 'pitch_rate',
                     '--out', tmp_path / 'out')
    assert "'pitch_rate'" in line and 'pitch, roll' in line
    lonely = tmp_path / 'lonely'
    with bags.BagWriter(lonely) as writer:
        writer.add_topic('/wind', Float64)
        for i in range(10):
            writer.write('/wind', Float64(data=float(i)), 1_000_000_000 * (i + 1))
    line = one_error(capsys, lonely, '--out', tmp_path / 'out')
    assert 'no sensor_msgs/msg/JointState' in line and '/wind' in line
    line = one_error(capsys, tmp_path / 'missing.mcap', '--out', tmp_path / 'out')
    assert 'missing.mcap' in line


def test_option_conflicts_are_one_error_line(swing_bag, capsys, tmp_path):
    line = one_error(capsys, swing_bag, '--absorber-frequency', 0.1, '--mass-ratio', 0.1,
                     '--out', tmp_path / 'out')
    assert '--absorber-frequency and --mass-ratio' in line
    line = one_error(capsys, swing_bag, '--column', 2, '--out', tmp_path / 'out')
    assert '--column' in line
    line = one_error(capsys, swing_bag, '--start', 500, '--out', tmp_path / 'out')
    assert '--start 500' in line and 'overlaps the record' in line


DOC = Path(__file__).resolve().parents[2] / 'docs' / 'identification.md'


def _doc_blocks():
    """Return the code blocks of the worked example of docs/identification.md."""
    text = DOC.read_text(encoding='utf-8')
    example = text.split('## Worked example from a bag', 1)[1].split('\n## ', 1)[0]
    return [b.split('\n', 1)[1] for b in example.split('```')[1::2]]


def test_the_worked_example_of_the_docs_is_what_the_commands_print(swing_bag, capsys, tmp_path):
    # swing_bag is the example's bag: write_swing with its defaults (120 s at 20 Hz).
    blocks = _doc_blocks()
    assert 'identify /tmp/swing20 --out /tmp/id' in blocks[0]
    status, out, err = run(capsys, swing_bag, '--out', tmp_path / 'id')
    assert status == 0, err
    shown_lines = [line for line in blocks[1].splitlines() if line.strip()]
    assert len(shown_lines) >= 5
    for line in shown_lines:
        assert line in out.splitlines(), line
    from crane_absorber.tools import tune
    argv = blocks[2].split()[1:]
    assert argv[:2] == ['--identified', '/tmp/id/identify.json']
    argv[1] = str(tmp_path / 'id' / 'identify.json')
    assert tune.main(argv) == 0
    out = capsys.readouterr().out
    shown_lines = [line for line in blocks[3].splitlines() if line.strip()]
    assert len(shown_lines) == 4
    for line in shown_lines:
        assert line in out.splitlines(), line
