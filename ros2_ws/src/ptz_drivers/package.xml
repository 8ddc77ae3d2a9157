<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_drivers</name>
  <version>0.1.0</version>
  <description>Real PTZ camera drivers: the generic driver core (shared with the simulated driver), the ONVIF back-end, PTZ calibration, a fake ONVIF device.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_msgs</exec_depend>
  <exec_depend>vision_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- pip exec_depend: onvif-zeep-async -->
  <!-- pip exec_depend: aiohttp -->
  <!-- pip exec_depend: zeep -->
  <exec_depend>python3-opencv</exec_depend>  <!-- the detector node's frames -->
  <!-- pip exec_depend: onnxruntime -->
  <!-- pip test_depend: onnx -->

  <!-- its tests (tests/drivers in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>ptz_sim</test_depend>  <!-- the simulated driver shares the one driver core: checked -->
  <test_depend>diagnostic_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
