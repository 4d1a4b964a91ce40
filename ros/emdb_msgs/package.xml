<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>emdb_msgs</name>
  <version>0.2.0</version>
  <description>Message types of e-MDB twin bags (percepts, executed policies, named values, memory events, trial
    ends). The .msg files are copies of logs/msg/ of the emdb-twin repository (make ros-msgs; a test checks they are
    equal).</description>
  <maintainer email="emdb-twin@example.org">emdb-twin</maintainer>
  <license>MIT</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
