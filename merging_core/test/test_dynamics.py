import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from merging_core.dynamics import (
    axis_forces,
    ball_joint_forces,
    min_norm_axis_forces,
    null_space_basis,
    null_space_projector,
    part_wrench,
    structure_matrix,
)
from merging_core.errors import PlanningError
from merging_core.kinematics import twist_jacobian
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.reference.force_distribution import (
    distribute_forces,
    minimize_paper_objective,
    paper_objective,
)
from tests.cells import cells

vec = st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array)
rotvec = st.tuples(*[st.floats(-0.05, 0.05)] * 3).map(np.array)


def random_state(model, rv, a, w, alpha, scale):
    rotation = Rotation.from_rotvec(rv).as_matrix()
    wrench = part_wrench(model, rotation, a * 0.01 * scale, w * 0.01, alpha * 0.001)
    return rotation, structure_matrix(model, rotation), wrench


@settings(max_examples=60)
@given(rotvec, vec, vec, vec, st.floats(0.5, 2.0))
def test_min_norm_solution_solves_and_matches_svd_pseudo_inverse(model, rv, a, w, alpha, k):
    rotation, structure, wrench = random_state(model, rv, a, w, alpha, k)
    forces = min_norm_axis_forces(model, rotation, wrench)
    assert np.abs(np.einsum("nij,nj->ni", structure, forces) - wrench).max() < 1e-8
    np.testing.assert_allclose(forces[0], np.linalg.pinv(structure[0]) @ wrench[0], atol=1e-7)


@settings(max_examples=60)
@given(rotvec, st.lists(st.floats(-1e4, 1e4), min_size=12, max_size=12).map(np.array))
def test_null_space_forces_leave_the_wrench_unchanged(model, rv, epsilon):
    structure = structure_matrix(model, Rotation.from_rotvec(rv).as_matrix())[0]
    internal = null_space_projector(structure) @ epsilon
    assert np.abs(structure @ internal).max() < 1e-7
    basis = null_space_basis(structure)
    assert basis.shape == (12, 6)
    np.testing.assert_allclose(
        null_space_projector(structure), np.eye(12) - np.linalg.pinv(structure) @ structure, atol=1e-12
    )


def test_paper_left_inverse_does_not_exist(model):
    structure = structure_matrix(model, np.eye(3))[0]
    assert np.linalg.matrix_rank(structure.T @ structure) == 6  # 12 x 12 of rank 6: (W^T W)^-1 is singular


def test_static_load_of_the_default_scenario(model):
    rotation = np.eye(3)
    zero = np.zeros((1, 3))
    forces = axis_forces(model, rotation, zero, zero, zero, np.zeros((1, 12)))[0].reshape(4, 3)
    g = 9.80665
    np.testing.assert_allclose(forces[:, 2], 5000 * g / 4 + 100 * g, rtol=1e-12)
    np.testing.assert_allclose(forces[:, :2], 0.0, atol=1e-9)
    joint = ball_joint_forces(model, forces.reshape(1, 12), np.zeros((1, 12)))[0]
    np.testing.assert_allclose(joint[:, 2], 5000 * g / 4, rtol=1e-12)


def test_coplanar_joints_have_the_table_wobble_mode(model):
    structure = structure_matrix(model, np.eye(3))[0]
    wobble = np.zeros(12)
    wobble[2::3] = [1.0, -1.0, 1.0, -1.0]
    assert np.abs(structure @ wobble).max() < 1e-12


def test_newton_euler_against_momentum_finite_differences(model, small_correction):
    """Independent check: the ball-joint forces from W+ P must change the part's linear and angular momentum as the
    sampled motion does; velocities and momenta here come from finite differences of sampled poses only."""
    plan = plan_merge(model, MergeSpec(small_correction, Pose.identity(), "quintic")).plan
    h = 1e-3
    times = np.linspace(0.5, plan.duration - 0.5, 7)
    now = plan.sample(times)
    joint = ball_joint_forces(model, now.axis_force, now.axis_acceleration)

    com = [plan.sample(times + k * h).com_position for k in (-1, 0, 1)]
    acceleration = (com[2] - 2 * com[1] + com[0]) / h**2
    np.testing.assert_allclose(model.part_mass * (acceleration - model.gravity), joint.sum(axis=1), atol=1e-4)

    def angular_momentum(t):
        before, after = plan.sample(t - h).rotation, plan.sample(t + h).rotation
        omega = (after * before.inv()).as_rotvec() / (2 * h)
        matrices = plan.sample(t).rotation.as_matrix()
        inertia = matrices @ model.part_inertia @ matrices.transpose(0, 2, 1)
        return np.einsum("nij,nj->ni", inertia, omega)

    momentum_rate = (angular_momentum(times + 2 * h) - angular_momentum(times - 2 * h)) / (4 * h)
    arms = now.axis_position.reshape(-1, 4, 3) + model.axis_bases - now.com_position[:, None, :]
    torque = np.cross(arms, joint).sum(axis=1)
    assert np.abs(torque).max() > 1.0  # the check is not trivially zero
    np.testing.assert_allclose(momentum_rate, torque, atol=2e-2 * np.abs(torque).max())


