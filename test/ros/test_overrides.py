"""
Start-up overrides and the parameter views of the node (issue 9, items 3 and 12).

The checks of ``crane_absorber.ros.overrides`` run without ROS; the node tests run in-process
on ROS domain 75 (see ``domains``), one after the other, localhost only.
"""

import os
from pathlib import Path

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber.ros import overrides  # noqa: E402, I100
from crane_absorber.ros.node import ConfigError  # noqa: E402
from node_harness import Ros  # noqa: E402 (test helper module)
from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'config' / 'default.yaml'


def checked(ros_argv, config=None):
    from crane_absorber.tools import sim
    path = CONFIG if config is None else config
    return sim._checked_overrides(path, sim.load_config(path), ros_argv)


@pytest.mark.parametrize('argument, name, words', [
    ('payload.mass:=abc', 'payload.mass', ["'abc'", 'STRING', 'DOUBLE']),
    ('payload.mass:=[1.0,2.0]', 'payload.mass', ['DOUBLE_ARRAY']),
    ('payload.mass:=6000', 'payload.mass', ['INTEGER', '5.0 not 5']),
    ('record.enabled:=1', 'record.enabled', ['INTEGER', 'true or false']),
    ('paylod.mass:=6000.0', 'paylod.mass', ['not a parameter', 'payload.mass']),
    ('absorber.mass:=5.0', 'absorber.mass', ["'tri_pendulum' has no such", 'below']),
    ('use_sim_time:=1', 'use_sim_time', ['INTEGER', 'BOOL']),
    ('record.directory:=', 'record.directory', ['no value', "''"]),
    ('payload.mass:=-5.0', 'payload.mass', ['-5.0', '[1, 1e+06]']),
    ('absorber.kind:=crane', 'absorber.kind', ["'crane'", 'tri_pendulum']),
])
def test_an_override_that_does_not_apply_is_an_error(argument, name, words):
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '-p', argument])
    message = str(caught.value)
    assert message.startswith(f'parameter {name}: '), message
    assert 'the command line' in message and argument in message, message
    for word in words:
        assert word in message, (word, message)


def test_params_files_are_read_with_rcl_rules_and_named(tmp_path):
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**:\n  ros__parameters:\n    payload:\n      mas: 5.0\n')
    with pytest.raises(ConfigError, match=r'^parameter payload\.mas: .*parameters file .*typo'):
        checked(['--ros-args', '--params-file', str(typo)])
    other = tmp_path / 'other.yaml'
    other.write_text('some_other_node:\n  ros__parameters:\n    payload:\n      mass: 5.0\n')
    with pytest.raises(ConfigError, match='no section for the node /crane_absorber'):
        checked(['--ros-args', '--params-file', str(other)])
    with pytest.raises(ConfigError, match='cannot read parameters file'):
        checked(['--ros-args', '--params-file', str(tmp_path / 'nonexistent.yaml')])
    good = tmp_path / 'good.yaml'
    good.write_text('/crane5/crane_absorber:\n  ros__parameters:\n    payload:\n'
                    '      mass: 1e3\n')
    given, arguments = checked(['--ros-args', '-r', '__ns:=/crane5', '--params-file',
                                str(good), '-p', 'force.amplitude:=10.0'])
    assert arguments.fully_qualified_name == '/crane5/crane_absorber'
    assert given['payload.mass'].value == 1000.0      # rcl reads 1e3 as a double
    assert given['payload.mass'].source == f'parameters file {good}'
    assert 'command line' in given['force.amplitude'].source
    assert given['gravity'].source == f'config {CONFIG}'
    # The command line after the file wins, as in rcl.
    given, _ = checked(['--ros-args', '-r', '__ns:=/crane5', '--params-file', str(good),
                        '-p', 'payload.mass:=7.0'])
    assert given['payload.mass'].value == 7.0


def test_node_prefixed_command_line_parameters():
    given, _ = checked(['--ros-args', '-p', 'crane_absorber:payload.mass:=6000.0'])
    assert given['payload.mass'].value == 6000.0
    with pytest.raises(ConfigError, match="for the node 'other'"):
        checked(['--ros-args', '-p', 'other:payload.mass:=6000.0'])


