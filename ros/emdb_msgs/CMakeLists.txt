cmake_minimum_required(VERSION 3.8)
project(emdb_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# The .msg files are copies of logs/msg/*.msg (the one source); keep this list equal to logs.types.MSG_NAMES.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Percept.msg"
  "msg/ExecutedPolicy.msg"
  "msg/NamedValue.msg"
  "msg/NamedValues.msg"
  "msg/MemoryEvent.msg"
  "msg/TrialEnd.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
