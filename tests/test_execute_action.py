"""The coordinated-execution action on the running simulated cell: feedback while merging, success at the target,
and cancel ending in a path-consistent stop.
A machine that holds a driver off for longer than the heartbeat timeout stops a merge: see tests/conftest.py."""

import signal
import time

import numpy as np
import psutil
import pytest
from action_msgs.msg import GoalStatus

from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM, merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import MergePlan, MergeStatus

pytestmark = pytest.mark.system


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    root = tmp_path_factory.mktemp("cell")
    system = System(model, str(default_model_path()), initial, root, "action_run", root)
    system.start()
    client = MergeClient("action_test")
    try:
        client.wait_ready([p.name for p in model.positioners])
        client.wait_until(lambda: client.execute_client.server_is_ready(), 30.0, "/execute_merge")
        client.system = system
        yield client
    finally:
        client.close()
        codes = system.stop()
    assert all(code == 0 for code in codes.values()), codes


def send(client, goal, feedback):
    future = client.send_goal(goal, feedback_callback=lambda f: feedback.append(f.feedback))
    client.wait_until(future.done, 30.0, "goal acceptance")
    handle = future.result()
    assert handle.accepted
    return handle


def test_execute_reports_progress_and_succeeds(cell):
    goal = ExecuteMerge.Goal(request=merge_request("time_optimal", 0.005, 0.002).request)
    feedback = []
    handle = send(cell, goal, feedback)
    result_future = cell.on_spin_thread(handle.get_result_async)
    cell.wait_until(result_future.done, 60.0, "the merge result")
    result = result_future.result()
    assert result.status == GoalStatus.STATUS_SUCCEEDED
    assert result.result.error_code == ExecuteMerge.Result.SUCCESSFUL, result.result.error_string
    assert result.result.position_error < 1e-4
    phases = [f.status.phase for f in feedback]
    assert MergeStatus.ALIGNING in phases and MergeStatus.DOCKING in phases
    progress = [f.status.progress for f in feedback]
    assert progress == sorted(progress) and progress[-1] == pytest.approx(1.0)
    assert max(f.status.position_error for f in feedback) < 1e-4  # the part follows the planned pose
    joints = [f for f in feedback if f.joint_names]
    assert len(joints) > 0.9 * len(feedback) and joints[0].joint_names[0] == "positioner_1_x"
    for f in joints:
        desired, actual, error = (np.array(point.positions) for point in (f.desired, f.actual, f.error))
        assert desired.shape == actual.shape == (12,)
        np.testing.assert_allclose(error, desired - actual, atol=1e-15)
        assert np.abs(error).max() < 2e-4  # within the drivers' path tolerance
    assert max(np.abs(f.desired.velocities).max() for f in joints) > 1e-3  # the plan was moving


def move_from_here(cell, dx: float):
    """A merge request to the part's current measured attitude, dx m along x from where it is now (whatever an
    earlier test left)."""
    cell.wait_until(lambda: cell.part_pose is not None, 10.0, "the part pose")
    here = cell.part_pose
    merge = merge_request("time_optimal", 0.0, 0.0).request
    target = merge.target_pose
    target.position.x, target.position.y, target.position.z = (
        float(v) for v in here.position + np.array([dx, 0.0, 0.0])
    )
    x, y, z, w = (float(v) for v in here.quaternion)
    target.orientation.x, target.orientation.y, target.orientation.z, target.orientation.w = x, y, z, w
    return merge, here.position[0]


def test_cancel_brings_the_cell_to_a_path_consistent_stop(cell):
    merge, start_x = move_from_here(cell, 0.02)
    feedback = []
    handle = send(cell, ExecuteMerge.Goal(request=merge), feedback)
    cell.wait_until(lambda: any(f.status.progress > 0.2 for f in feedback), 30.0, "20 % progress")
    cancel = cell.on_spin_thread(handle.cancel_goal_async)
    cell.wait_until(cancel.done, 10.0, "cancel acceptance")
    result_future = cell.on_spin_thread(handle.get_result_async)
    cell.wait_until(result_future.done, 30.0, "the cancelled result")
    result = result_future.result()
    assert result.status == GoalStatus.STATUS_CANCELED
    assert result.result.error_code == ExecuteMerge.Result.STOPPED and "cancelled" in result.result.error_string
    assert cell.path_stop is not None and "cancelled" in cell.path_stop.reason
    position = cell.part_pose.position.copy()
    time.sleep(0.5)
    assert np.linalg.norm(cell.part_pose.position - position) < 1e-6  # standing still
    assert 0.002 < position[0] - start_x < 0.018  # stopped on the way, not at either end


def test_repeated_merges_do_not_grow_memory_or_fail(cell):
    """A short soak: back and forth between two poses; every merge succeeds, no process keeps growing."""
    processes = {node.name: psutil.Process(node.process.pid) for node in cell.system.nodes}

    def merge_to(x: float) -> None:
        merge = merge_request("time_optimal", 0.0, 0.0).request
        merge.target_pose.position.x = x
        handle = send(cell, ExecuteMerge.Goal(request=merge), [])
        result = cell.on_spin_thread(handle.get_result_async)
        cell.wait_until(result.done, 60.0, "the merge result")
        assert result.result().result.error_code == ExecuteMerge.Result.SUCCESSFUL, result.result().result.error_string

    merge_to(0.0)
    before = {name: process.memory_info().rss for name, process in processes.items()}
    for k in range(6):
        merge_to(0.004 if k % 2 == 0 else 0.0)
    growth = {name: (process.memory_info().rss - before[name]) / 2**20 for name, process in processes.items()}
    assert max(growth.values()) < 20.0, growth


