<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vision_msgs</name>
  <version>4.1.1</version>
  <description>
    The ROS 2 Jazzy vision_msgs 2D detection interfaces (Detection2DArray, Detection2D, BoundingBox2D,
    Pose2D, Point2D, ObjectHypothesisWithPose, ObjectHypothesis), vendored verbatim from
    ros-perception/vision_msgs (branch ros2, 4.1.1) because vision_msgs is not among the ROS wheels on
    PyPI; same package, type and field names, so the type hashes equal upstream's.
  </description>
  <maintainer email="ptz-network@example.com">ptz-network developers</maintainer>

  <license>Apache License 2.0</license>
  <url type="repository">https://github.com/ros-perception/vision_msgs</url>

  <author email="adam.d.allevato@gmail.com">Adam Allevato</author>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
