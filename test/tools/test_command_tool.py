"""
``crane``, the one-shot command tool, against a running sim over DDS (localhost, domains 5-6).

One sim (``python -m crane_absorber.tools.sim`` from the source tree) serves the module. The
tests run ``crane`` as a process, as a shell user would (``process=True``; the no-node case),
or its ``main`` in the test process on a ROS context of its own (faster; the same exit
status and output), and check its exit status, its output and the node's state afterwards.
The helpers without DDS are tested at the end.
"""

import os
import re
import subprocess

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
pytest.importorskip('rclpy')

import domains  # noqa: E402, I100 (test helper module)
from shell_sim import Sim, tool, tool_env  # noqa: E402

from crane_absorber.errors import InputError  # noqa: E402, I100
from crane_absorber.tools import crane  # noqa: E402

DOMAIN = 5
EMPTY_DOMAIN = 6           # no node at all


@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    process = Sim(DOMAIN, tmp_path_factory.mktemp('crane_tool'))
    try:
        process.wait_ready()
        yield process
    finally:
        process.stop()


def value_of(sim, name):
    answer = sim.crane('get', name)
    assert answer.returncode == 0, answer.stderr
    return answer.stdout.strip()


def status_values(sim):
    answer = sim.crane('status', '--all')
    assert answer.returncode == 0, answer.stderr
    return dict(line.split(' = ', 1) for line in answer.stdout.splitlines() if ' = ' in line)


@pytest.mark.dds
def test_hoist_sets_the_target_and_get_returns_it(sim):
    answer = sim.crane('hoist', '31.5', process=True)          # the tool as a shell runs it
    assert answer.returncode == 0, answer.stderr
    assert re.fullmatch(r'hoist\.target_length: [0-9.]+ -> 31\.5 m\n', answer.stdout)
    assert value_of(sim, 'hoist.target_length') == '31.5'
    assert status_values(sim)['inputs.hoist_target'] == '31.5000'


@pytest.mark.dds
def test_a_refused_value_exits_1_with_the_node_reason(sim):
    before = value_of(sim, 'hoist.target_length')
    answer = sim.crane('hoist', '80', process=True)
    assert answer.returncode == 1
    assert answer.stdout == ''
    assert answer.stderr.startswith('ERROR: /crane_absorber refused: hoist.target_length = 80.0 '
                                    'is not allowed: expected a length within the hoist limits')
    assert len(answer.stderr.splitlines()) == 1
    assert value_of(sim, 'hoist.target_length') == before

    answer = sim.crane('mode', 'fastest')
    assert answer.returncode == 1
    assert "tuning.mode = 'fastest' is not allowed: expected one of 'manual'" in answer.stderr


@pytest.mark.dds
@pytest.mark.slow
def test_mode_and_set_are_accepted_and_typed_as_declared(sim):
    answer = sim.crane('mode', 'optimal')
    assert answer.returncode == 0, answer.stderr
    assert answer.stdout.endswith('-> optimal\n')
    assert value_of(sim, 'tuning.mode') == 'optimal'
    assert sim.crane('mode', 'manual').returncode == 0

    answer = sim.crane('set', 'absorber.damping', '200')     # a DOUBLE: 200 is sent as 200.0
    assert answer.returncode == 0, answer.stderr
    assert value_of(sim, 'absorber.damping') == '200.0'

    answer = sim.crane('set', 'absorber.damping', 'lots')
    assert answer.returncode == 1
    assert answer.stderr == ("ERROR: absorber.damping = 'lots' is not allowed: "
                             'absorber.damping is a DOUBLE (a number, e.g. 5.0)\n')

    answer = sim.crane('get', 'absorber.dampin')
    assert answer.returncode == 1
    assert answer.stderr == ("ERROR: /crane_absorber has no parameter 'absorber.dampin'; "
                             'did you mean absorber.damping?\n')

    answer = sim.crane('get', 'hoist.min_length', 'hoist.max_length')
    assert answer.returncode == 0, answer.stderr
    assert answer.stdout == 'hoist.min_length: 5.0\nhoist.max_length: 40.0\n'


@pytest.mark.dds
@pytest.mark.slow
def test_record_on_into_a_directory_and_off(sim, tmp_path):
    answer = sim.crane('record', 'on', str(tmp_path / 'bags'))
    assert answer.returncode == 0, answer.stderr
    assert answer.stdout.startswith(f'recording into {tmp_path / "bags"}/')
    assert status_values(sim)['recording.state'] == 'recording'
    answer = sim.crane('record', 'off')
    assert answer.returncode == 0, answer.stderr
    assert answer.stdout.startswith('recording stopped: ')
    bags = list((tmp_path / 'bags').iterdir())
    assert len(bags) == 1 and any(bags[0].glob('*.mcap')), bags

    answer = sim.crane('record', 'maybe')
    assert answer.returncode == 1
    assert answer.stderr == "ERROR: record 'maybe' is not allowed: expected on or off\n"


