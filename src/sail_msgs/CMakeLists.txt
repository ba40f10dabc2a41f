cmake_minimum_required(VERSION 3.16)
project(sail_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

# One list: every interface of the graph. Units, frames and ranges are stated in each file.
set(interface_files
  "msg/SailState.msg"
  "msg/FilmShape.msg"
  "msg/ReflectivityCommand.msg"
  "msg/AppliedReflectivity.msg"
  "msg/SailDescription.msg"
  "msg/EnergyReport.msg"
  "action/Reorient.action"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${interface_files}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

install(FILES LICENSE README.md CHANGELOG.rst DESTINATION share/${PROJECT_NAME})

ament_export_dependencies(rosidl_default_runtime)
ament_package()
