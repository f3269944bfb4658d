<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>crane_absorber</name>
  <version>0.1.0</version>
  <description>
    Real-time simulation, recording and design of passive pendulum absorbers for crane payload
    sway: payload alone, absorber on the cable, absorber below the payload and a tri-pendulum
    on the payload cage.
  </description>
  <maintainer email="dev@crane-absorber.invalid">crane_absorber developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- The pip key of the rosdep database that installs mcap-ros2-support and, with it, mcap. -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- Dask, for the cluster options of the study commands, is optional and has no rosdep key:
       sudo apt install python3-dask python3-distributed, or pip install dask distributed. -->

  <!-- launch/sim.launch.py: the node, robot_state_publisher, RViz and the Foxglove bridge. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <exec_depend>foxglove_bridge</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
