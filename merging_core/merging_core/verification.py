"""Independent check of a plan, sampled at >= 1 kHz: stroke, |v|, |a|, |jerk| of every axis, final pose (from
forward kinematics of the sampled axes) and rigid-body consistency (ball-joint distances) of the reference the
drivers execute, the trajectory points interpolated as they interpolate them; |F| of the planned forces."""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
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
VERIFY_CHUNK = 20_000  # samples checked at once (~60 MB of arrays)
JOINT_PAIRS = np.triu_indices(4, 1)  # the six pairs of ball joints whose distances a rigid part keeps
# the planned forces of each stretch are checked on this thread while the caller's checks the executed reference:
# numpy releases the GIL in its array loops (plan_merge of the benchmark's docking request 30.7 -> 21.7 ms; a third
# thread, halving the reference, made it 25.3 ms on two cores)
FORCE_CHECKS = ThreadPoolExecutor(1, "verification_forces")
AXIS_PEAK_MAXIMA = ("max_position", "velocity", "acceleration", "jerk", "force")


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
    points: PlanSamples  # the trajectory points the drivers receive
    reference: str  # what the kinematic checks were made on


def executed_reference(points: PlanSamples, times: np.ndarray) -> ExecutedReference:
    """The points' quintic interpolation at times (s)."""
    knots = points.time
    q, v, a = points.axis_position, points.axis_velocity, points.axis_acceleration
    return ExecutedReference(times, *sample_points(knots, q, v, a, times))


def piece_ends(points: PlanSamples) -> ExecutedReference:
    """Each interpolated piece at its end: the jerk's left limit at every point but the first."""
    knots = points.time
    q, v, a = points.axis_position, points.axis_velocity, points.axis_acceleration
    steps = np.diff(knots)
    return ExecutedReference(knots[1:], *quintic_hermite(q[:-1], v[:-1], a[:-1], q[1:], v[1:], a[1:], steps, steps))


