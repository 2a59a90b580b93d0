"""Kinematics of the 4 x 3-axis cell (Du & Zou eq. 1-5).

Axis coordinates are q_i - base_i with q_i = R r_i + p (eq. 1), base_i = the ball joint's world position at the
nominal pose, so all 12 coordinates are 0 there. Order of 12-vectors: positioner_1_x ... positioner_4_z. SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .pose import Pose
from .system_model import SystemModel


def skew(vector: np.ndarray) -> np.ndarray:
    """[v]x with [v]x w = v x w; works on (..., 3) arrays."""
    vector = np.asarray(vector, dtype=float)
    x, y, z = vector[..., 0], vector[..., 1], vector[..., 2]
    zero = np.zeros_like(x)
    return np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)],
        axis=-2,
    )


def lever_arms(model: SystemModel, rotation_matrices: np.ndarray) -> np.ndarray:
    """(n, 4, 3) world vectors from the CoM to each ball joint, m, for (3, 3) or (n, 3, 3) attitude matrices."""
    return np.swapaxes(np.reshape(rotation_matrices, (-1, 3, 3)) @ model.ball_joints.T, 1, 2)


def ball_joint_positions(model: SystemModel, pose: Pose) -> np.ndarray:
    """(4, 3) ball-joint centres in the world frame, m (eq. 1)."""
    return pose.rotation.apply(model.ball_joints) + pose.position


def inverse_kinematics(model: SystemModel, pose: Pose) -> np.ndarray:
    """(12,) axis coordinates, m."""
    return (ball_joint_positions(model, pose) - model.axis_bases).reshape(12)


def twist_jacobian(model: SystemModel, rotation: Rotation) -> np.ndarray:
    """(12, 6) map from the part twist (v of the CoM m/s, omega rad/s, both world) to axis velocities (eq. 2)."""
    lever_arms = rotation.apply(model.ball_joints)
    jacobian = np.zeros((12, 6))
    for i, arm in enumerate(lever_arms):
        jacobian[3 * i : 3 * i + 3, :3] = np.eye(3)
        jacobian[3 * i : 3 * i + 3, 3:] = -skew(arm)
    return jacobian


@dataclass(frozen=True)
class ForwardKinematicsResult:
    """Best rigid pose for 12 measured axis coordinates; residual_rms (m) measures their rigid-body inconsistency."""

    pose: Pose
    residual_rms: float
    residuals: np.ndarray


def forward_kinematics(model: SystemModel, axis_positions: np.ndarray) -> ForwardKinematicsResult:
    """Least-squares pose (Kabsch) from (12,) axis coordinates, m."""
    measured = np.asarray(axis_positions, dtype=float).reshape(4, 3) + model.axis_bases
    ball_joints = model.ball_joints
    measured_centroid, model_centroid = measured.mean(axis=0), ball_joints.mean(axis=0)
    rotation, _ = Rotation.align_vectors(measured - measured_centroid, ball_joints - model_centroid)
    position = measured_centroid - rotation.apply(model_centroid)
    pose = Pose(position, rotation)
    residuals = measured - ball_joint_positions(model, pose)
    return ForwardKinematicsResult(pose, float(np.sqrt(np.mean(np.sum(residuals**2, axis=1)))), residuals)
