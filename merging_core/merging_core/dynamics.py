"""Newton-Euler dynamics of part and sliders (Du & Zou eq. 6-11), world frame, SI units, batched over samples.

Part:    m_p a - m_p g = sum f_i,   I_w alpha + omega x I_w omega = sum rho_i x f_i,   rho_i = R r_i, I_w = R I_p R^T
         i.e. P_part = W f with W = [I3 ... I3; [rho_1]x ... [rho_4]x] (6 x 12), f the ball-joint forces on the part
Sliders: F_i = M_i q_ddot_i + f_i - m_iz g = f_i + L_i   (eq. 8)
The ball joints carry the part's wrench, f = W^+ P_part (minimum norm; W^+ = W^T (W W^T)^-1) plus any internal force
in null(W); each slider's load L_i stays on its own axis. The paper writes the moment rows in the part frame
([r_i]x R^-1); that is the same equations premultiplied by blockdiag(I, R^T), so the solution set, its
minimum-norm element and its null space are the same.
"""

from __future__ import annotations

import functools

import numpy as np

from .kinematics import lever_arms
from .system_model import Positioner, SystemModel


def structure_matrix(model: SystemModel, rotation_matrices: np.ndarray) -> np.ndarray:
    """(n, 6, 12) W for (3, 3) or (n, 3, 3) attitude matrices."""
    return _structure(lever_arms(model, rotation_matrices))


def _structure(arms: np.ndarray) -> np.ndarray:
    """(n, 6, 12) W of (n, 4, 3) lever arms (m, world)."""
    n = arms.shape[0]
    matrix = np.zeros((n, 6, 12))
    x, y, z = arms[..., 0], arms[..., 1], arms[..., 2]
    columns = 3 * np.arange(4)
    matrix[:, 0, columns] = matrix[:, 1, columns + 1] = matrix[:, 2, columns + 2] = 1.0
    # moment rows: [rho_i]x = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    matrix[:, 3, columns + 1], matrix[:, 3, columns + 2] = -z, y
    matrix[:, 4, columns], matrix[:, 4, columns + 2] = z, -x
    matrix[:, 5, columns], matrix[:, 5, columns + 1] = -y, x
    return matrix


@functools.lru_cache(maxsize=64)
def _part_frame_pseudo_inverse(ball_joints: bytes) -> np.ndarray:
    """(12, 6) W0^+ = W0^T (W0 W0^T)^-1 for the ball joints (4, 3) m in the part frame (float64 bytes): a cell's
    constant, computed once."""
    w0 = _structure(np.frombuffer(ball_joints).reshape(1, 4, 3))[0]
    pseudo_inverse = w0.T @ np.linalg.solve(w0 @ w0.T, np.eye(6))
    pseudo_inverse.setflags(write=False)  # shared by every caller
    return pseudo_inverse


def slider_load(positioner: Positioner, gravity: np.ndarray, axis_accelerations: np.ndarray) -> np.ndarray:
    """(..., 3) M_i q_ddot_i - m_iz g: what one positioner's drives spend on its own sliders, N (x carries y
    carries z: slider_mass_matrix), from its (..., 3) axis accelerations (m/s^2) and gravity (3,) m/s^2."""
    masses = np.diag(positioner.slider_mass_matrix)
    return masses * np.asarray(axis_accelerations, dtype=float) - positioner.axes[2].slider_mass * np.asarray(gravity)


def slider_loads(model: SystemModel, axis_accelerations: np.ndarray, gravity: bool = True) -> np.ndarray:
    """(n, 4, 3) slider_load of every positioner from (n, 12) axis accelerations (without gravity if not gravity)."""
    accelerations = np.asarray(axis_accelerations, dtype=float).reshape(-1, 4, 3)
    g = model.gravity if gravity else np.zeros(3)
    return np.stack([slider_load(p, g, accelerations[:, i]) for i, p in enumerate(model.positioners)], axis=1)


def part_wrench(
    model: SystemModel,
    rotation_matrices: np.ndarray,
    com_acceleration: np.ndarray,
    angular_velocity: np.ndarray,
    angular_acceleration: np.ndarray,
    gravity: bool = True,
) -> np.ndarray:
    """(n, 6) P_part: force (N) and moment about the CoM (N m) the four ball joints must apply to the part, world
    frame (Newton-Euler of the part alone; the sliders' loads never reach it): part_frame_wrench turned by R."""
    matrices = np.reshape(rotation_matrices, (-1, 3, 3))
    part = part_frame_wrench(model, matrices, com_acceleration, angular_velocity, angular_acceleration, gravity)
    return np.concatenate([(matrices @ part[:, k : k + 3, None])[..., 0] for k in (0, 3)], axis=1)


