import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from merging_core.dynamics import min_norm_axis_forces, part_wrench, structure_matrix
from merging_core.kinematics import ball_joint_positions
from merging_sim.part_dynamics import CompliantPart
from tests.cells import cells, poses_near


@settings(max_examples=25)
@given(st.data())
def test_a_synchronous_cell_at_rest_holds_the_part_with_no_internal_force(data):
    """Tips exactly at the ball joints of the part's pose, on a cell with unequal slider masses and no symmetry:
    the part stays put and the internal force is zero (the slider loads never reach the part)."""
    model = data.draw(cells())
    pose = data.draw(poses_near(model))
    part = CompliantPart(model, pose)
    tips = ball_joint_positions(model, pose)
    steps = int(np.ceil(0.5 / part.max_step))
    part.step(np.tile(tips, (steps, 1, 1)), np.zeros((steps, 4, 3)), 0.5 / steps)
    _moving, internal = part.internal_forces()
    assert np.abs(internal).max() < 1e-6
    np.testing.assert_allclose(part.state.position, pose.position, atol=1e-9)
    wrench = part_wrench(model, part.state.rotation, np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)))[0]
    structure = structure_matrix(model, part.state.rotation)[0]
    np.testing.assert_allclose(structure @ part.joint_forces.reshape(12), wrench, atol=1e-6)


def reference_step(model, part, tips, tip_velocities, step):
    """The part's semi-implicit Euler sub-steps written plainly in numpy: (position, rotation, velocity, angular
    velocity, mean joint forces) after them."""
    position, rotation = part.state.position.copy(), part.state.rotation.copy()
    velocity, angular_velocity = part.state.velocity.copy(), part.state.angular_velocity.copy()
    zero = np.zeros((1, 3))
    preload = min_norm_axis_forces(model, rotation, part_wrench(model, rotation, zero, zero, zero)).reshape(4, 3)
    total = np.zeros((4, 3))
    for tip, tip_velocity in zip(tips, tip_velocities, strict=True):
        arms = model.ball_joints @ rotation.T
        forces = (
            preload
            + part.stiffness * (tip - arms - position)
            + part.damping * (tip_velocity - velocity - np.cross(angular_velocity, arms))
        )
        total += forces
        inertia = rotation @ model.part_inertia @ rotation.T
        torque = np.cross(arms, forces).sum(axis=0) - np.cross(angular_velocity, inertia @ angular_velocity)
        velocity = velocity + step * (model.gravity + forces.sum(axis=0) / model.part_mass)
        angular_velocity = angular_velocity + step * np.linalg.solve(inertia, torque)
        position = position + step * velocity
        rotation = Rotation.from_rotvec(angular_velocity * step).as_matrix() @ rotation
    return position, rotation, velocity, angular_velocity, total / len(tips)


@settings(max_examples=25)
@given(st.data())
def test_the_compiled_sub_steps_are_the_semi_implicit_euler_step(data):
    """On random cells, poses and tip motions (tips up to 0.2 mm off the joints, moving at up to 10 mm/s), the
    compiled integration matches the same sub-steps written in numpy."""
    model = data.draw(cells())
    pose = data.draw(poses_near(model))
    part = CompliantPart(model, pose)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    part.state.velocity = rng.uniform(-0.01, 0.01, 3)
    part.state.angular_velocity = rng.uniform(-0.002, 0.002, 3)
    count = data.draw(st.integers(1, 20))
    tips = ball_joint_positions(model, pose) + rng.uniform(-2e-4, 2e-4, (count, 4, 3))
    tip_velocities = rng.uniform(-0.01, 0.01, (count, 4, 3))
    expected = reference_step(model, part, tips, tip_velocities, part.max_step)
    part.step(tips, tip_velocities, part.max_step)
    state = part.state
    actual = (state.position, state.rotation, state.velocity, state.angular_velocity, part.joint_forces)
    for name, value, reference, tolerance in zip(
        ("position", "rotation", "velocity", "angular velocity", "joint forces"),
        actual,
        expected,
        (1e-12, 1e-12, 1e-10, 1e-10, 1e-4),
        strict=True,
    ):
        np.testing.assert_allclose(value, reference, rtol=0, atol=tolerance, err_msg=name)
