<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_core</name>
  <version>0.1.0</version>
  <description>ROS-free shared models of ptz-network: camera geometry, motion models, Kalman steps, geodesy, scenarios. Never imports rclpy.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>  <!-- calibration import (OpenCV FileStorage) and the reference projection -->

  <!-- its tests (tests/ in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-scipy</test_depend>  <!-- test oracles (quad_vec, expm) -->
  <test_depend>python3-filterpy-pip</test_depend>  <!-- test oracle (filterpy's Kalman filters) -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
