from glob import glob

from setuptools import find_packages, setup

package_name = "merging_axis_driver"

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
    description="Axis driver for one 3-axis positioner: accepts trajectories with joint_trajectory_controller semantics, forwards them to its drives with movement authority, supervises.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "axis_driver_node = merging_axis_driver.axis_driver_node:main",
        ],
    },
)
