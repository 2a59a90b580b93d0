"""One positioner's three CiA 402 drives on its CAN bus, emulated, ROS-free (SI units inside, the drive units of
merging_core.cia402_profile on the bus, times in s of the common clock after an epoch).

Each drive is a canopen LocalNode with the object dictionary merging_axis_drive.eds: NMT slave with a heartbeat
producer and a consumer of the master's heartbeat, SDO server (configuration, PDO mapping, the trajectory table),
EMCY producer, the CiA 402 power state machine, RPDOs of the positioner's shared movement authority and TPDOs on
SYNC. Behind it is one axis of the simulated cell (merging_sim.simulated_cell, a merging_core.authority_trajectory of one axis): what the
bus delivers is queued as events for the simulation loop, which hands them to the drives at its step's instant.
Periodic sends (heartbeats) go out from the simulation loop, so a paused simulation pauses them as a frozen drive
would. A drive that loses its master's heartbeat raises EMCY and keeps to the authority it holds, which ends in a
standstill on the path.
"""

from __future__ import annotations

import collections
import math
import struct
import threading
from dataclasses import dataclass

import canopen
import numpy as np
from canopen.sdo import SdoAbortedError, SdoServer

from merging_core import cia402_profile as profile
from merging_core.cia402_profile import PowerState
from merging_core.common_clock import ns_at, seconds_after
from merging_core.joint_trajectory import AxisState, JointTrajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp

from .simulated_cell import CellSample, SimulatedCell

SDO_ABORT_LENGTH = 0x06070010  # data type does not match, length of service parameter does not match
SDO_ABORT_STATE = 0x08000022  # data cannot be transferred because of the present device state
SDO_ABORT_COMMAND = 0x05040001  # client/server command specifier not valid or unknown
BLOCK_SIZE = 127  # segments per block of an SDO block download


class BlockSdoServer(SdoServer):
    """canopen's SDO server with block download (CiA 301 7.2.4.3.10, without CRC): a table of a few kB arrives as
    blocks of BLOCK_SIZE segments with one acknowledgement each, instead of one round trip per 7 bytes."""

    def __init__(self, node):
        super().__init__(0x600 + node.id, 0x580 + node.id, node)
        self._block: bytearray | None = None  # data of the block download in progress
        self._sequence = 0
        self._last_segment = False

    def on_request(self, can_id: int, data, timestamp: float) -> None:
        command = data[0]
        if self._block is not None and not self._last_segment:
            self._block_segment(data)
        elif command & 0xE0 == 0xC0:  # block download: initiate, or end
            self._block_download(data)
        else:
            super().on_request(can_id, data, timestamp)

    def _block_download(self, data) -> None:
        command, index, subindex = struct.unpack_from("<BHB", data)
        if command & 0x01 == 0:  # initiate (client subcommand 0)
            self._index, self._subindex = index, subindex
            self._block, self._sequence, self._last_segment = bytearray(), 0, False
            self.send_response(struct.pack("<BHBB3x", 0xA0, index, subindex, BLOCK_SIZE))
            return
        if self._block is None:
            self.abort(SDO_ABORT_COMMAND)
            return
        unused = (command >> 2) & 0x07
        payload = bytes(self._block[: len(self._block) - unused])
        self._block = None
        try:
            self._node.set_data(self._index, self._subindex, payload, check_writable=True)
        except SdoAbortedError as error:
            self.abort(error.code)
            return
        self.send_response(struct.pack("<B7x", 0xA1))

    def _block_segment(self, data) -> None:
        sequence = data[0] & 0x7F
        if sequence == self._sequence + 1:
            self._sequence = sequence
            self._block.extend(data[1:8])
            self._last_segment = bool(data[0] & 0x80)
        if self._last_segment or sequence >= BLOCK_SIZE:
            self.send_response(struct.pack("<BBB5x", 0xA2, self._sequence, BLOCK_SIZE))
            self._sequence = 0


@dataclass(frozen=True)
class TableDownload:
    """A trajectory table as a drive received it: start ns of the common clock, times s after it, (n,) m, m/s,
    m/s^2."""

    start_ns: int
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


@dataclass(frozen=True)
class DriveSample:
    """One axis at a step (time ns of the common clock): demand position m, velocity m/s, acceleration m/s^2;
    actual position m, velocity m/s; the axis force N."""

    time_ns: int
    demand_position: float
    demand_velocity: float
    demand_acceleration: float
    position: float
    velocity: float
    force: float


