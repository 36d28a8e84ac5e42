<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swift_fdi</name>
  <version>0.1.0</version>
  <description>SVM fault detection and isolation for the SWIFT UAV actuators, and the swift-fdi CLI.</description>
  <maintainer email="maintainers@swift-health-monitor.org">SWIFT health monitor maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>swift_control</exec_depend>
  <exec_depend>swift_msgs_py</exec_depend>
  <exec_depend>swift_sim</exec_depend>

  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <exec_depend>python3-bayesian-optimization-pip</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-joblib</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-threadpoolctl</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>lifecycle_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
