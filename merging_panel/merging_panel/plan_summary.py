"""A MergePlan (merging_interfaces) as the panel shows it: durations and phases, the per-axis peaks against their
limits, and the 12 axis positions (mm) and velocities (mm/s) over time (s from the start) at the plan's points."""

from __future__ import annotations

from merging_core.errors import ErrorCode
from merging_ros.conversions import seconds

from .plan_form import field_of

PEAKS = (  # (label, peak field, limit field, scale to the shown unit)
    ("velocity mm/s", "peak_velocity", "velocity_limit", 1e3),
    ("acceleration mm/s^2", "peak_acceleration", "acceleration_limit", 1e3),
    ("jerk mm/s^3", "peak_jerk", "jerk_limit", 1e3),
    ("force N", "peak_force", "force_limit", 1.0),
)


def error_name(code: int) -> str:
    try:
        return ErrorCode(code).name
    except ValueError:
        return str(code)


def plan_summary(plan) -> dict:
    """JSON-ready summary of plan (a MergePlan); for a refusal, its code, message and the form field concerned."""
    if not plan.success:
        return {
            "success": False,
            "error_code": error_name(plan.error_code),
            "message": plan.message,
            "field": field_of(plan.error_code, plan.message),
        }
    peaks = []
    for peak in plan.axis_peaks:
        row = {"joint": peak.joint_name, "stroke_mm": [peak.min_position * 1e3, peak.max_position * 1e3]}
        row["stroke_limits_mm"] = [peak.stroke_min * 1e3, peak.stroke_max * 1e3]
        for label, value, limit, scale in PEAKS:
            row[label] = [getattr(peak, value) * scale, getattr(peak, limit) * scale]
        peaks.append(row)
    series = {"joints": [], "time": [], "position_mm": [], "velocity_mm_s": []}
    for trajectory in plan.trajectories:
        times = [seconds(point.time_from_start) for point in trajectory.points]
        series["time"] = times
        for k, joint in enumerate(trajectory.joint_names):
            series["joints"].append(joint)
            series["position_mm"].append([point.positions[k] * 1e3 for point in trajectory.points])
            series["velocity_mm_s"].append([point.velocities[k] * 1e3 for point in trajectory.points])
    phases = [{"name": "alignment", "duration": plan.alignment_duration}]
    if plan.docking_duration > 0.0:
        phases.append({"name": "docking", "duration": plan.docking_duration})
    return {
        "success": True,
        "message": plan.message,
        "duration": seconds(plan.duration),
        "phases": phases,
        "peaks": peaks,
        "series": series,
    }
