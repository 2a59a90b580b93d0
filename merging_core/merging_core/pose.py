"""Part pose: CoM position in the world frame (m) and attitude (scipy Rotation, part frame -> world frame).

The paper's S = (p, ZXZ Euler psi, theta, phi) with R = Rz(psi) Rx(theta) Rz(phi) is kept for the paper's own
forms (merging_core.reference): ZXZ is singular at theta = 0, the operating point of alignment, so nothing is
interpolated in it. The human edges read and write poses through merging_core.human_pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .errors import ErrorCode, PlanningError

QUATERNION_NORM_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Pose:
    """position (3,) in m, world frame; rotation maps part-frame vectors to the world frame."""

    position: np.ndarray
    rotation: Rotation

    @classmethod
    def identity(cls) -> Pose:
        return cls(np.zeros(3), Rotation.identity())

    @classmethod
    def from_position_quaternion(cls, position, quaternion_xyzw, name: str = "pose") -> Pose:
        """Validated: finite position, finite unit quaternion (x, y, z, w)."""
        position = np.asarray(position, dtype=float)
        quaternion = np.asarray(quaternion_xyzw, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise PlanningError(
                ErrorCode.INVALID_POSE, f"{name}.position must be 3 finite numbers (m), got {position.tolist()}"
            )
        if quaternion.shape != (4,) or not np.all(np.isfinite(quaternion)):
            raise PlanningError(
                ErrorCode.INVALID_POSE, f"{name}.orientation must be 4 finite numbers, got {quaternion.tolist()}"
            )
        norm = float(np.linalg.norm(quaternion))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise PlanningError(
                ErrorCode.INVALID_POSE,
                f"{name}.orientation must be a unit quaternion: |q| = {norm:.9g}, allowed 1 +/- {QUATERNION_NORM_TOLERANCE:g}",
            )
        return cls(position, Rotation.from_quat(quaternion / norm))

    @classmethod
    def from_zxz(cls, position, psi: float, theta: float, phi: float) -> Pose:
        """The paper's S: position m, ZXZ Euler angles rad, R = Rz(psi) Rx(theta) Rz(phi)."""
        return cls(np.asarray(position, dtype=float), Rotation.from_euler("ZXZ", [psi, theta, phi]))

    @classmethod
    def from_xyz_angles(cls, position, angles) -> Pose:
        """Small-correction convention: rotations about world x, then y, then z (rad), R = Rz Ry Rx."""
        return cls(np.asarray(position, dtype=float), Rotation.from_euler("xyz", angles))

    @property
    def quaternion(self) -> np.ndarray:
        """(x, y, z, w) with w >= 0."""
        q = self.rotation.as_quat()
        return -q if q[3] < 0 else q

    def distance_to(self, other: Pose) -> tuple[float, float]:
        """(position error m, geodesic attitude error rad)."""
        angle = (self.rotation.inv() * other.rotation).magnitude()
        return float(np.linalg.norm(self.position - other.position)), float(angle)
