"""
What ``launch/sim.launch.py`` starts, computed without ``launch`` or ``rclpy``.

The launch file is a thin shell: it declares :data:`ARGUMENTS`, reads their values and turns
every entry of :func:`nodes` into a ``launch_ros.actions.Node``. Everything else is here, so
that a plain venv (no ``launch``, no ``launch_ros``) can test it:

- the config is found and read as ``sim --config`` does (:func:`crane_absorber.tools.sim.
  find_config` and ``load_config``), and handed to the node as ``--config <absolute path>``;
- robot_state_publisher starts with ``robot_description`` = :func:`crane_absorber.live.
  description.urdf` of the same config's settings. The node is given
  ``description.state_publisher`` = :data:`RSP_NODE` (relative: the robot_state_publisher of
  its namespace), so it sets that parameter to every URDF it publishes, at start (the crane in
  use: a retune mode's start geometry is the retuned one) and after each change that moves
  the absorber; robot_state_publisher's fixed-joint TF follows. The node stays the one
  publisher of the ``robot_description`` topic: robot_state_publisher's own copy of its
  parameter goes to ``robot_state_publisher/robot_description`` (:data:`RSP_DESCRIPTION`);
- every node runs in ``namespace``. TF stays on the global ``/tf`` and ``/tf_static``
  (robot_state_publisher's default); in a namespace its ``frame_prefix`` is
  ``<namespace>/``, so that the TF frames are the node's own frame ids
  (``<namespace>/suspension`` for ``payload/position`` and the markers, ``<namespace>/crane``
  for ``suspension/position``, the node's defaults) and two cranes in two namespaces do not
  share a frame;
- rviz2 reads ``share/crane_absorber/rviz/crane.rviz`` (fixed frame ``crane``, the URDF's
  root; ``<namespace>/crane`` in a namespace through ``-f``), its topics remapped into the
  namespace;
- with a config that sets ``use_sim_time`` or ``publish_clock`` the other nodes use the
  simulated time too (the node's stamps are then simulated time).
"""

from dataclasses import dataclass
from pathlib import Path
import re

from crane_absorber.errors import cut, InputError, shown
from crane_absorber.live import description
from crane_absorber.live import settings as live_settings
from crane_absorber.tools import sim

PACKAGE = 'crane_absorber'
RVIZ_CONFIG = 'crane.rviz'
RVIZ_TOPICS = ('/robot_description', '/markers')
"""The topics crane.rviz names (absolute): remapped into the namespace for rviz2."""
RSP_NODE = 'robot_state_publisher'
"""robot_state_publisher's node name (its default), the node's ``description.state_publisher``."""
RSP_DESCRIPTION = ('robot_description', f'{RSP_NODE}/robot_description')
"""robot_state_publisher's remapping: its latched copy of its parameter off the node's topic."""
DEFAULT_PORT = 8765
"""foxglove_bridge's default WebSocket port."""


@dataclass(frozen=True)
class Argument:
    """A launch argument: its name, default value (text, as launch has it) and help."""

    name: str
    default: str
    description: str


ARGUMENTS = (
    Argument('config', sim.DEFAULT_CONFIG,
             'config/NAME.yaml of the package (default, case1, spatial, ...) or the path of a '
             'parameters file, as sim --config'),
    Argument('namespace', '',
             'ROS namespace of every node started (e.g. crane1); TF stays on /tf, its frames '
             'prefixed <namespace>/'),
    Argument('rviz', 'true', 'start rviz2 with share/crane_absorber/rviz/crane.rviz'),
    Argument('foxglove', 'false', 'start foxglove_bridge (the Foxglove WebSocket protocol)'),
    Argument('port', str(DEFAULT_PORT), "foxglove_bridge's WebSocket port"),
)
"""The arguments of sim.launch.py, in their order."""

TRUE = ('true', '1', 'yes', 'on')
FALSE = ('false', '0', 'no', 'off')
NAMESPACE_LIMIT = 200
"""Characters of a namespace: the node's topic names under it stay within DDS's 255."""
_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')


@dataclass(frozen=True)
class Plan:
    """The checked launch arguments and what follows from them."""

    config_path: str
    """The config file, absolute."""
    settings: dict
    """The config file's parameters (``sim.load_config``)."""
    namespace: str
    """'' (the root namespace) or ``/a/b``."""
    robot_description: str
    """The URDF robot_state_publisher starts with: ``description.urdf(settings)``."""
    use_sim_time: bool
    rviz: bool
    foxglove: bool
    port: int

    @property
    def frame_prefix(self):
        """Return the node's frame prefix: '' in the root namespace, else ``<namespace>/``."""
        name = self.namespace.strip('/')
        return name + '/' if name else ''

    @property
    def fixed_frame(self):
        """Return the fixed frame of RViz: the URDF's root ``crane`` in TF."""
        return self.frame_prefix + 'crane'


