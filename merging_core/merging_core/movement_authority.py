"""Movement authority, ROS-free, times in s (or ns) of the common clock: how far along its trajectory a drive may go.

A drive executes its positioner's trajectory on its own clock. Its driver keeps granting it authority: the
trajectory clock runs at rate 1 until the authority's ramp starts, then slows along the path to standstill within
the e-stop limits (a path_stop.StopRamp designed over all 12 axes). While all is well the driver moves the ramp
later every AUTHORITY_STEP_NS, so that it always starts between authority_lead - AUTHORITY_STEP and authority_lead
ahead of now; a drive that hears no more finishes its authority and stands still on the path. Every driver grants
ramps that start on the same grid of the common clock, designed from the same trajectories, so that the peers of a
lost driver, which hear it silent after heartbeat_timeout, stop on the very ramp its drives follow.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from .path_stop import StopRamp

AUTHORITY_STEP_NS = 50_000_000  # ns between the instants at which an authority may end
# s: the time a driver's stop needs from its decision to its drives (its loop step, delivery, the drive's cycle):
# heartbeat_timeout + AUTHORITY_MARGIN must fit in the shortest lead, authority_lead - AUTHORITY_STEP
AUTHORITY_MARGIN = 0.25
SAME_TRAJECTORY = 1e-6  # s: a grant names its trajectory by the start, sent in integer ns


def authority_start_ns(now_ns: int, lead: float) -> int:
    """The ramp start (ns) of the authority granted at now_ns: the latest grid instant at most lead (s) ahead."""
    return (now_ns + round(lead * 1e9)) // AUTHORITY_STEP_NS * AUTHORITY_STEP_NS


def shortest_lead(lead: float) -> float:
    """s: the least time between a grant and the start of its ramp."""
    return lead - AUTHORITY_STEP_NS * 1e-9


@dataclass(frozen=True)
class AuthorityGrant:
    """A driver's command as its drives (and its peers) hear it: the trajectory it refers to (by its start, s), the
    ramp that ends the authority or, stopping, the coordinated stop's ramp, and for a stop who asked and why."""

    trajectory_start: float
    ramp: StopRamp
    stopping: bool
    origin: str = ""
    reason: str = ""


@functools.lru_cache(maxsize=64)
def stop_ramp(start: float, deceleration: float, jerk: float, trajectory_acceleration: float) -> StopRamp:
    """The StopRamp of a heard command, designed once: a driver repeats one ramp for AUTHORITY_STEP (five loops) to
    its drives and its three peers, and designing one costs ~0.1 ms."""
    return StopRamp(start, deceleration, jerk, trajectory_acceleration)


@dataclass(frozen=True)
class HeardCommand:
    """A driver's command as a peer hears it, times in s: when it was sent, the trajectory it refers to, and the
    ramp's start and shape (deceleration 0: a heartbeat that grants nothing). The ramp itself is designed only when
    asked for (grant)."""

    stamp: float
    trajectory_start: float
    ramp_start: float
    deceleration: float
    jerk: float
    trajectory_acceleration: float
    stopping: bool
    origin: str = ""
    reason: str = ""

    @property
    def grants(self) -> bool:
        return self.deceleration > 0.0

    def grant(self) -> AuthorityGrant | None:
        """The authority this command grants, or None for a heartbeat that grants nothing."""
        if not self.grants:
            return None
        ramp = stop_ramp(self.ramp_start, self.deceleration, self.jerk, self.trajectory_acceleration)
        return AuthorityGrant(self.trajectory_start, ramp, self.stopping, self.origin, self.reason)
