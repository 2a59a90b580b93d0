import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from merging_core.joint_trajectory import AxisState, ReceivedTrajectory, accept_trajectory
from merging_core.path_stop import StopCommand, StopRamp
from merging_sim.tip_extrapolation import DriveWatchdog, SimulatedDrives

WATCHDOG = DriveWatchdog(timeout=0.05)
vectors = st.lists(st.floats(-0.01, 0.01), min_size=3, max_size=3).map(np.array)
BASE = np.zeros((1, 3))
QUICK_STOP = np.full((1, 3), 0.05)  # m/s^2


def extrapolate(drives, position, velocity, acceleration, age, silence=None, stamp=1.0, now=1.0):
    silence = age if silence is None else silence
    p, v = drives.tips(
        np.array([stamp]), position[None], velocity[None], acceleration[None], np.array([age]),
        np.array([silence]), now, BASE,
    )  # fmt: skip
    return p[0], v[0]


@given(vectors, vectors, vectors, st.floats(-0.02, 0.05))
def test_within_the_watchdog_a_tip_moves_on_with_its_reported_motion(position, velocity, acceleration, age):
    p, v = extrapolate(SimulatedDrives(WATCHDOG, QUICK_STOP), position, velocity, acceleration, age)
    np.testing.assert_allclose(p, position + velocity * age + acceleration * age**2 / 2, atol=1e-15)
    np.testing.assert_allclose(v, velocity + acceleration * age, atol=1e-15)


@given(vectors, vectors, st.floats(0.0, 0.04), st.floats(0.0, 0.2))
def test_a_pause_of_the_simulation_is_no_lost_drive(position, velocity, silence, pause):
    p, v = extrapolate(SimulatedDrives(WATCHDOG, QUICK_STOP), position, velocity, np.zeros(3), silence + pause, silence)
    np.testing.assert_allclose(p, position + velocity * (silence + pause), atol=1e-15)
    np.testing.assert_allclose(v, velocity, atol=1e-15)


@given(vectors, vectors, st.floats(0.051, 1.0))
def test_a_silent_drive_without_a_trajectory_makes_its_quick_stop_and_holds(position, velocity, silence):
    p, v = extrapolate(SimulatedDrives(WATCHDOG, QUICK_STOP), position, velocity, np.zeros(3), silence)
    fired = position + velocity * WATCHDOG.timeout
    braking = np.minimum(silence - WATCHDOG.timeout, np.abs(velocity) / 0.05)
    np.testing.assert_allclose(p, fired + velocity * braking - np.sign(velocity) * 0.05 * braking**2 / 2, atol=1e-15)
    np.testing.assert_allclose(
        np.abs(v), np.maximum(np.abs(velocity) - 0.05 * (silence - WATCHDOG.timeout), 0.0), atol=1e-15
    )
    if silence - WATCHDOG.timeout >= 0.2:  # 10 mm/s at 50 mm/s^2: at rest after 0.2 s, where the ramp ended
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        np.testing.assert_allclose(p, fired + velocity * np.abs(velocity) / 0.05 / 2, atol=1e-15)


def test_a_silent_drive_follows_its_trajectory_and_the_coordinated_stop():
    times = np.linspace(0.0, 2.0, 21)
    positions = np.outer(times, [0.01, 0.0, 0.0])
    velocities = np.tile([0.01, 0.0, 0.0], (21, 1))
    velocities[-1] = 0.0
    received = ReceivedTrajectory(
        ["x", "y", "z"], 10.0, list(times), positions.tolist(), velocities.tolist(), np.zeros((21, 3)).tolist()
    )
    rest = AxisState(np.zeros(3), np.zeros(3), np.zeros(3))
    trajectory = accept_trajectory(received, ["x", "y", "z"], (np.full(3, -1.0), np.full(3, 1.0)), 10.0, rest)
    drives = SimulatedDrives(WATCHDOG, QUICK_STOP)
    drives.followers[0].follow(trajectory)
    ramp = StopRamp(10.9, 5.0, 100.0)
    drives.followers[0].hear(StopCommand(ramp, "peer", "heartbeat missing"), 10.85)
    p, v = extrapolate(drives, np.zeros(3), np.zeros(3), np.zeros(3), 0.3, stamp=10.6, now=10.8)
    np.testing.assert_allclose(p, trajectory.sample(10.8).position, atol=1e-9)
    p, v = extrapolate(drives, np.zeros(3), np.zeros(3), np.zeros(3), 1.0, stamp=10.6, now=12.0)
    np.testing.assert_allclose(p, trajectory.sample(ramp.standstill).position, atol=1e-9)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
