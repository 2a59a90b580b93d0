"""/execute_merge goals on the planner's graph: plan and execute through the planner's one execution path, report
progress at 10 Hz, turn a cancel into a request for a coordinated stop, and judge the end; measured goals go to
MeasuredMerge."""

from __future__ import annotations

import copy

from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped

from merging_core.goal_tolerance import GoalTolerance
from merging_core.pose import Pose
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import MergePlan, PathStop
from merging_ros.conversions import pose_from_msg, seconds
from merging_ros.diagnostics import OK, WARN
from merging_ros.topics import PART_POSE_TOPIC, PATH_STOP_TOPIC

from .measured_merge import MeasuredMerge
from .merge_execution import MergeExecution

FEEDBACK_PERIOD = 0.1  # s


def measured_pose(part_pose: PoseStamped | None) -> Pose | None:
    return None if part_pose is None else pose_from_msg(part_pose.pose, PART_POSE_TOPIC)


class MergeAction:
    """The goals of planner (a PlannerNode): its part pose, joint states and plan() are read through it."""

    def __init__(self, planner, iteration_qos):
        self.planner = planner
        self.stop_publisher = planner.create_publisher(PathStop, PATH_STOP_TOPIC, 10)
        self.measured_merge = MeasuredMerge(self, iteration_qos)

    def execute(self, goal_handle) -> ExecuteMerge.Result:
        """Plan, execute, report progress at 10 Hz; cancel or a driver's stop ends in a coordinated stop."""
        planner = self.planner
        goal = goal_handle.request
        result = ExecuteMerge.Result()
        try:
            tolerance = GoalTolerance.requested(goal.goal_position_tolerance, goal.goal_orientation_tolerance)
        except ValueError as error:
            result.error_code, result.error_string = ExecuteMerge.Result.INVALID_GOAL, str(error)
            goal_handle.abort()
            return result
        if goal.measured:
            return self.measured_merge.execute(goal_handle, goal, result)
        merge = copy.copy(goal.request)
        merge.execute = True
        result.plan, execution = planner.plan(merge, tolerance)
        if execution is None:
            busy = result.plan.error_code == MergePlan.BUSY
            result.error_code = ExecuteMerge.Result.BUSY if busy else ExecuteMerge.Result.INVALID_GOAL
            result.error_string = result.plan.message
            goal_handle.abort()
            return result
        if not self.follow(goal_handle, execution):
            return self.shutting_down(goal_handle, result)
        part_pose = planner.part_pose
        result.final_pose = part_pose.pose if part_pose is not None else PoseMsg()
        result.error_code, result.error_string, result.position_error, result.orientation_error = execution.outcome(
            measured_pose(part_pose)
        )
        result.peak_internal_force = execution.peak_internal_force
        succeeded = result.error_code == ExecuteMerge.Result.SUCCESSFUL
        planner.last_merge = (result.error_string, OK if succeeded else WARN)
        if succeeded:
            goal_handle.succeed()
        elif execution.cancel_requested and execution.path_stop is not None:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return result

    def follow(self, goal_handle, execution: MergeExecution, iterations=()) -> bool:
        """Feedback at 10 Hz until the execution ends (a cancel becomes a coordinated stop); False on shutdown."""
        while self.planner.now() < execution.end:
            if goal_handle.is_cancel_requested and not execution.cancel_requested:
                self._request_stop("cancelled by the operator")
                execution.cancel_requested = True
            feedback = self._feedback(execution)
            feedback.iterations = list(iterations)
            goal_handle.publish_feedback(feedback)
            if self.planner.closing.wait(FEEDBACK_PERIOD):
                return False
        return True

    def shutting_down(self, goal_handle, result: ExecuteMerge.Result) -> ExecuteMerge.Result:
        result.error_code = ExecuteMerge.Result.INVALID_GOAL
        result.error_string = "the planner is shutting down; the drivers finish the verified trajectories"
        goal_handle.abort()
        return result

    def _request_stop(self, reason: str) -> None:
        """Ask the drivers for a coordinated stop; they design it within the e-stop limits and announce it."""
        msg = PathStop(origin=self.planner.get_fully_qualified_name(), reason=reason)
        msg.header.stamp = self.planner.get_clock().now().to_msg()
        self.stop_publisher.publish(msg)

    def _feedback(self, execution: MergeExecution) -> ExecuteMerge.Feedback:
        planner = self.planner
        feedback = ExecuteMerge.Feedback()
        feedback.header.stamp = planner.get_clock().now().to_msg()
        part_pose = planner.part_pose  # one message: the pose is compared with the plan at its own stamp
        measured_time = seconds(part_pose.header.stamp) if part_pose is not None else 0.0
        feedback.status = execution.status(planner.now(), measured_pose(part_pose), measured_time)
        feedback.status.header.stamp = feedback.header.stamp
        execution.joint_feedback(feedback, list(planner.joint_states))
        return feedback
