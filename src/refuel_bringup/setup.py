"""colcon/ament_python build of refuel_bringup (inside a ROS 2 Jazzy workspace).

Outside ROS, the repository root's pyproject.toml installs every package at once.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE_NAME = "refuel_bringup"

setup(
    name=PACKAGE_NAME,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE_NAME]),
        ("share/" + PACKAGE_NAME, ["package.xml"]),
        ("share/" + PACKAGE_NAME + "/config", glob("config/*.yaml") + glob("config/*.json")),
        ("share/" + PACKAGE_NAME + "/launch", glob("launch/*.py")),
    ],
    package_data={"": ["*.yaml", "*.xml", "*.json", "*.npz", "*.zip", "py.typed"]},
    include_package_data=True,
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=False,
    description="The refuel CLI, the process manager, launch files and mission launch descriptions",
    license="Apache-2.0",
    entry_points={"console_scripts": ['refuel = refuel_bringup.cli:main']},
)
