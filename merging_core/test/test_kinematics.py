import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_core.kinematics import forward_kinematics, inverse_kinematics, twist_jacobian
from merging_core.pose import Pose
from merging_core.reference.zxz_kinematics import zxz_hessian, zxz_jacobian

small = st.floats(-0.05, 0.05)
angle = st.floats(-0.2, 0.2)
poses_s = st.tuples(small, small, small, st.floats(-np.pi, np.pi), st.floats(0.05, 3.0), st.floats(-np.pi, np.pi))


def ik_s(model, s):
    return inverse_kinematics(model, Pose.from_zxz(s[:3], *s[3:]))


@settings(max_examples=60)
@given(small, small, small, angle, angle, angle)
def test_forward_kinematics_inverts_inverse_kinematics(model, x, y, z, ax, ay, az):
    pose = Pose.from_xyz_angles([x, y, z], [ax, ay, az])
    result = forward_kinematics(model, inverse_kinematics(model, pose))
    position_error, angle_error = result.pose.distance_to(pose)
    assert position_error < 1e-12 and angle_error < 1e-12
    assert result.residual_rms < 1e-12


def test_forward_kinematics_reports_rigid_body_inconsistency(model):
    axes = inverse_kinematics(model, Pose.identity())
    axes[2] += 1e-4  # positioner_1_z is 0.1 mm high
    result = forward_kinematics(model, axes)
    assert 1e-5 < result.residual_rms < 1e-4
    assert np.argmax(np.linalg.norm(result.residuals, axis=1)) in (0, 2)


@settings(max_examples=40)
@given(poses_s)
def test_zxz_jacobian_matches_finite_differences(model, s):
    s = np.array(s)
    h = 1e-6
    numeric = np.column_stack([(ik_s(model, s + h * e) - ik_s(model, s - h * e)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(zxz_jacobian(model, s), numeric, atol=1e-7)


@settings(max_examples=40)
@given(poses_s)
def test_zxz_hessian_matches_finite_differences_of_the_jacobian(model, s):
    s = np.array(s)
    h = 1e-6
    numeric = np.stack(
        [(zxz_jacobian(model, s + h * e) - zxz_jacobian(model, s - h * e)) / (2 * h) for e in np.eye(6)], axis=2
    )
    np.testing.assert_allclose(zxz_hessian(model, s), numeric, atol=1e-7)


def test_zxz_jacobian_is_singular_at_theta_zero(model):
    """The paper's parameterisation loses rank exactly at the alignment operating point."""
    assert np.linalg.matrix_rank(zxz_jacobian(model, np.array([0, 0, 0, 0.1, 0.0, 0.2])), tol=1e-9) == 5
    assert np.linalg.matrix_rank(twist_jacobian(model, Pose.identity().rotation), tol=1e-9) == 6
