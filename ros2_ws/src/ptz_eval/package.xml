<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_eval</name>
  <version>0.1.0</version>
  <description>ROS-free evaluation of ptz-network runs and bags: the in-process runner, metrics (Ilie-Welch metric, RMSE, MOTA, coverage, resolution, latency, fragmentation), policy comparison, plots and the Markdown report.</description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>ptz_core</exec_depend>
  <exec_depend>ptz_bag</exec_depend>
  <exec_depend>ptz_sim</exec_depend>
  <exec_depend>ptz_tracking</exec_depend>
  <exec_depend>ptz_control</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
