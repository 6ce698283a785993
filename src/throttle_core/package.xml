<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>throttle_core</name>
  <version>0.1.0</version>
  <description>Pure numerical core of the multi-surface sliding-mode throttle controller
    (Choi and Hedrick 1996): engine/dyno plant, maps, filters, sliding surfaces, stepper,
    adaptation, references, PI baseline and an offline closed-loop simulator. No rclpy.</description>
  <maintainer email="maintainers@example.org">Throttle control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
