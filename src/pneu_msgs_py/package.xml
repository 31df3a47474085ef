<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneu_msgs_py</name>
  <version>0.1.0</version>
  <description>
    Pure-Python mirrors of the ROS 2 Jazzy messages used by the pneumatic
    teleoperator, ROS-identical CDR serialization, the topic contract and
    rosbag2 (MCAP) recording. The rosbag2 part needs the rosbags Python
    package (pip).
  </description>
  <maintainer email="pneu-teleop@example.invalid">pneu teleoperation team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
