"""Merge planning: align to a standoff pose, then dock straight at creep speed; every plan verified before return.

Profiles (one shared time scaling per segment, so the 12 axes stay rigid-body consistent at every instant):
- quintic: the paper's eq. 19 on the SO(3) geodesic, shortest duration meeting the v, a, jerk and force limits in
  closed form (the paper's bisection is kept as bisect_quintic_duration for comparison).
- time_optimal: a 7-phase jerk-limited S-curve of s whose limits are the tightest per-axis bounds over the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .dynamics import axis_forces
from .errors import ErrorCode, PlanningError
from .geodesic_path import GeodesicPath
from .plan import Plan, PlanSegment
from .pose import Pose
from .system_model import SystemModel
from .time_scaling import QuinticScaling, SCurveScaling
from .verification import POINT_PERIOD, VerificationReport, verify_plan

PROFILES = ("quintic", "time_optimal")
QUINTIC_GRID = 4001  # tau samples for the closed-form quintic duration
QUINTIC_MARGIN = 1e-6  # relative, covers the peaks between grid samples
# relative: the S-curve keeps this far inside v, a and jerk limits, which covers the drivers' interpolation of the
# trajectory points (its jerk departs from the plan's by ~1e-9 relative on a rotating path)
S_CURVE_MARGIN = 1e-6
ZERO_MOTION = 1e-9  # m and rad


@dataclass(frozen=True)
class MergeSpec:
    """A merge request in SI: poses, profile, alignment duration (0 = shortest), docking approach."""

    initial: Pose
    target: Pose
    profile: str = "time_optimal"
    duration: float = 0.0
    standoff_distance: float = 0.0
    docking_axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    creep_speed: float = 0.0


@dataclass(frozen=True)
class VerifiedPlan:
    plan: Plan
    report: VerificationReport
    standoff_pose: Pose


@dataclass(frozen=True)
class ForceTerms:
    """Axis forces along a path, F = static + accel * s_ddot + velocity * s_dot^2, each (n, 12) N."""

    static: np.ndarray
    accel: np.ndarray
    velocity: np.ndarray


def force_terms(model: SystemModel, path: GeodesicPath, s: np.ndarray) -> ForceTerms:
    rotations = path.rotation_matrices(s)
    d = path.axis_derivatives(s, rotations)
    direction = path.angular_velocity_direction(rotations)
    zeros = np.zeros_like(direction)
    n = len(s)
    return ForceTerms(
        static=axis_forces(model, rotations, zeros, zeros, zeros, np.zeros((n, 12))),
        accel=axis_forces(
            model, rotations, np.tile(path.translation, (n, 1)), zeros, direction, d.first, gravity=False
        ),
        velocity=axis_forces(model, rotations, zeros, direction, zeros, d.second, gravity=False),
    )


def _check_static_forces(model: SystemModel, static: np.ndarray, limits: np.ndarray) -> None:
    ratio = np.abs(static) / limits
    worst_sample, worst_axis = np.unravel_index(np.argmax(ratio), ratio.shape)
    if ratio[worst_sample, worst_axis] >= 1.0:
        raise PlanningError(
            ErrorCode.INFEASIBLE_LIMITS,
            f"{model.joint_names[worst_axis]}: static load {abs(static[worst_sample, worst_axis]):.1f} N "
            f"reaches its force limit {limits[worst_axis]:.1f} N; no motion can respect it",
        )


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


def time_optimal_scaling(model: SystemModel, path: GeodesicPath, velocity_cap: float = math.inf) -> SCurveScaling:
    """The S-curve of s with the largest constant (s_dot, s_ddot, s_dddot) bounds that keep every axis within its
    v, a, jerk and force limits at every s (conservative in the curvature terms, which are ~1e-3 of the total)."""
    v, a, j = (model.axis_limit(name) * (1.0 - S_CURVE_MARGIN) for name in ("v_max", "a_max", "j_max"))
    f = model.axis_limit("f_max")
    d1, d2, d3 = path.derivative_bounds()
    terms = force_terms(model, path, np.linspace(0.0, 1.0, 129))
    _check_static_forces(model, terms.static, f)
    static, accel, velocity = (np.abs(x).max(axis=0) for x in (terms.static, terms.accel, terms.velocity))
    moving = d1 > 0.0
    sd = min(velocity_cap, float(np.min(v[moving] / d1[moving])))
    with np.errstate(divide="ignore"):
        sd = min(sd, float(np.min(np.sqrt(0.5 * a / d2))))
    for _ in range(200):
        sdd_axes = (a - d2 * sd**2)[moving] / d1[moving]
        sdd_force = np.where(accel > 0.0, (f - static - velocity * sd**2) / np.where(accel > 0.0, accel, 1.0), np.inf)
        sdd = float(min(sdd_axes.min(), sdd_force.min()))
        sddd = float(np.min((j - 3.0 * d2 * sd * sdd - d3 * sd**3)[moving] / d1[moving])) if sdd > 0.0 else -1.0
        if sdd > 0.0 and sddd > 0.0:
            return SCurveScaling(sd, sdd, sddd)
        sd *= 0.5
    raise PlanningError(
        ErrorCode.INFEASIBLE_LIMITS, "no time scaling satisfies the acceleration, jerk and force limits"
    )


@dataclass(frozen=True)
class QuinticBounds:
    """Per-sample numerators of the quintic's limits as functions of the duration T."""

    velocity: np.ndarray  # |q_dot| = velocity / T
    acceleration: np.ndarray  # |q_ddot| = acceleration / T^2
    jerk: np.ndarray  # |q_dddot| = jerk / T^3
    force_static: np.ndarray  # F = force_static + force_dynamic / T^2
    force_dynamic: np.ndarray


