"""System-test fixtures: every pytest session gets its own ROS_DOMAIN_ID and localhost-only discovery.

Load. A system test that runs a merge fails if this machine holds a driver's control loop off for longer than the
heartbeat timeout: its peers then make a coordinated stop, which is the right reaction, and the test fails naming
that driver's silence. Measured here with a 50 ms timeout: once in about 270 merges (tests/benchmarks/bench_soak.py,
two cores, the VM pausing vCPUs), and a 56 ms silence in the first merge of one of four fresh-clone runs; the
timeout is 150 ms since (merging_core.system_model.Supervision). No test is rerun automatically.
"""

import os

import pytest

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture
def log_dir(tmp_path):
    return tmp_path
