"""
Launch the crane simulator with robot_state_publisher and, optionally, RViz and Foxglove.

Usage::

    ros2 launch crane_absorber sim.launch.py config:=case1 rviz:=true
    ros2 launch crane_absorber sim.launch.py namespace:=crane1 rviz:=false foxglove:=true

Arguments: ``config`` (a name of config/ or a path, as ``sim --config``), ``namespace``,
``rviz`` (default true), ``foxglove`` (default false), ``port`` (foxglove_bridge's, 8765).
What starts, and why, is computed by :mod:`crane_absorber.tools._launch_plan` (no launch
import there); this file only turns its plan into launch actions.
"""

from crane_absorber.tools import _launch_plan
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _start(context):
    values = {argument.name: LaunchConfiguration(argument.name).perform(context)
              for argument in _launch_plan.ARGUMENTS}
    return [Node(**node) for node in _launch_plan.nodes(_launch_plan.make_plan(**values))]


def generate_launch_description():
    """Return the launch description: the arguments, then the nodes of the plan."""
    return LaunchDescription(
        [DeclareLaunchArgument(argument.name, default_value=argument.default,
                               description=argument.description)
         for argument in _launch_plan.ARGUMENTS]
        + [OpaqueFunction(function=_start)])
