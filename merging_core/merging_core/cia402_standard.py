"""The standard cyclic position modes of CiA 402 as a drive's own EDS describes them, ROS-free: cyclic synchronous
position (csp, mode 8) and interpolated position (ip, mode 7, sub-mode 0: linear). The objects the master needs and
may write, checked against the device's object dictionary before anything is written, and the PDOs it maps from
what that EDS marks mappable. One home for the master (merging_axis_driver.cyclic_master) and the emulated standard
drives (merging_sim.emulated_cyclic_drives).

Both modes hold (almost) nothing ahead: the master sends a set-point per SYNC, which the drive takes at a SYNC and
reaches one interpolation period (0x60C2) later in a straight line. csp: the target position 0x607A, one per SYNC.
ip: the interpolation data record 0x60C1 sub 1 with controlword bit 4 (enable ip mode); where the EDS has the
interpolation data configuration 0x60C4, a FIFO of up to IP_BUFFER_DEPTH set-points, so that a master late by less
than depth - 1 periods changes nothing. Drive-side protection is what the standard offers: software position
limits (0x607D), following-error window and time (0x6065, 0x6066), quick stop (0x605A, 0x6085), and what a lost
master or bus makes the drive do: heartbeat consumer 0x1016 or, without one, node guarding (0x100C, 0x100D), and
abort connection 0x6007.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import canopen

from . import cia402_profile as profile

VENDOR_EDS_DIRECTORY = Path(__file__).resolve().parent / "config" / "vendor"
DEVICE_PROFILE_MASK, DRIVE_PROFILE = 0xFFFF, 0x0192  # 0x1000: the low 16 bits name CiA 402
GUARD_TIME, LIFE_TIME_FACTOR = 0x100C, 0x100D  # UNSIGNED16 ms, UNSIGNED8: node guarding
ABORT_CONNECTION_OPTION = 0x6007  # 3: quick stop when the master or bus is lost
QUICK_STOP_OPTION = 0x605A  # 2: slow down on the quick stop ramp, then switch on disabled
FOLLOWING_ERROR_TIMEOUT = 0x6066  # UNSIGNED16, ms
TARGET_POSITION = 0x607A  # INTEGER32, increments
SOFTWARE_POSITION_LIMIT = 0x607D  # sub 1 min, sub 2 max, INTEGER32 increments
QUICK_STOP_DECELERATION = 0x6085  # UNSIGNED32, increments/s^2
INTERPOLATION_SUBMODE = 0x60C0  # INTEGER16: 0 linear
INTERPOLATION_DATA_RECORD = 0x60C1  # sub 1: the set-point, INTEGER32 increments
INTERPOLATION_TIME_PERIOD = 0x60C2  # sub 1 units (UNSIGNED8), sub 2 index (INTEGER8): units x 10^index s
INTERPOLATION_DATA_CONFIGURATION = 0x60C4  # sub 1 max buffer size, 3 organisation (0 FIFO), 6 buffer clear (1 on)
SUPPORTED_DRIVE_MODES = 0x6502  # bit (mode - 1) set for each mode the drive supports
CYCLIC_SYNCHRONOUS_POSITION, INTERPOLATED_POSITION = 8, profile.INTERPOLATED_POSITION
ENABLE_IP_MODE = 0x10  # controlword bit 4 in interpolated position
IP_MODE_ACTIVE = 0x1000  # statusword bit 12 in interpolated position
IP_BUFFER_DEPTH = 4  # set-points the master keeps ahead in a drive's FIFO (of its 0x60C4 maximum)
ABORT_QUICK_STOP, QUICK_STOP_RAMP = 3, 2
RPDO_COB_BASE, TPDO_COB_BASES = 0x200, (0x180, 0x280, 0x380, 0x480)  # + node id (the predefined connection set)
PDO_BITS = 64

SET_POINTS = {  # per mode: the set-point object (index, subindex)
    CYCLIC_SYNCHRONOUS_POSITION: (TARGET_POSITION, 0),
    INTERPOLATED_POSITION: (INTERPOLATION_DATA_RECORD, 1),
}
TPDO_POSITION = ((profile.STATUSWORD, 0, 16), (profile.POSITION_ACTUAL, 0, 32))  # on every SYNC
TPDO_MOTION_CANDIDATES = ((profile.VELOCITY_ACTUAL, 0, 32), (profile.FORCE_ACTUAL, 0, 16))  # where mappable
# what a drive cannot protect against when its EDS lacks the object (or has it read-only)
PROTECTION_GAPS = (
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
    profile.POSITION_ACTUAL,
    INTERPOLATION_TIME_PERIOD,
    SUPPORTED_DRIVE_MODES,
)
MODE_NAMES = {
    CYCLIC_SYNCHRONOUS_POSITION: "cyclic synchronous position",
    INTERPOLATED_POSITION: "interpolated position",
}


class EdsError(ValueError):
    """A drive's EDS that cannot serve the profile; the message names the node, the object and why."""


def default_eds(mode: int) -> Path:
    """The vendor EDS the emulated drives of a mode are built from when the YAML names none: ros2_canopen's CiA 402
    slave (csp), Ingenia's Everest XCR (ip: the one here with interpolated position and a buffer)."""
    name = "ros2_canopen_cia402_slave.eds" if mode == CYCLIC_SYNCHRONOUS_POSITION else "ingenia_everest_xcr.eds"
    return VENDOR_EDS_DIRECTORY / name


def load_eds(path: str | Path, node_id: int) -> canopen.ObjectDictionary:
    """The object dictionary of an EDS file; EdsError naming the file when it is missing or unparsable."""
    path = Path(path)
    if not path.is_file():
        raise EdsError(f"drive {node_id}: EDS {path} does not exist")
    try:
        return canopen.import_od(str(path), node_id)
    except Exception as error:  # the parser raises whatever its INI and type handling meet
        raise EdsError(f"drive {node_id}: EDS {path} cannot be read: {error}") from error


