<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.4</version>
  <description>
    The ROS 2 Jazzy tf2_msgs interfaces (TFMessage, TF2Error, FrameGraph), vendored verbatim from
    ros2/geometry2 (branch jazzy, 0.36.4) because tf2_msgs is not among the ROS wheels on PyPI; same
    package, type and field names, so the type hashes equal upstream's. The LookupTransform action is
    left out.
  </description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>

  <license>BSD</license>
  <url type="repository">https://github.com/ros2/geometry2</url>

  <author>Eitan Marder-Eppstein</author>
  <author email="tfoote@osrfoundation.org">Tully Foote</author>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
