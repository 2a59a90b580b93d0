"""Faults of the simulated drives (testing and demos only), t in s after the trajectory's start:
- 'stall:<joint>@<t>' jams an axis; 'lag:<joint>@<t>' divides its loop bandwidth by LAG_FACTOR and drops its
  feed-forward (either backend);
- 'drive_fault:<joint>@<t>' puts the axis's CiA 402 drive into a fault with a controlled stop (EMCY, statusword
  fault bit; it finishes the authority it holds, or the coordinated stop it hears, then disables);
- 'drive_heartbeat:<positioner>@<t>' stops the heartbeats of the positioner's drives (they keep working);
- 'bus_silence:<positioner>@<t>' silences the positioner's CAN bus: its drives hear nothing and nothing is heard
  of them (cia402 backend only).
Nothing here exists on real drives."""

from __future__ import annotations

import re
from dataclasses import dataclass

AXIS_FAULTS = ("stall", "lag", "drive_fault")
BUS_FAULTS = ("drive_heartbeat", "bus_silence")
CANOPEN_FAULTS = ("drive_fault", *BUS_FAULTS)  # faults of the cia402 backend's drives and buses only
FAULT = re.compile(r"^([a-z_]+):([a-z0-9_]+)@(-?[0-9.]+)s?$")


@dataclass(frozen=True)
class SimFault:
    text: str
    kind: str  # one of AXIS_FAULTS or BUS_FAULTS
    positioner: int  # index in the cell
    axis: int | None  # 0, 1, 2 for AXIS_FAULTS; None for BUS_FAULTS
    time: float  # s after the trajectory start


def parse_sim_fault(text: str, joint_names: list[str]) -> SimFault:
    """Raises ValueError naming the text and what is allowed."""
    positioners = list(dict.fromkeys(name.rsplit("_", 1)[0] for name in joint_names))
    allowed = (
        f"expected {'|'.join(AXIS_FAULTS)}:<joint>@<seconds> (joint one of {joint_names}) or "
        f"{'|'.join(BUS_FAULTS)}:<positioner>@<seconds> (positioner one of {positioners})"
    )
    match = FAULT.match(text)
    if not match:
        raise ValueError(f"fault {text!r}: {allowed}")
    kind, target, time = match.group(1), match.group(2), float(match.group(3))
    if kind in AXIS_FAULTS and target in joint_names:
        index = joint_names.index(target)
        return SimFault(text, kind, index // 3, index % 3, time)
    if kind in BUS_FAULTS and target in positioners:
        return SimFault(text, kind, positioners.index(target), None, time)
    raise ValueError(f"fault {text!r}: {allowed}")
