<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_bag</name>
  <version>0.1.0</version>
  <description>rosbag2 bags without ROS: a streaming reader (sqlite3 and MCAP storage plugins, bounded memory), the split MCAP writer, the ptz_msgs typestore, QoS and playback timing; the record and replay nodes are thin adapters over it.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>  <!-- message definitions of the installed interface packages -->
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_msgs</exec_depend>
  <!-- pip only: rosdep has no key for these (requirements.txt pins them) -->
  <!-- pip exec_depend: mcap -->
  <!-- pip exec_depend: zstandard (zstd-compressed bags and chunks) -->
  <!-- pip exec_depend: lz4 (lz4 MCAP chunks) -->

  <!-- its tests (tests/ in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>tf2_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>test_msgs</test_depend>  <!-- the stock rosbag2 test bags' types -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
