<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_scene</name>
  <version>0.1.0</version>
  <description>The 3D scene of the two arms and the object (visualization_msgs/MarkerArray) that Foxglove's 3D panel and RViz draw, live from the joint states and from each plan on its timeline.</description>
  <maintainer email="maintainers@coop-robotics.org">coop maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>coop_msgs</exec_depend>
  <exec_depend>coop_dynamics</exec_depend>
  <exec_depend>coop_planner</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>pinocchio</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