def quintic_bounds(model: SystemModel, path: GeodesicPath, samples: int = QUINTIC_GRID) -> QuinticBounds:
    tau = np.linspace(0.0, 1.0, samples)
    u, u1, u2, u3 = QuinticScaling.unit(tau)
    d = path.axis_derivatives(u)
    terms = force_terms(model, path, u)
    return QuinticBounds(
        velocity=np.abs(d.first * u1[:, None]),
        acceleration=np.abs(d.first * u2[:, None] + d.second * (u1**2)[:, None]),
        jerk=np.abs(d.first * u3[:, None] + 3.0 * d.second * (u1 * u2)[:, None] + d.third * (u1**3)[:, None]),
        force_static=terms.static,
        force_dynamic=terms.accel * u2[:, None] + terms.velocity * (u1**2)[:, None],
    )


def closed_form_quintic_duration(model: SystemModel, bounds: QuinticBounds) -> float:
    """Shortest T with every sampled limit met: the maximum of the per-sample closed-form bounds (no search)."""
    v, a, j, f = (model.axis_limit(name) for name in ("v_max", "a_max", "j_max", "f_max"))
    _check_static_forces(model, bounds.force_static, f)
    dynamic, static = bounds.force_dynamic, bounds.force_static
    headroom = np.where(dynamic > 0.0, f - static, f + static)
    force_t2 = np.abs(dynamic) / headroom
    return float(
        max(
            (bounds.velocity / v).max(),
            np.sqrt((bounds.acceleration / a).max()),
            np.cbrt((bounds.jerk / j).max()),
            np.sqrt(force_t2.max()),
        )
    )


def quintic_feasible(model: SystemModel, bounds: QuinticBounds, duration: float) -> bool:
    v, a, j, f = (model.axis_limit(name) for name in ("v_max", "a_max", "j_max", "f_max"))
    forces = bounds.force_static + bounds.force_dynamic / duration**2
    return bool(
        np.all(bounds.velocity / duration <= v)
        and np.all(bounds.acceleration / duration**2 <= a)
        and np.all(bounds.jerk / duration**3 <= j)
        and np.all(np.abs(forces) <= f)
    )


