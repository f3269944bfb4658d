"""
Every echo of a recorded value in analyze's table and JSON is bounded (issue 25 item 4).

A bag holding five 1 MB commands on ``tuning/mode`` and a 1 MB ``last_rejection`` in its
diagnostics prints short lines that give the true lengths; the JSON keeps the first
characters of each value and its size; the CSV keeps the whole values.
"""

import contextlib
import csv
import io
import json

from crane_absorber import bags
from crane_absorber import errors
from crane_absorber.bags import metrics
import pytest

pytest.importorskip('rclpy.serialization')
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
import synthetic_bag as syn  # noqa: E402,I100

MEGA = 1_000_000
COMMANDS = 5


def run(*args):
    """Run ``analyze ARGS``; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


def hostile_bag(path):
    """Write a short crane recording with five 1 MB mode commands and a 1 MB rejection."""
    with bags.BagWriter(path, flush_period=3600.0) as writer:
        writer.add_topic('/joint_states', JointState)
        writer.add_topic('/tuning/mode', String)
        writer.add_topic('/diagnostics', DiagnosticArray)
        for i in range(201):
            t = i / 20.0
            ns = syn.T0_NS + int(round(t * 1e9))
            writer.write('/joint_states', syn.joint_state(t, ns), ns)
            if i % 40 == 20:
                letter = 'abcde'[i // 40]
                writer.write('/tuning/mode', String(data=letter * MEGA), ns)
                values = [KeyValue(key='rejected_commands', value=str(i // 40 + 1)),
                          KeyValue(key='rejected.tuning/mode', value=str(i // 40 + 1)),
                          KeyValue(key='last_rejection', value='tuning/mode: ' + 'r' * MEGA)]
                writer.write('/diagnostics', DiagnosticArray(status=[DiagnosticStatus(
                    level=DiagnosticStatus.OK, name='crane_absorber: inputs', message='',
                    values=values)]), ns)
    return path


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    return hostile_bag(tmp_path_factory.mktemp('hostile') / 'bag')


def test_the_table_echoes_each_recorded_value_bounded_with_its_length(bag):
    status, out, err = run(bag)
    assert status == 0, err
    lines = out.splitlines()
    assert max(len(line) for line in lines) < 300, max(lines, key=len)[:300]
    assert len(out) < 10_000
    assert f'Commands received: {COMMANDS} (/tuning/mode {COMMANDS})' in lines
    commands = [line for line in lines if ' s  /tuning/mode: ' in line]
    assert len(commands) == COMMANDS
    for line, letter in zip(commands, 'abcde'):
        assert line.endswith(f"{letter * 3}...' ({MEGA} characters)"), line
        assert f": '{letter * 3}" in line
    rejected = [line for line in lines if ' rejected (' in line]
    assert len(rejected) == COMMANDS
    assert all(line.endswith(f'... ({MEGA + len("tuning/mode: ")} characters)')
               for line in rejected), rejected[0]


def test_the_json_keeps_the_first_characters_and_the_size(bag, tmp_path):
    status, out, err = run(bag, '--json', tmp_path / 'r.json', '--csv', tmp_path / 'csv')
    assert status == 0, err
    text = (tmp_path / 'r.json').read_text()
    assert len(text) < 100_000
    document = json.loads(text)
    limit = metrics.JSON_VALUE_LIMIT
    listed = document['commands']['list']
    assert len(listed) == COMMANDS
    for item, letter in zip(listed, 'abcde'):
        assert item['value'] == letter * (limit - 3) + '...'
        assert item['value_size'] == MEGA
    last = document['rejected']['reports'][0]['last']
    assert len(last) == limit and last.endswith(f'... ({MEGA + 13} characters)')
    inputs = document['diagnostics']['crane_absorber: inputs']
    assert len(inputs['last_rejection']) == limit
    # The CSV is the export of the data: the whole values (beyond csv's default field limit).
    default = csv.field_size_limit(2 * MEGA)
    try:
        with open(tmp_path / 'csv' / 'commands.csv', newline='') as stream:
            rows = [row for row in csv.DictReader(stream) if row['kind'] == 'received']
    finally:
        csv.field_size_limit(default)
    assert [row['value'] for row in rows] == [letter * MEGA for letter in 'abcde']


def test_short_values_are_whole_in_table_and_json(tmp_path):
    path = tmp_path / 'plain'
    syn.write_bag(path, duration=30.0)
    status, out, err = run(path, '--json', tmp_path / 'r.json')
    assert status == 0, err
    assert "      5.000 s  /tuning/mode: 'optimal'" in out.splitlines()
    assert f'last: {syn.LAST_REJECTION[3]}' in out
    document = json.loads((tmp_path / 'r.json').read_text())
    mode = next(c for c in document['commands']['list'] if c['topic'] == '/tuning/mode')
    assert mode == {'t': 5.0, 'topic': '/tuning/mode', 'type': 'std_msgs/msg/String',
                    'value': 'optimal'}
    assert errors.ECHO_LIMIT == 80
