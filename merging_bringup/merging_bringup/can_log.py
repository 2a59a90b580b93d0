"""The CAN logs of a cia402 run (<bag>/can/<positioner>.log, candump -L format), read back with python-can's
CanutilsLogReader, ROS-free: per bus the frame rate and, by CANopen function code, what was on it."""

from __future__ import annotations

import collections
from dataclasses import dataclass, field
from pathlib import Path

import can

NMT, SYNC = 0x000, 0x080


@dataclass
class BusTraffic:
    """One bus's frames: count, span s, SYNCs, PDO frames by COB-ID, heartbeats and emergencies by node id,
    SDO frames, and the longest gap between SYNCs (s)."""

    name: str
    frames: int = 0
    span: float = 0.0
    syncs: int = 0
    pdos: collections.Counter = field(default_factory=collections.Counter)
    heartbeats: collections.Counter = field(default_factory=collections.Counter)
    emergencies: list[tuple[float, int, int]] = field(default_factory=list)  # (timestamp s, node, code)
    sdo_frames: int = 0
    longest_sync_gap: float = 0.0
    first: float = 0.0  # s, timestamp of the first frame

    @property
    def frame_rate(self) -> float:
        """frames/s over the log's span."""
        return self.frames / self.span if self.span > 0.0 else 0.0


def read_can_log(path: Path) -> BusTraffic:
    traffic = BusTraffic(path.stem)
    first = last = last_sync = None
    for msg in can.CanutilsLogReader(path):
        cob = msg.arbitration_id
        first = msg.timestamp if first is None else first
        last = msg.timestamp
        traffic.frames += 1
        function, node = cob & 0x780, cob & 0x7F
        if cob == SYNC:
            traffic.syncs += 1
            if last_sync is not None:
                traffic.longest_sync_gap = max(traffic.longest_sync_gap, msg.timestamp - last_sync)
            last_sync = msg.timestamp
        elif function == 0x080 and node:
            code = int.from_bytes(bytes(msg.data[0:2]), "little")
            traffic.emergencies.append((msg.timestamp, node, code))
        elif 0x180 <= cob < 0x580 or function == 0x680:
            traffic.pdos[cob] += 1
        elif function in (0x580, 0x600):
            traffic.sdo_frames += 1
        elif function == 0x700:
            traffic.heartbeats[node] += 1
    traffic.span = (last - first) if first is not None else 0.0
    traffic.first = first or 0.0
    return traffic


def read_can_logs(bag: Path) -> list[BusTraffic]:
    """Every bus log of a bag directory, by name; empty without a can/ folder."""
    directory = bag / "can"
    return [read_can_log(path) for path in sorted(directory.glob("*.log"))] if directory.is_dir() else []
