from setuptools import find_packages, setup

package_name = "merging_planner_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="merging team",
    maintainer_email="merging@example.com",
    description="The planner node (/plan_merge, /execute_merge) and the offline merging-plan CLI.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "merging-plan = merging_planner_node.plan_cli:main",
            "planner_node = merging_planner_node.planner_node:main",
        ],
    },
)
