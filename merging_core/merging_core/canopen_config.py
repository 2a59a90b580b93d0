"""The CiA 402 backend's bus settings (the system YAML's canopen section), apart from the planning model: which
buses, node ids and periods the drivers and the emulated drives use, and the drive profile they speak:
table (merging_core.cia402_profile: the buffered trajectory under movement authority, this project's drives), csp
or ip (merging_core.cia402_standard: cyclic synchronous or interpolated position, any CiA 402 drive, from its own
EDS)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path

from . import cia402_profile, cia402_standard
from .config_fields import ConfigError, load_section, mapping, read_settings, setting

DEFAULT_NODE_IDS = ((11, 12, 13), (21, 22, 23), (31, 32, 33), (41, 42, 43))


class DriveProfile(StrEnum):
    """How the drivers command the drives' motion."""

    TABLE = "table"  # the verified trajectory buffered in the drive, executed under movement authority
    CSP = "csp"  # cyclic synchronous position (CiA 402 mode 8): a target position before every SYNC
    IP = "ip"  # interpolated position (CiA 402 mode 7, linear): set-points into the drive's buffer, one per SYNC

    @property
    def mode(self) -> int | None:
        """The CiA 402 mode of operation of a standard profile (None: table, the project's own)."""
        return {
            DriveProfile.CSP: cia402_standard.CYCLIC_SYNCHRONOUS_POSITION,
            DriveProfile.IP: cia402_standard.INTERPOLATED_POSITION,
        }.get(self)


def drive_profile_of(name: str) -> DriveProfile:
    """The profile named name; ConfigError naming it and the choices otherwise."""
    try:
        return DriveProfile(name)
    except ValueError:
        choices = ", ".join(p.value for p in DriveProfile)
        raise ConfigError(f"canopen.profile: {name!r} is not a drive profile ({choices})") from None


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
    profile: DriveProfile = DriveProfile.TABLE
    eds: Path | None = None  # the drives' EDS (relative to the YAML); None: the profile's default

    def eds_file(self) -> Path:
        """The drives' EDS: the one the YAML names, else table's own or the standard mode's vendor EDS
        (merging_core.cia402_standard.default_eds)."""
        if self.eds is not None:
            return self.eds
        mode = self.profile.mode
        return cia402_profile.EDS_FILE if mode is None else cia402_standard.default_eds(mode)

    def with_profile(self, name: str) -> Canopen:
        """These settings with another profile ('' keeps this one's); ConfigError naming an unknown one."""
        return replace(self, profile=drive_profile_of(name)) if name else self


def _node_id(value, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 127:
        raise ConfigError(f"{key}: expected a CANopen node id 1..127, got {value!r}")
    return value


def canopen_from_dict(fields: dict) -> Canopen:
    """The canopen section, checked; raises ConfigError naming the key."""
    fields = mapping(fields, "canopen")
    values = read_settings(Canopen, fields, "canopen", ("channels", "node_ids", "master_node_id", "profile", "eds"))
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
    profile = drive_profile_of(fields.get("profile", default.profile.value))
    eds = fields.get("eds")
    if eds is not None and (not isinstance(eds, str) or not eds):
        raise ConfigError(f"canopen.eds: expected the path of an EDS file, got {eds!r}")
    return Canopen(
        channels=tuple(channels),
        node_ids=ids,
        master_node_id=master,
        profile=profile,
        eds=Path(eds) if eds else None,
        **values,
    )


def load_canopen(path: str | Path) -> Canopen:
    """The canopen section of a system YAML file (defaults without one), its EDS path relative to the file;
    ConfigError naming the file and key."""
    config = load_section(path, lambda data: canopen_from_dict(mapping(data, "<root>").get("canopen", {})))
    if config.eds is not None and not config.eds.is_absolute():
        config = replace(config, eds=Path(path).resolve().parent / config.eds)
    return config
