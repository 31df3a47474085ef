<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneu_channel</name>
  <version>0.1.0</version>
  <description>Channel node of the pneumatic teleoperator: relays the state streams with configurable delay, jitter and loss.</description>
  <maintainer email="pneu-teleop@example.invalid">pneu teleoperation team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>pneu_msgs_py</exec_depend>
  <exec_depend>pneu_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