def test_a_second_execution_during_a_merge_is_refused_busy_and_the_first_finishes(cell):
    merge, _ = move_from_here(cell, 0.01)
    feedback = []
    handle = send(cell, ExecuteMerge.Goal(request=merge), feedback)
    cell.wait_until(lambda: any(f.status.progress > 0.1 for f in feedback), 30.0, "10 % progress")
    second = send(cell, ExecuteMerge.Goal(request=merge), [])
    second_result = cell.on_spin_thread(second.get_result_async)
    cell.wait_until(second_result.done, 30.0, "the second goal's result")
    assert second_result.result().status == GoalStatus.STATUS_ABORTED
    assert second_result.result().result.error_code == ExecuteMerge.Result.BUSY
    assert "one merge at a time" in second_result.result().result.error_string
    request = merge_request("time_optimal", 0.0, 0.0)
    request.request = merge
    busy = cell.plan_merge(request)
    assert not busy.success and busy.error_code == MergePlan.BUSY and not busy.trajectories
    request.request.execute = False
    assert cell.plan_merge(request).success  # planning without execution still works
    first = cell.on_spin_thread(handle.get_result_async)
    cell.wait_until(first.done, 60.0, "the first merge's result")
    result = first.result().result
    assert result.error_code == ExecuteMerge.Result.SUCCESSFUL, result.error_string
    assert result.position_error < 1e-4 and result.orientation_error < np.radians(0.001)


def test_the_goal_tolerance_of_the_goal_is_honoured(cell):
    merge, _ = move_from_here(cell, 0.002)
    before = cell.part_pose.position.copy()
    negative = ExecuteMerge.Goal(request=merge, goal_position_tolerance=-1e-4)
    refused = cell.on_spin_thread(send(cell, negative, []).get_result_async)
    cell.wait_until(refused.done, 30.0, "the refusal")
    assert refused.result().result.error_code == ExecuteMerge.Result.INVALID_GOAL
    assert "goal_position_tolerance = -0.0001" in refused.result().result.error_string
    time.sleep(2.5)  # longer than the planner's start delay: a published trajectory would have begun
    assert np.linalg.norm(cell.part_pose.position - before) < 1e-6  # nothing moved
    loose = ExecuteMerge.Goal(request=merge, goal_position_tolerance=5e-4, goal_orientation_tolerance=1e-4)
    result = cell.on_spin_thread(send(cell, loose, []).get_result_async)
    cell.wait_until(result.done, 60.0, "the merge result")
    assert result.result().result.error_code == ExecuteMerge.Result.SUCCESSFUL
    assert "within 0.5 mm / 0.00572958 deg" in result.result().result.error_string  # the goal's, not the default


def test_a_driver_not_ready_before_the_start_stops_the_cell_before_anything_moves(cell):
    """positioner_2's driver is held off (SIGSTOP) from before the plan until its peers have stopped the cell: it
    never takes its trajectory in time, so its drives never get authority; its peers, which never heard it take one,
    stop the cell when its silence exceeds the heartbeat timeout at the start. Nothing moves (its drives hold while
    the others would have driven into the part). Last in the module: what the paused driver missed reaches it only
    when DDS repairs it (a reliable writer's heartbeat, 3 s in Fast DDS), and a merge requested before that would
    stop at its start for the same reason."""
    merge, _ = move_from_here(cell, 0.01)
    before = cell.part_pose.position.copy()
    cell.peak_internal_force = 0.0
    cell.path_stop = None
    driver = cell.system.node("driver_positioner_2").process
    driver.send_signal(signal.SIGSTOP)
    try:
        result = cell.on_spin_thread(send(cell, ExecuteMerge.Goal(request=merge), []).get_result_async)
        # held off until its peers have stopped the cell (past the start), however long the planning took
        cell.wait_until(lambda: cell.path_stop is not None or result.done(), 60.0, "the peers' stop at the start")
    finally:
        driver.send_signal(signal.SIGCONT)
    cell.wait_until(result.done, 30.0, "the stopped merge's result")
    outcome = result.result().result
    assert outcome.error_code == ExecuteMerge.Result.STOPPED, outcome.error_string
    # announced by its peers (positioner_2's driver silent or not granting), or by itself just after its resume
    # (its peers' commands still on their way to it): either way before anything moved
    assert "not ready" in outcome.error_string and "positioner_2" in outcome.error_string, outcome.error_string
    time.sleep(0.5)
    # its peers decide at the start (a silent peer's commands may still be on their way before it), so the others
    # move a few um in the STOP_LEAD and the ramp before they stand still again (measured 8 um)
    print(f"the part moved {np.linalg.norm(cell.part_pose.position - before) * 1e6:.1f} um")
    assert np.linalg.norm(cell.part_pose.position - before) < 20e-6
    assert cell.peak_internal_force < 200.0, cell.peak_internal_force
