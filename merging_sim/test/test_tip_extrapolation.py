import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from merging_sim.tip_extrapolation import DriveWatchdog, SimulatedDrives

WATCHDOG = DriveWatchdog(timeout=0.05, quick_stop=0.05)
vectors = st.lists(st.floats(-0.01, 0.01), min_size=3, max_size=3).map(np.array)


def extrapolate(drives, position, velocity, acceleration, age, silence=None, stamp=1.0):
    silence = age if silence is None else silence
    p, v = drives.tips(
        np.array([stamp]),
        position[None],
        velocity[None],
        acceleration[None],
        np.array([age]),
        np.array([silence]),
    )
    return p[0], v[0]


@given(vectors, vectors, vectors, st.floats(-0.02, 0.05))
def test_within_the_watchdog_a_tip_moves_on_with_its_reported_motion(position, velocity, acceleration, age):
    p, v = extrapolate(SimulatedDrives(WATCHDOG, 1), position, velocity, acceleration, age)
    np.testing.assert_allclose(p, position + velocity * age + acceleration * age**2 / 2, atol=1e-15)
    np.testing.assert_allclose(v, velocity + acceleration * age, atol=1e-15)


@given(vectors, vectors, st.floats(0.0, 0.04), st.floats(0.0, 0.2))
def test_a_pause_of_the_simulation_is_no_lost_drive(position, velocity, silence, pause):
    p, v = extrapolate(SimulatedDrives(WATCHDOG, 1), position, velocity, np.zeros(3), silence + pause, silence)
    np.testing.assert_allclose(p, position + velocity * (silence + pause), atol=1e-15)
    np.testing.assert_allclose(v, velocity, atol=1e-15)


@given(vectors, vectors, st.lists(st.tuples(st.floats(0.001, 0.02), st.floats(0.0, 0.1)), min_size=1, max_size=60))
def test_a_silent_drive_ramps_to_standstill_and_holds_through_later_pauses(position, velocity, steps):
    drives = SimulatedDrives(WATCHDOG, 1)
    age = silence = 0.0
    for running, pause in steps:  # steps of running time, some followed by a pause of the simulating machine
        silence += running
        age += running
        p, v = extrapolate(drives, position, velocity, np.zeros(3), age, silence)
        if silence > WATCHDOG.timeout:  # pauses only once the watchdog has fired
            age += pause
    if silence >= WATCHDOG.timeout + WATCHDOG.quick_stop:
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        # coasting for the timeout, then half the velocity over the ramp: the area under the velocity profile
        stopped = position + velocity * (WATCHDOG.timeout + WATCHDOG.quick_stop / 2)
        np.testing.assert_allclose(p, stopped, atol=1e-6 * np.abs(velocity).max() + 1e-15)


def test_the_ramp_is_continuous_in_position_and_velocity():
    drives = SimulatedDrives(WATCHDOG, 1)
    position, velocity = np.zeros(3), np.array([0.005, -0.002, 0.001])
    ages = np.linspace(0.0, 0.2, 2001)
    samples = [extrapolate(drives, position, velocity, np.zeros(3), age) for age in ages]
    p, v = np.array([s[0] for s in samples]), np.array([s[1] for s in samples])
    assert np.abs(np.diff(p, axis=0)).max() <= np.abs(velocity).max() * 1e-4 * 1.001
    assert np.abs(np.diff(v, axis=0)).max() <= np.abs(velocity).max() / WATCHDOG.quick_stop * 1e-4 * 1.001
    np.testing.assert_allclose(np.gradient(p[:, 0], ages), v[:, 0], atol=1e-4 * 0.005 / WATCHDOG.quick_stop)


def test_a_new_report_revives_a_stopped_drive():
    drives = SimulatedDrives(WATCHDOG, 1)
    extrapolate(drives, np.zeros(3), np.full(3, 0.01), np.zeros(3), 0.5, stamp=1.0)
    p, _ = extrapolate(drives, np.ones(3), np.full(3, 0.002), np.zeros(3), 0.01, stamp=1.6)
    np.testing.assert_allclose(p, 1.0 + 0.002 * 0.01)
    assert drives.fired == [None]
