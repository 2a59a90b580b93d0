"""How the drivers reach their drives, named once for every node and tool."""

from __future__ import annotations

from enum import StrEnum


class Backend(StrEnum):
    SIM = "sim"  # the simulated drives over ROS topics (drive/trajectory, drive/command, drive/state)
    CIA402 = "cia402"  # CiA 402 drives over CANopen, the driver as each bus's NMT master


DEFAULT_BACKEND = Backend.SIM
BACKEND_HELP = "how the drivers reach the drives: " + ", ".join(f"{b.value}" for b in Backend)


def backend_of(name: str) -> Backend:
    """The Backend named name; ValueError naming it and the choices otherwise."""
    try:
        return Backend(name)
    except ValueError:
        raise ValueError(f"backend {name!r}: expected one of {[b.value for b in Backend]}") from None
