<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_util</name>
  <version>0.1.0</version>
  <description>The ROS 2 kit shared by the quadstack nodes: parameter tables, QoS profiles, the hot-path executor, CDR readers and the node entry point.</description>
  <maintainer email="dev@quadstack.invalid">quadstack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>nav_msgs</test_depend>
  <test_depend>quad_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
