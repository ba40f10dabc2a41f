<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sail_bringup</name>
  <version>0.1.0</version>
  <description>The sail's node graph: its graph and parameter files, the scenarios, the launcher, the scenario runner, the Reorient client and the graph benchmark.</description>
  <maintainer email="sail-dev@example.org">Solar sail GNC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>sail_controller</exec_depend>
  <exec_depend>sail_core</exec_depend>
  <exec_depend>sail_dynamics</exec_depend>
  <exec_depend>sail_msgs</exec_depend>
  <exec_depend>sail_ros_common</exec_depend>
  <exec_depend>sail_tools</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>unique_identifier_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
