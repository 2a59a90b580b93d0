"""How long a watched signal (a peer driver's heartbeat, a driver's own drive feed) has
been silent, counted on the watcher's own running time, ROS-free.

A watcher that misses its own loop deadline was itself not running: on this machine the whole VM pauses for up
to ~90 ms at a time (measured with a busy loop), freezing every process at once. Such a pause is no evidence
against the peer, so the part of each late loop interval beyond one period is not counted as the peer's silence.
While the watcher runs on schedule, silence grows with the wall clock and a dead peer is caught at the timeout.
"""

from __future__ import annotations

from collections import deque


class WatchdogClock:
    """Ticked once per loop iteration at now (s, the common clock) from one thread; period is the loop period (s).

    Running time is wall time minus this watcher's own stalls. Each signal's newest stamp is converted to running
    time once, when first seen, so its silence keeps growing steadily however long it stays silent.
    """

    def __init__(self, period: float, memory: float = 2.0):
        self.period = period
        self.memory = memory  # s of own stalls kept to convert stamps that arrive late
        self.stalls: deque[tuple[float, float]] = deque()  # (begin, end) s of intervals this watcher was stalled
        self.total_stalled = 0.0  # s, since the first tick
        self.last_tick: float | None = None
        self.heard: dict[str, tuple[float, float]] = {}  # signal -> (newest stamp s, its running time s)

    def tick(self, now: float) -> None:
        """Record the loop iteration at now; an interval longer than 1.5 periods is a stall after its first."""
        if self.last_tick is not None and now - self.last_tick > 1.5 * self.period:
            self.stalls.append((self.last_tick + self.period, now))
            self.total_stalled += now - self.last_tick - self.period
        self.last_tick = now
        while self.stalls and self.stalls[0][1] < now - self.memory:
            self.stalls.popleft()

    def stalled_within(self, now: float, span: float) -> bool:
        """True when this watcher's latest stall ended less than span s before now: what it heard during the
        stall may still be waiting in its queues."""
        return bool(self.stalls) and now - self.stalls[-1][1] < span

    def running(self, t: float) -> float:
        """Running time s at wall time t (s, within the memory)."""
        stalled_after = sum(max(0.0, end - max(begin, t)) for begin, end in self.stalls)
        return t - (self.total_stalled - stalled_after)

    def silence(self, signal: str, last_heard: float, now: float) -> float:
        """s of running time from last_heard (the stamp of the signal's newest message) to now; negative for a
        stamp after now."""
        heard = self.heard.get(signal)
        if heard is None or heard[0] != last_heard:
            heard = (last_heard, self.running(last_heard))
            self.heard[signal] = heard
        return self.running(now) - heard[1]
