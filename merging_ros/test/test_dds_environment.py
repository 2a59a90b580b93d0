import ast
import os
import subprocess
import sys

import pytest

from merging_ros.dds_environment import DISCOVERY_RANGE, LOOPBACK_PROFILE, PROFILES_FILE, dds_environment

HOST_ONLY = {PROFILES_FILE: str(LOOPBACK_PROFILE), DISCOVERY_RANGE: "SYSTEM_DEFAULT"}


@pytest.mark.parametrize("asked", [{}, {DISCOVERY_RANGE: "LOCALHOST"}, HOST_ONLY])
def test_this_host_only_becomes_the_loopback_profile_and_stays_so(asked):
    environment = dds_environment({"PATH": "/bin", **asked})
    assert environment == {"PATH": "/bin", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", **HOST_ONLY}
    assert dds_environment(environment) == environment


@pytest.mark.parametrize(
    "own",
    [
        {DISCOVERY_RANGE: "SUBNET"},
        {"ROS_DISCOVERY_SERVER": "10.0.0.1:11811"},
        {PROFILES_FILE: "/etc/cell_dds.xml"},
        {PROFILES_FILE: "/etc/cell_dds.xml", DISCOVERY_RANGE: "LOCALHOST"},
    ],
)
def test_an_environment_with_its_own_discovery_keeps_it_without_the_loopback_profile(own):
    assert dds_environment(own) == {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", **own}
    inherited = {**HOST_ONLY, **own}  # e.g. a test's nodes across hosts, started from a host-only test process
    expected = {key: value for key, value in inherited.items() if value != str(LOOPBACK_PROFILE)}
    assert dds_environment(inherited) == {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", **expected}


def test_the_system_default_without_the_loopback_profile_is_kept_and_so_is_a_transport_choice():
    assert dds_environment({DISCOVERY_RANGE: "SYSTEM_DEFAULT"}) == {
        DISCOVERY_RANGE: "SYSTEM_DEFAULT",
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    }
    assert dds_environment({"FASTDDS_BUILTIN_TRANSPORTS": "SHM"})["FASTDDS_BUILTIN_TRANSPORTS"] == "SHM"


PROBE = """
import os, rclpy, psutil
rclpy.init()
node = rclpy.create_node("dds_environment_probe")
threads = sorted(open(f"/proc/self/task/{t}/comm").read().strip() for t in os.listdir("/proc/self/task"))
sockets = sorted({c.laddr.ip for c in psutil.Process().net_connections(kind="udp")})
print(repr((threads, sockets)))
rclpy.shutdown()
"""


def test_a_host_only_participant_has_no_shared_memory_and_listens_on_loopback_alone():
    """What rmw_fastrtps makes of it: a participant started with the host-only environment has no shared-memory
    transport (no dds.shm threads) and UDP sockets on 127.0.0.1 only; with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
    kept as it is, the same participant has shared memory (what this module exists to avoid)."""
    base = {key: value for key, value in os.environ.items() if key not in (PROFILES_FILE, DISCOVERY_RANGE)}
    base["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 80)
    for environment, shared_memory in ((dds_environment(base), False), ({**base, DISCOVERY_RANGE: "LOCALHOST"}, True)):
        result = subprocess.run(
            [sys.executable, "-c", PROBE], env=environment, capture_output=True, text=True, timeout=60
        )
        assert result.returncode == 0, result.stderr
        threads, sockets = ast.literal_eval(result.stdout.strip().splitlines()[-1])
        assert any(name.startswith("dds.shm") for name in threads) == shared_memory, threads
        if not shared_memory:
            assert sockets == ["127.0.0.1"], sockets
