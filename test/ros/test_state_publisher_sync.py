"""
``description.state_publisher``: each URDF set as robot_state_publisher's parameter, over DDS.

A stand-in for robot_state_publisher (an rclpy node that declares ``robot_description`` as it
does, under its name and in the node's namespace) gets, through its ``set_parameters``
service, the URDF the node publishes at start and, after a retune that moves the absorber,
the new one. With the parameter '' no client exists and nothing is called. An absent service
gives one WARN line on ``/rosout`` while the loop ticks on without an overrun, and the next
publication tries again. A refusal is one WARN line naming the reason. Domains 7 and 8
(test/domains.py).
"""

import os

from crane_absorber.live import description
from crane_absorber.live import settings as live_settings
import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber.errors import ConfigError  # noqa: E402, I100
from crane_absorber.ros import robot_description  # noqa: E402
from crane_absorber.tools import _launch_plan as launch_plan  # noqa: E402
from node_harness import domain  # noqa: E402
from rcl_interfaces.msg import Log, ParameterDescriptor, SetParametersResult  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import String  # noqa: E402

LATE = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
ROSOUT = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
RETUNE = {'absorber.kind': 'tri_pendulum', 'payload.initial_angle': 0.1,
          'tuning.mass_speed': 5.0, 'tuning.mass_acceleration': 50.0}
"""A crane whose retune (tuning.mode optimal) moves the arm masses, quickly."""


class StandIn:
    """A node named as robot_state_publisher, with its ``robot_description`` parameter."""

    def __init__(self, ros, name='robot_state_publisher', namespace=None, refuse='', start=''):
        kwargs = {'context': ros.context}
        if namespace:
            kwargs['namespace'] = namespace
        self.node = rclpy.create_node(name, **kwargs)
        self.calls = []                 # every parameter list set_parameters was called with
        self.refuse = ''
        self.node.add_on_set_parameters_callback(self._on_set)
        self.node.declare_parameter('robot_description', start, ParameterDescriptor(
            description='Robot description in URDF form.'))
        self.calls.clear()              # the declaration itself is not a call
        self.refuse = refuse            # a reason: every later change refused with it
        ros.executor.add_node(self.node)
        self._ros = ros

    def _on_set(self, parameters):
        self.calls.append([(p.name, p.value) for p in parameters])
        return SetParametersResult(successful=not self.refuse, reason=self.refuse)

    @property
    def value(self):
        return self.node.get_parameter('robot_description').value

    def close(self):
        self._ros.executor.remove_node(self.node)
        self.node.destroy_node()


def warnings_of(log, name='crane_absorber'):
    return [m.msg for m in log if m.level == Log.WARN and m.name.endswith(name)
            and 'description.state_publisher' in m.msg]


def retune(ros, node):
    """Switch to tuning.mode optimal; return once the node published the retuned URDF."""
    published = node._description.published
    (result,) = ros.set_parameters(node.get_fully_qualified_name(), **{'tuning.mode': 'optimal'})
    assert result.successful, result.reason
    assert ros.spin_until(lambda: node._description.published == published + 1)
    return node._description.text


def test_the_setting_takes_a_node_name_or_nothing():
    name = 'description.state_publisher'
    assert live_settings.SETTINGS_BY_NAME[name].read_only
    for good in ('', 'robot_state_publisher', '/crane1/robot_state_publisher', 'a/b_2'):
        assert live_settings.check_value(name, good) == good
    for bad in ('robot state', '1rsp', 'a//b', '~/x', '/', 'a/', '{ns}/rsp'):
        with pytest.raises(live_settings.ParameterError, match="expected '' or a node name"):
            live_settings.check_value(name, bad)


@domain(7)
def test_robot_state_publisher_gets_the_start_urdf_and_the_retuned_one(ros):
    stand_in = StandIn(ros, namespace='crane1')
    node = ros.start(namespace='crane1', **RETUNE,
                     **{'description.state_publisher': 'robot_state_publisher'})
    sync = node._description.sync
    assert sync.service == '/crane1/robot_state_publisher/set_parameters'
    start = node._description.text
    assert start == description.urdf(node.sim.settings, node.sim.rig.crane)
    assert ros.spin_until(lambda: stand_in.calls)
    assert stand_in.calls == [[('robot_description', start)]] and stand_in.value == start
    assert ros.spin_until(lambda: sync.accepted == 1 and not sync.busy)
    retuned = retune(ros, node)
    assert retuned != start
    assert ros.spin_until(lambda: len(stand_in.calls) == 2)
    ros.spin_for(0.3)
    assert stand_in.calls[1] == [('robot_description', retuned)] and stand_in.value == retuned
    assert (sync.sent, sync.accepted, sync.warnings) == (2, 2, 0)
    # The topic carries the same text: what a late subscriber of robot_description gets.
    late = ros.collect(String, '/crane1/robot_description', LATE)
    assert ros.spin_until(lambda: late)
    assert late[0].data == retuned
    stand_in.close()


