<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_record</name>
  <version>0.1.0</version>
  <description>Records every topic of the coop suite to a rosbag2-layout MCAP bag, replays recordings, and turns them into plots.</description>
  <maintainer email="maintainers@coop-robotics.org">coop maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>coop_msgs</exec_depend>
  <exec_depend>coop_dynamics</exec_depend>
  <exec_depend>coop_planner</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
