"""
launch/sim.launch.py, its plan (crane_absorber/tools/_launch_plan.py) and rviz/crane.rviz.

``launch`` and ``launch_ros`` are not on the package index: the tests of the launch
description itself skip without them (they run on a ROS install). Everything else runs in a
plain venv: the plan of every config (the URDF robot_state_publisher gets is the node's own,
compared over DDS with what the node publishes in a namespace, domain 24), the RViz config
against the URDF and the node's topics, and the install of the launch file and the RViz config
(a wheel of a copy of the sources; a colcon build, slow).
"""

import importlib.util
import io
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

from crane_absorber.errors import ConfigFileError, InputError
from crane_absorber.live import description
from crane_absorber.tools import _launch_plan as launch_plan
from crane_absorber.tools import description as description_tool
from crane_absorber.tools import sim
import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
LAUNCH_FILE = REPO / 'launch' / 'sim.launch.py'
RVIZ_FILE = REPO / 'rviz' / 'crane.rviz'
CONFIGS = sorted(p.stem for p in (REPO / 'config').glob('*.yaml'))
SHARE = 'share/crane_absorber'
INSTALLED = (f'{SHARE}/launch/sim.launch.py', f'{SHARE}/rviz/crane.rviz')
BUILD_TIMEOUT_S = 180.0
NO_LAUNCH = ('launch and launch_ros are ROS packages, not on the package index: the launch '
             'description is tested on a ROS install')


def links_and_root(urdf):
    """Return the link names of a URDF and its root link (the one that is no joint's child)."""
    robot = ET.fromstring(urdf)
    links = {link.get('name') for link in robot.iter('link')}
    children = {joint.find('child').get('link') for joint in robot.iter('joint')}
    roots = links - children
    assert len(roots) == 1, roots
    return links, roots.pop()


def published_topics():
    """Return ``{topic: type}`` of the table *Published topics* of docs/ros_interface.md."""
    text = (REPO / 'docs' / 'ros_interface.md').read_text(encoding='utf-8')
    section = text.split('## Published topics', 1)[1].split('\n## ', 1)[0]
    return dict(re.findall(r'^\| `([^`]+)` \| ([\w/]+) \|', section, flags=re.M))


def rviz_displays():
    """Return crane.rviz parsed, and its displays by class."""
    config = yaml.safe_load(RVIZ_FILE.read_text(encoding='utf-8'))
    displays = {d['Class']: d for d in config['Visualization Manager']['Displays']}
    return config, displays


# --- the plan (no launch needed) --------------------------------------------------------------

def test_the_arguments_and_their_defaults():
    arguments = {a.name: a.default for a in launch_plan.ARGUMENTS}
    assert arguments == {'config': 'default', 'namespace': '', 'rviz': 'true',
                         'foxglove': 'false', 'port': '8765'}
    assert all(a.description for a in launch_plan.ARGUMENTS)


@pytest.mark.parametrize('config', CONFIGS)
def test_robot_state_publisher_gets_the_description_command_s_urdf(config):
    plan = launch_plan.make_plan(config=config)
    out = io.StringIO()
    assert description_tool.command(config, out=out) == 0
    assert plan.robot_description == out.getvalue()
    started = launch_plan.nodes(plan)
    assert [(n['package'], n['executable']) for n in started] == [
        ('crane_absorber', 'sim'), ('robot_state_publisher', 'robot_state_publisher'),
        ('rviz2', 'rviz2')]
    node, publisher = started[0], started[1]
    assert node['arguments'] == ['--config', str(sim.find_config(config).resolve())]
    # The node sets robot_state_publisher's parameter to each URDF it publishes (a params file
    # after the config: it wins over the config's '').
    assert node['parameters'] == [{'description.state_publisher': 'robot_state_publisher'}]
    assert publisher['name'] == 'robot_state_publisher'
    assert publisher['parameters'] == [{'robot_description': out.getvalue(), 'frame_prefix': '',
                                        'use_sim_time': False}]
    assert node['namespace'] is None and publisher['namespace'] is None
    # The node alone publishes robot_description; robot_state_publisher's copy goes elsewhere.
    assert publisher['remappings'] == [('robot_description',
                                        'robot_state_publisher/robot_description')]