@domain(7)
def test_the_launch_plan_s_state_publisher_ends_with_the_node_s_retuned_start_urdf(
        ros, tmp_path):
    config = tmp_path / 'optimal.yaml'
    config.write_text('/**:\n  ros__parameters:\n    tuning.mode: optimal\n', encoding='utf-8')
    plan = launch_plan.make_plan(config=str(config), namespace='crane2', rviz='false')
    crane, publisher = launch_plan.nodes(plan)
    # robot_state_publisher as the plan starts it: its name, namespace and start URDF.
    stand_in = StandIn(ros, name=publisher['name'], namespace=publisher['namespace'],
                       start=publisher['parameters'][0]['robot_description'])
    assert stand_in.value == plan.robot_description
    overrides = dict(plan.settings)
    for parameters in crane['parameters']:       # launch's params file, after the config
        overrides.update(parameters)
    node = ros.start(namespace=crane['namespace'], **overrides)
    assert ros.spin_until(lambda: stand_in.calls)
    # The retuned crane the node steps from the start, not the config's.
    assert stand_in.value == node._description.text != plan.robot_description
    assert node._description.text == description.urdf(node.sim.settings, node.sim.rig.crane)
    stand_in.close()


@domain(7)
def test_with_no_state_publisher_nothing_is_called(ros):
    stand_in = StandIn(ros)
    node = ros.start(**RETUNE)
    assert node.sim.settings['description.state_publisher'] == ''
    assert node._description.sync is None
    retune(ros, node)
    ros.spin_for(0.5)
    assert stand_in.calls == []
    clients = node.get_client_names_and_types_by_node(node.get_name(), node.get_namespace())
    assert not [c for c, _ in clients if c.endswith('/set_parameters')]
    stand_in.close()


@domain(8)
def test_an_absent_service_is_one_warning_and_the_next_publication_tries_again(
        ros, monkeypatch):
    monkeypatch.setattr(robot_description, 'SERVICE_WAIT', 1.0)
    log = ros.collect(Log, '/rosout', ROSOUT)
    node = ros.start(**RETUNE, **{'description.state_publisher': 'late_state_publisher'})
    sync = node._description.sync
    assert ros.spin_until(lambda: warnings_of(log))
    ticks, overruns = node._ticks, node._pacer.overruns
    assert ros.spin_until(lambda: node._ticks > ticks + 100)   # ticking on, a second more
    (warning,) = warnings_of(log)
    assert 'no service /late_state_publisher/set_parameters within 1 s' in warning
    assert 'tried again at the next robot_description' in warning
    assert (sync.sent, sync.warnings, sync.busy) == (0, 1, False)
    assert node._pacer.overruns == overruns
    # The service appears: nothing is sent until the next publication, which it gets.
    stand_in = StandIn(ros, name='late_state_publisher')
    ros.spin_for(1.0)
    assert stand_in.calls == []
    retuned = retune(ros, node)
    assert ros.spin_until(lambda: stand_in.calls)
    assert stand_in.calls == [[('robot_description', retuned)]]
    assert ros.spin_until(lambda: sync.accepted == 1)
    assert len(warnings_of(log)) == 1
    stand_in.close()


@domain(8)
def test_a_refusal_is_one_warning_with_its_reason(ros):
    stand_in = StandIn(ros, name='picky', refuse='Failed to parse the URDF')
    log = ros.collect(Log, '/rosout', ROSOUT)
    node = ros.start(**{'description.state_publisher': '/picky'})
    assert ros.spin_until(lambda: warnings_of(log))
    ros.spin_for(0.3)
    (warning,) = warnings_of(log)
    assert "/picky/set_parameters refused it: 'Failed to parse the URDF'" in warning
    assert len(stand_in.calls) == 1 and stand_in.value == ''
    sync = node._description.sync
    assert (sync.sent, sync.accepted, sync.warnings, sync.busy) == (1, 0, 1, False)
    stand_in.close()


@domain(8)
def test_a_bad_node_name_stops_the_start_naming_it(ros):
    with pytest.raises(ConfigError, match=r"description.state_publisher.*'robot state'.*"
                                          r"expected '' or a node name"):
        ros.start(**{'description.state_publisher': 'robot state'})
