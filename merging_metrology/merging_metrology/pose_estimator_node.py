"""pose_estimator_node: the measured part pose. From each reflector target's measurements (laser_tracker/<target>,
geometry_msgs/PointStamped, world) of the cell's metrology averaging_window, averaged, a weighted rigid fit with
outlier rejection (merging_core.pose_fit), weights from the tracker's noise at each target's distance over the
number averaged. Publishes merging_interfaces/PoseEstimate on part/pose_estimate at rate (valid or why not), and
geometry_msgs/PoseWithCovarianceStamped on part/measured_pose while valid; reports on /diagnostics."""

from __future__ import annotations

import collections

import numpy as np
from geometry_msgs.msg import PointStamped, PoseWithCovarianceStamped
from rclpy.node import Node

from merging_core.pose_fit import PoseFitError, fit_pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.msg import PoseEstimate
from merging_ros.conversions import pose_to_msg, time_msg
from merging_ros.diagnostics import ERROR, OK, DiagnosticsReporter
from merging_ros.node_runner import run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import MEASURED_POSE_TOPIC, POSE_ESTIMATE_TOPIC, STATE_QOS, tracker_topic

PARAMETERS = (
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML (its metrology section)"),
    NodeParameter("rate", 10.0, "Hz of the fit"),
)


class PoseEstimatorNode(Node):
    def __init__(self):
        super().__init__("pose_estimator")
        parameters = declare_parameters(self, PARAMETERS)
        model = load_model(parameters.system_file)
        if model.metrology is None:
            raise ValueError(f"{parameters.system_file}: no metrology section (targets, tracker position)")
        self.metrology = model.metrology
        self.history: dict[str, collections.deque] = {name: collections.deque() for name in self.metrology.targets}
        for name in self.metrology.targets:
            self.create_subscription(PointStamped, tracker_topic(name), self._on_point(name), STATE_QOS)
        self.estimate_publisher = self.create_publisher(PoseEstimate, POSE_ESTIMATE_TOPIC, STATE_QOS)
        self.pose_publisher = self.create_publisher(PoseWithCovarianceStamped, MEASURED_POSE_TOPIC, STATE_QOS)
        self.diagnostics = DiagnosticsReporter(self, "laser tracker targets")
        self.create_timer(1.0 / float(parameters.rate), self._estimate)
        self.get_logger().info(f"ready: {len(self.metrology.targets)} targets, at least {self.metrology.min_targets}")

    def _on_point(self, name: str):
        def on_point(msg: PointStamped) -> None:  # (stamp ns, world position m)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            self.history[name].append((stamp, np.array([msg.point.x, msg.point.y, msg.point.z])))

        return on_point

    def _estimate(self) -> None:
        now = self.get_clock().now()
        oldest_allowed = now.nanoseconds - round(self.metrology.averaging_window * 1e9)
        for measurements in self.history.values():
            while measurements and measurements[0][0] < oldest_allowed:
                measurements.popleft()
        names = [name for name in self.metrology.targets if self.history[name]]
        estimate = PoseEstimate()
        estimate.header.stamp, estimate.header.frame_id = now.to_msg(), "world"
        measured = np.array([np.mean([p for _, p in self.history[name]], axis=0) for name in names]).reshape(-1, 3)
        counts = np.array([len(self.history[name]) for name in names])
        distances = np.linalg.norm(measured - self.metrology.tracker_position, axis=1)
        try:
            fit = fit_pose(
                names,
                np.array([self.metrology.targets[name] for name in names]).reshape(-1, 3),
                measured,
                self.metrology.point_sigma(distances) / np.sqrt(counts),
                self.metrology.min_targets,
            )
        except PoseFitError as error:
            stale = sorted(set(self.metrology.targets) - set(names))
            window = self.metrology.averaging_window
            estimate.message = f"no pose: {error} (not measured within {window:g} s: {stale})"
            self.estimate_publisher.publish(estimate)
            self.diagnostics.update(ERROR, estimate.message, {"fresh targets": len(names)})
            return
        estimate.valid = True
        estimate.pose.pose = pose_to_msg(fit.pose)
        estimate.pose.covariance = fit.covariance.ravel().tolist()
        estimate.oldest_measurement = time_msg(min(self.history[name][0][0] for name in fit.names))
        estimate.targets = list(fit.names)
        estimate.residuals = np.linalg.norm(fit.residuals, axis=1).tolist()
        estimate.rejected = list(fit.rejected)
        estimate.position_sigma, estimate.angle_sigma = fit.position_sigma, fit.angle_sigma
        estimate.message = (
            f"{len(fit.names)} targets, sigma {fit.position_sigma * 1e6:.1f} um, {np.degrees(fit.angle_sigma):.5f} deg"
            + (f"; rejected {list(fit.rejected)}" if fit.rejected else "")
        )
        self.estimate_publisher.publish(estimate)
        standard = PoseWithCovarianceStamped()
        standard.header, standard.pose = estimate.header, estimate.pose
        self.pose_publisher.publish(standard)
        values = {f"residual {n} um": f"{r * 1e6:.1f}" for n, r in zip(fit.names, estimate.residuals, strict=True)}
        self.diagnostics.update(OK, estimate.message, values)


def main(args=None):
    run_node(PoseEstimatorNode, args)


if __name__ == "__main__":
    main()
