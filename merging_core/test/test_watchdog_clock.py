import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from merging_core.watchdog_clock import WatchdogClock

PERIOD = 0.01


def run(ticks, clock=None):
    clock = clock or WatchdogClock(PERIOD)
    for now in ticks:
        clock.tick(now)
    return clock


@given(st.lists(st.floats(0.0, 0.4 * PERIOD), min_size=5, max_size=200), st.floats(0.0, 1.0))
def test_on_schedule_silence_is_wall_time(jitters, last_heard_fraction):
    ticks = 100.0 + PERIOD * np.arange(len(jitters)) + np.array(jitters)
    clock = run(ticks)
    last_heard = ticks[0] + last_heard_fraction * (ticks[-1] - ticks[0])
    assert np.isclose(clock.silence("peer", last_heard, ticks[-1]), ticks[-1] - last_heard, atol=1e-12)


@given(st.floats(1.6 * PERIOD, 0.5), st.integers(1, 20))
def test_own_stall_is_not_counted_against_the_peer(stall, ticks_after):
    before = 100.0 + PERIOD * np.arange(10)
    after = before[-1] + stall + PERIOD * np.arange(ticks_after)
    clock = run(np.concatenate([before, after]))
    last_heard = before[-1]  # the peer was heard just before the machine paused
    assert np.isclose(clock.silence("peer", last_heard, after[-1]), PERIOD * ticks_after)


def test_dead_peer_is_caught_at_the_timeout_despite_earlier_stalls():
    ticks = list(100.0 + PERIOD * np.arange(10))
    ticks += list(ticks[-1] + 0.08 + PERIOD * np.arange(20))  # an 80 ms pause of the whole machine
    clock = run(ticks)
    last_heard = ticks[12]  # the peer died after the pause
    assert np.isclose(clock.silence("peer", last_heard, ticks[-1]), ticks[-1] - last_heard)


@given(st.lists(st.floats(1.0, 8.0), min_size=1, max_size=40))
def test_a_long_silence_grows_with_running_time_after_stalls_are_forgotten(intervals_in_periods):
    clock = WatchdogClock(PERIOD, memory=0.5)
    now = 100.0
    clock.tick(now)
    silences = [clock.silence("dead peer", now, now)]
    for interval in intervals_in_periods + [1.0] * 100:  # stalls, then 1 s on schedule: they leave the memory
        previous = now
        now += interval * PERIOD
        clock.tick(now)
        silence = clock.silence("dead peer", 100.0, now)
        assert silence - silences[-1] >= PERIOD - 1e-9  # grows by at least a period per tick, never shrinks
        assert silence - silences[-1] <= now - previous + 1e-9
        silences.append(silence)
    assert np.isclose(silences[-1], now - 100.0 - clock.total_stalled)


def test_a_stamp_after_now_is_a_negative_silence():
    clock = run(100.0 + PERIOD * np.arange(5))
    assert np.isclose(clock.silence("peer", 100.045, 100.04), -0.005)


def test_a_stall_is_recent_for_the_span_after_it_ends():
    clock = run(100.0 + PERIOD * np.array([0, 1, 2, 12, 13]))  # a stall from 100.03 to 100.12
    assert clock.stalled_within(100.13, 2 * PERIOD)
    assert not clock.stalled_within(100.15, 2 * PERIOD)
    assert not run(100.0 + PERIOD * np.arange(5)).stalled_within(100.04, 2 * PERIOD)
