"""Fault injection into the simulated servo (testing and demos only): 'stall:<axis>@<t>' freezes an axis,
'lag:<axis>@<t>' divides its loop bandwidth by 20 so that its following error grows; t in s from the trajectory
start. Nothing here exists on a fieldbus backend."""

from __future__ import annotations

import re
from dataclasses import dataclass

FAULT = re.compile(r"^(stall|lag):([xyz])@([0-9.]+)s?$")
LAG_FACTOR = 20.0


@dataclass(frozen=True)
class AxisFault:
    kind: str  # stall | lag
    axis: int  # 0, 1, 2
    time: float  # s after the trajectory start


def parse_fault(text: str) -> AxisFault | None:
    """'' -> None; raises ValueError naming the text otherwise."""
    if not text:
        return None
    match = FAULT.match(text)
    if not match:
        raise ValueError(f"fault {text!r}: expected stall|lag:<x|y|z>@<seconds>")
    return AxisFault(match.group(1), "xyz".index(match.group(2)), float(match.group(3)))