class LoopTask:
    """A periodic send that the simulation loop ticks (canopen's PeriodicMessageTask interface: stop, update)."""

    def __init__(self, network: DriveNetwork, can_id: int, data, period: float):
        self.network, self.can_id, self.data, self.period = network, can_id, bytes(data), period
        self.due = 0.0
        self.running = True

    def stop(self) -> None:
        self.running = False

    def update(self, data) -> None:
        self.data = bytes(data)

    def tick(self, now: float) -> None:
        if self.running and now >= self.due:
            self.network.send_message(self.can_id, self.data)
            self.due = max(self.due + self.period, now)  # on its schedule: a loop step late does not delay the next


class DriveNetwork(canopen.Network):
    """The drives' side of one bus: periodic sends ticked by the loop, and a silence fault that drops every frame."""

    def __init__(self):
        super().__init__()
        self.tasks: list[LoopTask] = []
        self.silent = False

    def send_periodic(self, can_id: int, data, period: float, remote: bool = False) -> LoopTask:
        task = LoopTask(self, can_id, data, period)
        self.tasks.append(task)
        return task

    def send_message(self, can_id: int, data, remote: bool = False) -> None:
        if not self.silent:
            super().send_message(can_id, data, remote)

    def notify(self, can_id: int, data, timestamp: float) -> None:
        if not self.silent:
            super().notify(can_id, data, timestamp)

    def tick(self, now: float) -> None:
        self.tasks = [task for task in self.tasks if task.running]
        for task in self.tasks:
            task.tick(now)


