from setuptools import find_packages, setup

package_name = "merging_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["config/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="merging team",
    maintainer_email="merging@example.com",
    description="The ROS side every node package shares: topic names with their QoS, message conversions, the node runner and its signal handling.",
    license="Apache-2.0",
)
