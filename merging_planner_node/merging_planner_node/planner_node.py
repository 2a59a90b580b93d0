"""planner_node: offers /plan_merge, publishes the four positioner trajectories with one common start time."""

from __future__ import annotations

import contextlib
import copy
import threading
import time

import numpy as np
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

from merging_core.errors import ErrorCode, PlanningError
from merging_core.planner import VerifiedPlan, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import ConfigError, default_model_path, load_model
from merging_core.verification import POINT_PERIOD
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import BallJointForces, MergePlan, MergeStatus, PathStop, PlanMergeEvent
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import pose_from_msg, time_msg
from merging_ros.node_runner import DrainingMultiThreadedExecutor, GracefulNode, poll_until, run_node
from merging_ros.topics import (
    BALL_JOINT_FORCES_TOPIC,
    EXECUTE_MERGE_ACTION,
    JOINT_TRAJECTORY_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    PLAN_EVENTS_TOPIC,
    PLAN_MERGE_SERVICE,
    TRAJECTORY_QOS,
    positioner_topic,
)

from .plan_messages import plan_to_msg, spec_from_request

# Requests wait in this queue while one is planned: deep enough for bursts from many operator clients.
SERVICE_QOS = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
FEEDBACK_PERIOD = 0.1  # s
GOAL_SETTLE = 0.5  # s after the planned end (or a stop) before the result
GOAL_POSITION, GOAL_ORIENTATION = 1e-4, np.radians(0.001)  # m, rad: the merge's goal tolerance
CONNECT_WAIT = 5.0  # s a request waits for the part pose and the drivers (discovery after a start takes seconds)
POLL_INTERVAL = 0.01  # s; the subscriptions' callbacks run on the executor's other threads
RESULT_KEPT = 60.0  # s a finished goal's result stays fetchable (rclpy keeps each plan 900 s by default)
EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


