"""Two real node processes over DDS: /plan_merge calls (refusals included), a trajectory topic to the driver,\njoint_states back; SIGINT, exit 0 for both."""

import math
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from merging_bringup.processes import NodeProcess
from merging_interfaces.msg import MergePlan, MergeRequest
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import seconds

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
    graph = GraphClient()
    try:
        states = []
        graph.node.create_subscription(JointState, "/positioner_1/joint_states", states.append, 10)
        client = graph.node.create_client(PlanMerge, "/plan_merge")
        publisher = graph.node.create_publisher(JointTrajectory, "/positioner_1/joint_trajectory", 10)
        graph.start()
        graph.wait_for(lambda: client.wait_for_service(timeout_sec=0.1), 30.0, "/plan_merge")
        graph.wait_for(lambda: states, 30.0, "/positioner_1/joint_states")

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
        publisher.publish(trajectory)  # stamp 0: start now
        duration = seconds(plan.duration)
        end = time.time() + duration
        graph.wait_for(lambda: time.time() > end + 1.0, duration + 10.0, "the end of the motion")
        final = np.array(states[-1].position)
        np.testing.assert_allclose(final, [0.002, 0.0, 0.0], atol=1e-6)
        moving = [s for s in states if abs(s.velocity[0]) > 1e-4]
        assert moving, "the driver never moved"
    finally:
        graph.close()
        codes = {p.name: p.stop() for p in (planner, driver)}
    for process in (planner, driver):
        assert "terminate called" not in process.output(), process.output()
    assert codes == {"planner": 0, "driver": 0}, {p.name: p.output()[-2000:] for p in (planner, driver)}
