"""System-test fixtures: every pytest session gets its own ROS_DOMAIN_ID and localhost-only discovery.

Load. A system test that runs a merge fails if this machine holds a driver's control loop off for longer than the
cell's heartbeat timeout (50 ms): its peers then make a coordinated stop, which is the right reaction while the
simulated servo runs inside the driver process (a stalled driver's axes stall too), and the test fails naming that
driver's silence. Measured here: once in about 270 merges (tests/benchmarks/bench_soak.py), and in 2 of the last 5
fresh-clone runs of the suite (~20 merges each) on this 2-core VM, which pauses vCPUs. A 150 ms timeout was tried
and turned such a stall into a 24 kN internal-force stop instead. No test is rerun automatically.
"""

import os

import pytest

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture
def log_dir(tmp_path):
    return tmp_path