def test_a_path_is_passed_to_the_node_absolute(tmp_path, monkeypatch):
    source = REPO / 'config' / 'spatial.yaml'
    (tmp_path / 'mine.yaml').write_text(source.read_text(encoding='utf-8'), encoding='utf-8')
    monkeypatch.chdir(tmp_path)
    plan = launch_plan.make_plan(config='./mine.yaml', rviz='false')
    assert plan.config_path == str(tmp_path.resolve() / 'mine.yaml')
    assert launch_plan.nodes(plan)[0]['arguments'] == ['--config', plan.config_path]
    assert plan.robot_description == description.urdf(sim.load_config(source))


@pytest.mark.parametrize('given, namespace, prefix', [
    ('', '', ''), ('/', '', ''), ('crane1', '/crane1', 'crane1/'),
    ('/site/crane_2/', '/site/crane_2', 'site/crane_2/')])
def test_every_node_is_in_the_namespace_and_tf_frames_carry_it(given, namespace, prefix):
    plan = launch_plan.make_plan(namespace=given, foxglove='true', port='9000')
    assert (plan.namespace, plan.frame_prefix, plan.fixed_frame) == (
        namespace, prefix, prefix + 'crane')
    started = launch_plan.nodes(plan)
    assert [n['executable'] for n in started] == [
        'sim', 'robot_state_publisher', 'rviz2', 'foxglove_bridge']
    assert {n['namespace'] for n in started} == {namespace or None}
    assert started[1]['parameters'][0]['frame_prefix'] == prefix
    rviz = started[2]
    assert rviz['arguments'][0] == '-d' and rviz['arguments'][2:] == ['-f', prefix + 'crane']
    assert Path(rviz['arguments'][1]).name == 'crane.rviz'      # installed, or the repo's
    assert Path(rviz['arguments'][1]).is_file()
    # The rviz config's absolute topics, remapped into the namespace (none in the root).
    assert rviz['remappings'] == ([(t, namespace + t) for t in launch_plan.RVIZ_TOPICS]
                                  if namespace else [])
    assert started[3]['parameters'] == [{'port': 9000, 'use_sim_time': False}]


def test_rviz_and_foxglove_are_optional():
    for rviz, foxglove, wanted in (('false', 'false', ['sim', 'robot_state_publisher']),
                                   ('False', 'TRUE', ['sim', 'robot_state_publisher',
                                                      'foxglove_bridge']),
                                   ('0', '1', ['sim', 'robot_state_publisher',
                                               'foxglove_bridge'])):
        plan = launch_plan.make_plan(rviz=rviz, foxglove=foxglove)
        assert [n['executable'] for n in launch_plan.nodes(plan)] == wanted


def test_a_config_with_simulated_time_puts_every_node_on_it(tmp_path):
    for extra in ('publish_clock: true', 'use_sim_time: true'):
        path = tmp_path / 'clocked.yaml'
        path.write_text(f'/**:\n  ros__parameters:\n    {extra}\n', encoding='utf-8')
        plan = launch_plan.make_plan(config=str(path), foxglove='true')
        assert plan.use_sim_time
        for started in launch_plan.nodes(plan)[1:]:
            assert started['parameters'][0]['use_sim_time'] is True, started['executable']


