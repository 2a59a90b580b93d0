"""The instants of a bus's SYNC from when its frames, or the drives' answers to them, were heard (ns of the common
clock), ROS-free. A frame is heard late by the listener's scheduling, never early, so the estimate keeps to the
period's grid through the earliest arrivals: a CSP master and the drives then agree on each SYNC instant to the bus
latency, not to their processes' jitter."""

from __future__ import annotations

import math

LATE_FRACTION = 0.75  # of a period: a frame heard up to this late belongs to the SYNC before
SLEW = 0.05  # of the lateness: how fast the grid follows frames that are all late (the SYNC producer's drift)
RESTART_PERIODS = 8  # a silence this long (periods) restarts the grid at the next frame


class SyncEstimate:
    """The SYNC grid of one bus: period (ns), anchored at the earliest arrivals."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self.last_ns: float | None = None  # the newest SYNC instant estimated

    def heard(self, heard_ns: int) -> int:
        """The instant (ns) of the SYNC whose frame (or answer) was heard at heard_ns."""
        period, last = self.period_ns, self.last_ns
        if last is None or heard_ns - last > RESTART_PERIODS * period or heard_ns < last:
            self.last_ns = float(heard_ns)
            return heard_ns
        count = max(1, math.floor((heard_ns - last) / period + 1.0 - LATE_FRACTION))
        predicted = last + count * period
        lateness = heard_ns - predicted
        self.last_ns = float(heard_ns) if lateness < 0 else predicted + SLEW * lateness
        return round(self.last_ns)
