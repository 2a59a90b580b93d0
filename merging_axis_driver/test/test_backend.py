import numpy as np
import pytest

from merging_axis_driver.backend import SimServoBackend
from merging_core.joint_trajectory import AxisState


def test_servo_follows_with_realistic_error_and_settles():
    backend = SimServoBackend(np.zeros(3), bandwidth=30.0)
    acceleration = 0.01
    for k in range(1, 1001):
        t = k * 0.001
        backend.write(AxisState(np.full(3, acceleration * t * t / 2), np.full(3, acceleration * t), np.zeros(3)), 0.001)
    lag = acceleration * 1.0**2 / 2 - backend.read().position[0]  # read() is the state at the last setpoint
    assert lag == pytest.approx(acceleration / 30.0**2, rel=0.5)  # following error a / w^2 of the position loop
    for _ in range(200):
        backend.write(AxisState(np.full(3, 0.005), np.zeros(3), np.zeros(3)), 0.01)
    np.testing.assert_allclose(backend.read().position, 0.005, atol=1e-9)


def test_a_stalled_axis_stays_and_a_lagging_one_falls_behind():
    backend = SimServoBackend(np.zeros(3), bandwidth=100.0)
    backend.inject("stall", 0, lag_factor=4.0)
    backend.inject("lag", 1, lag_factor=4.0)
    for k in range(1, 501):
        t = k * 0.001
        backend.write(AxisState(np.full(3, 0.01 * t), np.full(3, 0.01), np.zeros(3)), 0.001)
    position = backend.read().position
    assert position[0] == 0.0
    assert position[1] < position[2] - 1e-4  # no feed-forward, a quarter of the bandwidth: about 2 v / w behind
    assert position[2] == pytest.approx(0.005, abs=2e-5)
