<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>throttle_nodes</name>
  <version>0.2.0</version>
  <description>rclpy nodes of the throttle-control graph: engine/dyno plant simulator (managed),
    sensor filters, speed reference, speed surface, manifold surface with stepper actuator
    (managed), adaptation, PI baseline (managed), a lifecycle manager and a container that hosts
    several nodes in one process. Thin wrappers around the cores of throttle_core.</description>
  <maintainer email="maintainers@example.org">Throttle control maintainers</maintainer>
  <license>Apache-2.0</license>

  <build_depend>throttle_core</build_depend>
  <exec_depend>throttle_core</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