def variable(od, index: int, subindex: int = 0):
    """The EDS's variable at index/subindex, None where it has none."""
    entry = od.get(index)
    if entry is None:
        return None
    if isinstance(entry, canopen.objectdictionary.ODVariable):
        return entry if subindex == 0 else None
    return entry.get(subindex)


def writable(od, index: int, subindex: int = 0) -> bool:
    """Whether the EDS lists the object and lets the master write it."""
    found = variable(od, index, subindex)
    return found is not None and "w" in found.access_type


def within_limits(od, index: int, subindex: int, value: int) -> bool:
    """Whether value lies within the LowLimit/HighLimit the EDS gives the object (maxon's 0x6066: 0..0)."""
    found = variable(od, index, subindex)
    return found is not None and (found.min is None or value >= found.min) and (found.max is None or value <= found.max)


def _pdo_count(od, base: int) -> int:
    return sum(1 for index in range(base, base + 0x200) if index in od)


@dataclass(frozen=True)
class CyclicLayout:
    """What the master maps and writes on one drive, from its EDS: the mode, the RPDO it sends each set-point in,
    the TPDOs the drive sends on each SYNC ((index, subindex, bits) each), the protection objects it can write, how
    it watches its master (heartbeat consumer or node guarding), the set-points its buffer holds, and what it
    cannot protect against."""

    mode: int
    rpdo: tuple[tuple[int, int, int], ...]
    tpdos: tuple[tuple[tuple[int, int, int], ...], ...]
    protections: frozenset[int]
    guarding: bool
    buffer_depth: int
    unprotected: tuple[str, ...]

    @property
    def set_point(self) -> tuple[int, int]:
        return SET_POINTS[self.mode]

    @property
    def reports_force(self) -> bool:
        return any(index == profile.FORCE_ACTUAL for layout in self.tpdos for index, *_ in layout)


def _check_mappable(od, layout, node_id: int, eds: str, direction: str) -> None:
    bits = 0
    for index, subindex, size in layout:
        found = variable(od, index, subindex)
        if found is None or not found.pdo_mappable:
            raise EdsError(f"drive {node_id}: 0x{index:04X} sub {subindex} is not PDO-mappable in {eds} ({direction})")
        bits += size
    if bits > PDO_BITS:
        raise EdsError(f"drive {node_id}: {direction} of {bits} bits exceeds {PDO_BITS} bits")


def cyclic_layout(od, node_id: int, eds: str, mode: int) -> CyclicLayout:
    """The layout of a drive's object dictionary for mode (CYCLIC_SYNCHRONOUS_POSITION or INTERPOLATED_POSITION);
    EdsError naming the object when the EDS lacks one the mode needs, marks it unmappable or read-only, or has too
    few PDOs."""
    set_point = SET_POINTS[mode]
    for index in (*REQUIRED, set_point[0]):
        if index not in od:
            raise EdsError(f"drive {node_id}: {eds} has no 0x{index:04X}, which {MODE_NAMES[mode]} needs")
    for index, subindex in ((profile.CONTROLWORD, 0), (profile.MODES_OF_OPERATION, 0), set_point):
        if not writable(od, index, subindex):
            raise EdsError(f"drive {node_id}: 0x{index:04X} sub {subindex} is read-only in {eds}")
    for sub in (1, 2):
        if not writable(od, INTERPOLATION_TIME_PERIOD, sub):
            raise EdsError(f"drive {node_id}: 0x60C2 sub {sub} (interpolation time period) is read-only in {eds}")
    rpdo = ((profile.CONTROLWORD, 0, 16), (*set_point, 32))
    _check_mappable(od, rpdo, node_id, eds, "RPDO 1")
    _check_mappable(od, TPDO_POSITION, node_id, eds, "TPDO 1")
    motion = tuple(
        (index, subindex, bits)
        for index, subindex, bits in TPDO_MOTION_CANDIDATES
        if (found := variable(od, index, subindex)) is not None and found.pdo_mappable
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
            (GUARD_TIME, 0),
            (LIFE_TIME_FACTOR, 0),
            (profile.FOLLOWING_ERROR_WINDOW, 0),
            (FOLLOWING_ERROR_TIMEOUT, 0),
            (SOFTWARE_POSITION_LIMIT, 2),
            (QUICK_STOP_OPTION, 0),
            (QUICK_STOP_DECELERATION, 0),
            (ABORT_CONNECTION_OPTION, 0),
        )
        if writable(od, index, subindex)
    }
    guarding = profile.CONSUMER_HEARTBEAT not in protections and {GUARD_TIME, LIFE_TIME_FACTOR} <= protections
    unprotected = [why for index, why in PROTECTION_GAPS if index not in protections]
    if profile.CONSUMER_HEARTBEAT not in protections and not guarding:
        unprotected.append("a lost master (neither heartbeat consumer 0x1016 nor node guarding 0x100C/0x100D)")
    if not any(index == profile.FORCE_ACTUAL for index, *_ in motion):
        unprotected.append("force supervision: it reports no force (no mappable 0x6077)")
    depth = 1
    if mode == INTERPOLATED_POSITION and INTERPOLATION_DATA_CONFIGURATION in od:
        maximum = variable(od, INTERPOLATION_DATA_CONFIGURATION, 1)
        depth = max(1, min(IP_BUFFER_DEPTH, int(maximum.default or 1) if maximum is not None else 1))
    return CyclicLayout(mode, rpdo, tpdos, frozenset(protections), guarding, depth, tuple(unprotected))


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
