"""Merge planning: align to a standoff pose, then dock straight at creep speed; every plan verified before return.

Profiles (one shared time scaling per segment, so the 12 axes stay rigid-body consistent at every instant; the
scalings themselves in shortest_scaling):
- quintic: the paper's eq. 19 on the SO(3) geodesic, shortest duration meeting the v, a, jerk and force limits in
  closed form.
- time_optimal: a 7-phase jerk-limited S-curve of s whose limits are the tightest per-axis bounds over the path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ErrorCode, PlanningError
from .geodesic_path import GeodesicPath
from .merge_spec import PROFILES, MergeSpec, validate
from .plan import Plan, PlanSegment
from .pose import Pose
from .shortest_scaling import (
    QUINTIC_MARGIN,
    closed_form_quintic_duration,
    quintic_bounds,
    time_optimal_scaling,
)
from .system_model import SystemModel
from .time_scaling import QuinticScaling, SCurveScaling, WarpedScaling
from .verification import POINT_PERIOD, VerificationReport, verify_plan

__all__ = ["PROFILES", "MergeSpec", "VerifiedPlan", "plan_merge"]

ZERO_MOTION = 1e-9  # m and rad


@dataclass(frozen=True)
class VerifiedPlan:
    plan: Plan
    report: VerificationReport
    standoff_pose: Pose


def _check_stroke(model: SystemModel, path: GeodesicPath, phase: str, samples: int = 257) -> None:
    s = np.linspace(0.0, 1.0, samples)
    positions = path.axis_derivatives(s).position
    low, high = model.axis_limit("stroke_min"), model.axis_limit("stroke_max")
    for bound, side in ((low, "below"), (high, "above")):
        excess = (bound - positions) if side == "below" else (positions - bound)
        sample, axis = np.unravel_index(np.argmax(excess), excess.shape)
        if excess[sample, axis] > 0.0:
            ends_inside = excess[0, axis] <= 0.0 and excess[-1, axis] <= 0.0
            where = {0: "at the start", samples - 1: "at the end"}.get(
                int(sample),
                f"at s = {s[sample]:.3f} along the path"
                + (" (both its ends are within the stroke)" if ends_inside else ""),
            )
            raise PlanningError(
                ErrorCode.OUT_OF_STROKE,
                f"{model.joint_names[axis]} would reach {positions[sample, axis] * 1e3:.3f} mm, {side} its stroke "
                f"limit {bound[axis] * 1e3:.3f} mm (axis coordinate, 0 = nominal pose), {where} of the {phase} phase",
            )


def _alignment_scaling(
    model: SystemModel, path: GeodesicPath, spec: MergeSpec
) -> QuinticScaling | SCurveScaling | WarpedScaling:
    """The alignment's time scaling: the quintic, or for time_optimal the S-curve, unless a force limit bounds the
    S-curve and the quintic is shorter (the S-curve's constant bounds hold along the whole path; where a force
    limit binds at one end only, the quintic's can be less): time_optimal is never slower than the quintic."""
    use_quintic = spec.profile == "quintic"
    if not use_quintic:
        scaling, force_bound = time_optimal_scaling(model, path)
        shortest = scaling.duration
    if use_quintic or force_bound:
        quintic = closed_form_quintic_duration(model, quintic_bounds(model, path)) * (1.0 + QUINTIC_MARGIN)
        use_quintic = use_quintic or quintic < shortest
        shortest = quintic if use_quintic else shortest
    if spec.duration > 0.0 and spec.duration < shortest:
        raise PlanningError(
            ErrorCode.INVALID_DURATION,
            f"requested duration {spec.duration:.6g} s is shorter than the {spec.profile} minimum {shortest:.6g} s "
            "allowed by the axis limits",
        )
    duration = spec.duration if spec.duration > 0.0 else shortest
    if use_quintic:
        return QuinticScaling(duration)
    return scaling.time_scaled(duration)


def plan_merge(
    model: SystemModel, spec: MergeSpec, verification_rate: float = 1000.0, point_period: float = POINT_PERIOD
) -> VerifiedPlan:
    """Plan, verify at >= verification_rate Hz the reference the drivers execute from points every <= point_period
    s, and return; raises PlanningError with a code and a precise message."""
    docking_axis = validate(spec)
    standoff = spec.target
    if docking_axis is not None:
        standoff = Pose(spec.target.position - spec.standoff_distance * docking_axis, spec.target.rotation)
    alignment = GeodesicPath(model, spec.initial, standoff)
    segments = []
    start = 0.0
    if np.linalg.norm(alignment.translation) > ZERO_MOTION or np.linalg.norm(alignment.rotation_vector) > ZERO_MOTION:
        _check_stroke(model, alignment, "align")
        segments.append(PlanSegment("align", alignment, _alignment_scaling(model, alignment, spec), start))
        start = segments[-1].end_time
    elif spec.duration > 0.0:
        raise PlanningError(
            ErrorCode.INVALID_DURATION, "a duration was requested but the part is already at the standoff pose"
        )
    if docking_axis is not None:
        docking = GeodesicPath(model, standoff, spec.target)
        _check_stroke(model, docking, "dock")
        cap = spec.creep_speed / spec.standoff_distance
        segments.append(
            PlanSegment("dock", docking, time_optimal_scaling(model, docking, velocity_cap=cap).scaling, start)
        )
    if not segments:
        raise PlanningError(
            ErrorCode.INVALID_POSE,
            f"initial and target pose coincide within {ZERO_MOTION:g} m and rad: nothing to move",
        )
    plan = Plan(model, spec.profile, tuple(segments))
    return VerifiedPlan(plan, verify_plan(plan, verification_rate, point_period), standoff)
