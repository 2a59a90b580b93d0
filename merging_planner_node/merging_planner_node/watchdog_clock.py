"""How long a watched signal (a peer driver's heartbeat, the force feed, a driver's reports to the part sim) has
been silent, counted on the watcher's own running time, ROS-free.

A watcher that misses its own loop deadline was itself not running: on this machine the whole VM pauses for up
to ~90 ms at a time (measured with a busy loop), freezing every process at once. Such a pause is no evidence
against the peer, so the part of each late loop interval beyond one period is not counted as the peer's silence.
While the watcher runs on schedule, silence grows with the wall clock and a dead peer is caught at the timeout.
"""

from __future__ import annotations

from collections import deque


class WatchdogClock:
    """Ticked once per loop iteration at now (s, the common clock); period is the loop period (s)."""

    def __init__(self, period: float, memory: float = 2.0):
        self.period = period
        self.memory = memory  # s of own stalls kept; silences longer than this are counted on the wall clock
        self.stalls: deque[tuple[float, float]] = deque()  # (begin, end) s of intervals this watcher was stalled
        self.last_tick: float | None = None

    def tick(self, now: float) -> None:
        """Record the loop iteration at now; an interval longer than 1.5 periods is a stall after its first."""
        if self.last_tick is not None and now - self.last_tick > 1.5 * self.period:
            self.stalls.append((self.last_tick + self.period, now))
        self.last_tick = now
        while self.stalls and self.stalls[0][1] < now - self.memory:
            self.stalls.popleft()

    def stalled_between(self, begin: float, end: float) -> float:
        """s of own stalls within [begin, end]."""
        return sum(max(0.0, min(stop, end) - max(start, begin)) for start, stop in self.stalls)

    def silence(self, last_heard: float, now: float) -> float:
        """s since last_heard (the stamp of the newest message) during which this watcher was running; negative for
        a stamp after now."""
        return now - last_heard - self.stalled_between(last_heard, now)
