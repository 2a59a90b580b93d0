import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from merging_core.dynamics import part_wrench, structure_matrix
from merging_core.kinematics import ball_joint_positions
from merging_sim.part_dynamics import CompliantPart
from tests.cells import cells, poses_near


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
