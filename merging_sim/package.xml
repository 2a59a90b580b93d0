<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>merging_sim</name>
  <version>0.1.0</version>
  <description>Simulated part: a compliant rigid body held by four ball joints, publishing its pose and the ball-joint forces.</description>
  <maintainer email="merging@example.com">merging team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>merging_interfaces</exec_depend>
  <exec_depend>merging_core</exec_depend>
  <exec_depend>merging_ros</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
