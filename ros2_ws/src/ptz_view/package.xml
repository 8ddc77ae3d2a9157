<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_view</name>
  <version>0.1.0</version>
  <description>Foxglove view of the network: a Foxglove WebSocket server (view_node) for a running graph and an MCAP export of any bag (ptz_view_export), over one ROS-free conversion to Foxglove's standard schemas (SceneUpdate, FrameTransforms, CameraCalibration, ImageAnnotations, RawImage) and JSON plot channels.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_msgs</exec_depend>
  <exec_depend>ptz_bag</exec_depend>
  <!-- pip only: rosdep has no key for it (requirements.txt pins it) -->
  <!-- pip exec_depend: foxglove-sdk -->

  <!-- its tests (tests/view in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>ament_index_python</test_depend>
  <!-- pip test_depend: mcap -->
  <!-- pip test_depend: websockets -->
  <!-- pip test_depend: protobuf -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
