"""Fault injection for demos and tests of the simulated cell: what to break, where, and when.

  stall:<joint>@<t>     the simulated axis jams (e.g. stall:positioner_2_z@4s)
  lag:<joint>@<t>       the simulated axis loses bandwidth and feed-forward; its following error grows
  kill:<process>@<t>    SIGKILL of a node process: driver_positioner_<i>, planner, recorder, part_sim
  silence:<process>@<t> SIGSTOP of a node process (it stops publishing; resumed before shutdown)
t in s after the common motion start.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

INJECTION = re.compile(r"^(stall|lag|kill|silence):([a-z0-9_]+)@([0-9.]+)s?$")
PROCESS_FAULTS = ("kill", "silence")


@dataclass(frozen=True)
class Injection:
    kind: str
    target: str
    time: float

    @property
    def stops_the_merge(self) -> bool:
        """Whether the safe reaction is a coordinated stop (the merge cannot go on) rather than completion."""
        return self.kind in ("stall", "lag") or self.target.startswith("driver_") or self.target == "part_sim"


def parse_injection(text: str, joint_names: list[str], process_names: list[str]) -> Injection:
    """Raises ValueError naming the text and what is allowed."""
    match = INJECTION.match(text)
    if not match:
        raise ValueError(f"--inject {text!r}: expected <stall|lag|kill|silence>:<target>@<seconds>")
    kind, target, time = match.group(1), match.group(2), float(match.group(3))
    allowed = process_names if kind in PROCESS_FAULTS else joint_names
    if target not in allowed:
        raise ValueError(f"--inject {text!r}: {kind} needs one of {allowed}, got {target!r}")
    return Injection(kind, target, time)


def driver_faults(injections: list[Injection]) -> dict[str, str]:
    """positioner name -> the driver's 'fault' parameter (stall|lag:<axis>@<t>)."""
    faults = {}
    for injection in injections:
        if injection.kind in ("stall", "lag"):
            positioner, axis = injection.target.rsplit("_", 1)
            faults[positioner] = f"{injection.kind}:{axis}@{injection.time}"
    return faults
