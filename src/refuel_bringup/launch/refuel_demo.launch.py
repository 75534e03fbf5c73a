"""ROS 2 launch file of the demo graph, for users with a ROS 2 Jazzy installation.

    ros2 launch refuel_bringup refuel_demo.launch.py [record:=false]

Starts the same processes as ``refuel launch config/demo_launch.yaml``: refuel_graph's demo
talker and listener, and the MCAP recorder (a launch_ros ``Node``: the ``recorder_node``
console script that colcon installs in ``lib/refuel_recording``), with the parameter files
installed in ``share/refuel_bringup/config`` and ``share/refuel_recording/config``. The demo
roles have no console script, so they run as ``python3 -m refuel_graph.demo ROLE`` with the same
``--ros-args`` a launch_ros Node passes.

NOT TESTED HERE: the machines this project is built on have no ROS 2 (rclpy and launch_ros are
not installable from PyPI); ``refuel launch`` is the tested path.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _demo(role, params_file=None):
    cmd = ["python3", "-m", "refuel_graph.demo", role, "--ros-args", "-r", "__node:=" + role]
    if params_file is not None:
        cmd += ["--params-file", params_file]
    return ExecuteProcess(cmd=cmd, name=role, output="screen")


def generate_launch_description():
    config = os.path.join(get_package_share_directory("refuel_bringup"), "config")
    recorder_config = os.path.join(get_package_share_directory("refuel_recording"), "config")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "record", default_value="true", description="record every topic to an MCAP bag"
            ),
            _demo("talker", os.path.join(config, "demo_talker.yaml")),
            _demo("listener"),
            Node(
                package="refuel_recording",
                executable="recorder_node",
                name="recorder_node",
                parameters=[os.path.join(recorder_config, "recorder_node.yaml")],
                output="screen",
                condition=IfCondition(LaunchConfiguration("record")),
            ),
        ]
    )
