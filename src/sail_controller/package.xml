<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sail_controller</name>
  <version>0.1.0</version>
  <description>Flight software of the spinning solar sail: the attitude controller that commands sector reflectivity (Reorient action), and the power monitor that books the switching energy. Needs no simulator.</description>
  <maintainer email="sail-dev@example.org">Solar sail GNC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>sail_core</exec_depend>
  <exec_depend>sail_msgs</exec_depend>
  <exec_depend>sail_ros_common</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