def test_bounded_distribution_respects_limits_and_wrench(model):
    rotation = Rotation.from_rotvec([0.0, 0.0, 0.01]).as_matrix()
    zero = np.zeros((1, 3))
    wrench = part_wrench(model, rotation, np.array([[0.05, 0.0, 0.0]]), zero, zero)[0]
    structure = structure_matrix(model, rotation)[0]
    limits = model.axis_limit("f_max")
    unbounded = distribute_forces(structure, wrench, limits)
    np.testing.assert_allclose(unbounded.axis_forces, min_norm_axis_forces(model, rotation, wrench[None])[0], atol=1e-3)
    limits = limits.copy()
    limits[2] = 12000.0  # positioner_1_z may carry less than its min-norm share
    bounded = distribute_forces(structure, wrench, limits)
    assert abs(bounded.axis_forces[2]) <= 12000.0 + 1e-6
    assert np.abs(structure @ bounded.axis_forces - wrench).max() < 1e-6


def test_infeasible_distribution_is_reported(model):
    structure = structure_matrix(model, np.eye(3))[0]
    zero = np.zeros((1, 3))
    wrench = part_wrench(model, np.eye(3), zero, zero, zero)[0]
    limits = model.axis_limit("f_max").copy()
    limits[2::3] = 10000.0  # 4 x 10 kN < 53 kN of weight
    with pytest.raises(PlanningError, match="no axis force distribution"):
        distribute_forces(structure, wrench, limits, joint_names=model.joint_names)


def test_paper_objective_optimum_is_the_min_norm_force(model):
    rotation = Rotation.from_rotvec([0.001, -0.002, 0.003])
    twist = np.array([0.01, -0.005, 0.002, 0.0001, 0.0002, -0.0001])
    zero = np.zeros((1, 3))
    wrench = part_wrench(model, rotation.as_matrix(), np.array([[0.003, 0.0, 0.0]]), zero, zero)[0]
    structure = structure_matrix(model, rotation.as_matrix())[0]
    for c2 in (0.0, 1.0, 1e6):
        forces, velocities = minimize_paper_objective(
            structure, wrench, twist_jacobian(model, rotation), twist, 1.0, c2
        )
        np.testing.assert_allclose(forces, np.linalg.pinv(structure) @ wrench, atol=1e-4)
        np.testing.assert_allclose(velocities, twist_jacobian(model, rotation) @ twist, atol=1e-9)
        internal = null_space_basis(structure) @ np.full(6, 100.0)
        assert paper_objective(forces, velocities, 1.0, c2) < paper_objective(forces + internal, velocities, 1.0, c2)


@settings(max_examples=30)
@given(cells(), rotvec, st.lists(st.tuples(vec, vec, vec), min_size=2, max_size=6))
def test_one_attitude_gives_the_forces_each_sample_gives_alone(cell, rv, motions):
    """A translation's samples share one attitude: axis_forces then uses one W^+ and one inertia for all of them,
    and gives what each sample gives on its own (random cells: unequal slider masses, full inertia tensors)."""
    rotation = Rotation.from_rotvec(rv).as_matrix()
    a, w, alpha = (np.array([m[k] for m in motions]) * scale for k, scale in ((0, 0.01), (1, 0.01), (2, 0.001)))
    axis_accelerations = np.tile(a, 4)
    together = axis_forces(cell, np.repeat(rotation[None], len(motions), axis=0), a, w, alpha, axis_accelerations)
    alone = np.concatenate(
        [axis_forces(cell, rotation, a[k], w[k], alpha[k], axis_accelerations[k : k + 1]) for k in range(len(motions))]
    )
    np.testing.assert_allclose(together, alone, rtol=1e-10, atol=1e-7)
