import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from merging_planner_node.watchdog_clock import WatchdogClock

PERIOD = 0.01


def run(ticks):
    clock = WatchdogClock(PERIOD)
    for now in ticks:
        clock.tick(now)
    return clock


@given(st.lists(st.floats(0.0, 0.4 * PERIOD), min_size=5, max_size=200), st.floats(0.0, 1.0))
def test_on_schedule_silence_is_wall_time(jitters, last_heard_fraction):
    ticks = 100.0 + PERIOD * np.arange(len(jitters)) + np.array(jitters)
    clock = run(ticks)
    last_heard = ticks[0] + last_heard_fraction * (ticks[-1] - ticks[0])
    assert clock.silence(last_heard, ticks[-1]) == ticks[-1] - last_heard


@given(st.floats(1.6 * PERIOD, 0.5), st.integers(1, 20))
def test_own_stall_is_not_counted_against_the_peer(stall, ticks_after):
    before = 100.0 + PERIOD * np.arange(10)
    after = before[-1] + stall + PERIOD * np.arange(ticks_after)
    clock = run(np.concatenate([before, after]))
    last_heard = before[-1]  # the peer was heard just before the machine paused
    silence = clock.silence(last_heard, after[-1])
    assert np.isclose(silence, PERIOD + PERIOD * (ticks_after - 1))


def test_dead_peer_is_caught_at_the_timeout_despite_earlier_stalls():
    ticks = list(100.0 + PERIOD * np.arange(10))
    ticks += list(ticks[-1] + 0.08 + PERIOD * np.arange(20))  # an 80 ms pause of the whole machine
    clock = run(ticks)
    last_heard = ticks[12]  # the peer died after the pause
    assert np.isclose(clock.silence(last_heard, ticks[-1]), ticks[-1] - last_heard)


def test_stalls_older_than_the_memory_are_forgotten():
    clock = WatchdogClock(PERIOD, memory=1.0)
    clock.tick(100.0)
    clock.tick(100.1)
    for now in 100.1 + PERIOD * np.arange(1, 200):
        clock.tick(now)
    assert not clock.stalls
    assert np.isclose(clock.silence(100.0, 102.0), 2.0)
