"""Every node process exits 0 on SIGINT at any moment of its life, with no traceback and no log noise: at random
instants of its start-up (imports, discovery), and with the whole cell running a merge, stopping or answering a
service call."""

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM, merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import NodeProcess, System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.msg import PathStop
from merging_ros.conversions import seconds

pytestmark = pytest.mark.system

INSTANTS = 30  # per node kind
START_UP = 3.0  # s: the instants are drawn from the first seconds of the process
CONCURRENT = 6  # processes started at once
NOISE = ("Traceback", "terminate called", "Failed to publish log message", "never retrieved", "leaked")


def node_commands(tmp_path):
    system = ["-p", f"system_file:={default_model_path()}"]
    return {
        "planner": ["planner_node", "--ros-args", *system],
        "driver": ["axis_driver_node", "--ros-args", *system, "-r", "__ns:=/positioner_1"],
        "part_sim": ["part_sim_node", "--ros-args", *system],
        "recorder": ["recorder_node", "--ros-args", "-p", f"bag_root:={tmp_path / 'bags'}"],
    }


def assert_clean(node: NodeProcess, code: int, when: str) -> None:
    output = node.output()
    assert code == 0, f"{node.name} exited {code} after SIGINT {when}:\n{output[-2000:]}"
    for noise in NOISE:
        assert noise not in output, f"{node.name}, SIGINT {when}: {noise!r} in\n{output[-2000:]}"


@pytest.mark.parametrize("kind", ["planner", "driver", "part_sim", "recorder"])
def test_sigint_at_random_instants_of_start_up_exits_cleanly(tmp_path, kind):
    rng = random.Random(kind)  # reproducible instants, different per kind
    instants = sorted(rng.uniform(0.0, START_UP) for _ in range(INSTANTS))
    command = node_commands(tmp_path)[kind]
    for first in range(0, INSTANTS, CONCURRENT):
        batch = instants[first : first + CONCURRENT]
        # recorders started in the same second need their own bag names
        own = (lambda k: ["-p", f"run_name:=run_{k}"]) if kind == "recorder" else (lambda k: [])
        nodes = [NodeProcess(f"{kind}_{first + k}", command + own(first + k), tmp_path) for k in range(len(batch))]
        started = time.monotonic()
        for node in nodes:
            node.start()
        for node, instant in zip(nodes, batch, strict=True):
            time.sleep(max(0.0, started + instant - time.monotonic()))
            node.process.send_signal(signal.SIGINT)
        for node, instant in zip(nodes, batch, strict=True):
            assert_clean(node, node.stop(timeout=30.0), f"{instant:.3f} s after start")


@pytest.mark.parametrize("moment", ["mid-merge", "during a stop", "during a service call"])
def test_sigint_to_a_running_cell_exits_every_node_cleanly(tmp_path, moment):
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    system = System(model, str(default_model_path()), initial, tmp_path, "shutdown", tmp_path)
    system.start()
    client = MergeClient("shutdown_test")
    try:
        client.wait_ready([p.name for p in model.positioners])
        plan = client.plan_merge(merge_request("time_optimal", 0.005, 0.002))
        assert plan.success, plan.message
        start = seconds(plan.start_time)
        client.wait_until(lambda: client.now() > start + 1.0, 30.0, "the merge under way")
        if moment == "during a stop":
            publisher = client.node.create_publisher(PathStop, "/merging/path_stop", 10)

            def request_stop() -> bool:
                """A stop request, repeated until the drivers announce the stop they designed."""
                publisher.publish(PathStop(origin="shutdown_test", reason="operator stop"))
                return client.path_stop is not None

            client.wait_until(request_stop, 10.0, "the drivers' stop")
            ramp_start = seconds(client.path_stop.header.stamp)
            client.wait_until(lambda: client.now() >= ramp_start, 10.0, "the stop's ramp start")
        elif moment == "during a service call":
            # a plan with a slow creep takes the planner seconds to verify (1 kHz over ~2500 s, long enough that a loaded
            # machine does not answer it between the check below and the SIGINT): SIGINT comes once
            # it is seen computing, and the answer has not come
            request = merge_request("time_optimal", 0.005, 0.000002)
            request.request.execute = False
            planner = psutil.Process(system.node("planner").process.pid)
            busy = planner.cpu_times().user
            answer = client.plan_client.call_async(request)
            client.wait_until(lambda: planner.cpu_times().user > busy + 0.5, 30.0, "the planner computing the plan")
        for node in system.nodes:
            node.process.send_signal(signal.SIGINT)
        if moment == "during a stop":
            assert client.now() < ramp_start + client.path_stop.stop_duration, "SIGINT came after the stop's ramp"
        elif moment == "during a service call":
            assert not answer.done(), "SIGINT came after the planner's answer"
    finally:
        client.close()
        codes = system.stop()
    for node in system.nodes:
        assert_clean(node, codes[node.name], moment)


LAUNCHER = """
import sys, time
from pathlib import Path
from merging_bringup.processes import NodeProcess
node = NodeProcess("orphan", sys.argv[2:], Path(sys.argv[1]))
node.start()
print(node.process.pid, flush=True)
time.sleep(60)
"""


def test_a_node_does_not_outlive_a_killed_launcher(tmp_path):
    """SIGKILL to the launcher (a test or demo killed on timeout): its node gets SIGTERM and exits cleanly, instead
    of living on as an orphan on the next cell's domain."""
    command = node_commands(tmp_path)["driver"]
    launcher = subprocess.Popen([sys.executable, "-c", LAUNCHER, str(tmp_path), *command], stdout=subprocess.PIPE)
    node_pid = int(launcher.stdout.readline())
    time.sleep(3.0)  # the node is up and discovering
    launcher.kill()
    launcher.wait()
    deadline = time.monotonic() + 30.0
    while Path(f"/proc/{node_pid}").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not Path(f"/proc/{node_pid}").exists(), f"node {node_pid} outlived its launcher by 30 s"
    output = (tmp_path / "orphan.log").read_text()
    for noise in NOISE:
        assert noise not in output, f"{noise!r} in\n{output[-2000:]}"
