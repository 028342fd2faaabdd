cmake_minimum_required(VERSION 3.8)
project(quad_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ThrustTorque.msg"
  "msg/SimStatus.msg"
  "msg/Obstacle.msg"
  "msg/Pulse.msg"
  "msg/ControllerSwitch.msg"
  "srv/InjectDisturbance.srv"
  "srv/PlanPath.srv"
  "srv/ResetSim.srv"
  DEPENDENCIES std_msgs geometry_msgs nav_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
