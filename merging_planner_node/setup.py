from glob import glob

from setuptools import find_packages, setup

package_name = "merging_planner_node"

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
    description="ROS-free planning core for posture alignment and docking of large parts on four 3-axis positioners, and the /plan_merge node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "merging-plan = merging_planner_node.plan_cli:main",
            "planner_node = merging_planner_node.planner_node:main",
        ],
    },
)
