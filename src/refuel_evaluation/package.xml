<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>refuel_evaluation</name>
  <version>0.1.0</version>
  <description>Docking metrics, the campaign runner (Monte Carlo), summaries and plots</description>
  <maintainer email="maintainers@refuel.invalid">refuel maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-threadpoolctl-pip</exec_depend>
  <exec_depend>python3-tqdm-pip</exec_depend>
  <exec_depend>refuel_core</exec_depend>
  <exec_depend>refuel_graph</exec_depend>
  <exec_depend>refuel_sim_node</exec_depend>
  <exec_depend>refuel_drogue_node</exec_depend>
  <exec_depend>refuel_ampc_node</exec_depend>
  <exec_depend>refuel_baseline_node</exec_depend>
  <exec_depend>refuel_sac_node</exec_depend>
  <exec_depend>refuel_sac_training</exec_depend>
  <exec_depend>refuel_msgs</exec_depend>
  <exec_depend>refuel_msgs_py</exec_depend>
  <exec_depend>refuel_mission</exec_depend>
  <exec_depend>refuel_recording</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