class EmulatedDrive:
    """One axis's CiA 402 drive: its LocalNode and power state; events for the loop go to events as (axis, event)."""

    def __init__(self, node_id: int, axis: int, units: profile.AxisUnits, events: collections.deque, lock):
        self.node = canopen.LocalNode(node_id, str(profile.EDS_FILE))
        self.node.sdo = BlockSdoServer(self.node)
        self.axis, self.units, self.events, self.lock = axis, units, events, lock
        self.state = PowerState.SWITCH_ON_DISABLED
        self.controlword = 0
        self.following_error = False
        self.held = profile.NO_AUTHORITY  # AUTHORITY_HELD: the ramp start (s after the trajectory start) it holds
        self.trajectory_start_ns: int | None = None
        self.sample = DriveSample(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # at the latest step
        self.heartbeat_lost = False
        self.pdo_ready = False
        self.synchronous_tpdos: list[tuple[int, struct.Struct, list[int]]] = []  # (COB-ID, layout, objects)
        self.node.add_write_callback(self._on_write)
        self.node.add_read_callback(self._on_read)

    @property
    def executing(self) -> bool:
        return self.state in (PowerState.OPERATION_ENABLED, PowerState.FAULT_REACTION_ACTIVE)

    def _mode_ready(self) -> bool:
        store = self.node.data_store
        mode = struct.unpack("<b", store.get(profile.MODES_OF_OPERATION, {}).get(0, b"\x00"))[0]
        submode = struct.unpack("<h", store.get(profile.INTERPOLATION_SUBMODE, {}).get(0, b"\x00\x00"))[0]
        return mode == profile.INTERPOLATED_POSITION and submode == profile.BUFFERED_TABLE

    def _on_write(self, index: int, subindex: int, od, data: bytes) -> None:
        if index == profile.CONTROLWORD:
            self._control(struct.unpack("<H", data)[0])
        elif index == profile.TRAJECTORY_TABLE:
            if not (self.state is PowerState.OPERATION_ENABLED and self._mode_ready()):
                raise SdoAbortedError(SDO_ABORT_STATE)
            try:
                start_ns, times, positions, velocities, accelerations = profile.decode_table(bytes(data), self.units)
            except (ValueError, struct.error) as error:
                raise SdoAbortedError(SDO_ABORT_LENGTH) from error
            with self.lock:
                self.trajectory_start_ns = start_ns
                self.held = profile.NO_AUTHORITY
                self.events.append((self.axis, TableDownload(start_ns, times, positions, velocities, accelerations)))

    def values(self) -> dict[int, int | float]:
        """The drive's process values as its objects hold them (drive units)."""
        sample, units = self.sample, self.units
        return {
            profile.STATUSWORD: profile.statusword(self.state, self.following_error),
            profile.MODES_DISPLAY: profile.INTERPOLATED_POSITION if self._mode_ready() else 0,
            profile.POSITION_DEMAND: units.increments(sample.demand_position),
            profile.VELOCITY_DEMAND: units.increments(sample.demand_velocity),
            profile.ACCELERATION_DEMAND: units.increments(sample.demand_acceleration),
            profile.POSITION_ACTUAL: units.increments(sample.position),
            profile.VELOCITY_ACTUAL: units.increments(sample.velocity),
            profile.FORCE_ACTUAL: units.per_mille(sample.force),
            profile.FOLLOWING_ERROR_ACTUAL: units.increments(sample.demand_position - sample.position),
            profile.SAMPLE_TIME: sample.time_ns % profile.WRAP_NS,
            profile.AUTHORITY_HELD: self.held,
        }

    def _on_read(self, index: int, subindex: int, od):
        return self.values().get(index)

    def _control(self, controlword: int) -> None:
        with self.lock:
            self.state = profile.next_state(self.state, controlword, self.controlword)
            self.controlword = controlword

    def fault(self, code: int) -> None:
        """Enter a fault with a controlled stop: EMCY, the statusword's fault bit; it keeps to its authority."""
        with self.lock:
            if self.state in profile.FAULT_STATES:
                return
            self.state = (
                PowerState.FAULT_REACTION_ACTIVE if self.state is PowerState.OPERATION_ENABLED else PowerState.FAULT
            )
        self.node.emcy.send(code, 0x01)


class EmulatedPositionerDrives:
    """The three drives of one positioner (x, y, z: axes 3 p .. 3 p + 2 of the cell) on one bus."""

    def __init__(self, positioner: int, node_ids, units: list[profile.AxisUnits], config, epoch_ns: int):
        self.positioner, self.config, self.epoch_ns = positioner, config, epoch_ns
        self.network = DriveNetwork()
        self.events: collections.deque = collections.deque()  # (axis, event): the bus thread appends, the loop takes
        self.lock = threading.Lock()
        self.drives = [
            EmulatedDrive(node_id, 3 * positioner + k, units[k], self.events, self.lock)
            for k, node_id in enumerate(node_ids)
        ]
        self.heartbeats_stopped = False
        self.master_beat = False  # a master heartbeat arrived since the last tick (the bus thread sets it)
        self.master_heard: float | None = None  # s, the loop's time of the master's latest heartbeat

    def connect(self, interface: str, channel: str) -> None:
        """Join the bus and boot (NMT pre-operational, boot-up message)."""
        for drive in self.drives:
            self.network.add_node(drive.node)
        self.network.connect(interface=interface, channel=channel)
        self.network.subscribe(0x80, self._on_sync)
        self.network.subscribe(0, self._on_nmt)  # after each LocalNode's own NMT slave
        self.network.subscribe(0x700 + self.config.master_node_id, self._on_master_heartbeat)
        for drive in self.drives:
            drive.node.nmt.state = "PRE-OPERATIONAL"

    def disconnect(self) -> None:
        self.network.disconnect()

    def _on_nmt(self, can_id: int, data, timestamp: float) -> None:
        """NMT start: each drive takes the PDO configuration the master wrote."""
        for drive in self.drives:
            if drive.node.nmt.state == "OPERATIONAL" and not drive.pdo_ready:
                self._configure_pdos(drive)

    def _on_master_heartbeat(self, can_id: int, data, timestamp: float) -> None:
        self.master_beat = True

    def _on_sync(self, can_id: int, data, timestamp: float) -> None:
        """Every drive in a synchronous state sends its synchronous TPDOs: what it sampled at the latest step, and
        when (SAMPLE_TIME; the three at the same step)."""
        with self.lock:
            values = [drive.values() for drive in self.drives]
        for drive, drive_values in zip(self.drives, values, strict=True):
            if drive.pdo_ready and drive.node.nmt.state == "OPERATIONAL":
                for cob_id, layout, indices in drive.synchronous_tpdos:
                    self.network.send_message(cob_id, layout.pack(*(drive_values[index] for index in indices)))

    def _on_ramp_start(self, drive: EmulatedDrive):
        def on_message(pdo_map) -> None:
            rpdo = drive.node.rpdo
            stopping = bool(int(rpdo[1][profile.CONTROLWORD].raw) & profile.HALT)
            if drive.trajectory_start_ns is None or not drive.executing:
                return
            if drive.state is PowerState.FAULT_REACTION_ACTIVE and not stopping:
                return  # a faulted drive takes no more authority, only a coordinated stop
            start = seconds_after(drive.trajectory_start_ns, self.epoch_ns)
            ramp = StopRamp(start + float(pdo_map[profile.AUTHORITY_RAMP_START].raw), *profile.ramp_shape(rpdo))
            grant = AuthorityGrant(start, ramp, stopping, f"node {drive.node.id}", "halt" if stopping else "")
            self.events.append((drive.axis, grant))

        return on_message

    def _configure_pdos(self, drive: EmulatedDrive) -> None:
        """Take the PDO configuration the master wrote (NMT start)."""
        node = drive.node
        node.tpdo.read()
        node.rpdo.read()
        drive.synchronous_tpdos = [
            (pdo_map.cob_id, profile.pdo_struct(indices), indices)
            for pdo_map in node.tpdo.values()
            if pdo_map.enabled and pdo_map.trans_type is not None and 1 <= pdo_map.trans_type <= 240
            for indices in [[variable.index for variable in pdo_map]]
        ]
        node.rpdo.subscribe()
        node.rpdo[1].add_callback(lambda pdo_map: drive._control(int(pdo_map[profile.CONTROLWORD].raw)))
        node.rpdo[3].add_callback(self._on_ramp_start(drive))
        drive.pdo_ready = True

    def tick(self, now: float) -> None:
        """The loop's step at now (s): heartbeats, the master's heartbeat consumer."""
        if self.master_beat:
            self.master_beat, self.master_heard = False, now
        timeout, heard = self._consumer_timeout(), self.master_heard
        lost = timeout is not None and heard is not None and now - heard > timeout
        for drive in self.drives:
            if lost and not drive.heartbeat_lost and drive.executing:
                drive.node.emcy.send(profile.EMCY_HEARTBEAT, 0x10)
            drive.heartbeat_lost = lost
        if not self.heartbeats_stopped:
            self.network.tick(now)

    def _consumer_timeout(self) -> float | None:
        """s of the master's heartbeat consumer (0x1016 sub 1), None when not configured."""
        raw = self.drives[0].node.data_store.get(profile.CONSUMER_HEARTBEAT, {}).get(1)
        if raw is None:
            return None
        milliseconds = struct.unpack("<I", raw)[0] & 0xFFFF
        return milliseconds * 1e-3 if milliseconds else None

    def hand_over(self, cell: SimulatedCell, now: float) -> list[str]:
        """Give the cell's drives (one per axis) what the bus delivered since the last step, as heard at now (s);
        acknowledge each authority taken. Returns what the drives refused, for the log."""
        refusals = []
        for _ in range(len(self.events)):
            axis, event = self.events.popleft()
            drive = cell.drives[axis]
            if isinstance(event, TableDownload):
                drive.load(self._trajectory(event, float(cell.servos.position[axis])))
                continue
            refused = drive.refused
            drive.grant(event, now)
            if drive.refused != refused:
                refusals.append(f"drive {self.drives[axis % 3].node.id}: {drive.refused}")
            if not event.stopping and drive.clock.ramp is event.ramp:
                self._acknowledge(self.drives[axis % 3], event.ramp.start - event.trajectory_start)
        return refusals

    def report(self, cell: SimulatedCell, sample: CellSample) -> None:
        """Latch the positioner's demand, actual position, velocity and axis force of the newest step for the next
        SYNC; a drive whose following error leaves its window (0x6065) sets statusword bit 13 and raises EMCY once;
        a drive in fault reaction that stands still goes to FAULT."""
        p = self.positioner
        time_ns = ns_at(sample.time, self.epoch_ns)
        with self.lock:
            for k, drive in enumerate(self.drives):
                drive.sample = DriveSample(
                    time_ns,
                    *(
                        float(x[p, k])
                        for x in (sample.demand_position, sample.demand_velocity, sample.demand_acceleration)
                    ),
                    *(float(x[p, k]) for x in (sample.position, sample.velocity, sample.axis_force)),
                )
        for k, drive in enumerate(self.drives):
            window = drive.node.data_store.get(profile.FOLLOWING_ERROR_WINDOW, {}).get(0)
            limit = drive.units.metres(struct.unpack("<I", window)[0]) if window else math.inf
            beyond = abs(drive.sample.demand_position - drive.sample.position) > limit and drive.executing
            if beyond and not drive.following_error:
                drive.node.emcy.send(profile.EMCY_FOLLOWING_ERROR, 0x20)
            drive.following_error = beyond
            with self.lock:
                if drive.state is PowerState.FAULT_REACTION_ACTIVE and cell.drives[3 * p + k].clock.stopped(
                    sample.time
                ):
                    drive.state = PowerState.FAULT

    def _acknowledge(self, drive: EmulatedDrive, held: float) -> None:
        """Report the authority a drive took (TPDO 3, on change)."""
        if held != drive.held:
            drive.held = held
            if drive.pdo_ready:
                drive.node.tpdo[3][profile.AUTHORITY_HELD].raw = held
                drive.node.tpdo[3].transmit()

    def _trajectory(self, table: TableDownload, rest: float) -> JointTrajectory:
        """A downloaded table as the axis's trajectory; rest (m): where the axis holds before its start."""
        return JointTrajectory(
            seconds_after(table.start_ns, self.epoch_ns),
            table.times,
            table.positions[:, None],
            table.velocities[:, None],
            table.accelerations[:, None],
            AxisState(np.array([rest]), np.zeros(1), np.zeros(1)),
        )
