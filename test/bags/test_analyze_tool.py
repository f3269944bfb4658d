"""
Tests of the analyze tool: table, JSON, CSV (crane_absorber.bags.export) and plots.

Damaged input gives ERROR lines, never tracebacks.
"""

import contextlib
import csv
import io
import json
import shutil

from crane_absorber import bags
from crane_absorber.bags import analysis
import numpy as np
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from std_msgs.msg import Float64  # noqa: E402,I100
import synthetic_bag as syn  # noqa: E402,I100

REDUCTION = 1.0 - syn.PAYLOAD_AMPLITUDE / syn.BASELINE_AMPLITUDE


def run(*args):
    """Run ``analyze ARGS``; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()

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


def test_a_spatial_bag_gets_the_sway_in_both_axes_and_an_orbit_plot(tmp_path):
    bag = tmp_path / 'spatial'
    syn.write_bag(bag, heading=30.0, duration=20.0)
    status, out, err = run(bag, '--plots', tmp_path / 'plots', '--json', tmp_path / 'r.json')
    assert status == 0, err
    assert 'payload_swing_lateral' in out and 'payload_lateral' in out
    assert 'Sway in both axes' in out and 'principal axis 30.0 deg' in out
    document = json.loads((tmp_path / 'r.json').read_text())
    assert document['orbit']['heading_deg'] == pytest.approx(30.0, abs=1e-6)
    data = (tmp_path / 'plots' / 'orbit.png').read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000
    status, out, _ = run(syn.write_bag(tmp_path / 'planar', duration=5.0) and
                         tmp_path / 'planar', '--plots', tmp_path / 'planar_plots')
    assert status == 0 and 'Sway in both axes' not in out
    assert not (tmp_path / 'planar_plots' / 'orbit.png').exists()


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
    # The other chunks are analysed; the skipped one is a WARNING (and a note of the table).
    status, out, err = run(copy)
    assert status == 0, err
    assert err.startswith('WARNING: ') and 'is damaged: skipped chunk ' in err, err
    assert 'salvage' in err and 'is damaged: skipped chunk ' in out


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
