"""System-test fixtures: every pytest session gets its own ROS_DOMAIN_ID and localhost-only discovery.

Load. The drives execute in the simulated cell under movement authority, so a driver held off for less than the
cell's heartbeat timeout (400 ms) changes nothing in the motion (tests/test_faults.py pauses one for 0.1 s); one
held off for longer, or the cell itself, still makes a coordinated stop, which is the right reaction, and the test
fails naming the silence. Measured on this 2-core VM (fresh clones of main at 847361c): 2 of 3 consecutive runs of
the whole suite passed; the third failed in the SIGINT start-up stress (a planner that did not exit within 15 s of
a SIGINT 2.6 s after its start, 1 of 30 instants), none from load. With one busy loop per core the run failed 4
tests: two stops on a peer whose authority was due within 0.1 s (a driver held off > 0.3 s), and the dynamic axis
forces 11-13 % off the plan against the 10 % asserted. Later runs stopped on drivers held off ~150 ms whose
watchers were themselves ~100 ms behind; since then the lead is 0.6 s, the timeout 300 ms and the peers' margin
0.25 s (a fresh clone then passed 164/164). A later fresh clone stopped twice on drivers held off ~240 ms, whose
authority was then due within the peers' margin before their heartbeat timed out: the lead is now 0.8 s, so that
the 300 ms heartbeat timeout, counted on the watcher's running time, is what a stall must exceed. No test is rerun
automatically. Five fresh clones later in that session each failed 1-3 tests on drivers held off 240-330 ms
(heartbeat timeouts, or PathStops heard that late and joined harshly); the timeout is now 400 ms and half the
drivers run beside the recorder rather than next to the simulated cell.
Many of those hold-offs were not load: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST the nodes used Fast DDS's
shared-memory transport (FASTDDS_BUILTIN_TRANSPORTS notwithstanding), whose port opening held every publish of a
process for 300-450 ms when a participant joined or left; merging_ros.dds_environment now keeps DDS on UDP over
127.0.0.1 (tests/test_graph_changes.py).
"""

import os

import pytest

from merging_ros.dds_environment import dds_environment

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.update(dds_environment(os.environ))  # this host only, also for the nodes tests start themselves


@pytest.fixture
def log_dir(tmp_path):
    return tmp_path
