<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>merging_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up, recording, reporting and operator command line of the merging system.</description>
  <maintainer email="merging@example.com">merging team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>merging_interfaces</exec_depend>
  <exec_depend>merging_core</exec_depend>
  <exec_depend>merging_ros</exec_depend>
  <exec_depend>merging_panel</exec_depend>
  <exec_depend>merging_planner_node</exec_depend>
  <exec_depend>merging_axis_driver</exec_depend>
  <exec_depend>merging_sim</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
