"""A measured /execute_merge goal on the planner's graph: the nominal move from where the axes are, then, while the
part measured after settling is outside the tolerance, a correction move by what was measured, at most
max_corrections of them (the decisions: merging_core.measured_correction). Refused before anything moves without
metrology, without a valid measured pose, or when a correction exceeds the cell's limit (a wrong measurement)."""

from __future__ import annotations

import copy
import math

from merging_core.goal_tolerance import GoalTolerance
from merging_core.measured_correction import axes_pose, commanded_target, correction_refusal, within_tolerance
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import AlignmentIteration, DockingApproach, MergePlan, PoseEstimate
from merging_ros.conversions import pose_from_msg, pose_to_msg
from merging_ros.diagnostics import OK, WARN
from merging_ros.topics import ALIGNMENT_ITERATIONS_TOPIC, POSE_ESTIMATE_TOPIC, STATE_QOS

ESTIMATE_WAIT = 15.0  # s a measured merge waits at its start for a valid pose (the estimator starting up)
MEASUREMENT_WAIT = 5.0  # s beyond the averaging window a measured merge waits for a pose measured after a move
JOINT_STATES_WAIT = 5.0  # s for every driver's joint_states (discovery after a start takes seconds)


class MeasuredMerge:
    """The measured goals of action (a MergeAction, of a PlannerNode): its estimates heard on the planner's
    listener, each move planned and followed through the planner's one execution path, every move published on
    merging/alignment_iterations."""

    def __init__(self, action, iteration_qos):
        self.action = action
        planner = self.planner = action.planner
        self.estimate: PoseEstimate | None = None  # the pose estimator's newest
        planner.listener.subscribe(PoseEstimate, POSE_ESTIMATE_TOPIC, self._on_estimate, STATE_QOS)
        self.iteration_publisher = planner.create_publisher(
            AlignmentIteration, ALIGNMENT_ITERATIONS_TOPIC, iteration_qos
        )

    def _on_estimate(self, msg: PoseEstimate) -> None:
        self.estimate = msg

    def _fresh_estimate(self, since_ns: int, timeout: float) -> PoseEstimate | None:
        """The newest valid estimate whose every measurement was taken at or after since_ns, within timeout s; else
        the newest one heard (invalid, or older: its message says why), or None."""

        def fresh() -> bool:
            estimate = self.estimate
            return (
                estimate is not None
                and estimate.valid
                and estimate.oldest_measurement.sec * 1_000_000_000 + estimate.oldest_measurement.nanosec >= since_ns
            )

        self.planner.wait(fresh, timeout)
        return self.estimate

    def execute(self, goal_handle, goal, result: ExecuteMerge.Result) -> ExecuteMerge.Result:
        planner, model = self.planner, self.planner.model
        metrology = model.metrology

        def refuse(code: int, message: str) -> ExecuteMerge.Result:
            result.error_code, result.error_string = code, message
            planner.get_logger().warning(f"measured merge: {message}")
            goal_handle.abort()
            return result

        if metrology is None:
            return refuse(ExecuteMerge.Result.INVALID_GOAL, "the cell has no metrology section")
        tolerance = GoalTolerance.requested(
            goal.goal_position_tolerance or metrology.goal_position_tolerance,
            goal.goal_orientation_tolerance or metrology.goal_orientation_tolerance,
        )
        corrections = goal.max_corrections if goal.max_corrections >= 0 else metrology.max_corrections
        target = pose_from_msg(goal.request.target_pose, "target_pose")
        now_ns = planner.get_clock().now().nanoseconds
        estimate = self._fresh_estimate(now_ns - round(metrology.averaging_window * 1e9), ESTIMATE_WAIT)
        if estimate is None or not estimate.valid:
            why = "no estimate from the pose estimator" if estimate is None else estimate.message
            return refuse(ExecuteMerge.Result.INVALID_GOAL, f"measured merge refused, nothing moved: {why}")
        iterations = []
        planner.wait(lambda: all(state is not None for state in planner.joint_states), JOINT_STATES_WAIT)
        for iteration in range(corrections + 1):
            states = list(planner.joint_states)
            if any(state is None for state in states):
                missing = [p.name for p, state in zip(model.positioners, states, strict=True) if state is None]
                return refuse(ExecuteMerge.Result.INVALID_JOINTS, f"no joint_states from the drivers of {missing}")
            kinematic, offset = axes_pose(model, [v for state in states for v in state.position[:3]])
            merge = copy.copy(goal.request)
            merge.execute, merge.use_measured_pose = True, False
            command, correction = target, 0.0
            if iteration > 0:
                command = commanded_target(kinematic, pose_from_msg(estimate.pose.pose, "measured pose"), target)
                refusal = correction_refusal(iteration, kinematic, command, metrology)
                if refusal is not None:
                    return refuse(ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED, refusal)
                correction = kinematic.distance_to(command)[0]
                merge.docking, merge.duration = DockingApproach(), 0.0  # a straight, shortest correction move
            merge.target_pose = pose_to_msg(command)
            result.plan, execution = planner.plan(merge, tolerance, start=(kinematic, offset))
            if execution is None:
                busy = result.plan.error_code == MergePlan.BUSY
                return refuse(
                    ExecuteMerge.Result.BUSY if busy else ExecuteMerge.Result.INVALID_GOAL, result.plan.message
                )
            if not self.action.follow(goal_handle, execution, iterations):
                return self.action.shutting_down(goal_handle, result)
            result.peak_internal_force = max(result.peak_internal_force, execution.peak_internal_force)
            if execution.path_stop is not None:
                stop = execution.path_stop
                result.error_code = ExecuteMerge.Result.STOPPED
                result.error_string = f"coordinated stop by {stop.origin}: {stop.reason}"
                goal_handle.canceled() if execution.cancel_requested else goal_handle.abort()
                return result
            settled_ns = planner.get_clock().now().nanoseconds  # every averaged measurement taken since
            estimate = self._fresh_estimate(settled_ns, metrology.averaging_window + MEASUREMENT_WAIT)
            if estimate is None or not estimate.valid:
                why = "no estimate" if estimate is None else estimate.message
                return refuse(ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED, f"after move {iteration}: {why}")
            measured = pose_from_msg(estimate.pose.pose, "measured pose")
            position_error, orientation_error = measured.distance_to(target)
            record = AlignmentIteration(
                iteration=iteration,
                target=goal.request.target_pose,
                commanded_target=pose_to_msg(command),
                correction=correction,
                measured=estimate,
                position_error=position_error,
                orientation_error=orientation_error,
                within_tolerance=within_tolerance(
                    tolerance,
                    metrology,
                    position_error,
                    orientation_error,
                    estimate.position_sigma,
                    estimate.angle_sigma,
                ),
            )
            record.header.stamp = estimate.header.stamp
            self.iteration_publisher.publish(record)
            iterations.append(record)
            planner.get_logger().info(
                f"measured merge, move {iteration}: {position_error * 1e3:.4f} mm, "
                f"{math.degrees(orientation_error):.5f} deg from the target (sigma {estimate.position_sigma * 1e6:.1f} um)"
            )
            if record.within_tolerance:
                break
        return self._outcome(goal_handle, result, iterations, tolerance)

    def _outcome(self, goal_handle, result, iterations, tolerance: GoalTolerance) -> ExecuteMerge.Result:
        last = iterations[-1]
        result.iterations = iterations
        result.final_pose = last.measured.pose.pose
        result.position_error, result.orientation_error = last.position_error, last.orientation_error
        moves = f"{len(iterations)} move(s) ({len(iterations) - 1} correction(s))"
        errors = f"{result.position_error * 1e3:.4f} mm, {math.degrees(result.orientation_error):.5f} deg measured"
        if last.within_tolerance:
            result.error_code = ExecuteMerge.Result.SUCCESSFUL
            result.error_string = f"at the target within {tolerance.label()} after {moves}: {errors}"
            self.planner.last_merge = (result.error_string, OK)
            goal_handle.succeed()
        else:
            result.error_code = ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED
            result.error_string = f"outside {tolerance.label()} after {moves}: {errors}"
            self.planner.last_merge = (result.error_string, WARN)
            goal_handle.abort()
        return result
