"""The simulated cell on a full ROS 2 install: ros2 launch merging_bringup cell.launch.py (launch is not available
in the PyPI environment; there use merging-bringup). The process graph is merging_bringup.processes.System's, the
one merging-bringup, merging-demo and the tests start; the part starts at the cell's nominal pose."""

from datetime import datetime
from pathlib import Path

from launch import LaunchDescription
from launch_ros.actions import Node

from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model


def generate_launch_description():
    model = load_model(default_model_path())
    run = datetime.utcnow().strftime("merge_%Y%m%d_%H%M%S")
    nominal = Pose(model.nominal_position, model.nominal_rotation)
    system = System(model, str(default_model_path()), nominal, Path("bags").resolve(), run, Path("."))
    return LaunchDescription(
        [Node(package=node.package, executable=node.command[0], arguments=node.command[1:]) for node in system.nodes]
    )