def test_node_keys_match_like_rcl():
    match = overrides.node_key_matches
    assert match('/**', '/crane5/crane_absorber')
    assert match('crane_absorber', '/crane_absorber')
    assert not match('crane_absorber', '/crane5/crane_absorber')
    assert match('/**/crane_absorber', '/a/b/crane_absorber')
    assert match('/*/crane_absorber', '/crane5/crane_absorber')
    assert not match('/*/crane_absorber', '/crane_absorber')
    assert match('/crane*/crane_absorber', '/crane5/crane_absorber')


@pytest.mark.parametrize('name', ['default', 'case1', 'case2', 'case3', 'payload_only'])
def test_shipped_configs_apply_as_params_files_in_any_namespace(name):
    path = REPO / 'config' / f'{name}.yaml'
    given, _ = checked(['--ros-args', '-r', '__ns:=/crane5', '--params-file', str(path)])
    from crane_absorber.tools import sim
    kind = sim.load_config(path)['absorber.kind']
    assert overrides.kind_of(given) == kind


def test_changing_the_kind_leaves_out_the_config_values_of_the_old_kind():
    given, _ = checked(['--ros-args', '-p', 'absorber.kind:=below'])
    assert 'absorber.arm_length' not in given and given['payload.mass'].value == 5000.0


@pytest.fixture
def ros_on():
    started = []

    def make(domain):
        started.append(Ros(domain))
        return started[-1]

    yield make
    for instance in started:
        instance.close()


def get(ros, names):
    response = ros.call(GetParameters, '/crane_absorber/get_parameters',
                        GetParameters.Request(names=list(names)))
    return {n: parameter_value_to_python(v) for n, v in zip(names, response.values)}


@pytest.mark.dds
def test_undeclared_overrides_stop_the_node(ros_on):
    ros = ros_on(75)
    with pytest.raises(ConfigError, match=r'^parameter paylod\.mass: not a parameter'):
        ros.start(**{'paylod.mass': 6000.0})
    with pytest.raises(ConfigError, match=r'^parameter absorber\.mass: '):
        ros.start(**{'absorber.mass': 5.0})


@pytest.mark.dds
def test_tuning_active_parameters_show_the_absorber_in_use(ros_on):
    ros = ros_on(75)
    node = ros.start(**{'tuning.mode': 'den_hartog', 'tuning.mass_speed': 10.0,
                        'hoist.target_length': 30.0, 'hoist.max_speed': 10.0,
                        'hoist.max_acceleration': 10.0, 'real_time_factor': 20.0})
    names = ['absorber.arm_length', 'absorber.damping', 'tuning.active.arm_length',
             'tuning.active.damping', 'tuning.active.side_arm_length']
    manual = get(ros, names[:2])

    for _ in range(60):             # the hoist to 30 m retunes; the masses follow
        ros.spin_until(lambda: False, timeout=0.25)
        values = get(ros, names)
        if abs(values['tuning.active.arm_length'] - values['absorber.arm_length']) > 1e-3:
            break
    assert values['tuning.active.arm_length'] != values['absorber.arm_length'], values
    ros.spin_until(lambda: False, timeout=1.0)
    values = get(ros, names)
    state = node.sim.absorber_state
    assert values['absorber.arm_length'] == manual['absorber.arm_length']   # what was set
    assert abs(values['tuning.active.arm_length'] - state['arm_length']) < 0.05
    assert values['tuning.active.side_arm_length'] == state['side_arm_length']
    # Read-only: a set is refused and changes nothing.
    result = ros.call(SetParameters, '/crane_absorber/set_parameters', SetParameters.Request(
        parameters=[Parameter('tuning.active.arm_length', value=1.0).to_parameter_msg()]))
    assert not result.results[0].successful
    assert get(ros, ['tuning.active.arm_length'])['tuning.active.arm_length'] != 1.0


def test_a_config_is_read_like_a_params_file(tmp_path):
    """``--config`` and ``--params-file`` type values alike (rcl: ``5e3`` is a double)."""
    from crane_absorber.tools import sim
    path = tmp_path / 'mine.yaml'
    path.write_text('/**/crane_absorber:\n  ros__parameters:\n    payload:\n      mass: 5e3\n')
    assert sim.load_config(path) == {'payload.mass': 5000.0}
    assert overrides.read_params_file(str(path), '/crane_absorber') == {'payload.mass': 5000.0}


# --- bounded echoes and the periods of one tick (issue 25 items 4 and 5) ---------------------

HUGE = 'a' * 100_000


