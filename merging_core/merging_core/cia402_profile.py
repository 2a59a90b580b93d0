"""The CiA 402 drive profile as this cell's axis drives speak it over CANopen, ROS-free, SI units at the edges
(increments, per mille of rated force and REAL32/REAL64 words on the bus). One home for the master
(merging_axis_driver.cia402_master) and the emulated drives (merging_sim.emulated_drives); the object dictionary is
merging_axis_drive.eds next to this module.

Position mode: interpolated position (0x6060 = 7) with the manufacturer sub-mode BUFFERED_TABLE (0x60C0 = -1): the
drive buffers its axis's whole verified trajectory (the quintic points the planner verified, 0x2000, an SDO
download before the motion) and executes it on its own clock under movement authority
(merging_core.movement_authority): the ramp that ends it (0x2001-0x2003 and 0x2007, three shared RPDOs) and, with the halt bit
of the controlword, a coordinated stop. It acknowledges the authority it holds (0x2004, a TPDO on change). Not
cyclic synchronous position: there the drive holds nothing ahead of the next SYNC, so a master held off for one
cycle stops the reference, and a lost master leaves each drive to its own quick stop, off the path.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import numpy as np

EDS_FILE = Path(__file__).resolve().parent / "config" / "merging_axis_drive.eds"
DEVICE_TYPE_SERVO = 0x00020192  # 0x1000: CiA 402 (0x192), servo drive

# object indices
DEVICE_TYPE = 0x1000
PRODUCER_HEARTBEAT = 0x1017  # ms
CONSUMER_HEARTBEAT = 0x1016  # sub 1: node id << 16 | ms
NMT_OPERATIONAL = 0x05  # the state byte of a heartbeat (CiA 301): operational
RPDO_COMMUNICATION, RPDO_MAPPING, TPDO_COMMUNICATION, TPDO_MAPPING = 0x1400, 0x1600, 0x1800, 0x1A00
TRAJECTORY_TABLE = 0x2000  # DOMAIN: TABLE_HEADER then TABLE_RECORD per point
AUTHORITY_RAMP_START = 0x2001  # REAL64, s after the trajectory's start
AUTHORITY_DECELERATION = 0x2002  # REAL32, 1/s: the ramp's deceleration limit (merging_core.path_stop.StopRamp)
AUTHORITY_JERK = 0x2003  # REAL32, 1/s^2: the ramp's jerk limit
AUTHORITY_TRAJECTORY_ACCELERATION = 0x2007  # REAL32, 1/s: the ramp's trajectory acceleration
AUTHORITY_HELD = 0x2004  # REAL64, s after the trajectory's start: the ramp start the drive holds (NaN: none)
ACCELERATION_DEMAND = 0x2005  # INTEGER32, increments/s^2
SAMPLE_TIME = 0x2006  # UNSIGNED32, ns of the common clock modulo 2^32: when the drive sampled what it reports
ERROR_CODE = 0x603F
CONTROLWORD, STATUSWORD = 0x6040, 0x6041
MODES_OF_OPERATION, MODES_DISPLAY = 0x6060, 0x6061
POSITION_DEMAND, POSITION_ACTUAL = 0x6062, 0x6064  # INTEGER32, increments
FOLLOWING_ERROR_WINDOW = 0x6065  # UNSIGNED32, increments
VELOCITY_DEMAND, VELOCITY_ACTUAL = 0x606B, 0x606C  # INTEGER32, increments/s
RATED_FORCE = 0x6076  # UNSIGNED32, mN (the motor rated torque of a linear axis)
FORCE_ACTUAL = 0x6077  # INTEGER16, per mille of RATED_FORCE (torque actual value)
INTERPOLATION_SUBMODE = 0x60C0
FOLLOWING_ERROR_ACTUAL = 0x60F4

INTERPOLATED_POSITION = 7
BUFFERED_TABLE = -1

SYNCHRONOUS, ON_CHANGE = 1, 255  # transmission types

# PDO layouts (object, bits): what the master maps and the drives transmit or receive. The RPDOs carry the COB-IDs
# of the positioner's first drive and are received by all three (one authority per positioner).
RPDO_CONTROL = ((CONTROLWORD, 16),)
RPDO_RAMP_START = ((AUTHORITY_RAMP_START, 64),)  # received last: applies the grant
RPDO_RAMP_SHAPE = ((AUTHORITY_DECELERATION, 32), (AUTHORITY_JERK, 32))
RPDO_RAMP_TRAJECTORY = ((AUTHORITY_TRAJECTORY_ACCELERATION, 32),)
# RPDO 1..4, COB-ID 0x200/0x300/0x400/0x500 + first node id
RPDOS = (RPDO_CONTROL, RPDO_RAMP_SHAPE, RPDO_RAMP_START, RPDO_RAMP_TRAJECTORY)
TPDO_POSITIONS = ((POSITION_DEMAND, 32), (POSITION_ACTUAL, 32))  # on every SYNC
TPDO_STATE = ((STATUSWORD, 16), (FORCE_ACTUAL, 16), (VELOCITY_ACTUAL, 32))  # on every SYNC
TPDO_AUTHORITY = ((AUTHORITY_HELD, 64),)  # on change
TPDO_DEMAND_RATES = ((VELOCITY_DEMAND, 32), (ACCELERATION_DEMAND, 32))  # on every SYNC
TPDO_SAMPLE = ((SAMPLE_TIME, 32), (FOLLOWING_ERROR_ACTUAL, 32))  # on every SYNC
TPDOS = (TPDO_POSITIONS, TPDO_STATE, TPDO_AUTHORITY, TPDO_DEMAND_RATES, TPDO_SAMPLE)
TPDO_TRANSMISSION = (SYNCHRONOUS, SYNCHRONOUS, ON_CHANGE, SYNCHRONOUS, SYNCHRONOUS)
TPDO_COB_BASES = (0x180, 0x280, 0x380, 0x480, 0x680)  # + node id; the fifth outside the predefined set, unused here

# controlword commands and bits
SHUTDOWN, SWITCH_ON, ENABLE_OPERATION, DISABLE_VOLTAGE, QUICK_STOP = 0x06, 0x07, 0x0F, 0x00, 0x02
FAULT_RESET = 0x80
HALT = 0x100  # with ENABLE_OPERATION: the authority is a coordinated stop (the drive adopts it)


class PowerState(StrEnum):
    """The CiA 402 power states, named as the profile names them."""

    NOT_READY_TO_SWITCH_ON = "NOT READY TO SWITCH ON"
    SWITCH_ON_DISABLED = "SWITCH ON DISABLED"
    READY_TO_SWITCH_ON = "READY TO SWITCH ON"
    SWITCHED_ON = "SWITCHED ON"
    OPERATION_ENABLED = "OPERATION ENABLED"
    QUICK_STOP_ACTIVE = "QUICK STOP ACTIVE"
    FAULT_REACTION_ACTIVE = "FAULT REACTION ACTIVE"
    FAULT = "FAULT"


# statusword: (mask, value) of each power state; bit 4 voltage enabled, bit 13 following error
STATES = {
    PowerState.NOT_READY_TO_SWITCH_ON: (0x4F, 0x00),
    PowerState.SWITCH_ON_DISABLED: (0x4F, 0x40),
    PowerState.READY_TO_SWITCH_ON: (0x6F, 0x21),
    PowerState.SWITCHED_ON: (0x6F, 0x23),
    PowerState.OPERATION_ENABLED: (0x6F, 0x27),
    PowerState.QUICK_STOP_ACTIVE: (0x6F, 0x07),
    PowerState.FAULT_REACTION_ACTIVE: (0x4F, 0x0F),
    PowerState.FAULT: (0x4F, 0x08),
}
VOLTAGE_ENABLED = frozenset({PowerState.SWITCHED_ON, PowerState.OPERATION_ENABLED, PowerState.QUICK_STOP_ACTIVE})
FAULT_STATES = frozenset({PowerState.FAULT, PowerState.FAULT_REACTION_ACTIVE})
# device control with the voltage and quick-stop bits set: command (controlword & 0x0F) -> (the states it applies
# in, None for every state out of a fault; the state it leads to), CiA 402 transitions 2, 3, 4, 5, 6, 8, 16
COMMANDS = {
    SHUTDOWN: (None, PowerState.READY_TO_SWITCH_ON),
    SWITCH_ON: (
        frozenset({PowerState.READY_TO_SWITCH_ON, PowerState.SWITCHED_ON, PowerState.OPERATION_ENABLED}),
        PowerState.SWITCHED_ON,
    ),
    ENABLE_OPERATION: (VOLTAGE_ENABLED, PowerState.OPERATION_ENABLED),
}
# the states bring-up walks through to operation, with the command that reaches each
ENABLE_SEQUENCE = (
    (SHUTDOWN, PowerState.READY_TO_SWITCH_ON),
    (SWITCH_ON, PowerState.SWITCHED_ON),
    (ENABLE_OPERATION, PowerState.OPERATION_ENABLED),
)
FAULT_BIT = 0x0008
FOLLOWING_ERROR_BIT = 0x2000

# emergency error codes the drives raise
EMCY_FOLLOWING_ERROR = 0x8611
EMCY_HEARTBEAT = 0x8130  # the master's heartbeat is missing (consumer timeout)
EMCY_DRIVE_FAULT = 0x4310  # excess temperature, drive: a fault with a controlled stop
# after these the drive still follows the path (it keeps to its authority or a coordinated stop); EMCY_HEARTBEAT
# needs no stop at all: the drive keeps to the authority it holds, and a master that hears it is alive
ON_PATH_EMERGENCIES = (EMCY_DRIVE_FAULT,)

TABLE_HEADER = struct.Struct("<qI")  # trajectory start ns of the common clock, point count
TABLE_RECORD = struct.Struct("<dddd")  # s after the start, position increments, increments/s, increments/s^2


# struct codes of the mappable objects, for packing and unpacking PDOs without going through each variable
OBJECT_FORMATS = {
    CONTROLWORD: "H",
    STATUSWORD: "H",
    AUTHORITY_RAMP_START: "d",
    AUTHORITY_DECELERATION: "f",
    AUTHORITY_JERK: "f",
    AUTHORITY_TRAJECTORY_ACCELERATION: "f",
    AUTHORITY_HELD: "d",
    ACCELERATION_DEMAND: "i",
    POSITION_DEMAND: "i",
    POSITION_ACTUAL: "i",
    VELOCITY_DEMAND: "i",
    VELOCITY_ACTUAL: "i",
    FORCE_ACTUAL: "h",
    FOLLOWING_ERROR_ACTUAL: "i",
    SAMPLE_TIME: "I",
}


def pdo_struct(indices) -> struct.Struct:
    """The little-endian layout of a PDO mapping these objects in this order (KeyError for an unmappable one)."""
    return struct.Struct("<" + "".join(OBJECT_FORMATS[index] for index in indices))


def ramp_shape(rpdo) -> tuple[float, float, float]:
    """(deceleration 1/s, jerk 1/s^2, trajectory acceleration 1/s) of the authority ramp in a node's RPDO maps, as
    the drives receive them (REAL32)."""
    return (
        float(rpdo[2][AUTHORITY_DECELERATION].raw),
        float(rpdo[2][AUTHORITY_JERK].raw),
        float(rpdo[4][AUTHORITY_TRAJECTORY_ACCELERATION].raw),
    )


def power_state(statusword: int) -> PowerState:
    """The CiA 402 power state a statusword reports."""
    for state, (mask, value) in STATES.items():
        if statusword & mask == value:
            return state
    return PowerState.NOT_READY_TO_SWITCH_ON


def statusword(state: PowerState, following_error: bool = False) -> int:
    """The statusword of a power state (bit 4 voltage enabled where the power stage is on)."""
    word = STATES[state][1] | (0x10 if state in VOLTAGE_ENABLED else 0)
    return word | (FOLLOWING_ERROR_BIT if following_error else 0)


def next_state(state: PowerState, controlword: int, previous_controlword: int) -> PowerState:
    """The drive's power state after a controlword (CiA 402 device control, transitions 2-16); a fault is left only
    on the rising edge of FAULT_RESET."""
    if state in FAULT_STATES:
        rising = controlword & FAULT_RESET and not previous_controlword & FAULT_RESET
        return PowerState.SWITCH_ON_DISABLED if state is PowerState.FAULT and rising else state
    if controlword & 0x02 == 0:
        return PowerState.SWITCH_ON_DISABLED  # disable voltage (transitions 7, 9, 10, 12)
    if controlword & 0x04 == 0:  # quick stop (transition 11; 7, 10 from the states without power)
        return PowerState.QUICK_STOP_ACTIVE if state is PowerState.OPERATION_ENABLED else PowerState.SWITCH_ON_DISABLED
    applies, reached = COMMANDS.get(controlword & 0x0F, (frozenset(), state))
    return reached if applies is None or state in applies else state


@dataclass(frozen=True)
class AxisUnits:
    """One axis's drive units: increments per metre of its encoder, and its rated force (N) for FORCE_ACTUAL."""

    increments_per_metre: float
    rated_force: float

    def increments(self, metres: float) -> int:
        return round(metres * self.increments_per_metre)

    def metres(self, increments: float) -> float:
        return increments / self.increments_per_metre

    def per_mille(self, force: float) -> int:
        """FORCE_ACTUAL of a force (N), saturated to INTEGER16."""
        return int(np.clip(round(force / self.rated_force * 1000.0), -32768, 32767))

    def force(self, per_mille: int) -> float:
        return per_mille * self.rated_force / 1000.0


