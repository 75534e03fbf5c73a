"""colcon/ament_python build of refuel_sim_node (inside a ROS 2 Jazzy workspace).

Outside ROS, the repository root's pyproject.toml installs every package at once.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE_NAME = "refuel_sim_node"

setup(
    name=PACKAGE_NAME,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE_NAME]),
        ("share/" + PACKAGE_NAME, ["package.xml"]),
        ("share/" + PACKAGE_NAME + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE_NAME + "/launch", glob("launch/*.py")),
    ],
    package_data={
        "": ["*.yaml", "*.xml", "*.json", "*.npz", "*.zip", "py.typed"],
        # The JSBSim aircraft folder is data, not a Python package: list its files explicitly.
        PACKAGE_NAME: ["aircraft/*/*.xml"],
    },
    include_package_data=True,
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=False,
    description=(
        "Receiver plant: JSBSim 6-DOF receiver UAV in the tanker wake and Dryden turbulence; "
        "owns /clock"
    ),
    license="Apache-2.0",
    entry_points={"console_scripts": ['sim_node = refuel_sim_node.node:main']},
)
