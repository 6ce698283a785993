<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>throttle_bringup</name>
  <version>0.1.0</version>
  <description>Launch file, configuration (parameters, scenarios, engine maps) and a
    plain-Python runner for the throttle-control graph.</description>
  <maintainer email="maintainers@example.org">Throttle control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>throttle_core</exec_depend>
  <exec_depend>throttle_nodes</exec_depend>
  <exec_depend>throttle_bags</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
