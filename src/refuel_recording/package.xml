<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>refuel_recording</name>
  <version>0.1.0</version>
  <description>MCAP recorder node, rosbag2 bag writer, reader and repair</description>
  <maintainer email="maintainers@refuel.invalid">refuel maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>refuel_core</exec_depend>
  <exec_depend>refuel_msgs_py</exec_depend>
  <exec_depend>refuel_graph</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
