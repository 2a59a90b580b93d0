import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_bringup.report import RESTING_REFERENCE, rest_time

RATE_NS = 20_000_000  # the drivers' 50 Hz references


@settings(max_examples=50)
@given(st.floats(0.05, 0.4), st.floats(0.0, 0.02), st.floats(1e-3, 1e-2))
def test_the_rest_time_of_a_sampled_ramp_is_found_between_its_samples(stop, first_sample, v0):
    """A reference braking with a jerk-limited final phase (v = j r^2 / 2) comes to rest at stop s after the ramp
    start; sampled every 20 ms from first_sample s, its rest time is found to 1 us (and the time it spends slower
    than RESTING_REFERENCE), not to the sampling interval."""
    jerk = 2.0 * v0 / stop**2  # one phase from v0 to rest: v = v0 (r / stop)^2, a = -2 v0 r / stop^2
    ramp_ns = 5_000_000_000
    times = ramp_ns + round(first_sample * 1e9) + RATE_NS * np.arange(40)
    remaining = np.clip(stop - (times - ramp_ns) * 1e-9, 0.0, None)
    velocity, acceleration = 0.5 * jerk * remaining**2, -jerk * remaining
    # a sample slower than RESTING_REFERENCE is at rest: it is so within sqrt(2 RESTING_REFERENCE / jerk) of the stop
    within = 1e-6 + np.sqrt(2.0 * RESTING_REFERENCE / jerk)
    assert abs(rest_time(times, velocity, acceleration, ramp_ns) - max(stop, first_sample)) < within


def test_a_reference_that_never_rests_has_no_rest_time():
    times = np.arange(5) * RATE_NS
    assert rest_time(times, np.full(5, 1e-3), np.zeros(5), 0) == float("inf")
