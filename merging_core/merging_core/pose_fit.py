"""The part's pose from measured reflector targets, ROS-free: a weighted least-squares rigid transform (targets in
the part frame, m -> measured points in the world frame, m), outliers rejected one at a time, residuals per target
and the pose's covariance from the measurement noise.

Weights are 1/sigma^2 of each point (isotropic, m). The covariance is (sum J^T W J)^-1 for the perturbation
(dp, dtheta): the CoM displaced by dp (m, world) and the part rotated by dtheta (rad, world axes) about its CoM,
as geometry_msgs/PoseWithCovariance orders it (x, y, z, rotation about x, y, z).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .kinematics import skew
from .pose import Pose

MIN_TARGETS = 4  # a rigid fit with outlier rejection needs at least this many targets
OUTLIER_THRESHOLD = 5.0  # a target whose residual exceeds this many sigma is rejected (one at a time, worst first)


class PoseFitError(ValueError):
    """Too few targets to fit (the message names them and the minimum)."""


@dataclass(frozen=True)
class PoseFit:
    pose: Pose
    covariance: np.ndarray  # (6, 6): x, y, z (m), rotation about x, y, z (rad)
    names: tuple[str, ...]  # the targets used
    residuals: np.ndarray  # (len(names), 3) m: measured - fitted, world frame
    rejected: tuple[str, ...]  # outliers

    @property
    def position_sigma(self) -> float:
        """m: the RMS of the position's standard deviations (sqrt of the trace of its covariance / 3)."""
        return float(np.sqrt(np.trace(self.covariance[:3, :3]) / 3.0))

    @property
    def angle_sigma(self) -> float:
        """rad: the same for the attitude."""
        return float(np.sqrt(np.trace(self.covariance[3:, 3:]) / 3.0))


def _fit(model_points: np.ndarray, measured: np.ndarray, weights: np.ndarray) -> Pose:
    centre_model = np.average(model_points, axis=0, weights=weights)
    centre_measured = np.average(measured, axis=0, weights=weights)
    if len(model_points) >= 2:
        rotation, _ = Rotation.align_vectors(measured - centre_measured, model_points - centre_model, weights=weights)
    else:
        rotation = Rotation.identity()
    return Pose(centre_measured - rotation.apply(centre_model), rotation)


def covariance(pose: Pose, model_points: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """(6, 6) covariance of the fitted pose for independent isotropic point noise sigma (m, per point)."""
    information = np.zeros((6, 6))
    for arm, s in zip(pose.rotation.apply(model_points), sigma, strict=True):
        jacobian = np.hstack([np.eye(3), -skew(arm)])
        information += jacobian.T @ jacobian / s**2
    return np.linalg.inv(information)


def fit_pose(
    names: list[str],
    model_points: np.ndarray,
    measured: np.ndarray,
    sigma: np.ndarray,
    min_targets: int = MIN_TARGETS,
    outlier_threshold: float = OUTLIER_THRESHOLD,
) -> PoseFit:
    """The part pose from targets names at model_points (n, 3, part frame) measured at measured (n, 3, world) with
    noise sigma (n,) m; the worst target beyond outlier_threshold sigma is rejected and the rest refitted while more
    than min_targets remain. PoseFitError when fewer than min_targets are given."""
    if len(names) < min_targets:
        raise PoseFitError(
            f"{len(names)} fresh target(s) ({', '.join(names) or 'none'}): at least {min_targets} are needed"
        )
    keep = np.ones(len(names), dtype=bool)
    model_points, measured, sigma = (np.asarray(x, dtype=float) for x in (model_points, measured, sigma))
    while True:
        pose = _fit(model_points[keep], measured[keep], 1.0 / sigma[keep] ** 2)
        residuals = measured - (pose.rotation.apply(model_points) + pose.position)
        normalised = np.where(keep, np.linalg.norm(residuals, axis=1) / sigma, -np.inf)
        worst = int(np.argmax(normalised))
        if normalised[worst] <= outlier_threshold or keep.sum() <= min_targets:
            break
        keep[worst] = False
    used = tuple(name for name, k in zip(names, keep, strict=True) if k)
    return PoseFit(
        pose,
        covariance(pose, model_points[keep], sigma[keep]),
        used,
        residuals[keep],
        tuple(name for name, k in zip(names, keep, strict=True) if not k),
    )
