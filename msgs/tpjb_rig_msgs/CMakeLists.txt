cmake_minimum_required(VERSION 3.8)
project(tpjb_rig_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ProbeBlock.msg"
  "msg/Keyphasor.msg"
  "msg/BearingState.msg"
  "msg/Spectrum.msg"
  "msg/PoincareSet.msg"
  "msg/RubStatus.msg"
  "msg/RigStatus.msg"
  "msg/Labels.msg"
  "msg/HousingVelocity.msg"
  DEPENDENCIES std_msgs builtin_interfaces)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
