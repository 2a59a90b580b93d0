import numpy as np
import pytest

from merging_sim.sim_faults import parse_sim_fault
from merging_sim.simulated_drive import LAG_FACTOR, ServoLoops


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


def test_drive_fault_specifications():
    fault = parse_sim_fault("stall:positioner_2_z@4s", ["positioner_1_x", "positioner_2_y", "positioner_2_z"])
    assert (fault.kind, fault.positioner, fault.axis, fault.time) == ("stall", 0, 2, 4.0)
    with pytest.raises(ValueError, match="explode:positioner_2_z@1"):
        parse_sim_fault("explode:positioner_2_z@1", ["positioner_2_z"])
