"""The paper's kinematics in its own coordinates S = (p, psi theta phi ZXZ) (Du & Zou eq. 3-5), as a reference.

The runtime core works with twists (kinematics.twist_jacobian), which has no singularity; the ZXZ form is
singular at theta = 0 (psi and phi turn about the same axis), which tests show against this module. SI units.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from merging_core.kinematics import skew
from merging_core.system_model import SystemModel


def _zxz_rotation_derivatives(psi: float, theta: float, phi: float):
    """R and its first and second partial derivatives with respect to (psi, theta, phi)."""
    k_z, k_x = skew(np.array([0.0, 0.0, 1.0])), skew(np.array([1.0, 0.0, 0.0]))
    r_psi = Rotation.from_euler("z", psi).as_matrix()
    r_theta = Rotation.from_euler("x", theta).as_matrix()
    r_phi = Rotation.from_euler("z", phi).as_matrix()
    factors = [(r_psi, k_z), (r_theta, k_x), (r_phi, k_z)]

    def product(orders):
        matrix = np.eye(3)
        for (rotation, generator), order in zip(factors, orders, strict=True):
            matrix = matrix @ np.linalg.matrix_power(generator, order) @ rotation
        return matrix

    first = [product([1 if j == k else 0 for j in range(3)]) for k in range(3)]
    second = [[product([(j == k) + (j == m) for j in range(3)]) for m in range(3)] for k in range(3)]
    return product([0, 0, 0]), first, second


def zxz_jacobian(model: SystemModel, pose_s: np.ndarray) -> np.ndarray:
    """(12, 6) J with q_dot = J S_dot for the paper's S = (p m, psi theta phi rad) (eq. 3, as a forward map)."""
    _, first, _ = _zxz_rotation_derivatives(*pose_s[3:])
    jacobian = np.zeros((12, 6))
    for i, r_i in enumerate(model.ball_joints):
        jacobian[3 * i : 3 * i + 3, :3] = np.eye(3)
        for k in range(3):
            jacobian[3 * i : 3 * i + 3, 3 + k] = first[k] @ r_i
    return jacobian


def zxz_hessian(model: SystemModel, pose_s: np.ndarray) -> np.ndarray:
    """(12, 6, 6) H with q_ddot = J S_ddot + S_dot^T H S_dot (eq. 4-5); the translation block is zero."""
    _, _, second = _zxz_rotation_derivatives(*pose_s[3:])
    hessian = np.zeros((12, 6, 6))
    for i, r_i in enumerate(model.ball_joints):
        for k in range(3):
            for m in range(3):
                hessian[3 * i : 3 * i + 3, 3 + k, 3 + m] = second[k][m] @ r_i
    return hessian
