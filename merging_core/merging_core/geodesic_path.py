"""A rest-to-rest task-space path on SE(3): straight CoM line and SO(3) geodesic, parameterised by s in [0, 1].

p(s) = p0 + s (p1 - p0),  R(s) = R0 Exp(s phi) with phi = Log(R0^T R1) (part frame). Every axis then follows
q_i(s) = R(s) r_i + p(s) - base_i, so one shared s(t) keeps the 12 axes on the rigid-body motion exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematics import skew
from .pose import Pose
from .system_model import SystemModel


@dataclass(frozen=True)
class AxisPathDerivatives:
    """Axis coordinates and their s-derivatives on a grid: (n, 12) arrays, m per unit s^k."""

    position: np.ndarray
    first: np.ndarray
    second: np.ndarray
    third: np.ndarray


class GeodesicPath:
    """Path from start to end pose; the part-frame rotation vector phi is constant along it."""

    def __init__(self, model: SystemModel, start: Pose, end: Pose):
        self.model = model
        self.start = start
        self.end = end
        self.translation = end.position - start.position
        self.rotation_vector = (start.rotation.inv() * end.rotation).as_rotvec()
        self.angle = float(np.linalg.norm(self.rotation_vector))
        generator = skew(self.rotation_vector)
        unit = generator / self.angle if self.angle > 0.0 else np.zeros((3, 3))
        start_matrix = start.rotation.as_matrix()
        # Rodrigues: R(s) = R0 (I + sin(s angle) K + (1 - cos(s angle)) K^2) with K = [phi / angle]x.
        self._rodrigues = (start_matrix, start_matrix @ unit, start_matrix @ unit @ unit)
        # Part-frame vectors [phi]x^k r_i (k = 0 to 3) whose world images are the k-th s-derivatives of R(s) r_i.
        arm_derivatives = [model.ball_joints @ np.linalg.matrix_power(generator, k).T for k in (0, 1, 2, 3)]
        self._arm_vectors = np.concatenate(arm_derivatives).T  # (3, 16): kinds 0-3 (position, s-derivatives) x joints

    def rotation_matrices(self, s: np.ndarray) -> np.ndarray:
        """(n, 3, 3) attitudes R(s)."""
        identity, first, second = self._rodrigues
        if self.angle == 0.0:  # a translation
            return np.broadcast_to(identity, (np.size(s), 3, 3))
        angle = np.atleast_1d(s)[:, None, None] * self.angle
        return identity + np.sin(angle) * first + (1.0 - np.cos(angle)) * second

    def positions(self, s: np.ndarray) -> np.ndarray:
        """(n, 3) CoM positions, m."""
        return self.start.position + np.outer(np.atleast_1d(s), self.translation)

    def angular_velocity_direction(self, matrices: np.ndarray) -> np.ndarray:
        """(n, 3) world angular velocity per unit s_dot (rad) at attitudes R(s); times s_ddot: angular acceleration."""
        return matrices @ self.rotation_vector

    def axis_derivatives(self, s: np.ndarray, matrices: np.ndarray | None = None) -> AxisPathDerivatives:
        """Axis coordinates and s-derivatives, analytic; matrices = R(s) when the caller has them."""
        s = np.atleast_1d(s)
        n = len(s)
        offset = np.tile(self.positions(s), 4) - self.model.axis_bases.reshape(12)
        if self.angle == 0.0:  # a translation: every arm keeps the start's attitude, its s-derivatives vanish
            arms = (self.model.ball_joints @ self._rodrigues[0].T).reshape(12)
            first = np.tile(self.translation, (n, 4))
            return AxisPathDerivatives(arms + offset, first, np.zeros((n, 12)), np.zeros((n, 12)))
        matrices = self.rotation_matrices(s) if matrices is None else matrices
        # the world images R(s) v of the arms and of their three s-derivative vectors, in one batched product laid
        # out as (n, 4 kinds, 4 joints x 3): v^T R^T for the 16 part-frame vectors at each sample
        images = (self._arm_vectors.T @ np.swapaxes(matrices, 1, 2)).reshape(n, 4, 12)
        position, first, second, third = (images[:, kind] for kind in range(4))
        return AxisPathDerivatives(position + offset, first + np.tile(self.translation, 4), second, third)

    def derivative_bounds(self, samples: int = 513) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(12,) upper bounds of |q'|, |q''|, |q'''| over all s in [0, 1] (grid maxima plus the Lipschitz gap)."""
        grid = np.linspace(0.0, 1.0, samples)
        derivatives = self.axis_derivatives(grid)
        half_step = 0.5 / (samples - 1)
        arm = float(np.linalg.norm(self.model.ball_joints, axis=1).max())
        fourth = self.angle**4 * arm
        d3 = np.abs(derivatives.third).max(axis=0) + fourth * half_step
        d2 = np.abs(derivatives.second).max(axis=0) + d3 * half_step
        d1 = np.abs(derivatives.first).max(axis=0) + d2 * half_step
        return d1, d2, d3
