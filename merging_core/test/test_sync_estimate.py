import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from merging_core.sync_estimate import SLEW, SyncEstimate

PERIOD_NS = 20_000_000


@given(
    st.integers(0, 10**12),
    st.lists(st.integers(0, 5_000_000), min_size=40, max_size=200),
    st.integers(2, 6),
)
def test_the_estimate_keeps_to_the_sync_grid_through_late_frames(origin_ns, delays, every):
    """Frames heard up to 5 ms late, one in every few within 0.1 ms: each SYNC instant is estimated no later than
    the drift that SLEW allows since the last prompt frame, and never before the true one by more than 0.1 ms."""
    delays = [d if k % every else d % 100_000 for k, d in enumerate(delays)]
    estimate = SyncEstimate(PERIOD_NS)
    for k, delay in enumerate(delays):
        true_ns = origin_ns + k * PERIOD_NS
        error = estimate.heard(true_ns + delay) - true_ns
        if k >= every:
            assert -1 <= error <= 100_000 + SLEW * every * max(delays) + 1, (k, error)


def test_a_missed_sync_keeps_the_grid_and_a_long_silence_restarts_it():
    estimate = SyncEstimate(PERIOD_NS)
    assert estimate.heard(1_000_000_000) == 1_000_000_000
    assert estimate.heard(1_000_000_000 + 2 * PERIOD_NS + 3_000_000) == 1_000_000_000 + 2 * PERIOD_NS + 150_000
    later = 1_000_000_000 + 100 * PERIOD_NS + 7
    assert estimate.heard(later) == later
    assert np.isclose(estimate.period_ns, PERIOD_NS)
