# The dependency keys package.xml may use: ROS 2 Jazzy packages and keys of the rosdep database
# that resolve on Ubuntu 24.04 (noble) for a user of the apt Jazzy packages.
#
# Source: the ros/rosdistro repository, snapshot of 2026-08-22:
#   jazzy/distribution.yaml  (the released Jazzy packages; each repository named below)
#   rosdep/python.yaml       (python3-* and pip keys)
#   rosdep/base.yaml         (system keys; none is used)
# Neither python.yaml nor base.yaml has a Dask key (python3-dask, python3-distributed): Dask
# is optional and not a dependency of the package.
#
# test/test_package_xml.py checks every <*depend> of package.xml against this list. Add a key
# here only after finding it in those files.

jazzy_packages:
  # repository in jazzy/distribution.yaml: its released packages that package.xml uses
  ament_index: [ament_index_python]
  ament_lint: [ament_flake8, ament_pep257]
  common_interfaces: [diagnostic_msgs, geometry_msgs, sensor_msgs, std_msgs, std_srvs,
                      visualization_msgs]
  foxglove-sdk: [foxglove_bridge]
  geometry2: [tf2_msgs]
  launch: [launch]
  launch_ros: [launch_ros]
  rcl_interfaces: [builtin_interfaces, rcl_interfaces, rosgraph_msgs]
  rclpy: [rclpy]
  robot_state_publisher: [robot_state_publisher]
  rviz: [rviz2]

rosdep_keys:
  # key: what it installs on Ubuntu noble
  python3-matplotlib: apt python3-matplotlib
  python3-numba: apt python3-numba
  python3-numpy: apt python3-numpy
  python3-pytest: apt python3-pytest
  python3-scipy: apt python3-scipy
  python3-yaml: apt python3-yaml
  mcap-ros2-support: pip mcap-ros2-support (which requires mcap)