def axis_units(positioner, increments_per_metre: float) -> list[AxisUnits]:
    """The x, y, z drive units of a positioner (merging_core.system_model.Positioner): its encoders'
    increments per metre, and each axis's f_max as the rated force."""
    return [AxisUnits(increments_per_metre, axis.f_max) for axis in positioner.axes]


def encode_table(start_ns: int, times, positions, velocities, accelerations, units: AxisUnits) -> bytes:
    """TRAJECTORY_TABLE of one axis: points at times (n,) s after start_ns, states (n,) m, m/s, m/s^2."""
    scale = units.increments_per_metre
    records = b"".join(
        TABLE_RECORD.pack(float(t), float(q) * scale, float(v) * scale, float(a) * scale)
        for t, q, v, a in zip(times, positions, velocities, accelerations, strict=True)
    )
    return TABLE_HEADER.pack(start_ns, len(times)) + records


def decode_table(data: bytes, units: AxisUnits) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(start ns, times s, positions m, velocities m/s, accelerations m/s^2) of a TRAJECTORY_TABLE; ValueError when
    its length does not match its point count."""
    start_ns, count = TABLE_HEADER.unpack_from(data)
    if len(data) != TABLE_HEADER.size + count * TABLE_RECORD.size or count < 1:
        raise ValueError(f"trajectory table of {len(data)} bytes does not hold {count} points")
    values = np.frombuffer(data, dtype="<f8", offset=TABLE_HEADER.size).reshape(count, 4)
    scale = 1.0 / units.increments_per_metre
    return start_ns, values[:, 0].copy(), values[:, 1] * scale, values[:, 2] * scale, values[:, 3] * scale


NO_AUTHORITY = math.nan  # AUTHORITY_HELD of a drive that holds none
WRAP_NS = 1 << 32  # SAMPLE_TIME's modulus (4.29 s)


def sample_time_ns(sample_time: int, near_ns: int) -> int:
    """The common-clock ns of a SAMPLE_TIME, the one nearest near_ns (within 2.1 s of it)."""
    return near_ns + (sample_time - near_ns + WRAP_NS // 2) % WRAP_NS - WRAP_NS // 2