@pytest.mark.parametrize('argument', [f'{HUGE}:=1', f'payload.{HUGE}:=1.0', f'{HUGE}:=',
                                      f'other:{HUGE}:=1'])
def test_a_huge_parameter_name_is_one_bounded_error_line(argument, capsys):
    from crane_absorber.tools import sim
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '-p', argument])
    message = str(caught.value)
    assert message.startswith('parameter ') and len(message) < 400, message[:400]
    assert '... (100' in message and ' characters)' in message
    # Through the command: one ERROR line, exit 1, before ROS starts.
    assert sim.main(['--ros-args', '-p', argument]) == 1
    err = capsys.readouterr().err
    assert err.startswith('ERROR: parameter ') and err.count('\n') == 1 and len(err) < 400, \
        err[:400]


def test_a_huge_name_in_a_params_file_is_bounded(tmp_path):
    path = tmp_path / 'huge.yaml'
    path.write_text(f'/**:\n  ros__parameters:\n    ? {HUGE}\n    : 1.0\n')  # a long key
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '--params-file', str(path)])
    message = str(caught.value)
    assert message.startswith('parameter aaa') and len(message) < 400, message[:400]
    assert '(100000 characters)' in message
    path.write_text(f'? {HUGE}\n:\n  ros__parameters:\n    payload:\n      mass: 1.0\n')
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '--params-file', str(path)])
    assert len(str(caught.value)) < 400 and 'has no section' in str(caught.value)
    # YAML's own error (a plain key of more than 1024 characters): one bounded line.
    path.write_text(f'/**:\n  ros__parameters:\n    {HUGE}: 1.0\n')
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '--params-file', str(path)])
    message = str(caught.value)
    assert message.startswith('cannot read parameters file ') and '\n' not in message
    assert len(message) < 500


@pytest.mark.parametrize('argument, name, words', [
    ('publish.status_period:=1e-9', 'publish.status_period',
     ['1e-09', '0 (off) or at least one tick', '0.01 s', 'loop_rate 100 Hz',
      'the command line (-p publish.status_period:=1e-9)']),
    ('publish.diagnostics_rate:=100.0', None, []),          # 100 Hz: one a tick, allowed
    ('publish.rate:=200.0', 'publish.rate', ['200.0', 'at most loop_rate = 100 Hz']),
    ('publish.marker_rate:=60.0 -p loop_rate:=50.0 -p publish.rate:=50.0',
     'publish.marker_rate', ['60.0', 'at most loop_rate = 50 Hz', 'or 0 (off)',
                             'loop_rate from the command line']),
    ('publish.status_period:=0.01', None, []),              # exactly one tick
    ('publish.status_period:=0.0', None, []),               # off
])
def test_output_periods_are_at_least_one_tick(argument, name, words):
    argv = ['--ros-args', '-p', *argument.split(' ')]
    if name is None:
        checked(argv)
        return
    with pytest.raises(ConfigError) as caught:
        checked(argv)
    message = str(caught.value)
    assert message.startswith(f'parameter {name}: {name} = '), message
    for word in words:
        assert word in message, (word, message)


def test_a_slower_loop_blames_the_rate_and_names_the_loop_rate():
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '-p', 'loop_rate:=10.0'])
    message = str(caught.value)
    assert message.startswith('parameter publish.rate: publish.rate = 100.0 is not allowed: '
                              'expected at most loop_rate = 10 Hz'), message
    assert 'from config ' in message and 'loop_rate from the command line' in message
    checked(['--ros-args', '-p', 'loop_rate:=10.0', '-p', 'publish.rate:=10.0', '-p',
             'publish.position_rate:=10.0'])


def test_a_long_real_path_is_echoed_whole(tmp_path):
    deep = tmp_path / ('d' * 60) / ('e' * 60)
    deep.mkdir(parents=True)
    missing = deep / 'nonexistent.yaml'                  # over 80 characters, under 320
    assert 80 < len(str(missing)) < overrides.PATH_LIMIT
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '--params-file', str(missing)])
    assert repr(str(missing)) in str(caught.value)
    typo = deep / 'typo.yaml'
    typo.write_text('/**:\n  ros__parameters:\n    payload:\n      mas: 5.0\n')
    with pytest.raises(ConfigError) as caught:
        checked(['--ros-args', '--params-file', str(typo)])
    assert str(caught.value).endswith(f'from parameters file {typo}')
