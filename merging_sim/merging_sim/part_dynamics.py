"""The simulated part: a rigid body on four compliant ball joints, ROS-free, SI units, world frame.

Each joint is a spring-damper per axis between the positioner tip and the ball-joint centre on the part:
f_i = f0_i + k (tip_i - b_i) + c (tip_dot_i - b_dot_i), the force on the part. f0_i is the gravity preload: the
minimum-norm share of the part's weight at its current attitude, so a perfectly synchronous cell holds the part
exactly on the planned pose with no internal force (for any slider masses), and any mismatch between the 12 axes
shows up as internal force, as on a real cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.spatial.transform import Rotation

from merging_core.dynamics import (
    min_norm_axis_forces,
    null_space_projector,
    part_wrench,
    structure_matrix,
)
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


SCALAR, VECTOR, MATRIX, TIPS = numba.float64, numba.float64[::1], numba.float64[:, ::1], numba.float64[:, :, ::1]


# compiled when this module is first imported, then loaded from numba's cache beside it (the build imports it once)
@numba.njit(
    (TIPS, TIPS, SCALAR, VECTOR, MATRIX, VECTOR, VECTOR, MATRIX, MATRIX, MATRIX, SCALAR, VECTOR, SCALAR, SCALAR),
    cache=True,
    nogil=True,
)
def integrate(
    tips,
    tip_velocities,
    step,
    position,
    rotation,
    velocity,
    angular_velocity,
    preload,
    ball_joints,
    inertia,
    mass,
    gravity,
    stiffness,
    damping,
):
    """Semi-implicit Euler over len(tips) sub-steps of step s: tips (n, 4, 3) m and their velocities (n, 4, 3) m/s
    during each; the part's CoM position m, attitude matrix, CoM velocity m/s and angular velocity rad/s (world)
    at the start; preload (4, 3) N, ball_joints (4, 3) m and inertia (3, 3) kg m^2 in the part frame, mass kg,
    gravity m/s^2, the joints' stiffness N/m and damping N s/m. Returns the state at the end and the joint forces
    on the part (4, 3) N summed over the sub-steps. Compiled (numba, cached on disk): the numpy version of this
    loop made ~40 small-array calls per 1 ms sub-step (1.1 ms per 10 sub-steps alone, 0.05 ms compiled)."""
    total = np.zeros((4, 3))
    for n in range(tips.shape[0]):
        arms = ball_joints @ rotation.T
        forces = np.empty((4, 3))
        torque = np.zeros(3)
        net_force = np.zeros(3)
        for i in range(4):
            joint_velocity = velocity + np.cross(angular_velocity, arms[i])
            force = (
                preload[i]
                + stiffness * (tips[n, i] - arms[i] - position)
                + damping * (tip_velocities[n, i] - joint_velocity)
            )
            forces[i] = force
            torque += np.cross(arms[i], force)
            net_force += force
        total += forces
        world_inertia = rotation @ inertia @ rotation.T
        torque -= np.cross(angular_velocity, world_inertia @ angular_velocity)
        velocity = velocity + step * (gravity + net_force / mass)
        angular_velocity = angular_velocity + step * np.linalg.solve(world_inertia, torque)
        position = position + step * velocity
        rotation_vector = angular_velocity * step
        angle = np.sqrt(rotation_vector @ rotation_vector)
        if angle > 0.0:  # Rodrigues' formula
            x, y, z = rotation_vector / angle
            unit = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            rotation = (np.eye(3) + np.sin(angle) * unit + (1.0 - np.cos(angle)) * (unit @ unit)) @ rotation
    return position, rotation, velocity, angular_velocity, total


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
        arrays = (
            tips,
            tip_velocities,
            state.position,
            state.rotation,
            state.velocity,
            state.angular_velocity,
            preload,
            model.ball_joints,
            model.part_inertia,
        )
        tips, tip_velocities, position, rotation, velocity, angular_velocity, preload, joints, inertia = (
            np.ascontiguousarray(array, dtype=float) for array in arrays
        )
        state.position, state.rotation, state.velocity, state.angular_velocity, total = integrate(
            tips,
            tip_velocities,
            float(step),
            position,
            rotation,
            velocity,
            angular_velocity,
            preload,
            joints,
            inertia,
            float(model.part_mass),
            np.ascontiguousarray(model.gravity, dtype=float),
            float(self.stiffness),
            float(self.damping),
        )
        self.joint_forces = total / len(tips)

    def internal_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(12,) axis-force view of the joint forces split into the part that moves the part (minimum-norm for the
        same net wrench) and the internal part (null space of W, self-cancelling), N."""
        structure = structure_matrix(self.model, self.state.rotation)[0]
        forces = self.joint_forces.reshape(12)
        internal = null_space_projector(structure) @ forces
        return forces - internal, internal