@pytest.mark.parametrize('arguments, message', [
    ({'rviz': 'maybe'}, "launch argument rviz:='maybe' is not allowed: expected true or false"),
    ({'foxglove': ''}, "launch argument foxglove:='' is not allowed"),
    ({'port': '0'}, "launch argument port:='0' is not allowed: expected a whole number in "
                    '1..65535'),
    ({'port': '8765x'}, "port:='8765x'"),
    ({'port': '70000'}, "port:='70000'"),
    ({'namespace': '1crane'}, "launch argument namespace:='1crane' is not allowed"),
    ({'namespace': 'a//b'}, "namespace:='a//b'"),
    ({'namespace': 'crane 1'}, "namespace:='crane 1'"),
    ({'namespace': 'x' * 10000}, '(10000 characters)'),
    ({'namespace': 'a' * 201}, 'at most 200 characters'),
])
def test_a_bad_argument_is_one_bounded_error_naming_it(arguments, message):
    with pytest.raises(InputError) as caught:
        launch_plan.make_plan(**arguments)
    assert message in str(caught.value)
    assert len(str(caught.value)) < 300 and '\n' not in str(caught.value)


def test_an_unknown_config_names_the_available_ones():
    with pytest.raises(ConfigFileError, match=r"no config named 'nope' \(available: .*case1"):
        launch_plan.make_plan(config='nope')


# --- rviz/crane.rviz --------------------------------------------------------------------------

def test_the_rviz_config_shows_the_robot_model_tf_and_the_markers():
    config, displays = rviz_displays()
    assert {'rviz_default_plugins/RobotModel', 'rviz_default_plugins/TF',
            'rviz_default_plugins/MarkerArray'} <= set(displays)
    assert all(d['Enabled'] for d in displays.values())
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'crane'
    assert manager['Views']['Current']['Target Frame'] == '<Fixed Frame>'
    model = displays['rviz_default_plugins/RobotModel']
    assert model['Description Source'] == 'Topic'
    topics = {model['Description Topic']['Value'],
              displays['rviz_default_plugins/MarkerArray']['Topic']['Value']}
    assert topics == set(launch_plan.RVIZ_TOPICS)


def test_the_rviz_topics_are_the_node_s_with_its_types_and_qos():
    _, displays = rviz_displays()
    topics = published_topics()
    model = displays['rviz_default_plugins/RobotModel']['Description Topic']
    markers = displays['rviz_default_plugins/MarkerArray']['Topic']
    assert topics[model['Value'].lstrip('/')] == 'std_msgs/String'
    assert topics[markers['Value'].lstrip('/')] == 'visualization_msgs/MarkerArray'
    # robot_description is published once, transient local: RViz must ask for the kept copy.
    assert model['Durability Policy'] == 'Transient Local'
    assert model['Reliability Policy'] == markers['Reliability Policy'] == 'Reliable'


@pytest.mark.parametrize('config', CONFIGS)
def test_the_fixed_frame_is_the_root_of_every_config_s_urdf(config):
    config_file, _ = rviz_displays()
    links, root = links_and_root(launch_plan.make_plan(config=config).robot_description)
    assert root == config_file['Visualization Manager']['Global Options']['Fixed Frame']
    assert {'crane', 'suspension', 'payload'} <= links   # the node's frames, the markers'


# --- the install ------------------------------------------------------------------------------

def _ignore_at_root(directory, names):
    ignored = {n for n in names if n == '__pycache__' or n.endswith(('.pyc', '.egg-info'))}
    if Path(directory).resolve() == REPO:
        ignored |= {'.git', '.venv', 'build', 'install', 'log', 'out', 'test', 'bench',
                    '.pytest_cache'}.intersection(names)
    return ignored


@pytest.fixture(scope='module')
def source_copy(tmp_path_factory):
    """Return a copy of the sources (the build reads nothing else; the shared tree stays clean)."""
    copy = tmp_path_factory.mktemp('launch_install') / 'crane_absorber'
    shutil.copytree(str(REPO), str(copy), ignore=_ignore_at_root)
    return copy


