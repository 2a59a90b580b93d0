from glob import glob

from setuptools import find_packages, setup

package_name = "merging_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="merging team",
    maintainer_email="merging@example.com",
    description="Bring-up, recording, reporting and operator command line of the merging system.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "merging-bringup = merging_bringup.bringup:main",
            "merging-request = merging_bringup.request_cli:main",
            "merging-bag-recover = merging_bringup.bag_recover:main",
            "merging-report = merging_bringup.report:main",
            "merging-bag-play = merging_bringup.bag_play:main",
            "recorder_node = merging_bringup.recorder_node:main",
            "cell_view_node = merging_bringup.cell_view_node:main",
            "merging-demo = merging_bringup.demo:main",
        ],
    },
)
