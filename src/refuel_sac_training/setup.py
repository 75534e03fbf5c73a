"""colcon/ament_python build of refuel_sac_training (inside a ROS 2 Jazzy workspace).

Outside ROS, the repository root's pyproject.toml installs every package at once.
"""

from setuptools import find_packages, setup

PACKAGE_NAME = "refuel_sac_training"

setup(
    name=PACKAGE_NAME,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE_NAME]),
        ("share/" + PACKAGE_NAME, ["package.xml"]),
    ],
    package_data={"": ["*.yaml", "*.xml", "*.json", "*.npz", "*.zip", "py.typed"]},
    include_package_data=True,
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=False,
    description="SAC rendezvous training: Gymnasium environment, SB3 SAC/DDPG, demonstrations "
    "and DAgger, policy evaluation and export",
    license="Apache-2.0",
)
