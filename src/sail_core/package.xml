<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sail_core</name>
  <version>0.1.0</version>
  <description>The ROS-free core shared by the sail's simulation and its flight software: units, frames, attitude (quaternions and rotations), the sail's parameters with their checks, the reflectivity pattern, the optics of the paper's eqs (1) and (21), and the observation of the sail. Plain Python and numpy.</description>
  <maintainer email="sail-dev@example.org">Solar sail GNC developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
