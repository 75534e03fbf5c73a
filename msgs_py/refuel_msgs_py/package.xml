<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>refuel_msgs_py</name>
  <version>0.1.0</version>
  <description>Pure-Python ROS 2 Jazzy message classes (cyclonedds IdlStruct, generated from the rosbags Jazzy typestore and refuel_msgs), CDR serialisation and RIHS01 type hashes, for nodes that run without rclpy.</description>
  <maintainer email="maintainers@refuel.invalid">refuel maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-cyclonedds-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>refuel_core</exec_depend>
  <exec_depend>refuel_msgs</exec_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
