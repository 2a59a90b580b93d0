from glob import glob

from setuptools import find_packages, setup

package_name = "merging_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="merging team",
    maintainer_email="merging@example.com",
    description="Simulated part: a compliant rigid body held by four ball joints, publishing its pose and the ball-joint forces.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "part_sim_node = merging_sim.part_sim_node:main",
            "merging-can-bus = merging_sim.can_bus_host:main",
            "laser_tracker_node = merging_sim.laser_tracker_node:main",
        ],
    },
)
