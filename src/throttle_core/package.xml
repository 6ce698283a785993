<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>throttle_core</name>
  <version>0.2.0</version>
  <description>Pure numerical core of the multi-surface sliding-mode throttle controller
    (Choi and Hedrick 1996): engine maps, the controller's plant model and a test-stand engine,
    filters, sliding surfaces, stepper and throttle driver, adaptation, references and their
    guard, PI baseline, the nodes' per-sample cores, the registry of nodes and topics, and an
    offline closed-loop simulator. No rclpy. Installs the configuration (defaults, scenarios,
    engine maps) to share/throttle_core/config.</description>
  <maintainer email="maintainers@example.org">Throttle control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
