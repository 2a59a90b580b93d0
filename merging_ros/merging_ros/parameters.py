"""A node's parameters as one table (name, default, description with units), declared in one call, as
joint_trajectory_controller declares its own: the descriptions are what `ros2 param describe` shows."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node


@dataclass(frozen=True)
class NodeParameter:
    name: str
    default: object
    description: str  # with the unit


def declare_parameters(node: Node, table: tuple[NodeParameter, ...]) -> SimpleNamespace:
    """Declare every parameter of table on node and return their values by name."""
    values = {}
    for parameter in table:
        descriptor = ParameterDescriptor(description=parameter.description)
        values[parameter.name] = node.declare_parameter(parameter.name, parameter.default, descriptor).value
    return SimpleNamespace(**values)