@pytest.mark.dds
def test_status_prints_the_state(sim):
    answer = sim.crane('status')
    assert answer.returncode == 0, answer.stderr
    lines = answer.stdout.splitlines()
    assert lines[0].startswith(f'/crane_absorber on ROS domain {domains.shifted(DOMAIN)}: '
                               'sim time ')
    assert [line.split(':')[0].strip() for line in lines[1:]] == [
        'hoist', 'travel', 'swing', 'tuning', 'recording', 'health']
    assert 'tri_pendulum' in lines[4]


@pytest.mark.dds
@pytest.mark.slow
def test_travel_moves_the_trolley_and_a_gust_is_taken(sim):
    def trolley():
        return float(status_values(sim)['simulation.trolley'].split()[0])

    start = trolley()
    answer = sim.crane('travel', '0.8', '--for', '1.5')
    assert answer.returncode == 0, answer.stderr
    assert answer.stdout == 'travel: trolley 0.8 m/s, bridge 0 m/s: sent for 1.5 s, then a stop\n'
    assert trolley() > start + 0.1

    answer = sim.crane('travel', '5')
    assert answer.returncode == 0, answer.stderr
    assert 'the trolley is held to trolley.max_speed = 1 m/s' in answer.stdout

    answer = sim.crane('gust', '300', '--duration', '0.2')
    assert answer.returncode == 0, answer.stderr
    answer = sim.crane('gust', '2e6')
    assert answer.returncode == 1
    assert 'limits.external_force = 1e+06 N' in answer.stderr


@pytest.mark.dds
def test_reset_and_lock(sim):
    answer = sim.crane('lock', 'on')
    assert (answer.returncode, answer.stdout) == (0, 'absorber locked rigid\n'), answer.stderr
    assert value_of(sim, 'absorber.locked') == 'True'
    assert sim.crane('lock', 'off').returncode == 0
    answer = sim.crane('reset')
    assert answer.returncode == 0, answer.stderr
    assert answer.stdout.startswith('reset to the initial state')


@pytest.mark.dds
def test_no_node_exits_1_naming_the_node_and_the_domain(tmp_path):
    domain_id = domains.shifted(EMPTY_DOMAIN)
    answer = subprocess.run(tool('crane') + ['--timeout', '1', 'hoist', '30'],
                            env=tool_env(EMPTY_DOMAIN), capture_output=True, text=True,
                            timeout=120, stdin=subprocess.DEVNULL)
    assert answer.returncode == 1
    assert answer.stderr.startswith(
        f'ERROR: no simulator node /crane_absorber answered (service '
        f'/crane_absorber/get_parameters) on ROS domain {domain_id} within 1 s')
    assert len(answer.stderr.splitlines()) == 1


@pytest.mark.dds
def test_another_namespace_is_another_node(sim):
    answer = sim.crane('get', 'hoist.target_length', namespace='/crane9', timeout='1')
    assert answer.returncode == 1
    assert 'no simulator node /crane9/crane_absorber answered' in answer.stderr


# -- without DDS -----------------------------------------------------------------------------

def test_names_and_values_are_checked():
    assert crane.namespace_of('') == crane.namespace_of('/') == ''
    assert crane.namespace_of('crane1/') == crane.namespace_of('/crane1') == '/crane1'
    assert crane.namespace_of('/site/crane_2') == '/site/crane_2'
    for bad in ('/a b', '/1crane', '/cr-ane'):
        with pytest.raises(InputError, match='--namespace'):
            crane.namespace_of(bad)
    with pytest.raises(InputError, match='--node'):
        crane.node_name_of('crane/absorber')
    assert crane.typed('30', 'double', 'x') == 30.0 and isinstance(
        crane.typed('30', 'double', 'x'), float)
    assert crane.typed('3', 'integer', 'x') == 3
    assert crane.typed('off', 'bool', 'x') is False
    assert crane.typed('5', 'string', 'x') == '5'
    with pytest.raises(InputError, match="x = '3.5' is not allowed: x is an INTEGER"):
        crane.typed('3.5', 'integer', 'x')
    for bad in ('nan', 'inf', 'abc'):
        with pytest.raises(InputError, match='hoist length'):
            crane.number(bad, 'hoist length')


def test_usage_errors_exit_2_before_any_dds():
    for argv in ([], ['hoist'], ['fly', '3']):
        with pytest.raises(SystemExit) as stop:
            crane.main(argv)
        assert stop.value.code == 2


def test_bad_timeout_is_one_sentence(capsys):
    with pytest.raises(SystemExit) as stop:
        crane.main(['--timeout', '0', 'status'])
    assert stop.value.code == 2
    assert capsys.readouterr().err.endswith(
        "crane: error: argument --timeout: '0' is not allowed: expected a finite number > 0 "
        '(s)\n')
