from setuptools import find_packages, setup

package_name = "merging_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["config/*.yaml", "config/*.eds", "config/vendor/*.eds", "config/vendor/*.md"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="merging team",
    maintainer_email="merging@example.com",
    description="ROS-free foundation: cell model, poses, kinematics, dynamics, planning, verification, export, trajectory execution and path stops, watchdog clock.",
    license="Apache-2.0",
)