def _check_limit(model, name: str, unit: str, values: np.ndarray, limits: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(k,) peak |values| per axis; PlanningError at the sample of the largest relative excess if one exceeds."""
    peaks = np.abs(values).max(axis=0)
    if np.all(peaks <= limits * (1.0 + LIMIT_TOLERANCE)):
        return peaks
    axis = int(np.argmax(peaks / limits))
    sample = int(np.argmax(np.abs(values[:, axis])))
    over = abs(values[sample, axis]) - limits[axis]
    raise PlanningError(
        ErrorCode.VERIFICATION_FAILED,
        f"{model.joint_names[axis]}: |{name}| = {abs(values[sample, axis]):.9g} {unit} exceeds the limit "
        f"{limits[axis]:.9g} {unit} by {over:.3g} {unit} ({over / limits[axis]:.2e} relative) at t = {times[sample]:.4f} s",
    )


def _check_reference(model, executed: ExecutedReference) -> tuple[AxisPeaks, float]:
    """Stroke, v, a, jerk and rigidity of one stretch of the executed reference; its peaks (force: zeros) and its
    largest ball-joint distance change (m)."""
    times, q = executed.time, executed.position
    low, high = model.axis_limit("stroke_min"), model.axis_limit("stroke_max")
    lowest, highest = q.min(axis=0), q.max(axis=0)
    for bound, excess, extreme, side in (
        (low, low - lowest, np.argmin, "below"),
        (high, highest - high, np.argmax, "above"),
    ):
        axis = int(np.argmax(excess))
        if excess[axis] > LIMIT_TOLERANCE * abs(bound[axis]):
            sample = int(extreme(q[:, axis]))
            raise PlanningError(
                ErrorCode.VERIFICATION_FAILED,
                f"{model.joint_names[axis]}: position {q[sample, axis]:.9g} m is {side} the stroke limit "
                f"{bound[axis]:.9g} m at t = {times[sample]:.4f} s",
            )
    checks = (
        ("velocity", "m/s", executed.velocity, "v_max"),
        ("acceleration", "m/s^2", executed.acceleration, "a_max"),
        ("jerk", "m/s^3", executed.jerk, "j_max"),
    )
    velocity, acceleration, jerk = (
        _check_limit(model, name, unit, values, model.axis_limit(limit), times) for name, unit, values, limit in checks
    )
    joints = q.reshape(-1, 4, 3) + model.axis_bases
    first, second = JOINT_PAIRS
    differences = joints[:, first] - joints[:, second]
    distances = np.sqrt(np.einsum("npk,npk->np", differences, differences))
    nominal = np.linalg.norm(model.ball_joints[first] - model.ball_joints[second], axis=-1)
    distance_error = np.abs(distances - nominal)
    sample, pair = np.unravel_index(np.argmax(distance_error), distance_error.shape)
    if distance_error[sample, pair] > RIGIDITY_TOLERANCE:
        raise PlanningError(
            ErrorCode.VERIFICATION_FAILED,
            f"ball joints {first[pair] + 1} and {second[pair] + 1} change distance by "
            f"{distance_error[sample, pair]:.3g} m at t = {times[sample]:.4f} s (rigid-body tolerance "
            f"{RIGIDITY_TOLERANCE:g} m)",
        )
    peaks = AxisPeaks(lowest, highest, velocity, acceleration, jerk, force=np.zeros(q.shape[1]))
    return peaks, float(distance_error.max())


def _check_force(plan: Plan, times: np.ndarray) -> np.ndarray:
    """(12,) peak |F| of the plan's axis forces at times (s), N; PlanningError where one exceeds f_max."""
    return _check_limit(plan.model, "force", "N", plan.axis_forces(times), plan.model.axis_limit("f_max"), times)


def _merged(a: AxisPeaks, b: AxisPeaks) -> AxisPeaks:
    return AxisPeaks(
        np.minimum(a.min_position, b.min_position),
        *(np.maximum(getattr(a, name), getattr(b, name)) for name in AXIS_PEAK_MAXIMA),
    )


def verify_plan(plan: Plan, rate: float = 1000.0, point_period: float = POINT_PERIOD) -> VerificationReport:
    """Raise PlanningError(VERIFICATION_FAILED) naming axis, limit, time and amount; else return the peaks.
    The kinematic checks are made on the executed reference of the points every <= point_period s. The samples
    are checked VERIFY_CHUNK at a time: memory does not grow with the plan's length."""
    if rate < 1000.0:
        raise ValueError(f"verification rate must be >= 1000 Hz, got {rate}")
    model = plan.model
    points = plan.sample(plan.knot_times(point_period))
    times = np.unique(np.concatenate([plan.sample_times(rate), points.time]))
    peaks, distance_error = _check_reference(model, piece_ends(points))
    for first in range(0, len(times), VERIFY_CHUNK):
        chunk = times[first : first + VERIFY_CHUNK]
        forces = FORCE_CHECKS.submit(_check_force, plan, chunk)
        executed = executed_reference(points, chunk)
        chunk_peaks, chunk_distance = _check_reference(model, executed)
        chunk_peaks = dataclasses.replace(chunk_peaks, force=forces.result())
        peaks, distance_error = _merged(peaks, chunk_peaks), max(distance_error, chunk_distance)
    final = forward_kinematics(model, executed.position[-1]).pose
    position_error, orientation_error = final.distance_to(plan.target_pose)
    if position_error > POSE_TOLERANCE or orientation_error > POSE_TOLERANCE:
        raise PlanningError(
            ErrorCode.VERIFICATION_FAILED,
            f"final pose misses the target by {position_error:.3g} m and {orientation_error:.3g} rad "
            f"(tolerance {POSE_TOLERANCE:g} m, {POSE_TOLERANCE:g} rad)",
        )
    reference = (
        f"the executed reference: {len(points.time)} trajectory points (every <= {point_period:g} s and at every jerk "
        f"switch) interpolated by quintic splines as the drivers do, at {rate:.0f} Hz"
    )
    return VerificationReport(
        rate,
        len(times) + len(points.time) - 1,
        peaks,
        position_error,
        orientation_error,
        distance_error,
        points,
        reference,
    )


def check_stroke_with_offset(model, verified, offset: np.ndarray) -> None:
    """OUT_OF_STROKE when the plan's axis travel, shifted by the axes' offset (12,) m from the planning model,
    leaves a stroke (a measured merge plans from where the axes are)."""
    low, high = model.axis_limit("stroke_min"), model.axis_limit("stroke_max")
    peaks = verified.report.peaks
    for values, bound, side, outside in (
        (peaks.min_position + offset, low, "below", np.less),
        (peaks.max_position + offset, high, "above", np.greater),
    ):
        beyond = outside(values, bound)
        if beyond.any():
            axis = int(np.argmax(beyond))
            raise PlanningError(
                ErrorCode.OUT_OF_STROKE,
                f"{model.joint_names[axis]} would reach {values[axis] * 1e3:.3f} mm (with its offset "
                f"{offset[axis] * 1e3:.3f} mm from the planning model), {side} its stroke limit {bound[axis] * 1e3:.3f} mm",
            )
