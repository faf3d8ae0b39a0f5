<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_bringup</name>
  <version>0.1.0</version>
  <description>Launch file, demo pipeline and foreground runner of the coop suite.</description>
  <maintainer email="maintainers@coop-robotics.org">coop maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>coop_planner</exec_depend>
  <exec_depend>coop_dynamics</exec_depend>
  <exec_depend>coop_record</exec_depend>
  <exec_depend>coop_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
