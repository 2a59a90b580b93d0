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
from merging_core.kinematics import lever_arms, skew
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
    return min_norm_axis_forces(model, rotation, wrench).reshape(4, 3)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (3) of broadcastable arrays (numpy's cross costs ~10 us of axis handling per call,
    and the part's step runs at 1 kHz)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def rotation_step(rotation_vector: np.ndarray) -> np.ndarray:
    """(3, 3) the rotation by rotation_vector (rad), Rodrigues' formula: scipy's Rotation costs ~20 us per call,
    at 1 kHz a tenth of the step."""
    angle = float(np.linalg.norm(rotation_vector))
    if angle == 0.0:
        return np.eye(3)
    unit = skew(rotation_vector / angle)
    return np.eye(3) + np.sin(angle) * unit + (1.0 - np.cos(angle)) * (unit @ unit)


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

    def natural_frequency(self) -> float:
        """rad/s, the highest of the part's six modes on the joint springs (M^-1 K, K = k W W^T) at its attitude."""
        structure = structure_matrix(self.model, self.state.rotation)[0]
        inertia = self.state.rotation @ self.model.part_inertia @ self.state.rotation.T
        mass = np.zeros((6, 6))
        mass[:3, :3], mass[3:, 3:] = self.model.part_mass * np.eye(3), inertia
        return float(
            np.sqrt(np.linalg.eigvals(np.linalg.solve(mass, self.stiffness * structure @ structure.T)).real.max())
        )

    def step(self, tips: np.ndarray, tip_velocities: np.ndarray, step: float) -> None:
        """Advance by len(tips) sub-steps of step s (at most max_step), the tips at (n, 4, 3) m with velocities
        (n, 4, 3) m/s during each. joint_forces becomes the mean force of the interval, so that the part's
        momentum changes by exactly (mean force + m g) x duration (semi-implicit Euler)."""
        model, state = self.model, self.state
        preload = static_preload(model, state.rotation)  # the attitude changes by microradians within a step
        total = np.zeros((4, 3))
        stiffness, damping, mass = self.stiffness, self.damping, model.part_mass
        for tip, tip_velocity in zip(tips, tip_velocities, strict=True):
            arms = lever_arms(model, state.rotation)[0]
            joint_velocities = state.velocity + cross(state.angular_velocity, arms)
            forces = preload + stiffness * (tip - arms - state.position) + damping * (tip_velocity - joint_velocities)
            total += forces
            inertia = state.rotation @ model.part_inertia @ state.rotation.T
            omega = state.angular_velocity
            torque = cross(arms, forces).sum(axis=0) - cross(omega, inertia @ omega)
            state.velocity = state.velocity + step * (model.gravity + forces.sum(axis=0) / mass)
            state.angular_velocity = omega + step * np.linalg.solve(inertia, torque)
            state.position = state.position + step * state.velocity
            state.rotation = rotation_step(state.angular_velocity * step) @ state.rotation
        self.joint_forces = total / len(tips)

    def internal_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(12,) axis-force view of the joint forces split into the part that moves the part (minimum-norm for the
        same net wrench) and the internal part (null space of W, self-cancelling), N."""
        structure = structure_matrix(self.model, self.state.rotation)[0]
        forces = self.joint_forces.reshape(12)
        internal = null_space_projector(structure) @ forces
        return forces - internal, internal
