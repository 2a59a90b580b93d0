import numpy as np
import pytest

from merging_axis_driver.supervision import SupervisionLimits, detect_fault
from merging_core.system_model import Supervision

JOINTS = ["x", "y", "z"]

LIMITS = SupervisionLimits.of(Supervision(), np.array([5e3, 5e3, 3e4]))  # 0.2 mm, 400 ms, 1 kN


@pytest.mark.parametrize(
    "kwargs, text",
    [
        (
            {"following_error": np.array([0.0, 3e-4, 0.0])},
            "y: following error 0.300 mm exceeds the path tolerance 0.200",
        ),
        ({"peer_silence": {"positioner_2": 0.45}}, "heartbeat of positioner_2 missing for 450 ms (timeout 400 ms)"),
        ({"drive_feed_silence": 0.45}, "drive feed missing for 450 ms (timeout 400 ms)"),
        (
            {"peer_silence": {"positioner_2": 0.41, "positioner_3": 0.01}, "drive_feed_silence": 0.42},
            "heartbeat of positioner_2 missing for 410 ms, drive feed missing for 420 ms (timeout 400 ms)",
        ),
        ({"axis_force": np.array([6000.0, 0.0, 13000.0])}, "x: axis force 6000 N exceeds its limit 5000 N"),
        ({"planned_force": np.array([0.0, 0.0, 11000.0])}, "z: axis force 13000 N departs from the planned 11000 N"),
    ],
)
def test_each_fault_is_detected_with_value_and_limit(kwargs, text):
    arguments = {
        "following_error": np.zeros(3),
        "axis_force": np.array([0.0, 0.0, 13000.0]),
        "peer_silence": {"positioner_2": 0.01},
        "drive_feed_silence": 0.01,
        "planned_force": np.array([0.0, 0.0, 13000.0]),
        **kwargs,
    }
    reason = detect_fault(LIMITS, JOINTS, **arguments)
    assert reason is not None and text in reason


def test_healthy_state_is_not_a_fault():
    assert detect_fault(LIMITS, JOINTS, np.full(3, 1e-5), np.array([10.0, 0.0, 13e3]), {"p": 0.399}, 0.399) is None
