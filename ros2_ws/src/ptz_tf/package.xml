<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_tf</name>
  <version>0.1.0</version>
  <description>TF of the camera network: map -> &lt;cam&gt;_mount on /tf_static, &lt;cam&gt;_mount -> &lt;cam&gt;_head -> &lt;cam&gt;_optical on /tf from each camera's ptz/state.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_msgs</exec_depend>

  <!-- its tests (tests/tf in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-opencv</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>ptz_sim</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
