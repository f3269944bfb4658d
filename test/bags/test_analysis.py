"""
Tests of the offline analysis (crane_absorber.bags.analysis, plots and the analyze tool).

The bags are synthetic (test/synthetic_bag.py): sines of known amplitude and frequency, a
hoist ramp and a constant baseline, so every metric has an analytic value.
"""

import contextlib
import csv
import io
import json
import math
from pathlib import Path
import shutil
import subprocess
import sys

from crane_absorber import bags
from crane_absorber.bags import analysis, fast_reader
import numpy as np
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
import synthetic_bag as syn  # noqa: E402

REDUCTION = 1.0 - syn.PAYLOAD_AMPLITUDE / syn.BASELINE_AMPLITUDE


@pytest.fixture(scope='module')
def crane_bag(tmp_path_factory):
    """The node's layout under the namespace /crane."""
    path = tmp_path_factory.mktemp('bags') / 'crane_run'
    syn.write_bag(path, namespace='/crane')
    return path


@pytest.fixture(scope='module')
def result(crane_bag):
    return analysis.analyze_bag(crane_bag)


def run(*args):
    """Run ``analyze ARGS``; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


# --------------------------------------------------------------------------------------------
# Decoding


def test_cdr_decoding_matches_rclpy():
    cases = [
        JointState(name=['a'], position=[1.5], velocity=[], effort=[]),
        JointState(name=['payload_swing', 'absorber_swing', 'hoist'],
                   position=[0.1, -0.2, 12.0], velocity=[1.0, 2.0, 3.0], effort=[4.0, 5.0, 6.0]),
        JointState(name=['x' * 7, 'yy'], position=[], velocity=[-1.0, 2.5], effort=[]),
        JointState(),
    ]
    cases[1].header.frame_id = 'crane/suspension_'
    cases[1].header.stamp.sec, cases[1].header.stamp.nanosec = 1234, 999_999_999
    cases[2].header.stamp.sec = -3
    for msg in cases:
        stamp, frame, names, position, velocity, effort = analysis.parse_joint_state(
            serialize_message(msg))
        assert stamp == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert frame == msg.header.frame_id
        assert names == list(msg.name)
        assert list(position) == list(msg.position)
        assert list(velocity) == list(msg.velocity)
        assert list(effort) == list(msg.effort)
    with pytest.raises(ValueError):
        analysis.parse_joint_state(serialize_message(cases[1])[:40])
    with pytest.raises(ValueError):
        analysis.parse_joint_state(b'\x01\x02\x03')


def test_indexed_and_sequential_reads_agree(crane_bag):
    with bags.open_bag(crane_bag) as reader:
        topics = ['/crane/joint_states', '/crane/baseline/swing_amplitude',
                  '/crane/diagnostics', '/crane/hoist_length']
        fast = fast_reader.read_topics(reader, topics)
        slow = fast_reader.read_sequential(reader, topics)
        expected = {t: [(m.log_time_ns, m.message) for m in reader.messages([t], raw=True)]
                    for t in topics}
    for topic in topics:
        assert fast[topic].log_time.tolist() == [ns for ns, _ in expected[topic]]
        assert fast[topic].items == [data for _, data in expected[topic]]
        assert slow[topic].items == fast[topic].items
    assert fast['/crane/joint_states'].rows is not None  # fixed layout: vectorised


def test_joint_arrays(crane_bag):
    tel = analysis.load(crane_bag)
    joints = tel.joints
    assert joints.topic == '/crane/joint_states'
    assert tel.namespace == '/crane/'
    assert joints.names == ['payload_swing', 'absorber_swing', 'hoist']
    n = int(syn.DURATION * syn.RATE) + 1
    assert joints.t.size == n
    t = np.arange(n) / syn.RATE
    np.testing.assert_allclose(joints.t, t, atol=1e-9)
    np.testing.assert_allclose(
        joints.position['payload_swing'],
        syn.PAYLOAD_AMPLITUDE * np.sin(2 * np.pi * syn.PAYLOAD_FREQUENCY * t), atol=1e-12)
    np.testing.assert_allclose(joints.position['hoist'], [syn.hoist(x)[0] for x in t],
                               atol=1e-12)
    np.testing.assert_allclose(joints.velocity['hoist'], [syn.hoist(x)[1] for x in t])
    assert set(tel.amplitudes) == {'payload', 'absorber', 'baseline'}
    np.testing.assert_array_equal(tel.amplitudes['baseline'].value, syn.BASELINE_AMPLITUDE)
    header = analysis.load(crane_bag, time_base='header')
    np.testing.assert_allclose(header.joints.t, joints.t, atol=1e-9)


def test_variable_layout_falls_back_and_keeps_every_joint(tmp_path):
    path = tmp_path / 'varying'
    with bags.BagWriter(path) as writer:
        writer.add_topic('/robot/joint_states', JointState)
        for i in range(40):
            names = ['shoulder', 'elbow'] + (['wrist'] if i % 2 else [])
            msg = JointState(name=names, position=[0.1 * i, -0.1 * i] + ([i] if i % 2 else []),
                             velocity=[], effort=[])
            msg.header.frame_id = 'base' * (1 + i % 3)
            writer.write('/robot/joint_states', msg, 10**9 + i * 10**8)
    tel = analysis.load(path)
    assert tel.joints.names == ['shoulder', 'elbow', 'wrist']
    np.testing.assert_allclose(tel.joints.position['elbow'], -0.1 * np.arange(40))
    wrist = tel.joints.position['wrist']
    assert np.isnan(wrist[0::2]).all()
    np.testing.assert_allclose(wrist[1::2], np.arange(1, 40, 2))
    assert tel.joints.velocity == {}
    result = analysis.analyze(tel)
    assert [b.name for b in result.bodies] == ['shoulder', 'elbow', 'wrist']
    assert result.body('wrist').samples == 20
    assert result.hoist is None and result.body('payload') is None


# --------------------------------------------------------------------------------------------
# Metrics against the analytic values


def test_payload_metrics(result):
    payload = result.body('payload_swing')
    a = syn.PAYLOAD_AMPLITUDE
    assert payload.role == 'payload'
    assert payload.peak == pytest.approx(a, rel=1e-9)  # a sample falls on each crest
    assert payload.rms == pytest.approx(a / math.sqrt(2), rel=1e-6)  # whole periods
    assert abs(payload.mean) < 1e-9
    line = payload.dominant[0]
    assert line.frequency == pytest.approx(syn.PAYLOAD_FREQUENCY, abs=2e-3)
    assert line.amplitude == pytest.approx(a, rel=0.02)
    assert payload.envelope_window == pytest.approx(1 / syn.PAYLOAD_FREQUENCY, rel=0.01)
    steady = payload.t >= payload.envelope_window
    bound = a * math.cos(math.pi * syn.PAYLOAD_FREQUENCY / syn.RATE)
    assert np.all(payload.envelope[steady] >= bound - 1e-12)
    assert np.all(payload.envelope <= a + 1e-12)
    assert payload.envelope_final == pytest.approx(a, rel=1e-3)
    assert payload.recorded_amplitude['topic'] == '/crane/payload/swing_amplitude'
    assert payload.recorded_amplitude['mean'] == pytest.approx(a)


def test_absorber_metrics(result):
    absorber = result.body('absorber')
    assert absorber.name == 'absorber_swing'
    assert absorber.dominant[0].frequency == pytest.approx(syn.ABSORBER_FREQUENCY, abs=2e-3)
    assert absorber.dominant[0].amplitude == pytest.approx(syn.ABSORBER_AMPLITUDE, rel=0.02)
    assert absorber.rms == pytest.approx(syn.ABSORBER_AMPLITUDE / math.sqrt(2), rel=1e-6)
    assert syn.ABSORBER_AMPLITUDE * 0.999 < absorber.peak <= syn.ABSORBER_AMPLITUDE
    assert absorber.reduction is None


def test_reduction_against_baseline(result):
    payload = result.body('payload')
    reduction = payload.reduction
    assert reduction.compared == '/crane/payload/swing_amplitude'
    assert reduction.reference == '/crane/baseline/swing_amplitude'
    for value in (reduction.peak, reduction.mean, reduction.final):
        assert value == pytest.approx(REDUCTION, abs=1e-12)
    assert reduction.peak_db == pytest.approx(20 * math.log10(1 - REDUCTION))
    baseline = result.body('baseline')
    assert baseline.angle is None and baseline.envelope_max == syn.BASELINE_AMPLITUDE


def test_reduction_from_the_envelope_without_amplitude_topics(tmp_path):
    path = tmp_path / 'no_amplitudes'
    syn.write_bag(path, amplitude_topics=False, commands=False, diagnostics=False,
                  markers=False)
    payload = analysis.analyze_bag(path).body('payload')
    assert payload.recorded_amplitude is None
    assert payload.reduction.compared.startswith('envelope of /joint_states')
    # After the first window the envelope is within a sample step of the amplitude.
    assert payload.reduction.final == pytest.approx(REDUCTION, abs=2e-3)
    assert payload.reduction.peak == pytest.approx(REDUCTION, abs=1e-9)


def test_hoist_profile_and_amplitude_against_length(result):
    hoist = result.hoist
    assert (hoist.length_start, hoist.length_end) == (syn.LENGTH_START, syn.LENGTH_END)
    assert (hoist.length_min, hoist.length_max) == (syn.LENGTH_START, syn.LENGTH_END)
    assert hoist.travel == pytest.approx(syn.LENGTH_END - syn.LENGTH_START)
    assert hoist.max_speed == pytest.approx(syn.HOIST_SPEED)
    assert hoist.moving_time == pytest.approx(syn.RAMP_END - syn.RAMP_START, abs=2 / syn.RATE)
    assert hoist.moves_total == 1
    t0, t1, l0, l1 = hoist.moves[0]
    assert t0 == pytest.approx(syn.RAMP_START, abs=1.5 / syn.RATE)
    assert t1 == pytest.approx(syn.RAMP_END, abs=1.5 / syn.RATE)
    bins = result.amplitude_vs_length
    assert len(bins) == 20
    assert sum(b.samples for b in bins) == result.body('payload').samples
    assert bins[0].length_low == syn.LENGTH_START and bins[-1].length_high == syn.LENGTH_END
    for item in bins[1:]:  # the first bin holds the first, partial window
        assert item.amplitude['payload_swing'] == pytest.approx(syn.PAYLOAD_AMPLITUDE, rel=2e-3)
        assert item.amplitude['/crane/baseline/swing_amplitude'] == pytest.approx(
            syn.BASELINE_AMPLITUDE)


def test_commands_and_rejections(result):
    assert [(c.t, c.topic) for c in result.commands] == [
        (t, '/crane/' + relative) for t, relative, _ in syn.COMMANDS]
    values = {c.topic: c.value for c in result.commands}
    assert values['/crane/tuning/mode'] == 'optimal'
    assert values['/crane/hoist_length'] == syn.LENGTH_END
    assert values['/crane/external_force'] == [100.0, 0.0, -5.0]
    assert result.rejected_total == syn.REJECTIONS[-1][1]
    assert [(r.t, r.total) for r in result.rejections] == [
        (t, total) for t, total, _ in syn.REJECTIONS]
    assert result.rejections[1].sources == {'tuning/mode': 2}
    assert result.rejections[1].last == syn.LAST_REJECTION[3]
    assert result.diagnostics['crane_absorber: inputs']['rejected_commands'] == '3'


def test_spectrum_of_two_lines():
    t = np.arange(0, 100, 0.02)
    x = 0.3 * np.sin(2 * np.pi * 0.5 * t) + 0.05 * np.sin(2 * np.pi * 1.7 * t + 1.0) + 0.2
    lines = analysis.dominant_frequencies(analysis.spectrum(t, x), count=3)
    assert len(lines) == 2
    assert lines[0].frequency == pytest.approx(0.5, abs=1e-3)
    assert lines[0].amplitude == pytest.approx(0.3, rel=0.02)
    assert lines[1].frequency == pytest.approx(1.7, abs=1e-3)
    assert lines[1].amplitude == pytest.approx(0.05, rel=0.02)
    jittered = t + 0.004 * np.sin(7.0 * t)  # irregular samples are resampled
    spec = analysis.spectrum(jittered, 0.3 * np.sin(2 * np.pi * 0.5 * jittered))
    assert spec.resampled
    assert analysis.dominant_frequencies(spec)[0].frequency == pytest.approx(0.5, abs=1e-3)


def test_bad_options_raise_typed_errors(result, crane_bag):
    tel = analysis.load(crane_bag)
    for kwargs in ({'window': -1.0}, {'window': math.nan}, {'peaks': -1},
                   {'length_bins': 0}):
        with pytest.raises(analysis.AnalysisError):
            analysis.analyze(tel, **kwargs)
    with pytest.raises(analysis.AnalysisError):
        analysis.load(crane_bag, time_base='wall')


# --------------------------------------------------------------------------------------------
# Other rosbag2 MCAPs


def test_mcap_of_another_writer_without_indexes(tmp_path):
    """A bare .mcap (no metadata.yaml, no chunk or message indexes) still analyses."""
    from mcap.writer import IndexType, Writer
    path = tmp_path / 'other.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream, index_types=IndexType.NONE, chunk_size=4096)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('sensor_msgs/msg/JointState', 'ros2msg',
                                        bags.message_definition('sensor_msgs/msg/JointState')
                                        .encode())
        channel = writer.register_channel('/arm/joint_states', 'cdr', schema)
        for i in range(500):
            t = i / 100
            msg = JointState(name=['shoulder'], position=[0.3 * math.sin(2 * math.pi * t)])
            writer.add_message(channel, log_time=5 * 10**9 + i * 10**7,
                               data=serialize_message(msg), publish_time=0)
        writer.finish()
    result = analysis.analyze_bag(path)
    shoulder = result.body('shoulder')
    assert shoulder.role == 'joint' and shoulder.samples == 500
    assert shoulder.dominant[0].frequency == pytest.approx(1.0, abs=2e-3)
    assert shoulder.rms == pytest.approx(0.3 / math.sqrt(2), rel=1e-3)
    assert result.hoist is None and result.commands == []
    status, out, err = run(path)
    assert status == 0, err
    assert 'shoulder' in out and 'no baseline channel' in out


def test_several_joint_state_topics(tmp_path):
    path = tmp_path / 'two'
    with bags.BagWriter(path) as writer:
        for topic, n in (('/a/joint_states', 5), ('/b/joint_states', 9), ('/c/other', 20)):
            writer.add_topic(topic, JointState)
            for i in range(n):
                writer.write(topic, JointState(name=[topic], position=[i * 0.01]), i * 10**8)
    tel = analysis.load(path)
    assert tel.joints.topic == '/b/joint_states'
    assert any('3 JointState topics' in note for note in tel.notes)
    assert analysis.load(path, joint_topic='/c/other').joints.names == ['/c/other']
    with pytest.raises(analysis.NoJointStateError):
        analysis.load(path, joint_topic='/missing')


# --------------------------------------------------------------------------------------------
# The command: outputs


def test_table_json_csv_and_plots(crane_bag, tmp_path):
    status, out, err = run(crane_bag, '--csv', tmp_path / 'csv', '--plots', tmp_path / 'plots',
                           '--json', tmp_path / 'result.json')
    assert status == 0, err
    assert 'payload_swing' in out and 'absorber_swing' in out
    assert f'{100 * REDUCTION:.1f} %' in out
    assert 'Commands received: 4' in out and 'Commands rejected: 3' in out
    document = json.loads((tmp_path / 'result.json').read_text())
    payload = next(b for b in document['bodies'] if b['role'] == 'payload')
    assert payload['reduction']['mean'] == pytest.approx(REDUCTION)
    assert document['hoist']['length_end'] == syn.LENGTH_END
    assert document['rejected']['total'] == 3
    with open(tmp_path / 'csv' / 'summary.csv', newline='') as stream:
        rows = {row['name']: row for row in csv.DictReader(stream)}
    assert float(rows['payload_swing']['peak']) == pytest.approx(syn.PAYLOAD_AMPLITUDE)
    assert float(rows['payload_swing']['reduction_mean']) == pytest.approx(REDUCTION)
    series = np.genfromtxt(tmp_path / 'csv' / 'timeseries.csv', delimiter=',', names=True)
    assert series.size == int(syn.DURATION * syn.RATE) + 1
    np.testing.assert_allclose(series['cable_length'][-1], syn.LENGTH_END)
    with open(tmp_path / 'csv' / 'commands.csv', newline='') as stream:
        commands = list(csv.DictReader(stream))
    assert [row['kind'] for row in commands].count('received') == 4
    assert [row['kind'] for row in commands].count('rejected') == 2
    for name in ('time_series.png', 'spectrum.png', 'amplitude_vs_length.png'):
        data = (tmp_path / 'plots' / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000


def test_json_to_stdout(crane_bag):
    status, out, _ = run(crane_bag, '--json')
    assert status == 0
    document = json.loads(out)
    assert document['joint_topic'] == '/crane/joint_states'
    assert [b['role'] for b in document['bodies']] == ['payload', 'absorber', 'baseline']


def test_no_overwrite_without_force(crane_bag, tmp_path):
    (tmp_path / 'csv').mkdir()
    (tmp_path / 'csv' / 'summary.csv').write_text('keep me')
    status, _, err = run(crane_bag, '--csv', tmp_path / 'csv')
    assert status == 1 and err.startswith('ERROR:') and '--force' in err
    assert (tmp_path / 'csv' / 'summary.csv').read_text() == 'keep me'
    (tmp_path / 'r.json').write_text('{}')
    status, _, err = run(crane_bag, '--json', tmp_path / 'r.json')
    assert status == 1 and 'r.json' in err
    status, _, err = run(crane_bag, '--csv', tmp_path / 'csv', '--force')
    assert status == 0, err
    assert (tmp_path / 'csv' / 'summary.csv').read_text().startswith('name,')


# --------------------------------------------------------------------------------------------
# The command: damaged input gives ERROR lines, never tracebacks


def assert_error(status, out, err, *fragments):
    assert status == 1
    assert err.startswith('ERROR: ') and 'Traceback' not in err
    for fragment in fragments:
        assert fragment in err, err


def test_missing_bag(tmp_path):
    assert_error(*run(tmp_path / 'nothing'), 'no bag at')


def test_not_an_mcap(tmp_path):
    path = tmp_path / 'junk'
    path.mkdir()
    (path / 'junk_0.mcap').write_bytes(b'this is not an mcap file at all' * 10)
    assert_error(*run(path), 'not an MCAP file')


def test_corrupt_metadata(crane_bag, tmp_path):
    copy = tmp_path / 'bad_metadata'
    shutil.copytree(crane_bag, copy)
    (copy / 'metadata.yaml').write_text('rosbag2_bagfile_information: [unclosed')
    assert_error(*run(copy), 'metadata.yaml')


def test_damaged_chunk(crane_bag, tmp_path):
    copy = tmp_path / 'damaged'
    shutil.copytree(crane_bag, copy)
    mcap_file = next(copy.glob('*.mcap'))
    data = bytearray(mcap_file.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)  # zero 64 bytes inside a chunk
    mcap_file.write_bytes(bytes(data))
    assert_error(*run(copy))


def test_no_joint_state(tmp_path):
    path = tmp_path / 'floats'
    with bags.BagWriter(path) as writer:
        writer.add_topic('/x', Float64)
        writer.write('/x', Float64(data=1.0), 1)
    assert_error(*run(path), 'no sensor_msgs/msg/JointState topic', '/x (std_msgs/msg/Float64)')
    assert_error(*run(path, '--topic', '/x'), 'not sensor_msgs/msg/JointState')


def test_metadata_less_bag_is_read_from_the_summary(crane_bag, tmp_path):
    copy = tmp_path / 'no_metadata'
    shutil.copytree(crane_bag, copy)
    (copy / 'metadata.yaml').unlink()
    status, out, err = run(copy)
    assert status == 0, err
    assert 'no metadata.yaml' in out
    assert f'{100 * REDUCTION:.1f} %' in out


def test_truncated_bag_asks_for_salvage_then_analyses(crane_bag, tmp_path):
    copy = tmp_path / 'killed'
    shutil.copytree(crane_bag, copy)
    (copy / 'metadata.yaml').unlink()
    mcap_file = next(copy.glob('*.mcap'))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[:int(len(data) * 0.6)])  # as if killed mid-recording
    assert_error(*run(copy), 'salvage')
    report = bags.salvage(copy)
    assert report.action == 'rewritten' and report.messages > 0
    result = analysis.analyze_bag(copy)
    payload = result.body('payload')
    assert 0 < payload.duration < syn.DURATION
    assert payload.peak == pytest.approx(syn.PAYLOAD_AMPLITUDE, rel=1e-9)
    assert payload.dominant[0].frequency == pytest.approx(syn.PAYLOAD_FREQUENCY, abs=5e-3)
    assert payload.reduction.mean == pytest.approx(REDUCTION, abs=1e-12)
    status, out, err = run(copy)
    assert status == 0, err


def test_analysis_does_not_import_matplotlib_or_rclpy():
    code = ('import sys, crane_absorber.bags.analysis; '
            'print(sorted(m for m in ("matplotlib", "rclpy") if m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[2]).stdout
    assert out.strip() == '[]'


def test_short_record_is_noted(tmp_path):
    path = tmp_path / 'short'
    syn.write_bag(path, duration=6.0, commands=False, diagnostics=False, markers=False)
    result = analysis.analyze_bag(path)
    assert any('payload_swing: the record holds fewer than two periods' in note
               for note in result.notes)  # 6 s of a 4 s period
    assert not any(note.startswith('absorber_swing') for note in result.notes)  # 2.4 periods


def test_recorder_drops_are_noted(crane_bag):
    tel = analysis.load(crane_bag)
    assert not any('dropped' in note for note in analysis.analyze(tel).notes)
    tel.diagnostics['/crane_absorber: recording'] = {'state': 'recording', 'dropped': '7'}
    notes = analysis.analyze(tel).notes
    assert any('7 dropped message(s)' in note for note in notes)
