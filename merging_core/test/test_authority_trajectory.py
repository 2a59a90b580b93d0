import numpy as np

from merging_core.authority_trajectory import AuthorityTrajectory
from merging_core.joint_trajectory import AxisState, ReceivedTrajectory, accept_trajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp

JOINTS = ["x", "y", "z"]
START = 10.0  # s


def ramp_trajectory(start: float = START) -> object:
    """Rest to rest: 1 s at constant acceleration 0.01 m/s^2 on every axis, then 1 s of deceleration."""
    times = np.linspace(0.0, 2.0, 41)
    acceleration = np.where(times < 1.0, 0.01, -0.01)
    velocity = np.where(times < 1.0, 0.01 * times, 0.01 * (2.0 - times))
    position = np.where(times < 1.0, 0.005 * times**2, 0.01 - 0.005 * (2.0 - times) ** 2)
    received = ReceivedTrajectory(
        JOINTS,
        start,
        times.tolist(),
        np.tile(position[:, None], 3).tolist(),
        np.tile(velocity[:, None], 3).tolist(),
        np.tile(acceleration[:, None], 3).tolist(),
    )
    rest = AxisState(np.zeros(3), np.zeros(3), np.zeros(3))
    return accept_trajectory(received, JOINTS, (np.full(3, -1.0), np.full(3, 1.0)), start - 1.0, rest)


def test_without_authority_the_drive_holds_and_with_it_executes_the_trajectory():
    drive = AuthorityTrajectory(np.zeros(3))
    trajectory = ramp_trajectory()
    drive.load(trajectory)
    times = START + np.linspace(0.0, 1.5, 7)
    held = drive.demand(times)
    assert np.all(held[0] == 0.0) and np.all(held[1] == 0.0)
    drive.grant(AuthorityGrant(START, StopRamp(START + 5.0, 5.0, 100.0), False), START - 0.5)
    position, velocity, acceleration = drive.demand(times)
    for k, t in enumerate(times):
        expected = trajectory.sample(t)
        np.testing.assert_allclose(position[k], expected.position, atol=1e-15)
        np.testing.assert_allclose(velocity[k], expected.velocity, atol=1e-15)
        np.testing.assert_allclose(acceleration[k], expected.acceleration, atol=1e-12)


def test_a_drive_that_hears_no_more_stands_still_on_the_path_at_its_authority():
    drive = AuthorityTrajectory(np.zeros(3))
    trajectory = ramp_trajectory()
    drive.load(trajectory)
    authority = StopRamp(START + 0.5, 4.0, 40.0)
    drive.grant(AuthorityGrant(START, authority, False), START - 0.5)
    times = START + np.arange(1, 2001) * 1e-3
    position, velocity, _ = drive.demand(times)
    at_rest = times >= authority.end_time
    standstill = trajectory.sample(authority.standstill).position
    np.testing.assert_allclose(position[at_rest], np.tile(standstill, (at_rest.sum(), 1)), rtol=0, atol=1e-10)
    assert np.abs(velocity[at_rest]).max() < 1e-12
    assert np.abs(np.diff(position, axis=0)).max() < 0.01 * 1e-3 * 1.001  # no jump: never faster than planned


def test_grants_for_another_trajectory_or_after_the_start_move_nothing():
    drive = AuthorityTrajectory(np.zeros(3))
    drive.load(ramp_trajectory())
    drive.grant(AuthorityGrant(START + 1.0, StopRamp(START + 5.0, 5.0, 100.0), False), START - 0.5)
    assert drive.refused == "a grant for a trajectory this drive does not hold"
    drive.grant(AuthorityGrant(START, StopRamp(START + 5.0, 5.0, 100.0), False), START + 0.2)
    assert "after the trajectory's start" in drive.refused
    # nor does a stop: the drive never moved, and joining the stop from the trajectory's clock would jump along it
    drive.grant(AuthorityGrant(START, StopRamp(START + 0.1, 5.0, 100.0), True, "peer", "not ready"), START + 0.3)
    assert drive.refused == "first stop heard after the trajectory's start: holding"
    position = drive.demand(START + np.array([0.5, 1.0]))[0]
    assert np.all(position == 0.0)
