"""The /plan_merge service under bad input and concurrent load: specific error codes, messages that name the value
and the limit, nothing published to the drivers, and the node keeps serving."""

import math

import psutil
import pytest
from trajectory_msgs.msg import JointTrajectory

from merging_bringup.processes import NodeProcess
from merging_interfaces.msg import MergePlan, MergeRequest
from merging_interfaces.srv import PlanMerge
from merging_ros.topics import SERVICE_QOS

from .ros_graph import GraphClient

pytestmark = pytest.mark.system


def request(**edits) -> PlanMerge.Request:
    r = PlanMerge.Request()
    r.request.initial_pose.position.x = 0.01
    r.request.profile = MergeRequest.PROFILE_TIME_OPTIMAL
    for path, value in edits.items():
        target = r.request
        *parents, leaf = path.split("__")
        for parent in parents:
            target = getattr(target, parent)
        setattr(target, leaf, value)
    return r


BAD = [
    ({"target_pose__position__x": math.nan}, MergePlan.INVALID_POSE, "finite"),
    ({"initial_pose__position__y": math.inf}, MergePlan.INVALID_POSE, "finite"),
    ({"target_pose__orientation__w": 0.0}, MergePlan.INVALID_POSE, "|q| = 0"),
    ({"target_pose__orientation__w": 2.0}, MergePlan.INVALID_POSE, "|q| = 2"),
    ({"target_pose__position__z": 0.3}, MergePlan.OUT_OF_STROKE, "100.000 mm"),
    ({"profile": "warp"}, MergePlan.UNKNOWN_PROFILE, "'warp'"),
    ({"duration": -1.0}, MergePlan.INVALID_DURATION, "-1.0"),
    ({"duration": 0.1}, MergePlan.INVALID_DURATION, "shorter than"),
    ({"docking__standoff_distance": 0.01}, MergePlan.INVALID_DOCKING, "axis"),
    ({"docking__standoff_distance": -0.01}, MergePlan.INVALID_DOCKING, "-0.01"),
    ({"execute": True}, MergePlan.DRIVERS_UNAVAILABLE, "positioner_2"),
    ({"use_measured_pose": True}, MergePlan.NO_MEASURED_POSE, "no /part/pose received within 5 s"),
]


@pytest.fixture(scope="module")
def planner(tmp_path_factory):
    process = NodeProcess("planner", ["planner_node"], tmp_path_factory.mktemp("logs"))
    process.start()
    graph = GraphClient("service_test")
    trajectories = []
    graph.node.create_subscription(JointTrajectory, "/positioner_1/joint_trajectory", trajectories.append, 10)
    client = graph.node.create_client(PlanMerge, "/plan_merge", qos_profile=SERVICE_QOS)
    graph.start()
    graph.wait_for(lambda: client.wait_for_service(timeout_sec=0.1), 30.0, "/plan_merge")
    yield process, graph, client, trajectories
    graph.close()
    assert process.stop() == 0, process.output()[-2000:]


@pytest.mark.parametrize("edits, code, text", BAD)
def test_bad_request_is_refused_and_nothing_moves(planner, edits, code, text):
    _, graph, client, trajectories = planner
    plan = graph.call(client, request(**edits)).plan
    assert not plan.success and plan.error_code == code and text in plan.message, plan.message
    assert not plan.trajectories and not trajectories


def test_fifty_concurrent_requests_from_several_clients_all_get_answers(planner):
    process, graph, _, trajectories = planner
    clients = [graph.node.create_client(PlanMerge, "/plan_merge", qos_profile=SERVICE_QOS) for _ in range(5)]
    graph.wait_for(lambda: all(c.service_is_ready() for c in clients), 30.0, "five clients")
    # service_is_ready says the request reaches the server, not that its answers reach the client yet (its response
    # reader may still be matching): one answered call per client first
    for client in clients:
        assert graph.call(client, request()).plan.success
    memory_before = psutil.Process(process.process.pid).memory_info().rss
    for _ in range(2):  # warm-up and measured round
        futures = [
            c.call_async(request(initial_pose__position__x=0.001 * (k % 10 + 1))) for k, c in enumerate(clients * 10)
        ]
        graph.wait_for(lambda futures=futures: all(f.done() for f in futures), 120.0, "50 answers")
        plans = [f.result().plan for f in futures]
        assert all(p.success for p in plans)
        # the same request always gets the same plan, whichever client asked
        by_offset = {}
        for k, plan in enumerate(plans):
            by_offset.setdefault(k % 10, set()).add(plan.duration.sec * 10**9 + plan.duration.nanosec)
        assert all(len(durations) == 1 for durations in by_offset.values())
    growth = psutil.Process(process.process.pid).memory_info().rss - memory_before
    assert growth < 50 * 2**20, f"planner memory grew by {growth / 2**20:.1f} MiB over 50 requests"
    assert process.process.poll() is None and not trajectories
