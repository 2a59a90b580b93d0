"""Measure and correct on random cells: a cell off its planning model by a rigid transform is corrected in one
move; the axes' pose and offset reproduce the axes exactly; the pose fit recovers random poses from noisy targets
and rejects an outlier."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from merging_core.goal_tolerance import GoalTolerance
from merging_core.kinematics import inverse_kinematics
from merging_core.measured_correction import axes_pose, commanded_target, correction_refusal, within_tolerance
from merging_core.pose import Pose
from merging_core.pose_fit import PoseFitError, covariance, fit_pose
from merging_core.system_model import default_model_path, load_model
from tests.cells import cells, poses_near

unit = st.floats(-1.0, 1.0)
vectors = st.tuples(unit, unit, unit).map(np.array)


@settings(max_examples=25)
@given(cells(), st.data(), vectors, vectors)
def test_a_rigidly_displaced_cell_is_corrected_in_one_move(model, data, shift, turn):
    """The true part sits at E K for axes that the model puts at K (E: a world transform of up to 1 mm, 1 mrad):
    commanding X T with X = K M^-1 from the measurement M = E K puts the part exactly at T."""
    error = Pose(shift * 1e-3, Rotation.from_rotvec(turn * 1e-3))
    target = data.draw(poses_near(model))
    kinematic = data.draw(poses_near(model))

    def true(pose):  # where the part really is when the model puts it at pose
        return Pose(error.rotation.apply(pose.position) + error.position, error.rotation * pose.rotation)

    command = commanded_target(kinematic, true(kinematic), target)
    distance, angle = true(command).distance_to(target)
    assert distance < 1e-12 and angle < 1e-12


@settings(max_examples=25)
@given(cells(), st.data(), st.lists(st.floats(-3e-4, 3e-4), min_size=12, max_size=12))
def test_the_axes_pose_and_offset_reproduce_the_axes(model, data, departure):
    axes = inverse_kinematics(model, data.draw(poses_near(model))) + np.array(departure)
    kinematic, offset = axes_pose(model, axes)
    np.testing.assert_allclose(inverse_kinematics(model, kinematic) + offset, axes, atol=1e-15)
    assert np.abs(offset).max() <= np.abs(departure).max() * 2.0 + 1e-12


@st.composite
def layouts(draw, count: int):
    """count targets around a fuselage-sized ring (never collinear: the rotation about their line would not be
    observable), each moved by up to 1 m."""
    angles = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    ring = np.column_stack([3.5 * np.cos(angles), np.full(count, -2.0), 1.6 * np.sin(angles)])
    return ring + np.array(draw(st.lists(st.tuples(unit, unit, unit), min_size=count, max_size=count)))


@settings(max_examples=40)
@given(st.integers(4, 9).flatmap(layouts), vectors, vectors, st.integers(0, 2**31))
def test_the_fit_recovers_the_pose_within_its_reported_uncertainty(targets, position, angles, seed):
    rng = np.random.default_rng(seed)
    truth = Pose(position, Rotation.from_rotvec(angles * 0.3))
    sigma = rng.uniform(5e-6, 2e-5, len(targets))
    measured = truth.rotation.apply(targets) + truth.position + rng.normal(0.0, 1.0, targets.shape) * sigma[:, None]
    names = [f"t{k}" for k in range(len(targets))]
    fit = fit_pose(names, targets, measured, sigma)
    distance, angle = fit.pose.distance_to(truth)
    # a 6-sigma bound of the reported uncertainty (3 coordinates: the norm is ~sqrt(3) sigma at most typically)
    assert distance <= 6.0 * np.sqrt(3.0) * fit.position_sigma + 1e-12
    assert angle <= 6.0 * np.sqrt(3.0) * fit.angle_sigma + 1e-12
    np.testing.assert_allclose(fit.covariance, covariance(fit.pose, targets, sigma), rtol=1e-9)


@settings(max_examples=25)
@given(st.integers(5, 9).flatmap(layouts), st.integers(0, 2**31))
def test_a_displaced_target_is_rejected_and_the_rest_fit(targets, seed):
    rng = np.random.default_rng(seed)
    sigma = np.full(len(targets), 1e-5)
    measured = targets + rng.normal(0.0, 1e-5, targets.shape)
    bad = int(rng.integers(len(targets)))
    measured[bad] += np.array([0.0, 0.0, 1e-3])  # 100 sigma
    names = [f"t{k}" for k in range(len(targets))]
    fit = fit_pose(names, targets, measured, sigma)
    assert fit.rejected == (names[bad],) and names[bad] not in fit.names
    assert fit.pose.distance_to(Pose.identity())[0] < 1e-4


def test_too_few_targets_are_refused_naming_them():
    try:
        fit_pose(["t1", "t2", "t3"], np.eye(3), np.eye(3), np.full(3, 1e-5))
    except PoseFitError as error:
        assert "3 fresh target(s) (t1, t2, t3): at least 4 are needed" in str(error)
    else:
        raise AssertionError("three targets were fitted")


def test_a_correction_beyond_the_cells_limit_is_refused_naming_it():
    metrology = load_model(default_model_path()).metrology
    here = Pose.identity()
    near = Pose(np.array([0.9 * metrology.correction_limit, 0.0, 0.0]), Rotation.identity())
    far = Pose(np.array([0.0, 1.1 * metrology.correction_limit, 0.0]), Rotation.identity())
    turned = Pose(np.zeros(3), Rotation.from_rotvec([0.0, 0.0, 1.1 * metrology.correction_angle_limit]))
    assert correction_refusal(1, here, near, metrology) is None
    assert "correction 2 of 2.2000 mm" in correction_refusal(2, here, far, metrology)
    assert "exceeds the limit 2 mm" in correction_refusal(1, here, turned, metrology)


def test_the_tolerance_holds_with_the_guard_band_of_the_uncertainty():
    metrology = load_model(default_model_path()).metrology
    tolerance = GoalTolerance.requested(50e-6, 1e-3)
    band = metrology.guard_band_sigmas * np.sqrt(3.0) * 5e-6  # of a 5 um sigma
    assert within_tolerance(tolerance, metrology, 50e-6 - band - 1e-9, 0.0, 5e-6, 0.0)
    assert not within_tolerance(tolerance, metrology, 50e-6 - band + 1e-9, 0.0, 5e-6, 0.0)
