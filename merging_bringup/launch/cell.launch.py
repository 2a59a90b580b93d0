"""The simulated cell on a full ROS 2 install (launch is not available in the PyPI environment; there use
merging-bringup). ros2 launch merging_bringup cell.launch.py"""

from launch import LaunchDescription
from launch_ros.actions import Node

POSITIONERS = [f"positioner_{i}" for i in range(1, 5)]


def generate_launch_description():
    drivers = [
        Node(
            package="merging_axis_driver",
            executable="axis_driver_node",
            namespace=name,
            parameters=[{"positioner": name}],
        )
        for name in POSITIONERS
    ]
    return LaunchDescription(
        [
            Node(package="merging_bringup", executable="recorder_node"),
            Node(package="merging_sim", executable="part_sim_node"),
            *drivers,
            Node(package="merging_planner_node", executable="planner_node"),
        ]
    )
