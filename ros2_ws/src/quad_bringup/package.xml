<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the quadstack graph: the mission orchestrator, the MCAP recorder, Rerun replay and figures, mission scenarios and Rerun layouts.</description>
  <maintainer email="dev@quadstack.invalid">quadstack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>quad_msgs</exec_depend>
  <exec_depend>quad_util</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_planner</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- mcap, mcap-ros2-support and rerun-sdk have no rosdep keys: they come pinned from the
       repository's requirements.txt (pip), like the ROS 2 wheels themselves. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
