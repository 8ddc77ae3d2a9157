<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_tracking</name>
  <version>0.1.0</version>
  <description>Kalman multi-target tracker fusing PTZ camera detections and GPS.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_msgs</exec_depend>

  <!-- its tests (tests/ in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
