"""
A ``ros2 param dump`` of the node starts it again, as ``--params-file`` and as ``--config``.

The dump (``test/param_dump.py``: the ros2param layout from the node's own parameter
services) carries the read-only ``tuning.active.*`` views and rclpy's parameters
(``use_sim_time``, ``start_type_description_service``); a start from it skips the first with
one INFO line and takes the second. The round trip runs ``sim`` processes from the source tree
over real DDS (localhost only, ROS domain 28); the checks of the start-up arguments run without
ROS traffic.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber.errors import ConfigError  # noqa: E402, I100
from crane_absorber.ros import overrides, parameters  # noqa: E402
from crane_absorber.tools import sim  # noqa: E402
from dds_probe import Probe  # noqa: E402 (test helper module)
import domains  # noqa: E402 (test helper module)
from node_harness import Ros  # noqa: E402 (test helper module)
import param_dump  # noqa: E402 (test helper module)
import yaml  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
DOMAIN = 28
START_TIMEOUT = 60.0          # bounds a hang only
DAMPING = 250.0               # not the default's 181: a changed value must carry over

DUMP = """\
/crane_absorber:
  ros__parameters:
    absorber:
      arm_length: 2.787
      damping: 250.0
      kind: tri_pendulum
    start_type_description_service: true
    tuning:
      active:
        arm_length: 2.787
        damping: 181.0
        damping_mode: relative
    use_sim_time: false
"""


def test_the_views_are_the_nodes_read_only_state():
    assert parameters.ACTIVE_PREFIX in overrides.READ_ONLY_VIEWS
    assert overrides.is_view('tuning.active.arm_length')
    assert not overrides.is_view('tuning.mode') and not overrides.is_view('tuning.activex')
    assert set(overrides.RCL_PARAMETERS) == set(parameters.RCLPY_DECLARED)


@pytest.mark.parametrize('how', ['params-file', 'config'])
def test_a_dump_passes_the_start_up_checks(tmp_path, how):
    path = tmp_path / 'd.yaml'
    path.write_text(DUMP)
    if how == 'config':
        params = sim.load_config(path, whole=True)        # as sim.command reads it
        given, _ = sim._checked_overrides(path, params, [])
    else:
        config = REPO / 'config' / 'default.yaml'
        given, _ = sim._checked_overrides(config, sim.load_config(config),
                                          ['--ros-args', '--params-file', str(path)])
    assert given['absorber.damping'].value == DAMPING
    assert given['start_type_description_service'].value is True
    assert overrides.views(given) == ['tuning.active.arm_length', 'tuning.active.damping',
                                      'tuning.active.damping_mode']


def test_the_views_are_skipped_but_nothing_else(tmp_path):
    """A view of another kind is skipped too; a wrong rclpy value or a typo is still refused."""
    path = tmp_path / 'd.yaml'
    below = DUMP.replace('kind: tri_pendulum', 'kind: below')
    path.write_text(below.replace('      arm_length: 2.787\n      damping: 250.0',
                                  '      damping: 250.0'))
    given, _ = sim._checked_overrides(path, sim.load_config(path, whole=True), [])
    assert overrides.kind_of(given) == 'below' and 'tuning.active.arm_length' in given
    path.write_text(DUMP.replace('use_sim_time: false', 'use_sim_time: 0'))
    with pytest.raises(ConfigError, match='^parameter use_sim_time: 0 .INTEGER'):
        sim._checked_overrides(REPO / 'config' / 'default.yaml',
                               sim.load_config(REPO / 'config' / 'default.yaml'),
                               ['--ros-args', '--params-file', str(path)])
    path.write_text(DUMP.replace('      active:\n', '      activ:\n'))
    with pytest.raises(ConfigError, match='tuning.activ.arm_length'):
        sim.load_config(path)


def test_a_dump_of_a_namespaced_node_is_read_for_that_node(tmp_path):
    path = tmp_path / 'd.yaml'
    path.write_text(DUMP.replace('/crane_absorber:', '/crane1/crane_absorber:'))
    assert sim.load_config(path, '/crane1/crane_absorber')['absorber.damping'] == DAMPING
    with pytest.raises(ConfigError, match='no section for the node /crane_absorber'):
        sim.load_config(path)
    # A file keyed for the root namespace is still read under a namespace, as before.
    config = REPO / 'config' / 'default.yaml'
    assert sim.load_config(config, '/crane1/crane_absorber') == sim.load_config(config)


def test_the_other_readers_of_a_config_take_a_dump(tmp_path):
    """The description and launch tools read the crane's settings of a dump, nothing else."""
    from crane_absorber.tools import _launch_plan, description
    path = tmp_path / 'd.yaml'
    path.write_text(DUMP)
    settings = sim.load_config(path)
    assert set(settings) == {'absorber.arm_length', 'absorber.damping', 'absorber.kind',
                             'use_sim_time'}
    out = tmp_path / 'crane.urdf'
    assert description.command(str(path), str(out)) == 0
    assert '<robot name="crane_absorber">' in out.read_text()
    plan = _launch_plan.make_plan(str(path))
    assert plan.use_sim_time is False and 'tuning.active.damping' not in plan.settings


