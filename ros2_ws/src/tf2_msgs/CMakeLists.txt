# The upstream ROS 2 Jazzy tf2_msgs interfaces (ros2/geometry2, branch jazzy, 0.36.4), vendored because
# tf2_msgs is not among the ROS wheels on PyPI. The .msg/.srv files are upstream's, byte for byte, so the
# type hashes (RIHS01) are upstream's and real tf2 tools, RViz and Foxglove read our /tf. Left out:
# action/LookupTransform.action (it needs action_msgs and nothing here serves it).
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  "srv/FrameGraph.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
