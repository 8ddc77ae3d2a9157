# The upstream ROS 2 Jazzy vision_msgs 2D detection interfaces (ros-perception/vision_msgs, branch ros2,
# 4.1.1), vendored because vision_msgs is not among the ROS wheels on PyPI. The .msg files are upstream's,
# byte for byte, so the type hashes (RIHS01) are upstream's and real detectors (YOLO-family nodes and
# others publishing Detection2DArray) interoperate. Left out: the 3D, classification and vision-info types.
cmake_minimum_required(VERSION 3.8)
project(vision_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BoundingBox2D.msg"
  "msg/Detection2DArray.msg"
  "msg/Detection2D.msg"
  "msg/ObjectHypothesis.msg"
  "msg/ObjectHypothesisWithPose.msg"
  "msg/Point2D.msg"
  "msg/Pose2D.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
