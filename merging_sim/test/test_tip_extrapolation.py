import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from merging_sim.tip_extrapolation import DriveWatchdog, extrapolate_tips

WATCHDOG = DriveWatchdog(timeout=0.05, quick_stop=0.05)
vectors = st.lists(st.floats(-0.01, 0.01), min_size=3, max_size=3).map(np.array)


def extrapolate(position, velocity, acceleration, age, silence=None):
    silence = age if silence is None else silence
    p, v = extrapolate_tips(
        WATCHDOG, position[None], velocity[None], acceleration[None], np.array([age]), np.array([silence])
    )
    return p[0], v[0]


@given(vectors, vectors, vectors, st.floats(-0.02, 0.05))
def test_within_the_watchdog_a_tip_moves_on_with_its_reported_motion(position, velocity, acceleration, age):
    p, v = extrapolate(position, velocity, acceleration, age)
    np.testing.assert_allclose(p, position + velocity * age + acceleration * age**2 / 2, atol=1e-15)
    np.testing.assert_allclose(v, velocity + acceleration * age, atol=1e-15)


@given(vectors, vectors, st.floats(0.1, 10.0))
def test_a_silent_drive_stops_on_its_ramp_and_stays(position, velocity, age):
    p, v = extrapolate(position, velocity, np.zeros(3), age)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    # coasting for the timeout, then half the velocity over the ramp: the area under the velocity profile
    np.testing.assert_allclose(p, position + velocity * (WATCHDOG.timeout + WATCHDOG.quick_stop / 2), atol=1e-15)


@given(vectors, vectors, st.floats(0.0, 0.04), st.floats(0.0, 0.2))
def test_a_pause_of_the_simulation_is_no_lost_drive(position, velocity, silence, pause):
    p, v = extrapolate(position, velocity, np.zeros(3), silence + pause, silence)
    np.testing.assert_allclose(p, position + velocity * (silence + pause), atol=1e-15)
    np.testing.assert_allclose(v, velocity, atol=1e-15)


def test_the_ramp_is_continuous_in_position_and_velocity():
    position, velocity = np.zeros(3), np.array([0.005, -0.002, 0.001])
    ages = np.linspace(0.0, 0.2, 2001)
    p, v = extrapolate_tips(
        WATCHDOG,
        np.tile(position, (len(ages), 1)),
        np.tile(velocity, (len(ages), 1)),
        np.zeros((len(ages), 3)),
        ages,
        ages,
    )
    assert np.abs(np.diff(p, axis=0)).max() <= np.abs(velocity).max() * 1e-4 * 1.001
    assert np.abs(np.diff(v, axis=0)).max() <= np.abs(velocity).max() / WATCHDOG.quick_stop * 1e-4 * 1.001
    np.testing.assert_allclose(np.gradient(p[:, 0], ages), v[:, 0], atol=1e-4 * 0.005 / WATCHDOG.quick_stop)
