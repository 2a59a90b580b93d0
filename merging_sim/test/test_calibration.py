import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_core.kinematics import inverse_kinematics
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_sim.calibration import calibrated_cell
from tests.cells import cells


@settings(max_examples=25)
@given(cells(), st.floats(1e-5, 1e-3), st.integers(0, 2**31))
def test_the_true_cell_keeps_the_axis_zeros_of_the_nominal_one_plus_the_base_errors(model, error, seed):
    true = calibrated_cell(model, error, seed)
    base_errors = true.axis_bases - model.axis_bases
    joint_errors = true.ball_joints - model.ball_joints
    assert np.abs(base_errors).max() <= error and np.abs(joint_errors).max() <= error
    assert np.abs(base_errors).max() > 0.0 and np.abs(joint_errors).max() > 0.0
    # at the nominal pose the true axes read the joint errors (seen from the world) minus the base errors
    nominal = Pose(model.nominal_position, model.nominal_rotation)
    expected = (model.nominal_rotation.apply(joint_errors) - base_errors).reshape(12)
    np.testing.assert_allclose(inverse_kinematics(true, nominal), expected, atol=1e-15)
    again = calibrated_cell(model, error, seed)
    np.testing.assert_array_equal(again.axis_bases, true.axis_bases)


def test_no_error_is_the_cell_itself():
    model = load_model(default_model_path())
    assert calibrated_cell(model, 0.0, 1) is model
