<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swift_control</name>
  <version>0.1.0</version>
  <description>Linearisation and LQR control of the SWIFT UAV (scipy's Riccati solver, checked against python-control).</description>
  <maintainer email="maintainers@swift-health-monitor.org">SWIFT health monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>swift_msgs_py</exec_depend>
  <exec_depend>swift_sim</exec_depend>

  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-control</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
