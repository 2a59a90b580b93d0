from pathlib import Path

import numpy as np
import pytest

from merging_planner_node.planning.pose import Pose
from merging_planner_node.planning.system_model import load_model

CONFIG = Path(__file__).resolve().parents[1] / "config" / "fuselage_section.yaml"


@pytest.fixture(scope="session")
def config_path():
    return CONFIG


@pytest.fixture(scope="session")
def model():
    return load_model(CONFIG)


@pytest.fixture(scope="session")
def small_correction():
    """Default benchmark case 1: (20, -15, 10) mm and XYZ angles (0.3, -0.2, 0.25) deg."""
    return Pose.from_xyz_angles(np.array([20.0, -15.0, 10.0]) * 1e-3, np.radians([0.3, -0.2, 0.25]))


@pytest.fixture(scope="session")
def large_correction():
    """Default benchmark case 2: (50, -30, 20) mm and XYZ angles (0.5, -0.4, 0.5) deg."""
    return Pose.from_xyz_angles(np.array([50.0, -30.0, 20.0]) * 1e-3, np.radians([0.5, -0.4, 0.5]))