def checked_flag(name, value):
    """Return a boolean launch argument (true/false, 1/0, yes/no, on/off) as a bool."""
    text = str(value).strip().lower()
    if text in TRUE:
        return True
    if text in FALSE:
        return False
    raise InputError(f'launch argument {name}:={shown(str(value))} is not allowed: expected '
                     'true or false')


def checked_namespace(value):
    """Return a namespace argument as '' (root) or ``/a/b``; a ROS name's tokens only."""
    text = str(value).strip()
    tokens = text.strip('/').split('/') if text.strip('/') else []
    if (any(not _TOKEN.match(token) for token in tokens) or '//' in text
            or len(text) > NAMESPACE_LIMIT):
        raise InputError(f'launch argument namespace:={shown(text)} is not allowed: expected '
                         "'' or names of letters, digits and '_' separated by '/' (e.g. "
                         f'crane1 or /site/crane1), at most {NAMESPACE_LIMIT} characters')
    return '/' + '/'.join(tokens) if tokens else ''


def checked_port(value):
    """Return the port argument as an int in 1..65535."""
    text = str(value).strip()
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise InputError(f'launch argument port:={shown(text)} is not allowed: expected a '
                         'whole number in 1..65535')
    return int(text)


def make_plan(config=sim.DEFAULT_CONFIG, namespace='', rviz='true', foxglove='false',
              port=str(DEFAULT_PORT)):
    """
    Return the :class:`Plan` of the launch arguments (their text, as launch gives them).

    Raises
    ------
    InputError
        An argument that cannot be used (the message names it and what is allowed).
    ConfigError
        A config that cannot be found or read (``sim.find_config``, ``sim.load_config``), or
        whose settings the node would refuse (:class:`~crane_absorber.errors.ParameterError`
        from :func:`~crane_absorber.live.description.urdf` is a ``ModelError``).

    """
    checked = {'namespace': checked_namespace(namespace), 'rviz': checked_flag('rviz', rviz),
               'foxglove': checked_flag('foxglove', foxglove), 'port': checked_port(port)}
    path = sim.find_config(str(config))
    settings = sim.load_config(path)
    # The node's settings: the config's without ROS's own use_sim_time.
    crane = {name: value for name, value in settings.items() if name != 'use_sim_time'}
    return Plan(config_path=str(Path(path).resolve()), settings=settings,
                robot_description=description.urdf(crane),
                use_sim_time=bool(settings.get('use_sim_time', False) or live_settings
                                  .complete_settings(crane)['publish_clock']), **checked)


def share_dirs():
    """Directories that may hold the package's shipped files: the installed share dir, the repo."""
    dirs = []
    try:
        from ament_index_python.packages import get_package_share_directory
        from ament_index_python.packages import PackageNotFoundError
        try:
            dirs.append(Path(get_package_share_directory(PACKAGE)))
        except (PackageNotFoundError, OSError):   # OSError: no AMENT_PREFIX_PATH at all
            pass
    except ImportError:
        pass
    dirs.append(Path(__file__).resolve().parents[2])
    return dirs


def rviz_config():
    """Return the path of ``rviz/crane.rviz``: installed (share/crane_absorber) or the repo's."""
    for directory in share_dirs():
        path = directory / 'rviz' / RVIZ_CONFIG
        if path.is_file():
            return str(path)
    raise InputError(f'rviz/{RVIZ_CONFIG} not found in '
                     f'{cut(", ".join(str(d) for d in share_dirs()), 300)}: reinstall '
                     f'{PACKAGE}, or launch with rviz:=false')


def nodes(plan):
    """
    Return the nodes to start, each as the keyword arguments of ``launch_ros.actions.Node``.

    In this order: the simulator (``sim --config <path>``, its ``description.state_publisher``
    the robot_state_publisher started next, which launch passes as a parameters file after the
    config: it wins), robot_state_publisher, then rviz2 and foxglove_bridge when asked for.
    Every one in ``plan.namespace`` (None, launch's default, in the root namespace: a namespace
    pushed by an including launch file applies).
    """
    time = {'use_sim_time': plan.use_sim_time}
    common = {'namespace': plan.namespace or None, 'output': 'screen'}
    started = [
        dict(package=PACKAGE, executable='sim', arguments=['--config', plan.config_path],
             parameters=[{'description.state_publisher': RSP_NODE}], **common),
        dict(package='robot_state_publisher', executable='robot_state_publisher', name=RSP_NODE,
             parameters=[{'robot_description': plan.robot_description,
                          'frame_prefix': plan.frame_prefix, **time}],
             remappings=[RSP_DESCRIPTION], **common),
    ]
    if plan.rviz:
        started.append(dict(
            package='rviz2', executable='rviz2',
            arguments=['-d', rviz_config(), '-f', plan.fixed_frame],
            parameters=[time],
            remappings=[(topic, plan.namespace + topic) for topic in RVIZ_TOPICS
                        if plan.namespace], **common))
    if plan.foxglove:
        started.append(dict(package='foxglove_bridge', executable='foxglove_bridge',
                            parameters=[{'port': plan.port, **time}], **common))
    return started
