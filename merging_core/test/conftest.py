"""Fixtures of the core's tests: the default benchmark cases."""

import numpy as np
import pytest

from merging_core.pose import Pose


@pytest.fixture(scope="session")
def small_correction():
    """Default benchmark case 1: (20, -15, 10) mm and XYZ angles (0.3, -0.2, 0.25) deg."""
    return Pose.from_xyz_angles(np.array([20.0, -15.0, 10.0]) * 1e-3, np.radians([0.3, -0.2, 0.25]))


@pytest.fixture(scope="session")
def large_correction():
    """Default benchmark case 2: (50, -30, 20) mm and XYZ angles (0.5, -0.4, 0.5) deg."""
    return Pose.from_xyz_angles(np.array([50.0, -30.0, 20.0]) * 1e-3, np.radians([0.5, -0.4, 0.5]))
