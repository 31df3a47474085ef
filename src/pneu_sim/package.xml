<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pneu_sim</name>
  <version>0.1.0</version>
  <description>
    ROS-free core of the delayed bilateral teleoperator with pneumatic master and
    slave: cylinder and servovalve model, Eq. (4) valve fit, tangent linearization,
    4-channel controller, hand and environment models, delay line, in-process
    simulator, metrics and the parameter files.
  </description>
  <maintainer email="pneu-teleop@example.invalid">pneu teleoperation team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>pneu_msgs_py</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>

  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-dask-distributed-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
