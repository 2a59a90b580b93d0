"""A whole cell runs under a namespace by remapping alone (`__ns:=/cell_a`): every topic, service and action of
the cell lives under /cell_a, a merge executes there, and the recorder records it.
A machine that holds a driver off for longer than the heartbeat timeout stops a merge: see tests/conftest.py."""

import os

import numpy as np
import pytest
from action_msgs.msg import GoalStatus

from merging_bringup.bag_reader import read_recording
from merging_bringup.demo import merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from tests.bag_checks import assert_reference_within_limits

pytestmark = pytest.mark.system

CELL = "/cell_a"
OURS = ("part/pose", "part/ball_joint_forces", "plan_merge/events", "merging/path_stop", "joint_trajectory")


def test_a_cell_in_a_namespace_merges_and_records_there(tmp_path):
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array([3.0, -2.0, 1.0]) * 1e-3, np.radians([0.05, -0.04, 0.03]))
    system = System(model, str(default_model_path()), initial, tmp_path, "namespaced", tmp_path, namespace=CELL)
    cpus = os.sched_getaffinity(0)
    system.start()
    client = MergeClient("namespace_test", namespace=CELL)
    try:
        client.wait_ready([p.name for p in model.positioners])
        client.wait_until(lambda: client.execute_client.server_is_ready(), 30.0, f"{CELL}/execute_merge")
        future = client.send_goal(ExecuteMerge.Goal(request=merge_request("time_optimal", 0.0, 0.0).request))
        client.wait_until(future.done, 30.0, "goal acceptance")
        assert future.result().accepted
        result_future = client.on_spin_thread(future.result().get_result_async)
        client.wait_until(result_future.done, 60.0, "the merge result")
        result = result_future.result()
        topics = {name for name, _ in client.node.get_topic_names_and_types()}
        services = {name for name, _ in client.node.get_service_names_and_types()}
    finally:
        client.close()
        codes = system.stop()
    assert all(code == 0 for code in codes.values()), codes
    assert os.sched_getaffinity(0) == cpus  # the test process gets its CPUs back for the cells after this one
    assert result.status == GoalStatus.STATUS_SUCCEEDED, result.result.error_string
    assert result.result.position_error < 1e-4
    assert f"{CELL}/plan_merge" in services and "/plan_merge" not in services
    assert {f"{CELL}/part/pose", f"{CELL}/positioner_3/joint_trajectory", f"{CELL}/merging/path_stop"} <= topics
    outside = [t for t in topics if not t.startswith(f"{CELL}/") and any(t.endswith(o) for o in OURS)]
    assert not outside, f"topics of the cell outside {CELL}: {outside}"
    recording = read_recording(system.bag_directory, CELL)
    assert len(recording.part_time) > 100 and set(recording.reference_time_ns) == {p.name for p in model.positioners}
    assert all(topic.startswith(f"{CELL}/") for topic in recording.message_counts if "rosout" not in topic)
    assert_reference_within_limits(recording, model)
