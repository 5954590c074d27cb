<?xml version="1.0"?>
<package format="3">
  <name>substation_perception</name>
  <version>0.1.0</version>
  <description>
    Perception for substation-inspection robots: exact 6-DoF pose and boundary of the rectangular
    enclosures in front of the robot (mask crop, RANSAC face plane, minimum-area rectangle, catalog
    face matching, key-point pose), per-object distance with proximity alerts, and a lasting OctoMap
    of the substation. Zero-copy nodelets on a ROS-free core, plus a simulated substation RGB-D camera.
  </description>
  <maintainer email="maintainers@substation-perception.invalid">substation_perception maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>nodelet_topic_tools</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>message_filters</depend>
  <depend>cv_bridge</depend>
  <depend>image_transport</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>diagnostic_msgs</depend>
  <depend>eigen</depend>
  <depend>libpcl-all-dev</depend>
  <depend>libopencv-dev</depend>
  <depend>octomap</depend>
  <depend>yaml-cpp</depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>tf2_tools</exec_depend>

  <test_depend>rostest</test_depend>
  <exec_depend>rosbag</exec_depend>
  <test_depend>rosbag</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>rosdiagnostic</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>roslaunch</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
