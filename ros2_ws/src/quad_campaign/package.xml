<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_campaign</name>
  <version>0.1.0</version>
  <description>Declarative experiment campaigns (planner and closed-loop tracking trials) over the quadstack cores, run on an embedded Ray instance or a Ray cluster.</description>
  <maintainer email="dev@quadstack.invalid">quadstack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>quad_planner</exec_depend>
  <exec_depend>quad_control</exec_depend>
  <exec_depend>quad_sim</exec_depend>
  <exec_depend>quad_bringup</exec_depend>  <!-- shipped tracking scenarios; mission trials -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pip: ray==2.60.0, pyarrow (requirements.txt); no rosdep keys for Ray -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