@pytest.mark.dds
def test_an_in_process_node_skips_the_views_it_is_given():
    ros = Ros(DOMAIN + 1)
    try:
        node = ros.start(**{'tuning.active.arm_length': 9.0, 'absorber.damping': DAMPING})
        assert node.get_parameter('tuning.active.arm_length').value == 2.787
        assert node.get_parameter('tuning.active.damping').value == DAMPING
        assert parameters.skip_views(node) == ['tuning.active.arm_length']
    finally:
        ros.close()


def child_env():
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domains.shifted(DOMAIN))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH', '')) if p)
    return env


def run_and_dump(args, tmp_path, name):
    """Start ``sim args``, dump its parameters as ``ros2 param dump`` does; return (dump, log)."""
    err_path = tmp_path / f'{name}.err'
    with open(err_path, 'w') as err:
        process = subprocess.Popen([sys.executable, '-m', 'crane_absorber.tools.sim'] + args,
                                   env=child_env(), stdout=subprocess.DEVNULL, stderr=err,
                                   stdin=subprocess.DEVNULL, cwd=str(tmp_path))
    probe = Probe(DOMAIN, timeout=START_TIMEOUT)
    try:
        started = probe.spin_until(lambda: ']: config ' in err_path.read_text()
                                   or process.poll() is not None)
        assert started and process.poll() is None, err_path.read_text()[-3000:]
        text = param_dump.dump(probe.call, '/crane_absorber')
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=START_TIMEOUT) == 0, err_path.read_text()[-3000:]
    finally:
        probe.close()
        if process.poll() is None:
            process.kill()
            process.wait()
    return text, err_path.read_text()


@pytest.mark.dds
@pytest.mark.slow
def test_a_dump_of_the_node_starts_it_again_and_dumps_the_same(tmp_path):
    first, _ = run_and_dump(['--ros-args', '-p', f'absorber.damping:={DAMPING}'], tmp_path, 'a')
    tree = yaml.safe_load(first)
    values = tree['/crane_absorber']['ros__parameters']
    assert values['absorber']['damping'] == DAMPING
    assert values['tuning']['active']['damping'] == DAMPING
    assert values['start_type_description_service'] is True
    path = tmp_path / 'd.yaml'
    path.write_text(first)
    for args in (['--ros-args', '--params-file', str(path)], ['--config', str(path)]):
        again, log = run_and_dump(args, tmp_path, 'b')
        assert again == first, (args, again, first)
        skipped = [line for line in log.splitlines() if 'read-only value' in line]
        assert len(skipped) == 1, (args, log[-3000:])
        assert '[INFO]' in skipped[0], skipped
        for name in ('tuning.active.arm_length', 'tuning.active.arm_mass',
                     'tuning.active.damping', 'tuning.active.damping_mode',
                     'tuning.active.side_arm_length'):
            assert name in skipped[0], (name, skipped)
        assert 'ERROR' not in log, log[-3000:]
