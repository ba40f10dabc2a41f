<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sail_tools</name>
  <version>0.1.0</version>
  <description>Tools around the sail's graph and models: the recorder node (MCAP), replay and plots of recordings, the paper's tables and trade-off, the model comparison, the core benchmarks and the parameter table.</description>
  <maintainer email="sail-dev@example.org">Solar sail GNC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>sail_controller</exec_depend>
  <exec_depend>sail_core</exec_depend>
  <exec_depend>sail_dynamics</exec_depend>
  <exec_depend>sail_msgs</exec_depend>
  <exec_depend>sail_ros_common</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
