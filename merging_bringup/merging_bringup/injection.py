"""Fault injection for demos and tests of the simulated cell: what to break, where, and when.

  stall:<joint>@<t>            the simulated drive's axis jams (e.g. stall:positioner_2_z@4s)
  lag:<joint>@<t>              the simulated axis loses bandwidth and feed-forward; its following error grows
  kill:<process>@<t>           SIGKILL of a node process: driver_positioner_<i>, planner, recorder, part_sim
  silence:<process>@<t>        SIGSTOP of a node process (it stops publishing; resumed after the merge, recorded)
  pause:<process>@<t>:<d>      SIGSTOP of a node process, SIGCONT d s later (e.g. pause:driver_positioner_2@3s:0.1s)
  drive_fault:<joint>@<t>      cia402: the axis's drive faults (EMCY, statusword fault bit) with a controlled stop
  drive_heartbeat:<positioner>@<t>  cia402: the positioner's drives stop their heartbeats (and keep working)
  bus_silence:<positioner>@<t> cia402: the positioner's CAN bus falls silent (nothing in, nothing out)
t in s after the common motion start (negative: before it, once the plan is verified).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from merging_sim.sim_faults import AXIS_FAULTS, BUS_FAULTS

INJECTION = re.compile(
    r"^(stall|lag|kill|silence|pause|drive_fault|drive_heartbeat|bus_silence):([a-z0-9_]+)@(-?[0-9.]+)s?(?::([0-9.]+)s?)?$"
)
PROCESS_FAULTS = ("kill", "silence", "pause")


@dataclass(frozen=True)
class Injection:
    kind: str
    target: str
    time: float
    duration: float = 0.0  # s, of a pause

    def stops_the_merge(self, heartbeat_timeout: float) -> bool:
        """Whether the safe reaction is a coordinated stop (the merge cannot go on) rather than completion."""
        if self.kind == "pause":
            return self.duration > heartbeat_timeout  # a shorter pause changes nothing in the motion
        return (
            self.kind in (*AXIS_FAULTS, *BUS_FAULTS) or self.target.startswith("driver_") or self.target == "part_sim"
        )


def parse_injection(
    text: str, joint_names: list[str], process_names: list[str], positioner_names: list[str]
) -> Injection:
    """Raises ValueError naming the text and what is allowed."""
    match = INJECTION.match(text)
    if not match:
        raise ValueError(
            f"--inject {text!r}: expected <stall|lag|drive_fault|kill|silence|drive_heartbeat|bus_silence>:<target>"
            "@<seconds> or pause:<target>@<s>:<s>"
        )
    kind, target, time = match.group(1), match.group(2), float(match.group(3))
    if (kind == "pause") != (match.group(4) is not None):
        raise ValueError(f"--inject {text!r}: a pause, and only a pause, takes a duration (pause:<target>@<s>:<s>)")
    allowed = process_names if kind in PROCESS_FAULTS else positioner_names if kind in BUS_FAULTS else joint_names
    if target not in allowed:
        raise ValueError(f"--inject {text!r}: {kind} needs one of {allowed}, got {target!r}")
    return Injection(kind, target, time, float(match.group(4) or 0.0))


def drive_faults(injections: list[Injection]) -> list[str]:
    """The simulated cell's 'faults' parameter (merging_sim.sim_faults)."""
    return [f"{i.kind}:{i.target}@{i.time}" for i in injections if i.kind in (*AXIS_FAULTS, *BUS_FAULTS)]
