"""ROS 2 launch file of the demo graph, for users with a ROS 2 Jazzy installation.

    ros2 launch refuel_bringup refuel_demo.launch.py [record:=false] [python:=/path/to/python]

Starts the same processes as ``refuel launch config/demo_launch.yaml``: refuel_graph's demo
talker and listener, and the MCAP recorder, with the parameter files installed in
``share/refuel_bringup/config`` and ``share/refuel_recording/config``. Every node runs as
``PYTHON -m MODULE ... --ros-args`` with the refuel interpreter (``python:=``, else
``$REFUEL_PYTHON``, else the interpreter running this file), not with the ROS interpreter of the
installed console scripts, which cannot import cyclonedds (docs/ros2.md).

NOT TESTED HERE: the machines this project is built on have no ROS 2 (rclpy and launch_ros are
not installable from PyPI); ``refuel launch`` is the tested path.
"""

import os
import sys

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

#: Environment variable naming the interpreter that has refuel installed (the venv's python).
REFUEL_PYTHON_ENV = "REFUEL_PYTHON"


def refuel_python(argument):
    """The refuel interpreter: the ``python:=`` argument, else ``$REFUEL_PYTHON``, else this."""
    return argument or os.environ.get(REFUEL_PYTHON_ENV) or sys.executable


def _node(python, name, module, args=(), params_file=None, condition=None):
    """A launch_ros Node without a package: ``PYTHON -m MODULE ARGS --ros-args -r __node:=NAME
    [--params-file F]``."""
    return Node(
        executable=python,
        arguments=["-m", module, *args],
        name=name,
        parameters=[] if params_file is None else [params_file],
        output="screen",
        condition=condition,
    )


def _launch_setup(context):
    python = refuel_python(LaunchConfiguration("python").perform(context))
    config = os.path.join(get_package_share_directory("refuel_bringup"), "config")
    recorder_config = os.path.join(get_package_share_directory("refuel_recording"), "config")
    return [
        _node(python, "talker", "refuel_graph.demo", ["talker"],
              os.path.join(config, "demo_talker.yaml")),
        _node(python, "listener", "refuel_graph.demo", ["listener"]),
        _node(
            python,
            "recorder_node",
            "refuel_recording.node",
            params_file=os.path.join(recorder_config, "recorder_node.yaml"),
            condition=IfCondition(LaunchConfiguration("record")),
        ),
    ]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "record", default_value="true", description="record every topic to an MCAP bag"
            ),
            DeclareLaunchArgument(
                "python",
                default_value="",
                description="the interpreter with refuel installed (empty: $REFUEL_PYTHON)",
            ),
            OpaqueFunction(function=_launch_setup),
        ]
    )
