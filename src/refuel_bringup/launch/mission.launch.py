"""ROS 2 launch file of the mission graph, for users with a ROS 2 Jazzy installation.

    ros2 launch refuel_bringup mission.launch.py [scenario:=full] [seed:=N] [controller:=ampc]
        [realtime:=false] [record:=true] [out:=DIR] [python:=/path/to/.venv/bin/python]

Starts the same processes as ``refuel mission``. Their command lines come from
``python -m refuel_bringup.ros2_launch`` (which calls ``refuel_bringup.scenario.mission_launch``)
run with the refuel interpreter: ``python:=``, else ``$REFUEL_PYTHON``, else the interpreter
running this file. Every node runs with that interpreter, not the ROS one, which cannot import
cyclonedds and whose numpy would shadow refuel's; this file itself imports only the standard
library and ``launch``. Empty ``seed``/``controller`` keep the scenario's own. A ``start_gate``
process says go to the sim once the graph is ready and the recorder reads every topic
(``refuel_bringup.start_gate``), as refuel's process manager does. The exit of a required node
ends the launch. Unlike ``refuel mission``: no metrics or summary.json afterwards, no lockstep
watchdog, no check for another graph on the domain, and the recorder is stopped together with
the other nodes (docs/ros2.md).

NOT TESTED HERE: the machines this project is built on have no ROS 2.
"""

import json
import os
import subprocess
import sys

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, LogInfo, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration

#: Environment variable naming the interpreter that has refuel installed (the venv's python).
REFUEL_PYTHON_ENV = "REFUEL_PYTHON"
#: Module that prints the mission's processes as JSON (run with the refuel interpreter).
COMMANDS_MODULE = "refuel_bringup.ros2_launch"
#: Launch arguments: name, default, description.
ARGUMENTS = (
    ("scenario", "full", "embedded scenario name or scenario YAML path"),
    ("seed", "", "run seed (empty: the scenario's)"),
    ("controller", "", "docking controller: ampc, pid, fuzzy_pid, ndi, ... (empty: scenario's)"),
    ("realtime", "false", "pace the sim to the wall clock instead of lockstep"),
    ("record", "true", "record every topic to an MCAP bag"),
    ("out", "", "bag folder (empty: bags/<scenario>_seed<seed>_<UTC>)"),
    ("python", "", "the interpreter with refuel installed (empty: $REFUEL_PYTHON, else this one)"),
)


def refuel_python(argument):
    """The refuel interpreter: the ``python:=`` argument, else ``$REFUEL_PYTHON``, else this."""
    return argument or os.environ.get(REFUEL_PYTHON_ENV) or sys.executable


def _launch_setup(context):
    def arg(name):
        return LaunchConfiguration(name).perform(context)

    python = refuel_python(arg("python"))
    cmd = [python, "-m", COMMANDS_MODULE, arg("scenario")]
    for name in ("seed", "controller", "realtime", "record", "out"):
        cmd += ["--" + name, arg(name)]
    result = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(
            f"{' '.join(cmd)} failed ({result.returncode}): {result.stderr.strip()}\n"
            f"(set {REFUEL_PYTHON_ENV} or python:= to the python of refuel's venv)"
        )
    plan = json.loads(result.stdout)
    actions = [LogInfo(msg=f"refuel mission graph with {python}; scenario in {plan['folder']}")]
    for process in plan["processes"]:
        required = process["required"]
        actions.append(
            ExecuteProcess(
                cmd=process["cmd"],
                name=process["name"],
                additional_env=dict(process["env"]),
                output="screen",
                on_exit=[Shutdown(reason=process["name"] + " exited")] if required else None,
            )
        )
    return actions


def generate_launch_description():
    return LaunchDescription(
        [
            *(
                DeclareLaunchArgument(name, default_value=default, description=text)
                for name, default, text in ARGUMENTS
            ),
            OpaqueFunction(function=_launch_setup),
        ]
    )
