<?xml version="1.0"?>
<package format="2">
  <name>avatar_telemanip</name>
  <version>0.1.0</version>
  <description>
    Bimanual force-feedback telemanipulation through an anthropomorphic avatar: operator
    station (two torque-controlled arms with wrist F/T sensors and haptic gloves) and avatar
    station (two arms with anthropomorphic hands), with Simbody models of both arm chains.
  </description>
  <maintainer email="maintainers@avatar-telemanip.org">avatar_telemanip maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>diagnostic_updater</depend>
  <depend>tf2_ros</depend>
  <depend>interactive_markers</depend>
  <depend>urdfdom</depend>
  <depend>eigen</depend>
  <depend>simbody</depend>
  <depend>yaml-cpp</depend>
  <depend>boost</depend>
  <depend>rosgraph_msgs</depend>
  <depend>rosbag</depend>
  <depend>rviz</depend>
  <build_depend>message_generation</build_depend>
  <!-- the reference implementation that tests and benchmarks compare the Simbody models with,
       and the benchmarks' library: only tests and benchmarks use them -->
  <test_depend>kdl_parser</test_depend>
  <test_depend>orocos_kdl</test_depend>
  <test_depend>benchmark</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>roslaunch</test_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <rviz plugin="${prefix}/rviz_plugins.xml"/>
  </export>
</package>
