<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_eval</name>
  <version>0.1.0</version>
  <description>ROS-free evaluation of ptz-network runs and bags: the in-process runner, metrics (Ilie-Welch metric, RMSE, MOTA, coverage, resolution, latency, fragmentation), policy comparison, plots and the Markdown report.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <!-- run time (rosdep keys; the Python ones come from requirements.txt in this repo's venv) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>  <!-- the report's plots -->
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_bag</exec_depend>
  <exec_depend>ptz_sim</exec_depend>
  <exec_depend>ptz_tracking</exec_depend>
  <exec_depend>ptz_control</exec_depend>
  <!-- pip only: rosdep has no key for these (requirements.txt pins them) -->
  <!-- pip exec_depend: motmetrics (CLEAR-MOT) -->
  <exec_depend>python3-scipy</exec_depend>  <!-- the sweeps' t-intervals -->
  <!-- pip exec_depend: distributed (sweeps on a Dask cluster) -->

  <!-- its tests (tests/ in the repo, see setup.cfg [tool:pytest]) and their shared helpers -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>ptz_common</test_depend>
  <test_depend>ptz_msgs</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>rcl_interfaces</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
