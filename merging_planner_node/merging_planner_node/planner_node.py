"""planner_node: offers /plan_merge, publishes the four positioner trajectories with one common start time."""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

from merging_interfaces.msg import MergePlan, PlanMergeEvent
from merging_interfaces.srv import PlanMerge

from .node_runner import run_node
from .planning.errors import ErrorCode, PlanningError
from .planning.planner import plan_merge
from .planning.system_model import ConfigError, default_model_path, load_model
from .ros_conversions import plan_to_msg, pose_from_msg, spec_from_request, time_msg

# Requests wait in this queue while one is planned: deep enough for bursts from many operator clients.
SERVICE_QOS = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


class PlannerNode(Node):
    def __init__(self):
        super().__init__("merging_planner")
        self.declare_parameter("system_file", str(default_model_path()))
        self.declare_parameter("start_delay", 1.0)  # s between the answer and the common trajectory start
        self.declare_parameter(
            "point_period", 0.1
        )  # s between trajectory points (quintic interpolation error < 0.1 um)
        self.model = load_model(self.get_parameter("system_file").value)
        self.start_delay = float(self.get_parameter("start_delay").value)
        self.point_period = float(self.get_parameter("point_period").value)
        self._measured_pose = None
        self.trajectory_publishers = [
            self.create_publisher(JointTrajectory, f"/{p.name}/joint_trajectory", 10) for p in self.model.positioners
        ]
        self.event_publisher = self.create_publisher(PlanMergeEvent, "/plan_merge/events", EVENT_QOS)
        self.create_subscription(PoseStamped, "/part/pose", self._on_part_pose, 10)
        self.create_service(PlanMerge, "/plan_merge", self._on_plan_merge, qos_profile=SERVICE_QOS)
        self.get_logger().info(f"ready: /plan_merge for {len(self.model.positioners)} positioners")

    def _on_part_pose(self, msg: PoseStamped) -> None:
        self._measured_pose = msg.pose

    def _on_plan_merge(self, request: PlanMerge.Request, response: PlanMerge.Response) -> PlanMerge.Response:
        started = time.perf_counter()
        merge = request.request
        try:
            if merge.use_measured_pose:
                if self._measured_pose is None:
                    raise PlanningError(
                        ErrorCode.NO_MEASURED_POSE, "use_measured_pose is set but no /part/pose received"
                    )
                initial = pose_from_msg(self._measured_pose, "measured part pose")
            else:
                initial = pose_from_msg(merge.initial_pose, "initial_pose")
            if merge.execute:
                missing = [
                    p.name
                    for p, publisher in zip(self.model.positioners, self.trajectory_publishers, strict=True)
                    if publisher.get_subscription_count() == 0
                ]
                if missing:
                    raise PlanningError(
                        ErrorCode.DRIVERS_UNAVAILABLE, f"no axis driver subscribes to the trajectory of {missing}"
                    )
            verified = plan_merge(self.model, spec_from_request(merge, initial))
            start_ns = self.get_clock().now().nanoseconds + round(self.start_delay * 1e9) if merge.execute else 0
            response.plan = plan_to_msg(verified, self.point_period, time_msg(start_ns))
            if merge.execute:
                for publisher, trajectory in zip(self.trajectory_publishers, response.plan.trajectories, strict=True):
                    publisher.publish(trajectory)
        except PlanningError as error:
            response.plan = MergePlan(success=False, error_code=int(error.code), message=error.message)
        except ConfigError as error:
            response.plan = MergePlan(success=False, error_code=MergePlan.INTERNAL_ERROR, message=str(error))
        event = PlanMergeEvent(request=merge, plan=response.plan, planning_time=time.perf_counter() - started)
        event.header.stamp = self.get_clock().now().to_msg()
        self.event_publisher.publish(event)
        if response.plan.success:
            self.get_logger().info(f"/plan_merge: {response.plan.message}")
        else:
            self.get_logger().warning(f"/plan_merge refused: {response.plan.message}")
        return response


def main(args=None):
    run_node(PlannerNode, args)


if __name__ == "__main__":
    main()
