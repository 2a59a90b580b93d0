"""The simulated part: a rigid body on four compliant ball joints, ROS-free, SI units, world frame.

Each joint is a spring-damper per axis between the positioner tip and the ball-joint centre on the part:
f_i = f0_i + k (tip_i - b_i) + c (tip_dot_i - b_dot_i), the force on the part. f0_i is the gravity preload: the
minimum-norm share of the part's weight at its current attitude, so a perfectly synchronous cell holds the part
exactly on the planned pose with no internal force (for any slider masses), and any mismatch between the 12 axes
shows up as internal force, as on a real cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from merging_core.dynamics import (
    min_norm_axis_forces,
    null_space_projector,
    part_wrench,
    structure_matrix,
)
from merging_core.kinematics import lever_arms
from merging_core.pose import Pose
from merging_core.system_model import SystemModel


@dataclass
class PartState:
    """CoM position m, attitude matrix, CoM velocity m/s, angular velocity rad/s (world)."""

    position: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray

    @property
    def pose(self) -> Pose:
        return Pose(self.position.copy(), Rotation.from_matrix(self.rotation))


def static_preload(model: SystemModel, rotation: np.ndarray) -> np.ndarray:
    """(4, 3) ball-joint forces on the part that hold it at rest at attitude rotation (3, 3): the minimum-norm
    share W^+ P_part of its weight, N (no internal force)."""
    zero = np.zeros((1, 3))
    wrench = part_wrench(model, rotation, zero, zero, zero)
    return min_norm_axis_forces(structure_matrix(model, rotation), wrench).reshape(4, 3)


MAX_STEP = 5e-3  # s, longest integration sub-step
# rad of the stiffest mode per sub-step: semi-implicit Euler with the explicit damping term (damping ratio 0.7) is
# stable below ~1
STABLE_PHASE = 0.5


class CompliantPart:
    """Integrates the part (semi-implicit Euler, fixed step) under gravity and the four joint forces."""

    def __init__(self, model: SystemModel, initial: Pose, stiffness: float = 1e7, damping_ratio: float = 0.7):
        self.model = model
        self.stiffness = stiffness
        self.damping = 2.0 * damping_ratio * np.sqrt(stiffness * model.part_mass / 4.0)
        self.state = PartState(initial.position.copy(), initial.rotation.as_matrix(), np.zeros(3), np.zeros(3))
        self.joint_forces = static_preload(model, self.state.rotation)
        self.max_step = min(MAX_STEP, STABLE_PHASE / self.natural_frequency())  # s

    def ball_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """(4, 3) world positions m and velocities m/s of the ball-joint centres on the part."""
        arms = lever_arms(self.model, self.state.rotation)[0]
        return arms + self.state.position, self.state.velocity + np.cross(self.state.angular_velocity, arms)

    def forces(self, tips: np.ndarray, tip_velocities: np.ndarray, preload: np.ndarray) -> np.ndarray:
        """(4, 3) force on the part at each joint for tip positions m and velocities m/s (world) and the static
        preload (4, 3) N at the current attitude."""
        joints, joint_velocities = self.ball_joints()
        return preload + self.stiffness * (tips - joints) + self.damping * (tip_velocities - joint_velocities)

    def natural_frequency(self) -> float:
        """rad/s, the highest of the part's six modes on the joint springs (M^-1 K, K = k W W^T) at its attitude."""
        structure = structure_matrix(self.model, self.state.rotation)[0]
        inertia = self.state.rotation @ self.model.part_inertia @ self.state.rotation.T
        mass = np.zeros((6, 6))
        mass[:3, :3], mass[3:, 3:] = self.model.part_mass * np.eye(3), inertia
        return float(
            np.sqrt(np.linalg.eigvals(np.linalg.solve(mass, self.stiffness * structure @ structure.T)).real.max())
        )

    def step(self, tips: np.ndarray, tip_velocities: np.ndarray, duration: float) -> None:
        """Advance by duration s with the tips moving linearly at tip_velocities from tips, in sub-steps short
        enough for the stiffest mode (STABLE_PHASE rad of it each)."""
        steps = max(1, int(np.ceil(duration / self.max_step)))
        h = duration / steps
        model, state = self.model, self.state
        preload = static_preload(model, state.rotation)  # the attitude changes by microradians within a step
        for k in range(steps):
            forces = self.forces(tips + tip_velocities * (k * h), tip_velocities, preload)
            arms = lever_arms(model, state.rotation)[0]
            inertia = state.rotation @ model.part_inertia @ state.rotation.T
            torque = np.cross(arms, forces).sum(axis=0) - np.cross(
                state.angular_velocity, inertia @ state.angular_velocity
            )
            state.velocity = state.velocity + h * (model.gravity + forces.sum(axis=0) / model.part_mass)
            state.angular_velocity = state.angular_velocity + h * np.linalg.solve(inertia, torque)
            state.position = state.position + h * state.velocity
            state.rotation = Rotation.from_rotvec(state.angular_velocity * h).as_matrix() @ state.rotation
        self.joint_forces = forces

    def internal_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(12,) axis-force view of the joint forces split into the part that moves the part (minimum-norm for the
        same net wrench) and the internal part (null space of W, self-cancelling), N."""
        structure = structure_matrix(self.model, self.state.rotation)[0]
        forces = self.joint_forces.reshape(12)
        internal = null_space_projector(structure) @ forces
        return forces - internal, internal
