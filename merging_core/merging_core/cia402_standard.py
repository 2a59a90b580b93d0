"""Cyclic synchronous position (CSP, CiA 402 mode 8) as a drive's own EDS describes it, ROS-free: the objects the
master needs and may write, checked against the device's object dictionary before anything is written, and the
PDOs it maps from what that EDS marks mappable. One home for the master (merging_axis_driver.csp_master) and the
emulated standard drives (merging_sim.emulated_csp_drives).

In CSP the drive holds nothing ahead: the master sends a target position (0x607A) before every SYNC; the drive takes
it at the SYNC and reaches it one interpolation period (0x60C2) later. Drive-side protection is what the standard
offers: software position limits (0x607D), following-error window and time (0x6065, 0x6066), quick stop (0x605A,
0x6085) and what a lost master or bus makes the drive do (heartbeat consumer 0x1016, abort connection 0x6007).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import canopen

from . import cia402_profile as profile

STANDARD_EDS_FILE = Path(__file__).resolve().parent / "config" / "vendor" / "ros2_canopen_cia402_slave.eds"
DEVICE_PROFILE_MASK, DRIVE_PROFILE = 0xFFFF, 0x0192  # 0x1000: the low 16 bits name CiA 402
IDENTITY = 0x1018  # sub 1 vendor id, sub 2 product code
ABORT_CONNECTION_OPTION = 0x6007  # 3: quick stop when the master or bus is lost
QUICK_STOP_OPTION = 0x605A  # 2: slow down on the quick stop ramp, then switch on disabled
FOLLOWING_ERROR_TIMEOUT = 0x6066  # UNSIGNED16, ms
TARGET_POSITION = 0x607A  # INTEGER32, increments
SOFTWARE_POSITION_LIMIT = 0x607D  # sub 1 min, sub 2 max, INTEGER32 increments
QUICK_STOP_DECELERATION = 0x6085  # UNSIGNED32, increments/s^2
INTERPOLATION_TIME_PERIOD = 0x60C2  # sub 1 units (UNSIGNED8), sub 2 index (INTEGER8): units x 10^index s
SUPPORTED_DRIVE_MODES = 0x6502  # bit (mode - 1) set for each mode the drive supports
CYCLIC_SYNCHRONOUS_POSITION = 8
ABORT_QUICK_STOP, QUICK_STOP_RAMP = 3, 2
RPDO_COB_BASE, TPDO_COB_BASES = 0x200, (0x180, 0x280, 0x380, 0x480)  # + node id (the predefined connection set)
PDO_BITS = 64

RPDO_TARGET = ((profile.CONTROLWORD, 16), (TARGET_POSITION, 32))  # before every SYNC
TPDO_POSITION = ((profile.STATUSWORD, 16), (profile.POSITION_ACTUAL, 32))  # on every SYNC
TPDO_MOTION_CANDIDATES = ((profile.VELOCITY_ACTUAL, 32), (profile.FORCE_ACTUAL, 16))  # on every SYNC, where mappable
# what a drive cannot protect against when its EDS lacks the object (or has it read-only)
PROTECTION_GAPS = (
    (profile.CONSUMER_HEARTBEAT, "a lost master (no heartbeat consumer 0x1016)"),
    (ABORT_CONNECTION_OPTION, "its reaction to a lost connection is its firmware's (no 0x6007)"),
    (FOLLOWING_ERROR_TIMEOUT, "following error only from the window, without a time (no 0x6066)"),
    (SOFTWARE_POSITION_LIMIT, "travel beyond the stroke (no 0x607D)"),
    (QUICK_STOP_DECELERATION, "a quick stop at a_stop (no 0x6085)"),
)
REQUIRED = (
    profile.DEVICE_TYPE,
    profile.CONTROLWORD,
    profile.STATUSWORD,
    profile.MODES_OF_OPERATION,
    TARGET_POSITION,
    profile.POSITION_ACTUAL,
    INTERPOLATION_TIME_PERIOD,
    SUPPORTED_DRIVE_MODES,
)


class EdsError(ValueError):
    """A drive's EDS that cannot serve the profile; the message names the node, the object and why."""


def load_eds(path: str | Path, node_id: int) -> canopen.ObjectDictionary:
    """The object dictionary of an EDS file; EdsError naming the file when it is missing or unparsable."""
    path = Path(path)
    if not path.is_file():
        raise EdsError(f"drive {node_id}: EDS {path} does not exist")
    try:
        return canopen.import_od(str(path), node_id)
    except Exception as error:  # the parser raises whatever its INI and type handling meet
        raise EdsError(f"drive {node_id}: EDS {path} cannot be read: {error}") from error


def _variable(od, index: int, subindex: int = 0):
    entry = od.get(index)
    if entry is None:
        return None
    if isinstance(entry, canopen.objectdictionary.ODVariable):
        return entry if subindex == 0 else None
    return entry.get(subindex)


def writable(od, index: int, subindex: int = 0) -> bool:
    """Whether the EDS lists the object and lets the master write it."""
    variable = _variable(od, index, subindex)
    return variable is not None and "w" in variable.access_type


