"""Epoch-relative times: an epoch is shared by nodes started within the same EPOCH_NS, and an instant survives the
round trip through s after the epoch exactly (to the ns) for a day either side of it."""

from hypothesis import given
from hypothesis import strategies as st

from merging_core.common_clock import EPOCH_NS, clock_epoch_ns, ns_at, seconds_after

NOW_NS = st.integers(1_600_000_000 * 10**9, 2_200_000_000 * 10**9)  # 2020 .. 2039


@given(NOW_NS)
def test_the_epoch_is_the_start_up_down_to_a_whole_epoch_step(now_ns):
    epoch_ns = clock_epoch_ns(now_ns)
    assert epoch_ns % EPOCH_NS == 0 and epoch_ns <= now_ns < epoch_ns + EPOCH_NS


@given(NOW_NS, st.integers(-86_400 * 10**9, 86_400 * 10**9))
def test_an_instant_survives_the_round_trip_through_seconds_after_the_epoch(now_ns, offset_ns):
    epoch_ns = clock_epoch_ns(now_ns)
    instant_ns = epoch_ns + offset_ns
    assert ns_at(seconds_after(instant_ns, epoch_ns), epoch_ns) == instant_ns
    assert abs(seconds_after(instant_ns, epoch_ns) - offset_ns / 1e9) <= 1e-13 * max(1.0, abs(offset_ns) / 1e9)
