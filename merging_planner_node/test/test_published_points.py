"""The points the planner publishes, read as a driver reads them and interpolated as it does, on random cells."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_core.kinematics import inverse_kinematics
from merging_core.planner import MergeSpec, plan_merge
from merging_core.trajectory_interpolation import sample_points
from merging_ros.conversions import duration_msg, seconds
from tests.cells import merges


def published_times(times: np.ndarray) -> np.ndarray:
    """The point times as a driver reads them from builtin_interfaces/Duration."""
    return np.array([seconds(duration_msg(float(t))) for t in times])


@settings(max_examples=12)
@given(merges(), st.sampled_from(["time_optimal", "quintic"]))
def test_the_published_points_as_a_driver_interpolates_them_stay_within_the_limits(merge, profile):
    model, initial, target = merge
    verified = plan_merge(model, MergeSpec(initial, target, profile))
    points = verified.report.points
    t = np.linspace(0.0, verified.plan.duration, max(2001, int(verified.plan.duration * 5000)))
    q, v, a, j = sample_points(
        published_times(points.time), points.axis_position, points.axis_velocity, points.axis_acceleration, t
    )
    for values, limit in ((v, "v_max"), (a, "a_max"), (j, "j_max")):
        assert np.all(np.abs(values) <= model.axis_limit(limit) * (1 + 1e-9)), limit
    np.testing.assert_allclose(q[-1], inverse_kinematics(model, target), atol=1e-9)
    assert verified.report.reference.startswith("the executed reference")
