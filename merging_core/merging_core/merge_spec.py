"""What to merge, in SI, and its validation (every error names the value and the rule)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import ErrorCode, PlanningError
from .pose import Pose

PROFILES = ("quintic", "time_optimal")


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


def validate(spec: MergeSpec) -> np.ndarray | None:
    """The unit docking axis, or None without a docking phase; raises PlanningError."""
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