def _pdo_count(od, base: int) -> int:
    return sum(1 for index in range(base, base + 0x200) if index in od)


@dataclass(frozen=True)
class CspLayout:
    """What the master maps and writes on one drive, from its EDS: the RPDO it sends before each SYNC, the TPDOs the
    drive sends on each SYNC, the protection objects it can write, and what the drive cannot protect against."""

    rpdo: tuple[tuple[int, int], ...]
    tpdos: tuple[tuple[tuple[int, int], ...], ...]
    protections: frozenset[int]
    unprotected: tuple[str, ...]

    @property
    def reports_force(self) -> bool:
        return any(index == profile.FORCE_ACTUAL for layout in self.tpdos for index, _ in layout)


def _check_mappable(od, layout, node_id: int, eds: str, direction: str) -> None:
    bits = 0
    for index, size in layout:
        variable = _variable(od, index)
        if variable is None or not variable.pdo_mappable:
            raise EdsError(f"drive {node_id}: 0x{index:04X} is not PDO-mappable in {eds} ({direction})")
        bits += size
    if bits > PDO_BITS:
        raise EdsError(f"drive {node_id}: {direction} of {bits} bits exceeds {PDO_BITS} bits")


def csp_layout(od, node_id: int, eds: str) -> CspLayout:
    """The CSP layout of a drive's object dictionary; EdsError naming the object when the EDS lacks one the profile
    needs, marks it unmappable or read-only, or has too few PDOs."""
    for index in REQUIRED:
        if index not in od:
            raise EdsError(f"drive {node_id}: {eds} has no 0x{index:04X}, which cyclic synchronous position needs")
    for index, subindex in ((profile.CONTROLWORD, 0), (profile.MODES_OF_OPERATION, 0), (TARGET_POSITION, 0)):
        if not writable(od, index, subindex):
            raise EdsError(f"drive {node_id}: 0x{index:04X} is read-only in {eds}")
    for sub in (1, 2):
        if not writable(od, INTERPOLATION_TIME_PERIOD, sub):
            raise EdsError(f"drive {node_id}: 0x60C2 sub {sub} (interpolation time period) is read-only in {eds}")
    _check_mappable(od, RPDO_TARGET, node_id, eds, "RPDO 1")
    _check_mappable(od, TPDO_POSITION, node_id, eds, "TPDO 1")
    motion = tuple(
        (index, bits)
        for index, bits in TPDO_MOTION_CANDIDATES
        if (variable := _variable(od, index)) is not None and variable.pdo_mappable
    )
    tpdos = (TPDO_POSITION, motion) if motion else (TPDO_POSITION,)
    if _pdo_count(od, profile.RPDO_MAPPING) < 1 or _pdo_count(od, profile.TPDO_MAPPING) < len(tpdos):
        raise EdsError(f"drive {node_id}: {eds} has too few PDOs for {len(tpdos)} TPDOs and one RPDO")
    for number, layout in enumerate(tpdos, start=1):
        mapping = od[profile.TPDO_MAPPING + number - 1]
        if len(layout) > len(mapping) - 1:
            raise EdsError(f"drive {node_id}: TPDO {number} maps at most {len(mapping) - 1} objects in {eds}")
    protections = {
        index
        for index, subindex in (
            (profile.PRODUCER_HEARTBEAT, 0),
            (profile.CONSUMER_HEARTBEAT, 1),
            (profile.FOLLOWING_ERROR_WINDOW, 0),
            (FOLLOWING_ERROR_TIMEOUT, 0),
            (SOFTWARE_POSITION_LIMIT, 2),
            (QUICK_STOP_OPTION, 0),
            (QUICK_STOP_DECELERATION, 0),
            (ABORT_CONNECTION_OPTION, 0),
        )
        if writable(od, index, subindex)
    }
    unprotected = [why for index, why in PROTECTION_GAPS if index not in protections]
    if not any(index == profile.FORCE_ACTUAL for index, _ in motion):
        unprotected.append("force supervision: it reports no force (no mappable 0x6077)")
    return CspLayout(RPDO_TARGET, tpdos, frozenset(protections), tuple(unprotected))


def supports_mode(supported_drive_modes: int, mode: int) -> bool:
    """Whether 0x6502's value lists a standard mode (1..32)."""
    return bool(supported_drive_modes >> (mode - 1) & 1)


def is_drive_profile(device_type: int) -> bool:
    """Whether 0x1000 names a CiA 402 device (any type and axis count in its high 16 bits)."""
    return device_type & DEVICE_PROFILE_MASK == DRIVE_PROFILE


def interpolation_period(period: float) -> tuple[int, int]:
    """0x60C2 (units, index) of a period (s), to the millisecond: units x 10^-3 s; ValueError beyond 255 ms."""
    units = round(period * 1e3)
    if not 1 <= units <= 255:
        raise ValueError(f"interpolation period {period} s: 0x60C2 holds 1..255 ms")
    return units, -3


def period_of(units: int, index: int) -> float:
    """s of an interpolation time period (0x60C2 sub 1, sub 2)."""
    return units * math.pow(10.0, index)
