import numpy as np
import pytest

from merging_core.joint_trajectory import AxisState, ReceivedTrajectory, accept_trajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp
from merging_sim.sim_faults import parse_sim_fault
from merging_sim.simulated_drive import LAG_FACTOR, ServoLoops, SimulatedDrive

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


def test_servo_follows_with_the_error_of_a_real_drive_and_settles():
    servos = ServoLoops(np.zeros(3), bandwidth=30.0)
    times = np.arange(0, 1000) * 1e-3  # the sub-steps' starts
    acceleration = 0.01
    servos.advance(np.tile(acceleration * times[:, None] ** 2 / 2, 3), np.tile(acceleration * times[:, None], 3), 1e-3)
    lag = acceleration / 2 - servos.position[0]  # at the end, t = 1 s
    assert lag == pytest.approx(
        acceleration / 30.0**2, rel=0.2
    )  # a / w^2 of a position loop with velocity feed-forward
    servos.advance(np.full((2000, 3), 0.005), np.zeros((2000, 3)), 1e-3)
    np.testing.assert_allclose(servos.position, 0.005, atol=1e-9)


def test_a_stalled_axis_stays_and_a_lagging_one_falls_behind():
    servos = ServoLoops(np.zeros(3), bandwidth=100.0)
    servos.inject("stall", 0)
    servos.inject("lag", 1)
    times = np.arange(0, 500) * 1e-3
    servos.advance(np.tile(0.01 * times[:, None], 3), np.full((500, 3), 0.01), 1e-3)
    assert servos.position[0] == 0.0 and servos.velocity[0] == 0.0
    # no feed-forward and bandwidth / LAG_FACTOR: about 2 v / w behind once settled
    assert servos.position[2] - servos.position[1] > 0.5 * 2 * 0.01 / (100.0 / LAG_FACTOR)


def test_without_authority_the_drive_holds_and_with_it_executes_the_trajectory():
    drive = SimulatedDrive(np.zeros(3))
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
    drive = SimulatedDrive(np.zeros(3))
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
    drive = SimulatedDrive(np.zeros(3))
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


def test_drive_fault_specifications():
    fault = parse_sim_fault("stall:positioner_2_z@4s", ["positioner_1_x", "positioner_2_y", "positioner_2_z"])
    assert (fault.kind, fault.positioner, fault.axis, fault.time) == ("stall", 0, 2, 4.0)
    with pytest.raises(ValueError, match="explode:positioner_2_z@1"):
        parse_sim_fault("explode:positioner_2_z@1", ["positioner_2_z"])