class PlannerNode(GracefulNode):
    def __init__(self):
        super().__init__("merging_planner")
        self.declare_parameter("system_file", str(default_model_path()))
        self.declare_parameter("start_delay", 1.0)  # s between the answer and the common trajectory start
        # s, longest interval between trajectory points (also placed at every jerk switch; the verification checks
        # the drivers' interpolation of exactly these points)
        self.declare_parameter("point_period", POINT_PERIOD)
        self.model = load_model(self.get_parameter("system_file").value)
        self.start_delay = float(self.get_parameter("start_delay").value)
        self.point_period = float(self.get_parameter("point_period").value)
        self._measured_pose, self._measured_time = None, 0.0
        # One merge at a time: an execution is refused with BUSY until the running one has ended (s, node clock).
        self._schedule_lock = threading.Lock()
        self._busy_until = 0.0
        # Shutdown: long-running callbacks end early; run_node spins until no callback is in flight.
        self._closing = threading.Event()
        self._in_flight = 0
        self._in_flight_lock = threading.Lock()
        self.trajectory_publishers = [
            self.create_publisher(JointTrajectory, positioner_topic(p.name, JOINT_TRAJECTORY_TOPIC), TRAJECTORY_QOS)
            for p in self.model.positioners
        ]
        self.event_publisher = self.create_publisher(PlanMergeEvent, PLAN_EVENTS_TOPIC, EVENT_QOS)
        self.create_subscription(
            PoseStamped, PART_POSE_TOPIC, self._on_part_pose, 10, callback_group=ReentrantCallbackGroup()
        )
        self.create_service(PlanMerge, PLAN_MERGE_SERVICE, self._on_plan_merge, qos_profile=SERVICE_QOS)
        # Execution runs for the length of a merge: its own group, so that /plan_merge and the monitors keep working.
        monitors = ReentrantCallbackGroup()
        self._path_stop, self._peak_internal_force = None, 0.0
        self.stop_publisher = self.create_publisher(PathStop, PATH_STOP_TOPIC, 10)
        self.create_subscription(PathStop, PATH_STOP_TOPIC, self._on_path_stop, 10, callback_group=monitors)
        self.create_subscription(BallJointForces, BALL_JOINT_FORCES_TOPIC, self._on_forces, 10, callback_group=monitors)
        ActionServer(
            self,
            ExecuteMerge,
            EXECUTE_MERGE_ACTION,
            self._execute,
            cancel_callback=lambda _: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup(),
            result_timeout=RESULT_KEPT,
        )
        self.get_logger().info(f"ready: {PLAN_MERGE_SERVICE} for {len(self.model.positioners)} positioners")

    def _on_part_pose(self, msg: PoseStamped) -> None:
        self._measured_pose, self._measured_time = msg.pose, _seconds(msg.header.stamp)

    def _on_plan_merge(self, request: PlanMerge.Request, response: PlanMerge.Response) -> PlanMerge.Response:
        with self._callback_in_flight():
            response.plan, _ = self._plan(request.request)
        return response

    @contextlib.contextmanager
    def _callback_in_flight(self):
        with self._in_flight_lock:
            self._in_flight += 1
        try:
            yield
        finally:
            with self._in_flight_lock:
                self._in_flight -= 1

    def _wait(self, condition, timeout: float):
        """poll_until that gives up as soon as the node is shutting down."""
        return poll_until(lambda: condition() or self._closing.is_set(), timeout, POLL_INTERVAL) and condition()

    def _reserve_execution(self) -> None:
        """Claim the cell for one merge, or refuse with BUSY while another is executing or being planned."""
        with self._schedule_lock:
            now = self._now()
            if now < self._busy_until:
                remaining = "being planned" if self._busy_until == float("inf") else f"{self._busy_until - now:.1f} s"
                raise PlanningError(
                    ErrorCode.BUSY, f"another merge is executing ({remaining} left); one merge at a time"
                )
            self._busy_until = float("inf")

    def _release_execution(self, until: float) -> None:
        with self._schedule_lock:
            self._busy_until = until

    def _plan(self, merge) -> tuple[MergePlan, VerifiedPlan | None]:
        """Plan (and with merge.execute publish) one request; every call is also published as a PlanMergeEvent."""
        started = time.perf_counter()
        verified = None
        reserved = False
        try:
            if merge.execute:
                self._reserve_execution()
                reserved = True
            if merge.use_measured_pose:
                self._wait(lambda: self._measured_pose is not None, CONNECT_WAIT)
                if self._measured_pose is None:
                    raise PlanningError(
                        ErrorCode.NO_MEASURED_POSE,
                        f"use_measured_pose is set but no /part/pose received within {CONNECT_WAIT:.0f} s",
                    )
                initial = pose_from_msg(self._measured_pose, "measured part pose")
            else:
                initial = pose_from_msg(merge.initial_pose, "initial_pose")
            if merge.execute:
                self._wait(lambda: not self._unconnected_drivers(), CONNECT_WAIT)
                missing = self._unconnected_drivers()
                if missing:
                    raise PlanningError(
                        ErrorCode.DRIVERS_UNAVAILABLE,
                        f"no axis driver connected to the trajectory of {missing} within {CONNECT_WAIT:.0f} s",
                    )
            verified = plan_merge(self.model, spec_from_request(merge, initial), point_period=self.point_period)
            start_ns = self.get_clock().now().nanoseconds + round(self.start_delay * 1e9) if merge.execute else 0
            plan = plan_to_msg(verified, time_msg(start_ns))
            if merge.execute:
                for publisher, trajectory in zip(self.trajectory_publishers, plan.trajectories, strict=True):
                    publisher.publish(trajectory)
                self._release_execution(start_ns * 1e-9 + verified.plan.duration + GOAL_SETTLE)
                reserved = False
        except PlanningError as error:
            plan = MergePlan(success=False, error_code=int(error.code), message=error.message)
        except ConfigError as error:
            plan = MergePlan(success=False, error_code=MergePlan.INTERNAL_ERROR, message=str(error))
        finally:
            if reserved:
                self._release_execution(0.0)
        event = PlanMergeEvent(request=merge, plan=plan, planning_time=time.perf_counter() - started)
        event.header.stamp = self.get_clock().now().to_msg()
        self.event_publisher.publish(event)
        if plan.success:
            self.get_logger().info(f"{PLAN_MERGE_SERVICE}: {plan.message}")
        else:
            self.get_logger().warning(f"{PLAN_MERGE_SERVICE} refused: {plan.message}")
        return plan, verified

    def _unconnected_drivers(self) -> list[str]:
        """Positioners whose trajectory topic has no axis driver subscribing, or a subscriber the graph knows of
        that this publisher has not matched yet (a trajectory published before matching would be lost to it)."""
        names, cell = [], self.get_namespace().rstrip("/")
        for positioner, publisher in zip(self.model.positioners, self.trajectory_publishers, strict=True):
            subscribers = self.get_subscriptions_info_by_topic(publisher.topic_name)
            # its own driver: peers subscribe to every trajectory too (to design stops of all 12 axes)
            connected = any(
                s.node_name == "axis_driver" and s.node_namespace == f"{cell}/{positioner.name}" for s in subscribers
            )
            if not connected or publisher.get_subscription_count() < len(subscribers):
                names.append(positioner.name)
        return names

    def _on_forces(self, msg: BallJointForces) -> None:
        self._peak_internal_force = max(self._peak_internal_force, msg.peak_internal_force)

    def _on_path_stop(self, msg: PathStop) -> None:
        if msg.path_deceleration == 0.0:
            return  # a request: the drivers design the stop and announce it
        self._path_stop = msg
        with self._schedule_lock:
            self._busy_until = min(self._busy_until, _seconds(msg.header.stamp) + msg.stop_duration + GOAL_SETTLE)

    def _execute(self, goal_handle) -> ExecuteMerge.Result:
        with self._callback_in_flight():
            return self._execute_goal(goal_handle)

    def _execute_goal(self, goal_handle) -> ExecuteMerge.Result:
        """Plan, execute, report progress at 10 Hz; cancel or a driver's stop ends in a coordinated stop."""
        merge = copy.copy(goal_handle.request.request)
        merge.execute = True
        self._path_stop, self._peak_internal_force = None, 0.0
        plan, verified = self._plan(merge)
        result = ExecuteMerge.Result(plan=plan)
        if verified is None:
            busy = plan.error_code == MergePlan.BUSY
            result.error_code = ExecuteMerge.Result.BUSY if busy else ExecuteMerge.Result.INVALID_GOAL
            result.error_string = plan.message
            goal_handle.abort()
            return result
        start = plan.start_time.sec + plan.start_time.nanosec * 1e-9
        end = start + verified.plan.duration + GOAL_SETTLE
        cancelled = False
        while self._now() < end:
            if goal_handle.is_cancel_requested and not cancelled:
                self._request_stop("cancelled by the operator")
                cancelled = True
            if self._path_stop is not None:
                end = min(end, _seconds(self._path_stop.header.stamp) + self._path_stop.stop_duration + GOAL_SETTLE)
            goal_handle.publish_feedback(self._feedback(verified, start, plan))
            if self._closing.wait(FEEDBACK_PERIOD):
                result.error_code = ExecuteMerge.Result.INVALID_GOAL
                result.error_string = "the planner is shutting down; the drivers finish the verified trajectories"
                goal_handle.abort()
                return result
        feedback = self._feedback(verified, start, plan)
        result.final_pose = self._measured_pose or PoseMsg()
        result.position_error, result.orientation_error = self._target_error(verified)
        result.peak_internal_force = self._peak_internal_force
        if self._path_stop is not None:
            result.error_code = ExecuteMerge.Result.STOPPED
            result.error_string = f"coordinated stop by {self._path_stop.origin}: {self._path_stop.reason}"
            if cancelled:
                goal_handle.canceled()
            else:
                goal_handle.abort()
            return result
        within = result.position_error <= GOAL_POSITION and result.orientation_error <= GOAL_ORIENTATION
        result.error_code = ExecuteMerge.Result.SUCCESSFUL if within else ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED
        result.error_string = feedback.status.message
        goal_handle.succeed()
        return result

    def _request_stop(self, reason: str) -> None:
        """Ask the drivers for a coordinated stop; they design it within the e-stop limits and announce it."""
        msg = PathStop(origin=self.get_fully_qualified_name(), reason=reason)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.stop_publisher.publish(msg)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _target_error(self, verified: VerifiedPlan) -> tuple[float, float]:
        if self._measured_pose is None:
            return float("inf"), float("inf")
        return pose_from_msg(self._measured_pose, PART_POSE_TOPIC).distance_to(verified.plan.target_pose)

    def _feedback(self, verified: VerifiedPlan, start: float, plan: MergePlan) -> ExecuteMerge.Feedback:
        elapsed = min(max(self._now() - start, 0.0), verified.plan.duration)
        feedback = ExecuteMerge.Feedback()
        feedback.header.stamp = self.get_clock().now().to_msg()
        status = feedback.status
        status.header.stamp = feedback.header.stamp
        status.progress = elapsed / verified.plan.duration
        if self._path_stop is not None:
            status.phase, status.message = MergeStatus.STOPPED, f"stopped: {self._path_stop.reason}"
        elif elapsed < plan.alignment_duration:
            status.phase, status.message = MergeStatus.ALIGNING, "aligning to the standoff pose"
        elif elapsed < verified.plan.duration:
            status.phase, status.message = MergeStatus.DOCKING, "docking"
        else:
            status.phase, status.message = MergeStatus.SUCCEEDED, "at the target"
        measured, measured_time = self._measured_pose, self._measured_time
        if measured is not None:
            # against the planned pose at the instant the pose was measured
            at = min(max(measured_time - start, 0.0), verified.plan.duration)
            samples = verified.plan.sample(np.array([at]))
            planned = Pose(samples.com_position[0], samples.rotation[0])
            status.position_error, status.orientation_error = pose_from_msg(measured, PART_POSE_TOPIC).distance_to(
                planned
            )
        status.peak_internal_force = self._peak_internal_force
        return feedback

    def request_finish(self) -> None:
        self._closing.set()

    def finished(self) -> bool:
        with self._in_flight_lock:
            return self._in_flight == 0


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def main(args=None):
    run_node(PlannerNode, args, lambda: DrainingMultiThreadedExecutor(num_threads=3))


if __name__ == "__main__":
    main()
