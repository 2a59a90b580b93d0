"""Assertions on recorded bags shared by the system tests."""

from merging_bringup.report import reference_peaks


def assert_reference_within_limits(recording, model):
    """What the drivers executed, read back from the bag: v, a, jerk within the motion limits while following and
    a, jerk within the e-stop limits while stopping, 1e-6 relative."""
    peaks = reference_peaks(recording, model)
    for name in ("velocity", "acceleration", "jerk", "stop_acceleration", "stop_jerk"):
        assert getattr(peaks, name) <= 1.0 + 1e-6, peaks
