import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_core.joint_trajectory import (
    AxisState,
    ReceivedTrajectory,
    RejectedTrajectoryError,
    accept_trajectory,
    quintic_hermite,
)
from merging_core.trajectory_interpolation import quintic_hermite as piece_quintic
from merging_core.trajectory_interpolation import sample_points

JOINTS = ["positioner_1_x", "positioner_1_y", "positioner_1_z"]
STROKE = (np.array([-0.15, -0.15, -0.1]), np.array([0.15, 0.15, 0.1]))
REST = AxisState(np.zeros(3), np.zeros(3), np.zeros(3))


def accept(joints=JOINTS, stamp=0.0, times=(0.0, 1.0), positions=None, velocities=None, accelerations=None, now=10.0):
    positions = positions if positions is not None else [[0.0, 0.0, 0.0], [0.001, 0.0, 0.0]]
    velocities = velocities if velocities is not None else [[]] * len(times)
    accelerations = accelerations if accelerations is not None else [[]] * len(times)
    received = ReceivedTrajectory(list(joints), stamp, list(times), positions, velocities, accelerations)
    return accept_trajectory(received, JOINTS, STROKE, now, REST)


value = st.floats(-1.0, 1.0)


@settings(max_examples=50)
@given(*[st.tuples(value, value, value).map(np.array) for _ in range(6)], st.floats(0.05, 5.0))
def test_quintic_hermite_meets_both_end_states(p0, v0, a0, p1, v1, a1, h):
    start, end = AxisState(p0, v0, a0), AxisState(p1, v1, a1)
    at_start, at_end = quintic_hermite(start, end, h, 0.0), quintic_hermite(start, end, h, h)
    for got, want in ((at_start, start), (at_end, end)):
        np.testing.assert_allclose(got.position, want.position, atol=1e-9)
        np.testing.assert_allclose(got.velocity, want.velocity, atol=1e-9)
        np.testing.assert_allclose(got.acceleration, want.acceleration, atol=1e-8)


def test_stamp_zero_means_now_and_joint_order_is_mapped():
    trajectory = accept(joints=[JOINTS[1], JOINTS[0], JOINTS[2]], positions=[[0, 0, 0], [0.0, 0.001, 0.0]])
    assert trajectory.start_time == 10.0
    np.testing.assert_allclose(trajectory.sample(11.5).position, [0.001, 0.0, 0.0])
    np.testing.assert_allclose(trajectory.sample(9.0).position, 0.0)


@pytest.mark.parametrize(
    "kwargs, text",
    [
        ({"joints": ["a", "b", "c"]}, "do not match"),
        ({"joints": []}, "empty"),
        ({"times": (0.0, 1.0, 1.0), "positions": [[0, 0, 0]] * 3}, "increase strictly"),
        ({"positions": [[0, 0, 0], [0.001, 0.0]]}, "positions has 2 values"),
        ({"positions": [[0, 0, 0], [np.nan, 0, 0]]}, "must be finite"),
        ({"velocities": [[0, 0, 0], [0.001, 0, 0]]}, "final point velocity"),
        ({"positions": [[0, 0, 0], [0.2, 0, 0]]}, "outside the stroke"),
        ({"stamp": 5.0}, "in the past"),
        ({"times": ()}, "no points"),
    ],
)
def test_bad_trajectories_are_rejected(kwargs, text):
    if kwargs.get("times") == ():
        kwargs["positions"] = []
    with pytest.raises(RejectedTrajectoryError, match=None) as error:
        accept(**kwargs)
    assert text in str(error.value)


@settings(max_examples=30)
@given(st.integers(2, 12), st.integers(0, 2**32 - 1))
def test_sampled_points_are_each_pieces_own_quintic_exactly(count, seed):
    """sample_points (coefficients once per piece) gives bit for bit what quintic_hermite, the drivers'
    interpolation, gives for each sample's piece."""
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.01, 0.1, count))
    positions, velocities, accelerations = (rng.normal(size=(count, 3)) for _ in range(3))
    at = np.sort(rng.uniform(times[0], times[-1], 50))
    sampled = sample_points(times, positions, velocities, accelerations, at)
    for k, t in enumerate(at):
        piece = min(int(np.searchsorted(times, t, side="right")) - 1, count - 2)
        own = piece_quintic(
            positions[piece], velocities[piece], accelerations[piece],
            positions[piece + 1], velocities[piece + 1], accelerations[piece + 1],
            times[piece + 1] - times[piece], min(t - times[piece], times[piece + 1] - times[piece]),
        )  # fmt: skip
        for field, value in zip(sampled, own, strict=True):
            np.testing.assert_array_equal(field[k], value)
