"""Real node processes over DDS: /plan_merge calls (refusals included), a trajectory topic to a driver, which
subscribes to it only once its drives (the simulated cell) listen, forwards it to them and grants them movement
authority ahead of now; SIGINT, exit 0 for all."""

import math
import time

import pytest
from builtin_interfaces.msg import Time
from trajectory_msgs.msg import JointTrajectory

from merging_bringup.processes import NodeProcess
from merging_core.movement_authority import shortest_lead
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.msg import DriveCommand, DriverStatus, MergePlan, MergeRequest
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import seconds
from merging_ros.topics import SERVICE_QOS

from .ros_graph import GraphClient

pytestmark = pytest.mark.system


def test_planner_and_driver_talk_over_dds_and_stop_cleanly(log_dir):
    planner = NodeProcess("planner", ["planner_node"], log_dir)
    planner.start()
    driver = NodeProcess(
        "driver",
        ["axis_driver_node", "--ros-args", "-r", "__ns:=/positioner_1", "-p", "positioner:=positioner_1"],
        log_dir,
    )
    driver.start()
    drives = NodeProcess("drives", ["part_sim_node"], log_dir)
    drives.start()
    graph = GraphClient()
    try:
        statuses, commands, forwarded = [], [], []
        graph.node.create_subscription(DriverStatus, "/positioner_1/driver_status", statuses.append, 10)
        graph.node.create_subscription(DriveCommand, "/positioner_1/drive/command", commands.append, 100)
        graph.node.create_subscription(JointTrajectory, "/positioner_1/drive/trajectory", forwarded.append, 10)
        client = graph.node.create_client(PlanMerge, "/plan_merge", qos_profile=SERVICE_QOS)
        publisher = graph.node.create_publisher(JointTrajectory, "/positioner_1/joint_trajectory", 10)
        graph.start()
        graph.wait_for(lambda: client.wait_for_service(timeout_sec=0.1), 30.0, "/plan_merge")
        graph.wait_for(lambda: statuses, 30.0, "/positioner_1/driver_status")

        bad = PlanMerge.Request()
        bad.request.target_pose.position.x = math.nan
        answer = graph.call(client, bad).plan
        assert not answer.success and answer.error_code == MergePlan.INVALID_POSE and "finite" in answer.message

        request = PlanMerge.Request()
        request.request.target_pose.position.x = 0.002  # 2 mm from the nominal pose the driver holds
        request.request.profile = MergeRequest.PROFILE_TIME_OPTIMAL
        request.request.execute = True
        refused = graph.call(client, request).plan
        assert not refused.success and refused.error_code == MergePlan.DRIVERS_UNAVAILABLE
        assert "positioner_2" in refused.message and "positioner_1" not in refused.message  # nothing moves

        request.request.execute = False
        plan = graph.call(client, request).plan
        assert plan.success, plan.message
        assert len(plan.trajectories) == 4
        trajectory = plan.trajectories[0]
        assert trajectory.joint_names == ["positioner_1_x", "positioner_1_y", "positioner_1_z"]
        graph.wait_for(lambda: publisher.get_subscription_count() > 0, 30.0, "the driver's trajectory subscription")
        published = time.time()
        start_ns = time.time_ns() + 3_000_000_000  # nothing moves while the grants are checked
        trajectory.header.stamp = Time(sec=start_ns // 1_000_000_000, nanosec=start_ns % 1_000_000_000)
        publisher.publish(trajectory)
        graph.wait_for(lambda: forwarded and len(commands) > 20 and commands[-1].path_deceleration > 0, 10.0, "grants")
        start = seconds(forwarded[0].header.stamp)
        assert start == start_ns * 1e-9 and published < start  # forwarded with its start
        assert [list(p.positions) for p in forwarded[0].points] == [list(p.positions) for p in trajectory.points]
        grants = [c for c in commands if c.path_deceleration > 0]
        lead = load_model(default_model_path()).supervision.authority_lead
        shortest = shortest_lead(lead)
        for command in grants:
            assert seconds(command.trajectory_start) == start and not command.stopping
            ahead = seconds(command.ramp_start) - seconds(command.header.stamp)
            assert shortest - 1e-6 <= ahead <= lead + 1e-6, ahead
        sequences = [c.sequence for c in commands]
        assert sequences == list(range(sequences[0], sequences[0] + len(sequences)))
    finally:
        graph.close()
        codes = {p.name: p.stop() for p in (planner, driver, drives)}
    for process in (planner, driver, drives):
        assert "terminate called" not in process.output(), process.output()
    assert codes == {"planner": 0, "driver": 0, "drives": 0}, {p.name: p.output()[-2000:] for p in (planner, driver)}
