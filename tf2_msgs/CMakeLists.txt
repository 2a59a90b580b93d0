# tf2_msgs/msg/TFMessage, the one message of geometry2's tf2_msgs that /tf needs: no tf2_msgs wheel exists for
# Jazzy on PyPI. The definition is geometry2's, so the type hash and every reader's schema match the original.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME} msg/TFMessage.msg DEPENDENCIES geometry_msgs)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