def part_frame_wrench(
    model: SystemModel,
    rotation_matrices: np.ndarray,
    com_acceleration: np.ndarray,
    angular_velocity: np.ndarray,
    angular_acceleration: np.ndarray,
    gravity: bool = True,
) -> np.ndarray:
    """(n, 6) P_part in the part's own frame, from world (n or 1, 3) CoM acceleration (m/s^2), angular velocity
    (rad/s) and acceleration (rad/s^2) at (n or 1, 3, 3) attitudes: R^T m (a - g) and I_p alpha_p + omega_p x I_p
    omega_p with omega_p = R^T omega, where the inertia is the constant I_p."""
    matrices = np.reshape(rotation_matrices, (-1, 3, 3))
    force = model.part_mass * np.atleast_2d(com_acceleration)
    if gravity:
        force = force - model.part_mass * model.gravity
    omega, alpha = (_to_part_frame(np.atleast_2d(x), matrices) for x in (angular_velocity, angular_acceleration))
    inertia = model.part_inertia
    moment = alpha @ inertia.T + np.cross(omega, omega @ inertia.T)
    return np.concatenate(np.broadcast_arrays(_to_part_frame(force, matrices), moment), axis=1)


def axis_forces(
    model: SystemModel,
    rotation_matrices: np.ndarray,
    com_acceleration: np.ndarray,
    angular_velocity: np.ndarray,
    angular_acceleration: np.ndarray,
    axis_accelerations: np.ndarray,
    gravity: bool = True,
) -> np.ndarray:
    """(n, 12) axis drive forces F = W^+ P_part + L, N: the minimum-norm ball-joint forces for the part's wrench
    plus each slider's own weight and inertia on its own axis (eq. 8). Distributing L through W^+ instead would
    add a false internal force (I - W^+ W)(-L) whenever the slider masses differ."""
    matrices = np.reshape(rotation_matrices, (-1, 3, 3))
    if len(matrices) > 1 and np.array_equal(matrices, np.broadcast_to(matrices[0], matrices.shape)):
        matrices = matrices[:1]  # one attitude (a translation): one rotation for every sample
    part = part_frame_wrench(model, matrices, com_acceleration, angular_velocity, angular_acceleration, gravity)
    loads = slider_loads(model, axis_accelerations, gravity).reshape(-1, 12)
    return _joint_forces(model, matrices, part) + loads


def _to_part_frame(vectors: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    """(n, 3) R^T x for (n or 1, 3) world vectors x and (n or 1, 3, 3) attitudes (as row vectors: x^T R)."""
    return (vectors[:, None, :] @ matrices)[:, 0]


def min_norm_axis_forces(model: SystemModel, rotation_matrices: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """(n, 12) F = W^+ P (eq. 11 with the right pseudo-inverse W^+ = W^T (W W^T)^-1 of the 6 x 12 W), for (3, 3),
    (1, 3, 3) or (n, 3, 3) attitudes and (n, 6) P (world frame)."""
    matrices = np.reshape(rotation_matrices, (-1, 3, 3))
    wrench = np.atleast_2d(wrench)
    part_frame = np.concatenate([_to_part_frame(wrench[:, :3], matrices), _to_part_frame(wrench[:, 3:], matrices)], 1)
    return _joint_forces(model, matrices, part_frame)


def _joint_forces(model: SystemModel, matrices: np.ndarray, part_frame_wrench: np.ndarray) -> np.ndarray:
    """(n, 12) world W^+ P from P in the part frame ((n, 6)) at (n or 1, 3, 3) attitudes.

    Every arm is R r_i and [R r]x = R [r]x R^T, so W(R) = diag(R, R) W0 diag(R, R, R, R)^T with W0 = W(I), and
    W(R)^+ = diag(R, R, R, R) W0^+ diag(R, R)^T: the wrench in the part frame, one constant (12, 6) W0^+ for every
    sample, the joint forces turned back. W0^+ solves the 6 x 6 SPD system W0 W0^T by pivoted LU instead of forming
    an inverse; its condition number is cond(W)^2, about 10 for a cell whose ball joints span a few metres.
    """
    pseudo_inverse = _part_frame_pseudo_inverse(np.ascontiguousarray(model.ball_joints, dtype=float).tobytes())
    n = len(part_frame_wrench)
    joint_forces = (part_frame_wrench @ pseudo_inverse.T).reshape(n, 4, 3)
    return (joint_forces @ np.swapaxes(matrices, 1, 2)).reshape(n, 12)


def null_space_basis(structure: np.ndarray) -> np.ndarray:
    """(12, 6) orthonormal basis of the internal forces: W N = 0, for one (6, 12) W."""
    _, _, vt = np.linalg.svd(structure)
    return vt[6:].T


def null_space_projector(structure: np.ndarray) -> np.ndarray:
    """(12, 12) I - W^+ W of eq. 10, for one (6, 12) W."""
    basis = null_space_basis(structure)
    return basis @ basis.T


def ball_joint_forces(model: SystemModel, axis_forces: np.ndarray, axis_accelerations: np.ndarray) -> np.ndarray:
    """(n, 4, 3) force on the part at each ball joint, N: f_i = F_i - (M_i q_ddot_i - m_iz g)."""
    return np.asarray(axis_forces).reshape(-1, 4, 3) - slider_loads(model, axis_accelerations)
