"""A node's health on /diagnostics (diagnostic_msgs/DiagnosticArray), the ROS convention that monitoring tools
(rqt_robot_monitor, diagnostic_aggregator, Foxglove) read: one DiagnosticStatus per node, published at 1 Hz and at
once whenever its level changes. Values are SI, each key naming its unit."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from .topics import DIAGNOSTICS_TOPIC

OK, WARN, ERROR, STALE = (
    ord(level) for level in (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.STALE)
)
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}
PERIOD_NS = 1_000_000_000


def level_value(level: int | bytes) -> int:
    """A DiagnosticStatus level (byte: bytes from rclpy, int from some readers) as an int."""
    return level if isinstance(level, int) else ord(level)


class DiagnosticsReporter:
    """node's status, named by its fully qualified name; hardware_id: what it drives or simulates."""

    def __init__(self, node: Node, hardware_id: str, topic: str = DIAGNOSTICS_TOPIC):
        """topic: the cell's diagnostics, fully qualified for a node in a positioner's namespace (cell_name)."""
        self.node, self.hardware_id = node, hardware_id
        self.publisher = node.create_publisher(DiagnosticArray, topic, 10)
        self.level: int | None = None
        self.published_ns = 0

    def update(self, level: int, message: str, values: dict[str, object]) -> None:
        """The node's newest status; published when its level changed or a PERIOD_NS has passed."""
        now = self.node.get_clock().now()
        if level == self.level and now.nanoseconds - self.published_ns < PERIOD_NS:
            return
        self.level, self.published_ns = level, now.nanoseconds
        status = DiagnosticStatus(
            level=bytes([level]),
            name=self.node.get_fully_qualified_name(),
            message=message,
            hardware_id=self.hardware_id,
            values=[KeyValue(key=key, value=str(value)) for key, value in values.items()],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = now.to_msg()
        self.publisher.publish(array)
