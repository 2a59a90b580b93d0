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
