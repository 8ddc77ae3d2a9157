<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_control</name>
  <version>0.1.0</version>
  <description>Ilie-Welch 2012 PTZ network planner and the other papers' policies.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_msgs</exec_depend>

  <!-- its tests (tests/ in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>rcl_interfaces</test_depend>
  <test_depend>python3-scipy</test_depend>  <!-- test oracle of the PSS Riccati solution -->
  <test_depend>python3-filterpy-pip</test_depend>  <!-- test oracle of the Ilie-Welch metric (metric_reference) -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
