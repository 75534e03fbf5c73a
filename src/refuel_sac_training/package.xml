<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>refuel_sac_training</name>
  <version>0.1.0</version>
  <description>SAC rendezvous training: Gymnasium environment, SB3 SAC/DDPG, demonstrations and DAgger, policy evaluation and export</description>
  <maintainer email="maintainers@refuel.invalid">refuel maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-gymnasium-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-stable-baselines3-pip</exec_depend>
  <exec_depend>python3-threadpoolctl-pip</exec_depend>
  <exec_depend>python3-torch-pip</exec_depend>
  <exec_depend>python3-tqdm-pip</exec_depend>
  <exec_depend>refuel_core</exec_depend>
  <exec_depend>refuel_sim_node</exec_depend>
  <exec_depend>refuel_drogue_node</exec_depend>
  <exec_depend>refuel_sac_node</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
