"""Poses at the human edges: Rx, Ry, Rz about the fixed axes (and the paper's ZXZ on request) read back as the same
pose from what is written, near the identity where every merge ends and near each convention's singularity."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from merging_core.errors import PlanningError
from merging_core.human_pose import fields, parse_pose, pose_text, pose_values

ROUNDING = 3 * 0.5e-6  # deg: the attitude error of three angles each rounded to 1e-6 deg (any convention)
positions = st.lists(st.floats(-2000.0, 2000.0), min_size=3, max_size=3)
small = st.floats(-1.0, 1.0)  # deg: the misalignments of a merge


def round_trip_error(pose, angles: str) -> tuple[float, float]:
    """(mm, deg) between pose and what its text reads back as."""
    again = parse_pose(pose_text(pose, angles), "pose", angles)
    distance, angle = pose.distance_to(again)
    return distance * 1e3, float(np.degrees(angle))


def test_rx_ry_rz_are_rotations_about_the_fixed_x_then_y_then_z_axes():
    pose = parse_pose("20,-15,10,0.3,0,0", "--initial")
    np.testing.assert_allclose(pose.position, [0.02, -0.015, 0.01])
    np.testing.assert_allclose(pose.rotation.as_rotvec(), [np.radians(0.3), 0.0, 0.0], atol=1e-15)
    pose = parse_pose("0,0,0,10,20,30", "--initial")
    expected = Rotation.from_rotvec([0, 0, np.radians(30)]) * Rotation.from_rotvec([0, np.radians(20), 0])
    expected = expected * Rotation.from_rotvec([np.radians(10), 0, 0])  # R = Rz Ry Rx
    assert pose.rotation.approx_equal(expected, atol=1e-12)


def test_the_demo_start_attitude_reads_as_what_it_is():
    """The demo's 0.3, -0.2, 0.25 deg (the paper's ZXZ showed it as -33.44, 0.36, 33.69)."""
    pose = parse_pose("20,-15,10,0.3,-0.2,0.25", "start")
    assert pose_text(pose) == "20,-15,10,0.3,-0.2,0.25"
    np.testing.assert_allclose(pose_values(pose, "zxz")[3:], [-33.44, 0.36, 33.69], atol=0.01)


@settings(max_examples=200)
@given(positions, small, small, small)
def test_small_rotations_read_back_in_either_convention(position, rx, ry, rz):
    pose = parse_pose(",".join(str(v) for v in [*position, rx, ry, rz]), "pose")
    for angles in ("xyz", "zxz"):
        distance, angle = round_trip_error(pose, angles)
        assert distance < 1e-6 and angle < ROUNDING, angles


@settings(max_examples=100)
@given(st.floats(-180.0, 180.0), st.sampled_from([-90.0, 90.0]), st.floats(-1e-3, 1e-3), st.floats(-180.0, 180.0))
@example(0.0, 90.0, 1e-6, 0.0)  # within scipy's gimbal-lock tolerance, where its as_euler is off by 2e-6 deg
def test_poses_at_and_near_the_xyz_singularity_read_back(rx, ry, near, rz):
    pose = parse_pose(f"0,0,0,{rx},{ry + near},{rz}", "pose")
    assert round_trip_error(pose, "xyz")[1] < ROUNDING


@settings(max_examples=100)
@given(st.floats(-180.0, 180.0), st.sampled_from([0.0, 180.0]), st.floats(-1e-3, 1e-3), st.floats(-180.0, 180.0))
@example(0.0, 180.0, 1e-6, 0.0)
def test_poses_at_and_near_the_zxz_singularities_read_back(psi, theta, near, phi):
    pose = parse_pose(f"0,0,0,{psi},{theta + near},{phi}", "pose", "zxz")
    assert round_trip_error(pose, "zxz")[1] < ROUNDING


@pytest.mark.parametrize("text", ["1,2,3", "1,2,3,4,5,6,7", "1,2,3,0,0,nan", "1,2,3,inf,0,0", "1,2,x,0,0,0", ""])
def test_a_pose_that_is_not_six_finite_numbers_is_refused_naming_it(text):
    with pytest.raises(
        PlanningError, match=rf"--target: expected 6 finite numbers X,Y,Z mm,RX,RY,RZ deg, got {text!r}"
    ):
        parse_pose(text, "--target")


def test_the_labels_say_the_convention():
    assert fields() == "X,Y,Z mm,RX,RY,RZ deg" and fields("zxz") == "X,Y,Z mm,PSI,THETA,PHI deg"
