"""ament_python build of refuel_msgs_py (the repository root's pyproject installs it too)."""

from setuptools import find_packages, setup

PACKAGE = "refuel_msgs_py"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools", "cyclonedds==11.0.1", "rosbags==0.11.9"],
    tests_require=["pytest"],
    zip_safe=True,
    maintainer="refuel maintainers",
    description="ROS 2 Jazzy message classes, CDR and RIHS01 hashes without rclpy",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
