from setuptools import find_packages, setup

package_name = "merging_metrology"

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
    description="The part pose fitted to a laser tracker's reflector targets.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["pose_estimator_node = merging_metrology.pose_estimator_node:main"]},
)
