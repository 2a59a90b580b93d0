"""The planner's messages: a MergeRequest as the core's MergeSpec, a verified plan as MergePlan and per-positioner
JointTrajectory (SI units)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from merging_core.planner import MergeSpec, VerifiedPlan
from merging_core.pose import Pose
from merging_interfaces.msg import AxisPeak, MergePlan, MergeRequest
from merging_ros.conversions import duration_msg, pose_from_msg, pose_to_msg


def spec_from_request(request: MergeRequest, initial: Pose) -> MergeSpec:
    """initial is the request's initial pose or the measured one, chosen by the caller."""
    axis = request.docking.axis
    return MergeSpec(
        initial=initial,
        target=pose_from_msg(request.target_pose, "target_pose"),
        profile=request.profile or MergeRequest.PROFILE_TIME_OPTIMAL,
        duration=float(request.duration),
        standoff_distance=float(request.docking.standoff_distance),
        docking_axis=np.array([axis.x, axis.y, axis.z]),
        creep_speed=float(request.docking.creep_speed),
    )


def trajectories(
    verified: VerifiedPlan, start_time: Time, axis_offset: np.ndarray | None = None
) -> list[JointTrajectory]:
    """One JointTrajectory per positioner with the verified points (positions, velocities, accelerations, planned
    efforts): a quintic-interpolating driver executes exactly the reference the verification checked, its
    positions shifted by axis_offset (12,) m if given (the axes' own departure from the planning model's rigid
    pose, merging_core.measured_correction: constant, so velocity, acceleration, jerk and forces are unchanged)."""
    plan = verified.plan
    samples = verified.report.points
    times = samples.time
    positions = samples.axis_position + (0.0 if axis_offset is None else axis_offset)
    messages = []
    for index, positioner in enumerate(plan.model.positioners):
        columns = slice(3 * index, 3 * index + 3)
        msg = JointTrajectory()
        msg.header.stamp = start_time
        msg.header.frame_id = "world"
        msg.joint_names = positioner.joint_names
        for k, t in enumerate(times):
            point = JointTrajectoryPoint()
            point.positions = positions[k, columns].tolist()
            point.velocities = samples.axis_velocity[k, columns].tolist()
            point.accelerations = samples.axis_acceleration[k, columns].tolist()
            point.effort = samples.axis_force[k, columns].tolist()
            point.time_from_start = duration_msg(float(t))
            msg.points.append(point)
        messages.append(msg)
    return messages


def plan_to_msg(verified: VerifiedPlan, start_time: Time, axis_offset: np.ndarray | None = None) -> MergePlan:
    plan, report, model = verified.plan, verified.report, verified.plan.model
    msg = MergePlan(success=True, error_code=MergePlan.SUCCESS)
    msg.message = f"{plan.profile} plan of {plan.duration:.3f} s verified on {report.reference}"
    msg.trajectories = trajectories(verified, start_time, axis_offset)
    msg.start_time = start_time
    msg.duration = duration_msg(plan.duration)
    msg.alignment_duration = plan.phase_duration("align")
    msg.docking_duration = plan.phase_duration("dock")
    msg.standoff_pose = pose_to_msg(verified.standoff_pose)
    peaks = report.peaks
    offset = np.zeros(12) if axis_offset is None else axis_offset
    limits = {name: model.axis_limit(name) for name in ("stroke_min", "stroke_max", "v_max", "a_max", "j_max", "f_max")}
    for k, joint in enumerate(model.joint_names):
        msg.axis_peaks.append(
            AxisPeak(
                joint_name=joint,
                min_position=float(peaks.min_position[k] + offset[k]),
                max_position=float(peaks.max_position[k] + offset[k]),
                stroke_min=float(limits["stroke_min"][k]),
                stroke_max=float(limits["stroke_max"][k]),
                peak_velocity=float(peaks.velocity[k]),
                velocity_limit=float(limits["v_max"][k]),
                peak_acceleration=float(peaks.acceleration[k]),
                acceleration_limit=float(limits["a_max"][k]),
                peak_jerk=float(peaks.jerk[k]),
                jerk_limit=float(limits["j_max"][k]),
                peak_force=float(peaks.force[k]),
                force_limit=float(limits["f_max"][k]),
            )
        )
    return msg
