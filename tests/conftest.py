"""System-test fixtures: every pytest session gets its own ROS_DOMAIN_ID and localhost-only discovery."""

import os

import pytest

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture
def log_dir(tmp_path):
    return tmp_path
