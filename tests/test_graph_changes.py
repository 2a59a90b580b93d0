"""Participants joining and leaving the running cell (operator GUIs, tools, recorders come and go): a merge goes on,
no driver comes near its peers' heartbeat timeout, and no node process uses Fast DDS's shared-memory transport.

Before merging_ros.dds_environment kept DDS off shared memory, each join or leave held every driver's loop off for
300-450 ms inside a publish (the discovery thread opening the newcomer's shared-memory port under the writer's
lock), and a peer silent for the 400 ms heartbeat timeout stops the cell."""

import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from action_msgs.msg import GoalStatus

from merging_bringup.bag_reader import read_recording
from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM, merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from tests.ros_graph import GraphClient

VISITOR = """
import sys, time
import rclpy
from sensor_msgs.msg import JointState
from merging_interfaces.msg import DriveCommand
from merging_ros.topics import STATE_QOS
rclpy.init()
node = rclpy.create_node(f"visitor_{sys.argv[1]}")
for name in sys.argv[2:]:
    node.create_subscription(DriveCommand, f"/{name}/drive/command", lambda msg: None, STATE_QOS)
    node.create_subscription(JointState, f"/{name}/joint_states", lambda msg: None, STATE_QOS)
end = time.monotonic() + 1.0
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
node.destroy_node()
rclpy.shutdown()
"""


VISITS = 3  # visitors that join and leave during the merge


def shared_memory_threads(node) -> list[str]:
    """The names of a node process's threads of Fast DDS's shared-memory transport (dds.shm.*)."""
    tasks = Path(f"/proc/{node.process.pid}/task")
    names = [(task / "comm").read_text().strip() for task in tasks.iterdir()]
    return [name for name in names if name.startswith("dds.shm")]


def test_participants_joining_and_leaving_during_a_merge_change_nothing(tmp_path):
    model = load_model(default_model_path())
    names = [p.name for p in model.positioners]
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    system = System(model, str(default_model_path()), initial, tmp_path, "graph_changes", tmp_path)
    system.start()
    client = MergeClient("graph_changes_test")
    visits, failures, done = [], [], threading.Event()

    def visit() -> None:
        """Visitors one after another until done; a visitor that fails is reported to the test's thread."""
        while not done.is_set():
            started = time.monotonic()
            visitor = subprocess.run(
                [sys.executable, "-c", VISITOR, str(len(visits)), *names], capture_output=True, text=True, timeout=60
            )
            if visitor.returncode != 0:
                failures.append(visitor.stderr)
            visits.append((started, time.monotonic()))

    try:
        client.wait_ready(names)
        client.wait_until(lambda: client.execute_client.server_is_ready(), 30.0, "/execute_merge")
        # a long merge (a 0.25 mm/s creep over the 5 mm standoff: ~30 s) so that visitors come and go during it on
        # a busy machine too; the test also waits for them below
        goal = ExecuteMerge.Goal(request=merge_request("time_optimal", 0.005, 0.00025).request)
        visitors = threading.Thread(target=visit, daemon=True)
        visitors.start()
        begin = time.monotonic()
        _, result = client.start_merge(goal)
        client.wait_until(lambda: result.done() or len([v for v in visits if v[0] > begin]) >= VISITS, 120.0, "visits")
        client.wait_until(result.done, 120.0, "the merge result")
        end = time.monotonic()
        done.set()
        visitors.join(60.0)
        assert not visitors.is_alive(), "a visitor process did not end"
        shared_memory = {node.name: threads for node in system.nodes if (threads := shared_memory_threads(node))}
        outcome = result.result()
        assert outcome.status == GoalStatus.STATUS_SUCCEEDED
        assert outcome.result.error_code == ExecuteMerge.Result.SUCCESSFUL, outcome.result.error_string
        assert not failures, failures
        during = [v for v in visits if begin < v[0] and v[1] < end]
        assert len(during) >= VISITS, (len(during), end - begin)  # each joined and left while the cell moved
    finally:
        done.set()
        client.close()
        codes = system.stop()
    assert all(code == 0 for code in codes.values()), codes
    assert not shared_memory, shared_memory
    # the longest silence of its peers each driver saw while following: within the heartbeat timeout, or the merge
    # would have stopped (its timing figure is the system benchmark's)
    silences = {name: max(values) for name, values in read_recording(system.bag_directory).following_silence.items()}
    print(f"longest peer silence while visitors came and went: {silences}")
    assert sorted(silences) == names and max(silences.values()) < model.supervision.heartbeat_timeout, silences


def test_a_closed_client_leaves_the_graph_while_its_process_lives_on():
    """An operator tool that closes its MergeClient and goes on leaves no node and no topic behind: Node.destroy_node
    alone leaves the action client, and with it the node and its DDS participant, discoverable with their endpoints
    for as long as the process lives."""
    watcher = GraphClient("close_watcher")
    watcher.start()
    try:
        client = MergeClient("closing_client", namespace="/closing")

        def seen() -> tuple[set[str], list[str]]:
            topics = {name for name, _ in watcher.node.get_topic_names_and_types()}
            return {t for t in topics if t.startswith("/closing/")}, watcher.node.get_node_names()

        watcher.wait_for(lambda: "/closing/execute_merge/_action/status" in seen()[0], 30.0, "the client's topics")
        client.close()
        watcher.wait_for(
            lambda: not seen()[0] and "closing_client" not in seen()[1], 30.0, "the closed client to leave the graph"
        )
    finally:
        watcher.close()
