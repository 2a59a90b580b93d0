"""Measure-and-correct alignment, ROS-free: what a cell whose geometry differs from its planning model commands to
bring the measured part to its target, and from where it plans.

A move is planned on the planning model from where the axes are (their least-squares pose K on the model) and its
published axis positions keep the axes' own departure from that rigid pose (the offset), so nothing jumps at the
start. After a move the part is measured at M while the axes say K: the cell's error is the world transform
X = K M^-1, and commanding X T brings the part to T (exactly when the error is a rigid transform; the next
measurement corrects the rest)."""

from __future__ import annotations

import math

import numpy as np

from .goal_tolerance import GoalTolerance
from .kinematics import forward_kinematics, inverse_kinematics
from .pose import Pose
from .system_model import Metrology, SystemModel


def axes_pose(model: SystemModel, axis_positions: np.ndarray) -> tuple[Pose, np.ndarray]:
    """The pose K of 12 axis coordinates (m) on model, and the (12,) offset axes - IK(K) (m) a move keeps."""
    axes = np.asarray(axis_positions, dtype=float).reshape(12)
    kinematic = forward_kinematics(model, axes).pose
    return kinematic, axes - inverse_kinematics(model, kinematic)


def commanded_target(kinematic: Pose, measured: Pose, target: Pose) -> Pose:
    """X T with X = K M^-1: the pose to command on the planning model so that the part measured at M while the
    axes said K ends at T."""
    rotation = kinematic.rotation * measured.rotation.inv()
    return Pose(rotation.apply(target.position - measured.position) + kinematic.position, rotation * target.rotation)


def correction_refusal(iteration: int, kinematic: Pose, command: Pose, metrology: Metrology) -> str | None:
    """Why the correction move from kinematic to command is refused (larger than the cell's correction limits: a
    wrong measurement, more likely than a cell that far off), or None."""
    correction, angle = kinematic.distance_to(command)
    if correction <= metrology.correction_limit and angle <= metrology.correction_angle_limit:
        return None
    return (
        f"correction {iteration} of {correction * 1e3:.4f} mm, {math.degrees(angle):.5f} deg exceeds "
        f"the limit {metrology.correction_limit * 1e3:g} mm, "
        f"{math.degrees(metrology.correction_angle_limit):g} deg: a wrong measurement? nothing moved"
    )


def within_tolerance(
    tolerance: GoalTolerance,
    metrology: Metrology,
    position_error: float,
    orientation_error: float,
    position_sigma: float,
    angle_sigma: float,
) -> bool:
    """Whether a measured error (m, rad) is within tolerance with the guard band of its uncertainty (sigma per
    coordinate; the error is a norm over three: guard_band_sigmas x sqrt 3 of it)."""
    guard = metrology.guard_band_sigmas * math.sqrt(3.0)
    return tolerance.holds(position_error + guard * position_sigma, orientation_error + guard * angle_sigma)
