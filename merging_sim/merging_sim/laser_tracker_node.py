"""laser_tracker_node: a simulated laser tracker. It measures the reflector targets on the part (the cell YAML's
metrology section) one after another at measurement_rate, from the simulation's ground-truth part pose, with the
tracker's noise (merging_core.system_model.Metrology.point_sigma) and line-of-sight dropouts, and publishes each
measurement as geometry_msgs/PointStamped (world frame, stamped when taken) on laser_tracker/<target>. A blocked
target is never measured."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.node import Node

from merging_core.system_model import default_model_path, load_model
from merging_ros.conversions import pose_from_msg
from merging_ros.node_runner import run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import PART_POSE_TOPIC, STATE_QOS, tracker_topic

PARAMETERS = (
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML (its metrology section)"),
    NodeParameter("seed", 0, "of the measurement noise and dropouts"),
    NodeParameter("dropout_probability", 0.02, "of a measurement lost to a broken line of sight"),
    NodeParameter("blocked_targets", [""], "targets the tracker cannot see at all"),
)


class LaserTrackerNode(Node):
    def __init__(self):
        super().__init__("laser_tracker")
        parameters = declare_parameters(self, PARAMETERS)
        model = load_model(parameters.system_file)
        if model.metrology is None:
            raise ValueError(f"{parameters.system_file}: no metrology section (targets, tracker position)")
        self.metrology = model.metrology
        unknown = sorted(set(parameters.blocked_targets) - set(self.metrology.targets) - {""})
        if unknown:
            raise ValueError(f"blocked_targets: {unknown} are not targets of the cell ({list(self.metrology.targets)})")
        self.blocked = set(parameters.blocked_targets)
        self.rng = np.random.default_rng(int(parameters.seed))
        self.dropout = float(parameters.dropout_probability)
        self.names = list(self.metrology.targets)
        self.next_target = 0
        self.true_pose = None
        self.create_subscription(PoseStamped, PART_POSE_TOPIC, self._on_pose, STATE_QOS)
        self.publishers_by_target = {
            name: self.create_publisher(PointStamped, tracker_topic(name), STATE_QOS) for name in self.names
        }
        self.create_timer(1.0 / self.metrology.measurement_rate, self._measure)
        self.get_logger().info(
            f"ready: {len(self.names)} targets at {self.metrology.measurement_rate:g} Hz"
            + (f", blocked: {sorted(self.blocked - {''})}" if self.blocked - {""} else "")
        )

    def _on_pose(self, msg: PoseStamped) -> None:
        self.true_pose = pose_from_msg(msg.pose, PART_POSE_TOPIC)

    def _measure(self) -> None:
        """The next target in turn: its ground-truth world position plus the tracker's noise."""
        name = self.names[self.next_target]
        self.next_target = (self.next_target + 1) % len(self.names)
        if self.true_pose is None or name in self.blocked or self.rng.random() < self.dropout:
            return
        point = self.true_pose.rotation.apply(self.metrology.targets[name]) + self.true_pose.position
        sigma = self.metrology.point_sigma(np.linalg.norm(point - self.metrology.tracker_position))
        measured = point + self.rng.normal(0.0, sigma, 3)
        msg = PointStamped()
        msg.header.stamp, msg.header.frame_id = self.get_clock().now().to_msg(), "world"
        msg.point.x, msg.point.y, msg.point.z = (float(v) for v in measured)
        self.publishers_by_target[name].publish(msg)


def main(args=None):
    run_node(LaserTrackerNode, args)


if __name__ == "__main__":
    main()
