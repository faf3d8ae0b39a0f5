<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_study</name>
  <version>0.1.0</version>
  <description>Studies of many transfers as one job (capability maps: goal regions, base placement, payload): a study file expanded into variants, planned on a local process pool or a Ray cluster, rows in Parquet, resumable, with maps.</description>
  <maintainer email="maintainers@coop-robotics.org">coop maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>coop_dynamics</exec_depend>
  <exec_depend>coop_planner</exec_depend>
  <exec_depend>coop_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-jsonschema</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>pyarrow</exec_depend>
  <exec_depend>ray</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-threadpoolctl</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