def test_setup_py_installs_the_launch_file_and_the_rviz_config(source_copy, tmp_path):
    pytest.importorskip('wheel', reason='building a wheel needs the wheel package')
    build = subprocess.run(
        [sys.executable, '-m', 'pip', 'wheel', '--no-deps', '--no-build-isolation', '-q',
         '-w', str(tmp_path), str(source_copy)],
        cwd=str(tmp_path), capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    (wheel,) = tmp_path.glob('crane_absorber-*.whl')
    with zipfile.ZipFile(wheel) as archive:
        data = {name.split('.data/data/', 1)[1]: archive.read(name)
                for name in archive.namelist() if '.data/data/' in name}
        assert 'crane_absorber/tools/_launch_plan.py' in archive.namelist()
    for path in INSTALLED:
        assert data[path] == (REPO / path.split('/', 2)[2]).read_bytes(), path


def test_the_venv_install_has_the_launch_file_and_the_rviz_config():
    prefix = Path(sys.prefix)
    if prefix.resolve() != (REPO / '.venv').resolve():
        pytest.skip('the project venv is made by bash .ci/setup; this is ' + sys.prefix)
    missing = [path for path in INSTALLED if not (prefix / path).is_file()]
    assert not missing, f'{missing} not installed in .venv: run bash .ci/setup'


@pytest.mark.slow
def test_colcon_installs_the_launch_file_where_ros2_launch_looks(source_copy, tmp_path):
    if importlib.util.find_spec('colcon_core') is None:
        pytest.skip(f'colcon is not importable in {sys.executable}')
    workspace = tmp_path / 'ws'
    shutil.copytree(str(source_copy), str(workspace / 'src' / 'crane_absorber'))
    env = dict(os.environ, COLCON_HOME=str(workspace / 'colcon_home'))
    env.pop('PYTHONPATH', None)
    build = subprocess.run(
        [sys.executable, '-c', 'import sys; from colcon_core.command import main; '
         'sys.exit(main())', '--log-base', str(workspace / 'log'), 'build',
         '--packages-select', 'crane_absorber', '--base-paths', str(workspace / 'src'),
         '--build-base', str(workspace / 'build'), '--install-base', str(workspace / 'install')],
        cwd=str(workspace), env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True,
        timeout=BUILD_TIMEOUT_S)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    prefix = workspace / 'install' / 'crane_absorber'
    for path in INSTALLED:
        assert (prefix / path).is_file(), path
    # ros2 launch finds a package's launch files under <share directory>/launch.
    from ament_index_python.packages import get_package_share_directory
    env_path = os.environ.get('AMENT_PREFIX_PATH')
    os.environ['AMENT_PREFIX_PATH'] = str(prefix)
    try:
        share = Path(get_package_share_directory('crane_absorber'))
    finally:
        if env_path is None:
            os.environ.pop('AMENT_PREFIX_PATH')
        else:
            os.environ['AMENT_PREFIX_PATH'] = env_path
    assert (share / 'launch' / 'sim.launch.py').is_file()
    assert (share / 'rviz' / 'crane.rviz').is_file()


# --- the launch description (needs launch and launch_ros) -------------------------------------

def load_launch_file():
    """Import launch/sim.launch.py as a module."""
    spec = importlib.util.spec_from_file_location('crane_absorber_sim_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def launch_context(**values):
    """Return a LaunchContext in which the description's arguments have ``values``."""
    launch = pytest.importorskip('launch', reason=NO_LAUNCH)
    context = launch.LaunchContext()
    context.launch_configurations.update(values)
    return context


def declared_and_started(module, context):
    """Run the description's actions on ``context``; return its arguments and started nodes."""
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    arguments, started = {}, []
    for entity in module.generate_launch_description().entities:
        if isinstance(entity, DeclareLaunchArgument):
            entity.execute(context)                   # sets the default where none is given
            arguments[entity.name] = context.launch_configurations[entity.name]
        else:
            assert isinstance(entity, OpaqueFunction), entity
            started.extend(entity.execute(context))
    return arguments, started


def test_the_launch_description_declares_the_plan_s_arguments():
    pytest.importorskip('launch', reason=NO_LAUNCH)
    pytest.importorskip('launch_ros', reason=NO_LAUNCH)
    module = load_launch_file()
    arguments, started = declared_and_started(module, launch_context())
    assert arguments == {a.name: a.default for a in launch_plan.ARGUMENTS}
    from launch_ros.actions import Node
    assert len(started) == 3 and all(isinstance(n, Node) for n in started)


def test_the_launch_description_starts_the_plan_s_nodes(monkeypatch):
    pytest.importorskip('launch', reason=NO_LAUNCH)
    pytest.importorskip('launch_ros', reason=NO_LAUNCH)
    module = load_launch_file()
    monkeypatch.setattr(module, 'Node', lambda **kwargs: kwargs)   # what each Node is given
    values = {'config': 'spatial_two_units', 'namespace': 'crane1', 'rviz': 'false',
              'foxglove': 'true', 'port': '9001'}
    _, started = declared_and_started(module, launch_context(**values))
    assert started == launch_plan.nodes(launch_plan.make_plan(**values))
    publisher = next(n for n in started if n['executable'] == 'robot_state_publisher')
    assert publisher['namespace'] == '/crane1'
    assert publisher['parameters'][0]['robot_description'] == description.urdf(
        sim.load_config(sim.find_config('spatial_two_units')))


def test_the_launch_file_needs_no_rclpy_and_holds_no_logic():
    # Thin: what starts is the plan's (tested above without launch); the file has one helper.
    source = LAUNCH_FILE.read_text(encoding='utf-8')
    assert 'rclpy' not in source
    assert re.findall(r'^def (\w+)', source, flags=re.M) == ['_start',
                                                             'generate_launch_description']
    probe = subprocess.run(
        [sys.executable, '-c', 'import sys; import crane_absorber.tools._launch_plan; '
         'print(sorted(m for m in ("rclpy", "launch", "launch_ros") if m in sys.modules))'],
        cwd=str(REPO), env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True,
        text=True, timeout=60, check=True)
    assert probe.stdout.strip() == '[]'


# --- the node's own description, over DDS -----------------------------------------------------

@pytest.fixture
def ros(request):
    """Yield the in-process node harness on domain 24 (after a skip without rclpy)."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    pytest.importorskip('rclpy')
    from node_harness import Ros
    harness = Ros(24)
    yield harness
    harness.close()


@pytest.mark.dds
def test_the_node_publishes_what_robot_state_publisher_gets_in_each_namespace(ros):
    from geometry_msgs.msg import PointStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    cases = (('default', ''), ('spatial_two_units', 'crane1'), ('case1', '/site/crane2'))
    received = {}
    for config, namespace in cases:
        plan = launch_plan.make_plan(config=config, namespace=namespace)
        ros.start(namespace=plan.namespace or None, **plan.settings)
        received[config] = (plan, {
            'description': ros.collect(String, plan.namespace + '/robot_description', latched),
            'markers': ros.collect(MarkerArray, plan.namespace + '/markers'),
            'suspension': ros.collect(PointStamped, plan.namespace + '/suspension/position')})
    assert ros.spin_until(lambda: all(all(got.values()) for _, got in received.values()))
    for config, (plan, got) in received.items():
        publisher = launch_plan.nodes(plan)[1]
        assert got['description'][0].data == publisher['parameters'][0]['robot_description']
        links, root = links_and_root(got['description'][0].data)
        # The node's frames are TF's (robot_state_publisher's links with its frame_prefix).
        assert got['suspension'][0].header.frame_id == plan.frame_prefix + root == (
            plan.fixed_frame)
        marker_frames = {m.header.frame_id for m in got['markers'][0].markers}
        assert marker_frames == {plan.frame_prefix + 'suspension'}, config
        assert 'suspension' in links
