"""
Tests of reading a bag into arrays (crane_absorber.bags.telemetry.load).

The bags are synthetic (test/synthetic_bag.py).
"""

import io
import math
from pathlib import Path
import subprocess
import sys

from crane_absorber import bags
from crane_absorber.bags import analysis
import numpy as np
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from rclpy.serialization import serialize_message  # noqa: E402,I100
from sensor_msgs.msg import JointState  # noqa: E402,I100
import synthetic_bag as syn  # noqa: E402,I100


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
    out, err = io.StringIO(), io.StringIO()
    status = analyze_tool.command(path, out=out, err=err)
    out, err = out.getvalue(), err.getvalue()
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


def test_analysis_does_not_import_matplotlib_or_rclpy():
    code = ('import sys, crane_absorber.bags.analysis; '
            'print(sorted(m for m in ("matplotlib", "rclpy") if m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[2]).stdout
    assert out.strip() == '[]'
