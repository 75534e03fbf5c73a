<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>refuel_graph</name>
  <version>0.1.0</version>
  <description>Node runtime over Cyclone DDS following ROS 2 Jazzy wire conventions (no rclpy): nodes, QoS, timers, parameters, sim time, ros_discovery_info</description>
  <maintainer email="maintainers@refuel.invalid">refuel maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-cyclonedds-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>refuel_core</exec_depend>
  <exec_depend>refuel_msgs</exec_depend>
  <exec_depend>refuel_msgs_py</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
