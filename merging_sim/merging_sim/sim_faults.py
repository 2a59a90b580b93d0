"""Faults of the simulated drives (testing and demos only): 'stall:<joint>@<t>' jams an axis, 'lag:<joint>@<t>'
divides its loop bandwidth by LAG_FACTOR and drops its feed-forward; t in s after its trajectory's start. Nothing
here exists on real drives."""

from __future__ import annotations

import re
from dataclasses import dataclass

FAULT = re.compile(r"^(stall|lag):([a-z0-9_]+)_([xyz])@([0-9.]+)s?$")


@dataclass(frozen=True)
class SimFault:
    text: str
    kind: str  # stall | lag
    positioner: int  # index in the cell
    axis: int  # 0, 1, 2
    time: float  # s after the trajectory start


def parse_sim_fault(text: str, joint_names: list[str]) -> SimFault:
    """Raises ValueError naming the text and what is allowed."""
    match = FAULT.match(text)
    joint = f"{match.group(2)}_{match.group(3)}" if match else ""
    if not match or joint not in joint_names:
        raise ValueError(f"fault {text!r}: expected stall|lag:<joint>@<seconds>, joint one of {joint_names}")
    return SimFault(
        text, match.group(1), joint_names.index(joint) // 3, "xyz".index(match.group(3)), float(match.group(4))
    )
