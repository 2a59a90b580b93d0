"""The CiA 402 backend's bus settings (the system YAML's canopen section), apart from the planning model: which
buses, node ids and periods the drivers and the emulated drives use (merging_core.cia402_profile on the bus)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .config_fields import ConfigError, load_section, mapping, read_settings, setting

DEFAULT_NODE_IDS = ((11, 12, 13), (21, 22, 23), (31, 32, 33), (41, 42, 43))


@dataclass(frozen=True)
class Canopen:
    """One CAN channel per positioner on a python-can interface, the node ids of its x, y, z drives, the master's
    node id, the SYNC and heartbeat periods and the position encoders' resolution."""

    interface: str = setting("socketcan", "", "python-can interface of the buses", "name")
    channels: tuple[str, ...] = ("can0", "can1", "can2", "can3")  # one per positioner
    node_ids: tuple[tuple[int, int, int], ...] = DEFAULT_NODE_IDS  # per positioner: its x, y, z drives
    master_node_id: int = 127  # the drivers' node id as NMT master (each on its own bus)
    sync_period: float = setting(0.04, "s", "SYNC period of every bus")
    heartbeat_period: float = setting(0.1, "s", "heartbeat period of the drives and of the master")
    increments_per_metre: float = setting(1e8, "1/m", "position encoder increments per metre of axis travel")


def _node_id(value, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 127:
        raise ConfigError(f"{key}: expected a CANopen node id 1..127, got {value!r}")
    return value


def canopen_from_dict(fields: dict) -> Canopen:
    """The canopen section, checked; raises ConfigError naming the key."""
    fields = mapping(fields, "canopen")
    values = read_settings(Canopen, fields, "canopen", ("channels", "node_ids", "master_node_id"))
    default = Canopen()
    channels = fields.get("channels", list(default.channels))
    if not isinstance(channels, list) or len(channels) != 4 or not all(isinstance(c, str) and c for c in channels):
        raise ConfigError(f"canopen.channels: expected 4 channel names, one per positioner, got {channels!r}")
    node_ids = fields.get("node_ids", [list(ids) for ids in default.node_ids])
    if (
        not isinstance(node_ids, list)
        or len(node_ids) != 4
        or not all(isinstance(r, list) and len(r) == 3 for r in node_ids)
    ):
        raise ConfigError(f"canopen.node_ids: expected 4 lists of 3 node ids (x, y, z), got {node_ids!r}")
    ids = tuple(
        tuple(_node_id(v, f"canopen.node_ids[{i}][{j}]") for j, v in enumerate(r)) for i, r in enumerate(node_ids)
    )
    master = _node_id(fields.get("master_node_id", default.master_node_id), "canopen.master_node_id")
    for i, row in enumerate(ids):
        if len(set(row)) < 3 or master in row:
            raise ConfigError(
                f"canopen.node_ids[{i}]: {list(row)} must be distinct and differ from the master's {master}"
            )
    return Canopen(channels=tuple(channels), node_ids=ids, master_node_id=master, **values)


def load_canopen(path: str | Path) -> Canopen:
    """The canopen section of a system YAML file (defaults without one); ConfigError naming the file and key."""
    return load_section(path, lambda data: canopen_from_dict(mapping(data, "<root>").get("canopen", {})))
