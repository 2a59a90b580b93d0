from glob import glob

from setuptools import find_packages, setup

package_name = "merging_panel"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["static/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/static", glob("merging_panel/static/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="merging team",
    maintainer_email="merging@example.com",
    description="The operator panel: watch the cell, preview, execute and stop merges from a browser.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["merging-panel = merging_panel.panel_node:main"]},
)
