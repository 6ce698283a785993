<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>throttle_bags</name>
  <version>0.2.0</version>
  <description>Bags of the throttle-control graph: the recorder node (rosbag2 layout, MCAP split
    files), reading bags into numpy arrays, metrics, figures, replay with /clock and re-running a
    controller node against recorded data.</description>
  <maintainer email="maintainers@example.org">Throttle control maintainers</maintainer>
  <license>Apache-2.0</license>

  <build_depend>throttle_core</build_depend>
  <exec_depend>throttle_core</exec_depend>
  <exec_depend>throttle_nodes</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
