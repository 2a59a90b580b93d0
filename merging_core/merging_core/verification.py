"""Independent check of a plan, sampled at >= 1 kHz: stroke, |v|, |a|, |jerk| of every axis, final pose (from
forward kinematics of the sampled axes) and rigid-body consistency (ball-joint distances) of the reference the
drivers execute, the trajectory points interpolated as they interpolate them; |F| of the planned forces."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import ErrorCode, PlanningError
from .kinematics import forward_kinematics
from .trajectory_interpolation import quintic_hermite, sample_points

if TYPE_CHECKING:
    from .plan import Plan, PlanSamples

POINT_PERIOD = 0.1  # s, longest interval between published trajectory points
LIMIT_TOLERANCE = 1e-9  # relative
POSE_TOLERANCE = 1e-9  # m and rad
RIGIDITY_TOLERANCE = 1e-9  # m


@dataclass(frozen=True)
class AxisPeaks:
    """Per-axis extremes over the plan, (12,) each, SI."""

    min_position: np.ndarray
    max_position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    force: np.ndarray


@dataclass(frozen=True)
class ExecutedReference:
    """The 12 axes' reference a quintic-interpolating driver executes, at times (n,) s: (n, 12) each, SI."""

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray


@dataclass(frozen=True)
class VerificationReport:
    sample_rate: float
    sample_count: int
    peaks: AxisPeaks
    final_position_error: float  # m
    final_orientation_error: float  # rad
    max_distance_error: float  # m, ball-joint-to-ball-joint distance change
    samples: PlanSamples  # the analytic plan at the verification times
    points: PlanSamples  # the trajectory points the drivers receive
    reference: str  # what the kinematic checks were made on


def executed_reference(points: PlanSamples, times: np.ndarray) -> ExecutedReference:
    """The points' quintic interpolation at times, plus each piece's end (the jerk's left limit at every point)."""
    knots = points.time
    q, v, a = points.axis_position, points.axis_velocity, points.axis_acceleration
    inside = sample_points(knots, q, v, a, times)
    steps = np.diff(knots)
    ends = quintic_hermite(q[:-1], v[:-1], a[:-1], q[1:], v[1:], a[1:], steps, steps)
    joined = [np.concatenate([x, y]) for x, y in zip(inside, ends, strict=True)]
    return ExecutedReference(np.concatenate([times, knots[1:]]), *joined)


def _check_limit(model, name: str, unit: str, values: np.ndarray, limits: np.ndarray, times: np.ndarray) -> None:
    excess = np.abs(values) - limits * (1.0 + LIMIT_TOLERANCE)
    sample, axis = np.unravel_index(np.argmax(excess / limits), excess.shape)
    if excess[sample, axis] > 0.0:
        over = abs(values[sample, axis]) - limits[axis]
        raise PlanningError(
            ErrorCode.VERIFICATION_FAILED,
            f"{model.joint_names[axis]}: |{name}| = {abs(values[sample, axis]):.9g} {unit} exceeds the limit "
            f"{limits[axis]:.9g} {unit} by {over:.3g} {unit} ({over / limits[axis]:.2e} relative) at t = {times[sample]:.4f} s",
        )


def verify_plan(plan: Plan, rate: float = 1000.0, point_period: float = POINT_PERIOD) -> VerificationReport:
    """Raise PlanningError(VERIFICATION_FAILED) naming axis, limit, time and amount; else return the peaks.
    The kinematic checks are made on the executed reference of the points every <= point_period s."""
    if rate < 1000.0:
        raise ValueError(f"verification rate must be >= 1000 Hz, got {rate}")
    model = plan.model
    points = plan.sample(plan.knot_times(point_period))
    samples = plan.sample(np.unique(np.concatenate([plan.sample_times(rate), points.time])))
    executed = executed_reference(points, samples.time)
    times = executed.time
    q = executed.position
    low, high = model.axis_limit("stroke_min"), model.axis_limit("stroke_max")
    for bound, values, side in ((low, -q + low, "below"), (high, q - high, "above")):
        sample, axis = np.unravel_index(np.argmax(values), values.shape)
        if values[sample, axis] > LIMIT_TOLERANCE * abs(bound[axis]):
            raise PlanningError(
                ErrorCode.VERIFICATION_FAILED,
                f"{model.joint_names[axis]}: position {q[sample, axis]:.9g} m is {side} the stroke limit "
                f"{bound[axis]:.9g} m at t = {times[sample]:.4f} s",
            )
    checks = (
        ("velocity", "m/s", executed.velocity, "v_max", times),
        ("acceleration", "m/s^2", executed.acceleration, "a_max", times),
        ("jerk", "m/s^3", executed.jerk, "j_max", times),
        ("force", "N", samples.axis_force, "f_max", samples.time),
    )
    for name, unit, values, limit, at in checks:
        _check_limit(model, name, unit, values, model.axis_limit(limit), at)

    final = forward_kinematics(model, q[-1]).pose
    position_error, orientation_error = final.distance_to(plan.target_pose)
    if position_error > POSE_TOLERANCE or orientation_error > POSE_TOLERANCE:
        raise PlanningError(
            ErrorCode.VERIFICATION_FAILED,
            f"final pose misses the target by {position_error:.3g} m and {orientation_error:.3g} rad "
            f"(tolerance {POSE_TOLERANCE:g} m, {POSE_TOLERANCE:g} rad)",
        )
    joints = (q.reshape(-1, 4, 3) + model.axis_bases)[:, :, None, :]
    distances = np.linalg.norm(joints - joints.transpose(0, 2, 1, 3), axis=-1)
    nominal = np.linalg.norm(model.ball_joints[:, None] - model.ball_joints[None], axis=-1)
    distance_error = np.abs(distances - nominal)
    worst = np.unravel_index(np.argmax(distance_error), distance_error.shape)
    if distance_error[worst] > RIGIDITY_TOLERANCE:
        raise PlanningError(
            ErrorCode.VERIFICATION_FAILED,
            f"ball joints {worst[1] + 1} and {worst[2] + 1} change distance by {distance_error[worst]:.3g} m at "
            f"t = {times[worst[0]]:.4f} s (rigid-body tolerance {RIGIDITY_TOLERANCE:g} m)",
        )
    peaks = AxisPeaks(
        min_position=q.min(axis=0),
        max_position=q.max(axis=0),
        velocity=np.abs(executed.velocity).max(axis=0),
        acceleration=np.abs(executed.acceleration).max(axis=0),
        jerk=np.abs(executed.jerk).max(axis=0),
        force=np.abs(samples.axis_force).max(axis=0),
    )
    reference = (
        f"the executed reference: {len(points.time)} trajectory points (every <= {point_period:g} s and at every jerk "
        f"switch) interpolated by quintic splines as the drivers do, at {rate:.0f} Hz"
    )
    return VerificationReport(
        rate,
        len(times),
        peaks,
        position_error,
        orientation_error,
        float(distance_error.max()),
        samples,
        points,
        reference,
    )
