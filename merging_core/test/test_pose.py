"""Pose: validated construction (the name and the value in every refusal), the paper's ZXZ and the small-rotation
x-y-z conventions as the matrices they name, a canonical quaternion, and distances that are metrics."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from merging_core.errors import ErrorCode, PlanningError
from merging_core.pose import Pose

ANGLE = st.floats(-np.pi, np.pi)
POSITION = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3)


def rotation_about(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3  # the right-handed pair after axis
    matrix = np.eye(3)
    matrix[i, i], matrix[i, j], matrix[j, i], matrix[j, j] = c, -s, s, c
    return matrix


@given(POSITION, ANGLE, ANGLE, ANGLE)
def test_the_paper_zxz_and_the_xyz_angles_are_the_matrices_they_name(position, a, b, c):
    zxz = Pose.from_zxz(position, a, b, c).rotation.as_matrix()
    np.testing.assert_allclose(zxz, rotation_about(2, a) @ rotation_about(0, b) @ rotation_about(2, c), atol=1e-12)
    xyz = Pose.from_xyz_angles(position, [a, b, c]).rotation.as_matrix()
    np.testing.assert_allclose(xyz, rotation_about(2, c) @ rotation_about(1, b) @ rotation_about(0, a), atol=1e-12)


@given(POSITION, st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_a_unit_quaternion_within_tolerance_is_normalised_and_reads_back_with_w_nonnegative(position, q):
    q = np.array(q) / np.linalg.norm(q) * (1.0 + 5e-7)
    pose = Pose.from_position_quaternion(position, q)
    assert pose.quaternion[3] >= 0.0 and abs(np.linalg.norm(pose.quaternion) - 1.0) < 1e-12
    assert Rotation.from_quat(pose.quaternion).approx_equal(Rotation.from_quat(q / np.linalg.norm(q)), atol=1e-12)


@pytest.mark.parametrize(
    ("position", "quaternion", "message"),
    [
        ([0.0, np.nan, 0.0], [0, 0, 0, 1], "target.position must be 3 finite numbers (m), got [0.0, nan, 0.0]"),
        ([0.0, 0.0], [0, 0, 0, 1], "target.position must be 3 finite numbers"),
        ([0.0, 0.0, 0.0], [0, 0, 0, np.inf], "target.orientation must be 4 finite numbers"),
        ([0.0, 0.0, 0.0], [0, 0, 0, 0.9], "target.orientation must be a unit quaternion: |q| = 0.9"),
    ],
)
def test_a_bad_pose_is_refused_naming_it_and_the_value(position, quaternion, message):
    with pytest.raises(PlanningError) as error:
        Pose.from_position_quaternion(position, quaternion, "target")
    assert error.value.code == ErrorCode.INVALID_POSE and message in error.value.message


@given(POSITION, POSITION, st.lists(ANGLE, min_size=3, max_size=3), st.lists(ANGLE, min_size=3, max_size=3))
def test_distances_are_zero_to_itself_and_symmetric(p, q, a, b):
    first, second = Pose.from_xyz_angles(p, a), Pose.from_xyz_angles(q, b)
    assert first.distance_to(first) == (0.0, pytest.approx(0.0, abs=1e-7))
    forward, backward = first.distance_to(second), second.distance_to(first)
    assert forward[0] == pytest.approx(backward[0]) and forward[1] == pytest.approx(backward[1], abs=1e-9)
    assert 0.0 <= forward[1] <= np.pi + 1e-12
