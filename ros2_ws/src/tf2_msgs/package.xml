<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.1.0</version>
  <description>
    Stand-in for ROS 2's tf2_msgs where no ROS installation provides it (the PyPI wheels of
    Jazzy ship none): only tf2_msgs/msg/TFMessage, with the interface's definition, so its type
    hash and wire format are those of the real package. scripts/setup.sh builds it only when no
    tf2_msgs is on AMENT_PREFIX_PATH; with an installed ROS 2 (apt) the real one is used.
  </description>
  <maintainer email="dev@quadstack.invalid">quadstack developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
