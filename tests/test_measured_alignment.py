"""Measurement-assisted alignment on a simulated cell that differs from its YAML by calibration errors: a laser
tracker, the pose estimator and /execute_merge in measured mode. Judged on the ground truth (the simulation's part
pose), which the measured mode never reads."""

import subprocess
import sys
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from merging_bringup.bag_reader import read_recording
from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM, merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_ros.conversions import pose_from_msg, seconds
from tests.bag_checks import assert_strict_mcap

pytestmark = pytest.mark.system


def run_demo(tmp_path, *arguments):
    result = subprocess.run(
        [sys.executable, "-m", "merging_bringup.demo", "--bags", str(tmp_path), "--measured", *arguments],
        capture_output=True,
        text=True,
        timeout=300,
    )
    bag = next(p for p in tmp_path.iterdir() if (p / "metadata.yaml").exists())
    return result, bag


def ground_truth_errors(recording, record) -> tuple[float, float]:
    """The simulation's part pose at the record's measurement, against the target (m, rad)."""
    times = np.array(recording.part_time)
    k = int(np.argmin(np.abs(times - seconds(record.header.stamp))))
    truth = Pose(np.array(recording.part_position[k]), Rotation.from_quat(recording.part_quaternion[k]))
    return truth.distance_to(pose_from_msg(record.target, "target"))


def test_a_measured_merge_ends_within_tolerance_in_ground_truth_with_a_target_blocked(tmp_path):
    result, bag = run_demo(tmp_path, "--seed", "7", "--block-target", "t3")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert_strict_mcap(bag)
    recording = read_recording(bag)
    iterations = recording.alignment_iterations
    assert 2 <= len(iterations) <= 4  # the nominal move, then at most 3 corrections
    open_loop = ground_truth_errors(recording, iterations[0])[0]
    assert 2e-4 <= open_loop <= 1e-3, open_loop  # the calibration errors: what an open-loop cell ends with
    final_position, final_angle = ground_truth_errors(recording, iterations[-1])
    assert final_position <= 5e-5 and final_angle <= np.radians(0.003)
    for record in iterations:
        assert "t3" not in record.measured.targets and len(record.measured.targets) >= 4
        truth_position, _ = ground_truth_errors(recording, record)
        # the estimate's error is within a few of its own sigma (3 coordinates: ~sqrt(3) sigma typical)
        assert abs(record.position_error - truth_position) <= 6.0 * record.measured.position_sigma + 1e-6
    for record in iterations[1:]:
        assert record.correction < 2e-3
    report = (bag / "report.md").read_text()
    assert "## Measured alignment" in report


def test_a_correction_beyond_the_limit_is_refused(tmp_path):
    """3 mm of calibration error: the first correction exceeds the cell's 2 mm limit (a sign of a wrong
    measurement) and is refused with its size and the limit."""
    result, _ = run_demo(tmp_path, "--seed", "3", "--calibration-error", "3")
    assert result.returncode == 1
    assert "correction 1 of" in result.stdout and "exceeds the limit 2 mm" in result.stdout, result.stdout[-3000:]


@pytest.fixture(scope="module")
def blind_cell(tmp_path_factory):
    """A cell whose tracker sees only 3 of the 6 targets."""
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    root = tmp_path_factory.mktemp("blind")
    system = System(
        model, str(default_model_path()), initial, root, "blind_run", root,
        measured=True, calibration_error=3e-4, seed=5, blocked_targets=("t1", "t2", "t3"),
    )  # fmt: skip
    system.start()
    client = MergeClient("blind_test")
    try:
        client.wait_ready([p.name for p in model.positioners])
        client.wait_until(lambda: client.execute_client.server_is_ready(), 30.0, "/execute_merge")
        yield client
    finally:
        client.close()
        codes = system.stop()
    assert all(code == 0 for code in codes.values()), codes


def test_fewer_than_four_visible_targets_are_refused_and_nothing_moves(blind_cell):
    before = blind_cell.part_pose
    goal = ExecuteMerge.Goal(request=merge_request("time_optimal", 0.0, 0.0).request, measured=True, max_corrections=-1)
    goal.request.target_pose.orientation.w = 1.0
    _, result = blind_cell.start_merge(goal)
    blind_cell.wait_until(result.done, 30.0, "the refusal")
    answer = result.result().result
    assert answer.error_code == ExecuteMerge.Result.INVALID_GOAL
    assert "nothing moved" in answer.error_string and "at least 4 are needed" in answer.error_string
    assert "t1" in answer.error_string  # the targets not measured are named
    time.sleep(1.0)  # a window in which nothing may move
    assert blind_cell.part_pose.distance_to(before)[0] < 1e-6
