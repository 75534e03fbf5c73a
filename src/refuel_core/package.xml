<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>refuel_core</name>
  <version>0.1.0</version>
  <description>ROS-free shared numerics: frames, units, configuration dataclasses, the shared wind field (Burnham-Hallock wake, frozen Dryden turbulence), controller protocol</description>
  <maintainer email="maintainers@refuel.invalid">refuel maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numba-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-threadpoolctl-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
