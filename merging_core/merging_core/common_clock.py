"""Times on the common clock (REP 103: s; stamps in integer ns) relative to a node's epoch, ROS-free.

Every node keeps its times in s after an epoch: the clock at its start-up, down to EPOCH_NS, so that nodes share
it and a float resolves it to ~1e-13 s (a time of ~1.8e9 s in a float is off by up to ~0.1 us, a jerk over a loop
period by ~2e-5 relative). Stamps stay integer ns until they become s after the epoch.
"""

from __future__ import annotations

EPOCH_NS = 1000 * 1_000_000_000  # ns: epochs are whole multiples of this


def clock_epoch_ns(now_ns: int) -> int:
    """The epoch (ns) of a node started at now_ns (ns)."""
    return now_ns // EPOCH_NS * EPOCH_NS


def seconds_after(ns: int, epoch_ns: int) -> float:
    """s after epoch_ns of the instant ns (both ns), exact in integers before the conversion."""
    return (ns - epoch_ns) * 1e-9


def ns_at(seconds: float, epoch_ns: int) -> int:
    """The instant (ns) seconds (s) after epoch_ns (ns)."""
    return round(seconds * 1e9) + epoch_ns