def bisect_quintic_duration(model: SystemModel, bounds: QuinticBounds, relative_tolerance: float = 1e-9) -> float:
    """The paper's §3.3 search: bisection on t_end until the feasibility boundary is bracketed to the tolerance."""
    low, high = 1e-3, 1.0
    while not quintic_feasible(model, bounds, high):
        low, high = high, 2.0 * high
        if high > 1e7:
            raise PlanningError(ErrorCode.INFEASIBLE_LIMITS, "no quintic duration below 1e7 s meets the limits")
    while high - low > relative_tolerance * high:
        middle = 0.5 * (low + high)
        if quintic_feasible(model, bounds, middle):
            high = middle
        else:
            low = middle
    return high


def _alignment_scaling(model: SystemModel, path: GeodesicPath, spec: MergeSpec) -> QuinticScaling | SCurveScaling:
    if spec.profile == "quintic":
        shortest = closed_form_quintic_duration(model, quintic_bounds(model, path)) * (1.0 + QUINTIC_MARGIN)
    else:
        scaling = time_optimal_scaling(model, path)
        shortest = scaling.duration
    if spec.duration > 0.0 and spec.duration < shortest:
        raise PlanningError(
            ErrorCode.INVALID_DURATION,
            f"requested duration {spec.duration:.6g} s is shorter than the {spec.profile} minimum {shortest:.6g} s "
            "allowed by the axis limits",
        )
    duration = spec.duration if spec.duration > 0.0 else shortest
    if spec.profile == "quintic":
        return QuinticScaling(duration)
    return SCurveScaling(scaling.v_max, scaling.a_max, scaling.j_max, time_scale=duration / scaling.unscaled_duration)


def _validate(spec: MergeSpec) -> np.ndarray | None:
    if spec.profile not in PROFILES:
        raise PlanningError(ErrorCode.UNKNOWN_PROFILE, f"unknown profile {spec.profile!r}; known: {list(PROFILES)}")
    if not math.isfinite(spec.duration) or spec.duration < 0.0:
        raise PlanningError(
            ErrorCode.INVALID_DURATION, f"duration must be finite and >= 0 s (0 = shortest), got {spec.duration}"
        )
    for name, pose in (("initial_pose", spec.initial), ("target_pose", spec.target)):
        Pose.from_position_quaternion(pose.position, pose.rotation.as_quat(), name)
    if not math.isfinite(spec.standoff_distance) or spec.standoff_distance < 0.0:
        raise PlanningError(
            ErrorCode.INVALID_DOCKING,
            f"docking standoff distance must be finite and >= 0 m, got {spec.standoff_distance}",
        )
    if spec.standoff_distance == 0.0:
        return None
    axis = np.asarray(spec.docking_axis, dtype=float)
    norm = float(np.linalg.norm(axis)) if axis.shape == (3,) and np.all(np.isfinite(axis)) else math.nan
    if not norm > 1e-9:
        raise PlanningError(
            ErrorCode.INVALID_DOCKING, f"docking axis must be a finite non-zero vector, got {axis.tolist()}"
        )
    if not math.isfinite(spec.creep_speed) or spec.creep_speed <= 0.0:
        raise PlanningError(
            ErrorCode.INVALID_DOCKING, f"docking creep speed must be finite and > 0 m/s, got {spec.creep_speed}"
        )
    return axis / norm


def plan_merge(
    model: SystemModel, spec: MergeSpec, verification_rate: float = 1000.0, point_period: float = POINT_PERIOD
) -> VerifiedPlan:
    """Plan, verify at >= verification_rate Hz the reference the drivers execute from points every <= point_period
    s, and return; raises PlanningError with a code and a precise message."""
    docking_axis = _validate(spec)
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
        segments.append(PlanSegment("dock", docking, time_optimal_scaling(model, docking, velocity_cap=cap), start))
    if not segments:
        raise PlanningError(
            ErrorCode.INVALID_POSE,
            f"initial and target pose coincide within {ZERO_MOTION:g} m and rad: nothing to move",
        )
    plan = Plan(model, spec.profile, tuple(segments))
    return VerifiedPlan(plan, verify_plan(plan, verification_rate, point_period), standoff)
