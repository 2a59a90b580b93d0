"""One merge being executed, whichever way it was started (/execute_merge, or /plan_merge with execute): its plan,
goal tolerance, the coordinated stop that ended it, its progress and its outcome. Times in s on the node clock."""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectoryPoint

from merging_core.goal_tolerance import GoalTolerance
from merging_core.planner import VerifiedPlan
from merging_core.pose import Pose
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import MergePlan, MergeStatus, PathStop
from merging_ros.conversions import seconds

SETTLE = 0.5  # s after the planned end, or after a stop's standstill, before the outcome is judged


class MergeExecution:
    def __init__(self, verified: VerifiedPlan, plan: MergePlan, tolerance: GoalTolerance):
        self.verified, self.plan, self.tolerance = verified, plan, tolerance
        self.start = seconds(plan.start_time)
        self.duration = verified.plan.duration
        self.path_stop: PathStop | None = None  # the first announced stop (with a ramp) during this merge
        self.peak_internal_force = 0.0  # N
        self.cancel_requested = False

    @property
    def end(self) -> float:
        """When the outcome can be judged: the planned end, or the stop's standstill, plus SETTLE."""
        end = self.start + self.duration + SETTLE
        if self.path_stop is not None:
            end = min(end, seconds(self.path_stop.header.stamp) + self.path_stop.stop_duration + SETTLE)
        return end

    def on_path_stop(self, msg: PathStop) -> None:
        if self.path_stop is None:
            self.path_stop = msg

    def on_internal_force(self, peak: float) -> None:
        self.peak_internal_force = max(self.peak_internal_force, peak)

    def planned_pose(self, t: float) -> Pose:
        samples = self.verified.plan.sample(np.array([min(max(t - self.start, 0.0), self.duration)]))
        return Pose(samples.com_position[0], samples.rotation[0])

    def status(self, now: float, measured: Pose | None, measured_time: float) -> MergeStatus:
        """Phase and progress at now; pose error of the measurement against the plan at the measurement's time."""
        elapsed = min(max(now - self.start, 0.0), self.duration)
        status = MergeStatus(progress=elapsed / self.duration, peak_internal_force=self.peak_internal_force)
        status.start_time, status.duration = self.plan.start_time, self.duration
        if self.path_stop is not None:
            status.phase, status.message = MergeStatus.STOPPED, f"stopped: {self.path_stop.reason}"
        elif elapsed < self.plan.alignment_duration:
            status.phase, status.message = MergeStatus.ALIGNING, "aligning to the standoff pose"
        elif elapsed < self.duration:
            status.phase, status.message = MergeStatus.DOCKING, "docking"
        else:
            status.phase, status.message = MergeStatus.SUCCEEDED, "at the target"
        if measured is not None:
            status.position_error, status.orientation_error = measured.distance_to(self.planned_pose(measured_time))
        return status

    def joint_feedback(self, feedback: ExecuteMerge.Feedback, joint_states: list) -> None:
        """desired (the plan at each driver's state instant), actual (its joint_states) and their difference, for
        the 12 axes; left empty until every driver has reported."""
        if any(state is None for state in joint_states):
            return
        times = np.array([seconds(state.header.stamp) for state in joint_states]) - self.start
        samples = self.verified.plan.sample(np.clip(times, 0.0, self.duration))
        rows = np.repeat(np.arange(len(joint_states)), 3)
        columns = np.arange(3 * len(joint_states))
        desired_position = samples.axis_position[rows, columns]
        desired_velocity = samples.axis_velocity[rows, columns]
        actual_position = np.concatenate([state.position for state in joint_states])
        actual_velocity = np.concatenate([state.velocity for state in joint_states])
        feedback.joint_names = list(self.verified.plan.model.joint_names)
        feedback.desired = JointTrajectoryPoint(
            positions=desired_position.tolist(), velocities=desired_velocity.tolist()
        )
        feedback.actual = JointTrajectoryPoint(positions=actual_position.tolist(), velocities=actual_velocity.tolist())
        feedback.error = JointTrajectoryPoint(
            positions=(desired_position - actual_position).tolist(),
            velocities=(desired_velocity - actual_velocity).tolist(),
        )

    def outcome(self, measured: Pose | None) -> tuple[int, str, float, float]:
        """(ExecuteMerge result code, message, position error m, orientation error rad) of the ended merge."""
        if measured is None:
            position_error = orientation_error = float("inf")
        else:
            position_error, orientation_error = measured.distance_to(self.verified.plan.target_pose)
        if self.path_stop is not None:
            stop = f"coordinated stop by {self.path_stop.origin}: {self.path_stop.reason}"
            return ExecuteMerge.Result.STOPPED, stop, position_error, orientation_error
        if self.tolerance.holds(position_error, orientation_error):
            message = f"at the target within {self.tolerance.label()}"
            return ExecuteMerge.Result.SUCCESSFUL, message, position_error, orientation_error
        message = (
            f"ended {position_error * 1e3:.4f} mm, {np.degrees(orientation_error):.6f} deg from the target, "
            f"outside {self.tolerance.label()}"
        )
        return ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED, message, position_error, orientation_error
