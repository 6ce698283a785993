<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>throttle_bringup</name>
  <version>0.2.0</version>
  <description>Launch files (the graph; two vehicles in one domain), the plain-Python runner,
    the fault and attack campaigns and the paper's figures for the throttle-control graph.</description>
  <maintainer email="maintainers@example.org">Throttle control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>throttle_core</exec_depend>
  <exec_depend>throttle_nodes</exec_depend>
  <exec_depend>throttle_bags</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>launch_testing</test_depend>
  <test_depend>launch_testing_ros</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
