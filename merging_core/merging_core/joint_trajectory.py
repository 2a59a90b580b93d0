"""A received JointTrajectory with joint_trajectory_controller semantics, ROS-free (SI units, times in s).

Acceptance (jtc validate_trajectory_msg): known joint names, non-empty points, strictly increasing
time_from_start, full-size finite positions/velocities/accelerations, zero final velocity, not ending in the past,
plus this cell's own rule: every position inside the axis stroke. Sampling: quintic Hermite between points;
before the first point, from the state held when the trajectory arrived.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .trajectory_interpolation import QuinticSpline
from .trajectory_interpolation import quintic_hermite as interpolate

VELOCITY_EPSILON = 1e-12  # m/s, "zero" final velocity


class RejectedTrajectoryError(ValueError):
    """The trajectory is refused as a whole; the message names the value and the rule."""


@dataclass(frozen=True)
class AxisState:
    """Per-axis (3,) position m, velocity m/s, acceleration m/s^2."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def quintic_hermite(start: AxisState, end: AxisState, duration: float, t: float) -> AxisState:
    """Position-velocity-acceleration continuous interpolation over [0, duration] (the planner verifies this one)."""
    position, velocity, acceleration, _ = interpolate(
        start.position, start.velocity, start.acceleration, end.position, end.velocity, end.acceleration, duration, t
    )
    return AxisState(position, velocity, acceleration)


@dataclass(frozen=True)
class JointTrajectory:
    """Validated points in the driver's joint order (k axes: a positioner's 3, or one drive's 1); start_time in s of
    the driver's clock."""

    start_time: float
    times: np.ndarray  # (n,) s from start, strictly increasing
    positions: np.ndarray  # (n, k)
    velocities: np.ndarray
    accelerations: np.ndarray
    state_at_receipt: AxisState
    efforts: np.ndarray | None = None  # (n, 3) N, planned axis forces, interpolated linearly (as jtc does)

    @property
    def end_time(self) -> float:
        return self.start_time + float(self.times[-1])

    def sample(self, now: float) -> AxisState:
        t = now - self.start_time
        if t >= self.times[-1]:
            return AxisState(self.positions[-1], np.zeros_like(self.positions[-1]), np.zeros_like(self.positions[-1]))
        if t < 0.0:
            return self.state_at_receipt
        k = int(np.searchsorted(self.times, t, side="right"))
        if k == 0:
            return quintic_hermite(self.state_at_receipt, self._point(0), float(self.times[0]), t)
        return quintic_hermite(
            self._point(k - 1), self._point(k), self.times[k] - self.times[k - 1], t - self.times[k - 1]
        )

    def kinematics(self, clock: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration, jerk), each (n, 3), at trajectory clock values clock (n,) s; held
        at the first point before the start and at the last after the end."""
        return self.spline.sample(clock - self.start_time)

    @cached_property
    def spline(self) -> QuinticSpline:
        """The points' quintic pieces (coefficients computed once: a drive samples its trajectory every cycle)."""
        return QuinticSpline(self.times, self.positions, self.velocities, self.accelerations)

    def planned_effort(self, now: float) -> np.ndarray | None:
        """(3,) planned axis forces at now (N), or None when the trajectory carries none."""
        if self.efforts is None:
            return None
        t = now - self.start_time
        return np.array([np.interp(t, self.times, self.efforts[:, j]) for j in range(3)])

    def _point(self, k: int) -> AxisState:
        return AxisState(self.positions[k], self.velocities[k], self.accelerations[k])


@dataclass(frozen=True)
class ReceivedTrajectory:
    """A trajectory_msgs/JointTrajectory's content as received, before validation: per point, one value per joint
    in joint_names order (velocities, accelerations, efforts may be empty lists); times in s after stamp."""

    joint_names: list[str]
    stamp: float  # s; 0 = start on receipt
    times: list[float]
    positions: list[list[float]]  # m
    velocities: list[list[float]]  # m/s
    accelerations: list[list[float]]  # m/s^2
    efforts: list[list[float]] | None = None  # N, the planned axis forces


def accept_trajectory(
    received: ReceivedTrajectory,
    expected_joints: list[str],
    stroke: tuple[np.ndarray, np.ndarray],
    now: float,
    state: AxisState,
) -> JointTrajectory:
    """Validate a received trajectory against this driver's joints and stroke (m) and return it in expected_joints
    order, starting now (s) if its stamp is 0; raises RejectedTrajectoryError naming the value and the rule."""
    joint_names, stamp, times = received.joint_names, received.stamp, received.times
    positions, velocities, accelerations = received.positions, received.velocities, received.accelerations
    efforts = received.efforts
    if not joint_names:
        raise RejectedTrajectoryError("joint_names is empty")
    if sorted(joint_names) != sorted(expected_joints) or len(set(joint_names)) != len(joint_names):
        raise RejectedTrajectoryError(
            f"joint_names {list(joint_names)} do not match this driver's joints {expected_joints}"
        )
    if not times:
        raise RejectedTrajectoryError("trajectory has no points")
    order = [joint_names.index(name) for name in expected_joints]
    times_array = np.asarray(times, dtype=float)
    steps = np.diff(times_array)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise RejectedTrajectoryError(
            f"time_from_start must increase strictly: point {k} at {times_array[k]:.6f} s follows {times_array[k - 1]:.6f} s"
        )
    if times_array[0] < 0.0:
        raise RejectedTrajectoryError(f"time_from_start of point 0 is negative ({times_array[0]} s)")
    arrays = {}
    efforts = efforts if efforts is not None else [[]] * len(times)
    for name, values, required in (
        ("positions", positions, True),
        ("velocities", velocities, False),
        ("accelerations", accelerations, False),
        ("efforts", efforts, False),
    ):
        for k, row in enumerate(values):
            if len(row) not in ((3,) if required else (0, 3)):
                raise RejectedTrajectoryError(
                    f"point {k}: {name} has {len(row)} values, expected {len(expected_joints)}"
                )
        if not required and all(len(row) == 0 for row in values):
            arrays[name] = None if name == "efforts" else np.zeros((len(times), 3))
            continue
        if any(len(row) == 0 for row in values):
            raise RejectedTrajectoryError(f"{name} given on some points only")
        array = np.asarray(values, dtype=float)[:, order]
        if not np.all(np.isfinite(array)):
            k, j = np.argwhere(~np.isfinite(array))[0]
            raise RejectedTrajectoryError(f"point {k}: {name}[{expected_joints[j]}] is {array[k, j]}, must be finite")
        arrays[name] = array
    final_velocity = np.abs(arrays["velocities"][-1]).max()
    if final_velocity > VELOCITY_EPSILON:
        raise RejectedTrajectoryError(f"final point velocity {final_velocity:.3g} m/s is not zero")
    low, high = stroke
    outside = (arrays["positions"] < low) | (arrays["positions"] > high)
    if outside.any():
        k, j = np.argwhere(outside)[0]
        raise RejectedTrajectoryError(
            f"point {k}: {expected_joints[j]} position {arrays['positions'][k, j] * 1e3:.3f} mm is outside the stroke "
            f"[{low[j] * 1e3:.3f}, {high[j] * 1e3:.3f}] mm"
        )
    start = now if stamp == 0.0 else stamp
    if start + times_array[-1] < now:
        raise RejectedTrajectoryError(f"trajectory ends {now - start - times_array[-1]:.3f} s in the past")
    return JointTrajectory(
        start, times_array, arrays["positions"], arrays["velocities"], arrays["accelerations"], state, arrays["efforts"]
    )
