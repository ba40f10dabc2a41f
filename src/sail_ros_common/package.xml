<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sail_ros_common</name>
  <version>0.1.0</version>
  <description>The ROS glue every sail node shares: message conversions in both directions, validation of incoming messages, QoS profiles, /diagnostics, parameter declaration, atomic checkpoints and the uniform node main(). No physics.</description>
  <maintainer email="sail-dev@example.org">Solar sail GNC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>sail_core</exec_depend>
  <exec_depend>sail_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
