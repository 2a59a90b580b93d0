"""The cell on separate hosts, as a cell deploys it: planner, recorder and viewer on the control host, each driver on
its own, the simulated cell (the drives' cabinet) on another. Hosts are network namespaces joined by veth pairs to
a bridge (tests/netns.py); DDS discovery goes through the Fast DDS discovery server the wheels ship; the operator
merges from the control host through /execute_merge. Fails, with the reason, where namespaces cannot be made."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from merging_bringup.bag_reader import read_recording
from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_ros.dds_environment import dds_environment
from tests.netns import Hosts, NetnsError

pytestmark = pytest.mark.system

ROOT = Path(__file__).resolve().parents[1]
DISCOVERY_PORT = 11811
ACROSS_HOSTS = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}  # the hosts' own interfaces, not the loopback profile


def discovery_server_environment() -> dict[str, str]:
    """fast-discovery-server needs the wheels' shared libraries on its path."""
    venv = Path(sys.executable).parents[1]
    libraries = [str(venv / "lib"), *map(str, venv.glob("lib/python3*/site-packages/ros_fastrtps.libs"))]
    library_path = ":".join([*libraries, os.environ.get("LD_LIBRARY_PATH", "")])
    return {**dds_environment({**os.environ, **ACROSS_HOSTS}), "LD_LIBRARY_PATH": library_path}


def test_a_merge_across_hosts_reaches_the_target_and_every_process_exits_cleanly(tmp_path):
    model = load_model(default_model_path())
    positioners = [p.name for p in model.positioners]
    hosts = Hosts(["control", *positioners, "cell"], mtu=int(os.environ.get("MERGING_TEST_MTU", "1500")))
    try:
        hosts.create()
    except NetnsError as error:
        hosts.delete()
        pytest.fail(f"network namespaces cannot be created here: {error}")
    server, system, codes = None, None, {}
    try:
        address = hosts.addresses["control"]
        server_command = [str(Path(sys.executable).parent / "fast-discovery-server"), "-i", "0", "-l", address]
        server = subprocess.Popen(
            hosts.command("control", [*server_command, "-p", str(DISCOVERY_PORT)]),
            env=discovery_server_environment(),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
        )
        environment = {
            **ACROSS_HOSTS,
            "ROS_DISCOVERY_SERVER": f"{address}:{DISCOVERY_PORT}",
            "ROS_SUPER_CLIENT": "TRUE",  # every node sees the whole graph (the recorder discovers every topic)
        }
        placement = {"recorder": "control", "cell_view": "control", "planner": "control", "part_sim": "cell"}
        placement.update({f"driver_{name}": name for name in positioners})
        initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
        system = System(
            model,
            str(default_model_path()),
            initial,
            tmp_path,
            "across_hosts",
            tmp_path,
            launch_prefix={name: hosts.command(host, []) for name, host in placement.items()},
            environment=environment,
        )
        system.start()
        operator = subprocess.run(
            hosts.command("control", [sys.executable, "-m", "tests.netns_client"]),
            env=dds_environment({**os.environ, **environment}),
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=240,
        )
    finally:
        if system is not None:
            codes = system.stop()
        if server is not None:
            server.terminate()
            server.wait(10)
        hosts.delete()
    assert operator.returncode == 0, operator.stdout[-3000:] + operator.stderr[-3000:]
    figures = json.loads(operator.stdout.strip().splitlines()[-1])
    print(f"across hosts: {figures}")
    assert figures["error_code"] == ExecuteMerge.Result.SUCCESSFUL, figures
    assert figures["position_error_m"] < 1e-4 and figures["peak_internal_force_n"] < 100.0, figures
    assert all(code == 0 for code in codes.values()), codes
    recording = read_recording(tmp_path / "across_hosts")
    assert np.linalg.norm(np.array(recording.part_position[-1]) - model.nominal_position) < 1e-4
    assert set(recording.joint_time) == set(positioners)  # the recorder on the control host heard every driver
