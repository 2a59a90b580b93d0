"""One positioner's three off-the-shelf CiA 402 drives in cyclic synchronous position (mode 8) or interpolated
position (mode 7), emulated from the EDS they are given, ROS-free (SI units inside, increments on the bus, times in
s of the common clock after an epoch). What they do is what CiA 301/402 and that EDS say, not what the master
module does:

- NMT slave, SDO server and heartbeat producer of a canopen LocalNode built from the EDS; the PDOs the master
  wrote, taken at NMT start; EMCY on faults.
- the power state machine (merging_core.cia402_profile.next_state) from the controlword, by SDO or RPDO.
- csp: the target position (0x607A) received before a SYNC is taken at that SYNC and reached one interpolation
  period (0x60C2) later, in a straight line; without a new one the drive holds the last. ip: the same for the
  set-points of 0x60C1 sub 1 while controlword bit 4 is set (statusword bit 12), taken one per SYNC from a FIFO
  of the EDS's 0x60C4 maximum (one without 0x60C4). The TPDOs on SYNC carry what the drive sampled at that SYNC.
- a master heartbeat missing beyond the consumer time (0x1016), or, guarded, no guarding request within guard time
  x life time factor (0x100C, 0x100D: each request answered with the NMT state and the toggle bit), is a lost
  connection: EMCY 0x8130 and the abort connection option (0x6007; quick stop where the EDS has none): a quick
  stop at 0x6085, off the path.
- a following error beyond 0x6065 sets statusword bit 13 and raises EMCY 0x8611.
"""

from __future__ import annotations

import collections
import functools
import math
import struct
import threading
from collections.abc import Callable
from dataclasses import dataclass

import can
import canopen
import numpy as np

from merging_core import cia402_profile as profile
from merging_core import cia402_standard as standard
from merging_core.cia402_profile import PowerState
from merging_core.common_clock import seconds_after

from .emulated_drives import DriveNetwork
from .simulated_cell import CellSample, SimulatedCell

SYNC_WAIT = 2.0  # SYNC periods the cell waits for a bus's next SYNC before it integrates without it (the others'
# samples, which its drives report, grow staler the longer it waits)
QUICK_STOPPING_OPTIONS = frozenset({2, 3})  # 0x6007 values that quick-stop (2: disable voltage is a coast: not here)
LOST_MASTER = 0x10  # EMCY error register: communication
CYCLIC_MODES = (standard.CYCLIC_SYNCHRONOUS_POSITION, standard.INTERPOLATED_POSITION)
IMPLEMENTED_MODES = sum(1 << (mode - 1) for mode in CYCLIC_MODES)  # 0x6502 of an EDS that gives none
NMT_STATE_BYTES = {"INITIALISING": 0x00, "STOPPED": 0x04, "OPERATIONAL": 0x05, "PRE-OPERATIONAL": 0x7F}


@dataclass(frozen=True)
class CyclicTarget:
    """A target position (m) a drive took at a SYNC (s), to reach one period (s) later."""

    sync_time: float
    position: float
    period: float


@dataclass(frozen=True)
class QuickStop:
    """A drive's own stop at time (s), at deceleration (m/s^2)."""

    time: float
    deceleration: float


class CyclicPositionDrive:
    """One axis's interpolator in CSP, the cell's drive of that axis (merging_sim.simulated_cell): straight lines
    between the targets taken at each SYNC, or its own quick stop."""

    def __init__(self, initial_position: np.ndarray):
        position = float(initial_position[0])
        self.segment = (0.0, position, 0.0, position)  # (s, m) from, (s, m) to; held after its end
        self.stopping: tuple[float, float, float, float] | None = None  # (s, m, m/s, m/s^2) of a quick stop

    def state(self, t: float) -> tuple[float, float]:
        """(m, m/s) of the interpolator at t (s)."""
        position, velocity, _ = self.demand(np.array([t]))
        return float(position[0, 0]), float(velocity[0, 0])

    def take(self, target: CyclicTarget) -> None:
        if self.stopping is None:
            start = self.state(target.sync_time)[0]
            self.segment = (target.sync_time, start, target.sync_time + target.period, target.position)

    def quick_stop(self, stop: QuickStop) -> None:
        if self.stopping is None:
            position, velocity = self.state(stop.time)
            self.stopping = (stop.time, position, velocity, stop.deceleration)

    def demand(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n, 1) position m, velocity m/s, acceleration m/s^2 at times (n,) s."""
        if self.stopping is not None:
            t0, p0, v0, deceleration = self.stopping
            duration = abs(v0) / deceleration
            tau = np.clip(times - t0, 0.0, duration)
            slowing = -math.copysign(deceleration, v0)
            position = p0 + v0 * tau + 0.5 * slowing * tau**2
            velocity = v0 + slowing * tau
            acceleration = np.where((times >= t0) & (times - t0 < duration), slowing, 0.0)
        else:
            t0, p0, t1, p1 = self.segment
            rate = (p1 - p0) / (t1 - t0) if t1 > t0 else 0.0
            tau = np.clip(times - t0, 0.0, t1 - t0)
            position = p0 + rate * tau
            velocity = np.where((times >= t0) & (times < t1), rate, 0.0)
            acceleration = np.zeros(len(times))
        return position[:, None], velocity[:, None], acceleration[:, None]


class EmulatedCyclicDrive:
    """One axis's drive: its LocalNode from the EDS, power state and the target it holds."""

    def __init__(self, node_id: int, axis: int, units: profile.AxisUnits, eds: str, position: float, lock):
        """position: m, where the axis stands at power-up."""
        self.node = canopen.LocalNode(node_id, eds)
        self.axis, self.units, self.lock = axis, units, lock
        self.state = PowerState.SWITCH_ON_DISABLED
        self.controlword = 0
        self.following_error = False
        self.target = 0  # increments: 0x607A as last received
        size = self.stored(standard.INTERPOLATION_DATA_CONFIGURATION, 1, default=1)
        self.buffer: collections.deque[int] = collections.deque(maxlen=max(1, size))  # ip set-points, increments
        self.guard_toggle = 0
        self.guarded = False  # a guarding request arrived since the last tick (the bus thread sets it)
        self.guard_heard: float | None = None  # s, the loop's time of the newest guarding request
        self.position, self.velocity, self.force, self.sampled = position, 0.0, 0.0, 0.0  # m, m/s, N at s
        self.heartbeat_lost = False
        self.pdo_ready = False
        # what the device itself answers where its EDS leaves the value to it (maxon's 0x1000, 0x6502)
        self.device_values = {
            index: value
            for index, value in (
                (profile.DEVICE_TYPE, profile.DEVICE_TYPE_SERVO),
                (standard.SUPPORTED_DRIVE_MODES, IMPLEMENTED_MODES),
            )
            if not self.stored(index, default=0)
        }
        self.node.add_write_callback(self._on_write)
        self.node.add_read_callback(self._on_read)

    def stored(self, index: int, subindex: int = 0, default: int | None = None) -> int | None:
        """The object as the master wrote it, else the EDS's value; default where the EDS lacks it or has none."""
        try:
            obj = self.node._find_object(index, subindex)
        except canopen.SdoAbortedError:
            return default
        raw = self.node.data_store.get(index, {}).get(subindex)
        if raw is not None:
            return obj.decode_raw(raw)
        value = obj.value if obj.value is not None else obj.default
        return default if value is None else value

    @property
    def mode(self) -> int:
        return self.stored(profile.MODES_OF_OPERATION, default=0)

    @property
    def period(self) -> float:
        """s of the interpolation time period (0x60C2)."""
        units = self.stored(standard.INTERPOLATION_TIME_PERIOD, 1, default=0)
        index = self.stored(standard.INTERPOLATION_TIME_PERIOD, 2, default=0)
        return standard.period_of(units, index)

    def at(self, t: float) -> tuple[float, float]:
        """(m, m/s) of the axis at t (s): its newest sample, carried to t at its velocity (the drive samples at
        SYNC; the simulated cell steps on its own grid)."""
        return self.position + self.velocity * (t - self.sampled), self.velocity

    @property
    def ip_active(self) -> bool:
        """Interpolated position enabled: operation enabled in mode 7 with controlword bit 4."""
        return (
            self.state is PowerState.OPERATION_ENABLED
            and self.mode == standard.INTERPOLATED_POSITION
            and bool(self.controlword & standard.ENABLE_IP_MODE)
        )

    def values(self, t: float) -> dict[int, int]:
        position, velocity = self.at(t)
        active = standard.IP_MODE_ACTIVE if self.ip_active else 0
        return {
            profile.STATUSWORD: profile.statusword(self.state, self.following_error) | active,
            profile.MODES_DISPLAY: self.mode,
            profile.POSITION_ACTUAL: self.units.increments(position),
            profile.VELOCITY_ACTUAL: self.units.increments(velocity),
            profile.FORCE_ACTUAL: self.units.per_mille(self.force),
        }

    def _on_write(self, index: int, subindex: int, od, data: bytes) -> None:
        if index == profile.CONTROLWORD:
            self.control(struct.unpack("<H", data)[0])
        elif index == standard.TARGET_POSITION:
            self.target = struct.unpack("<i", data)[0]
        elif index == standard.INTERPOLATION_DATA_RECORD and subindex == 1:
            self.set_point(struct.unpack("<i", data)[0])
        elif index == standard.INTERPOLATION_DATA_CONFIGURATION and subindex == 6 and data[0] == 0:
            self.buffer.clear()

    def set_point(self, increments: int) -> None:
        """An ip set-point into the FIFO (a full one keeps its oldest); the current one without a buffer."""
        self.target = increments
        if len(self.buffer) < self.buffer.maxlen:
            self.buffer.append(increments)

    def take(self) -> int | None:
        """The set-point the drive takes at a SYNC (increments), None when it has none: csp its target, ip the
        FIFO's next (while ip is enabled)."""
        if self.state is not PowerState.OPERATION_ENABLED:
            return None
        if self.mode == standard.CYCLIC_SYNCHRONOUS_POSITION:
            return self.target
        if self.ip_active and self.buffer:
            return self.buffer.popleft()
        return None

    def _on_read(self, index: int, subindex: int, od):
        if index in self.device_values:
            return self.device_values[index]
        return self.values(self.sampled).get(index)

    def control(self, controlword: int) -> None:
        with self.lock:
            self.state = profile.next_state(self.state, controlword, self.controlword)
            self.controlword = controlword


class GuardingListener(can.Listener):
    """The node guarding requests of a bus's drives, to them."""

    def __init__(self, bus: EmulatedCyclicDrives):
        self.by_cob = {0x700 + drive.node.id: drive for drive in bus.drives}
        self.bus = bus

    def on_message_received(self, msg: can.Message) -> None:
        if msg.is_remote_frame and (drive := self.by_cob.get(msg.arbitration_id)) is not None:
            self.bus.on_guarding(drive)


class EmulatedCyclicDrives:
    """The three drives of one positioner (x, y, z: axes 3 p .. 3 p + 2 of the cell) on one bus."""

    def __init__(self, positioner: int, node_ids, units, config, eds: str, positions, epoch_ns: int):
        """positions: (3,) m where the axes stand at power-up."""
        self.positioner, self.config, self.epoch_ns = positioner, config, epoch_ns
        self.network = DriveNetwork()
        self.events: collections.deque = collections.deque()  # (time s, axis, event): the bus thread appends
        self.lock = threading.Lock()
        self.drives = [
            EmulatedCyclicDrive(node_id, 3 * positioner + k, units[k], eds, float(positions[k]), self.lock)
            for k, node_id in enumerate(node_ids)
        ]
        self.last_sync: float | None = None  # s of the newest SYNC taken
        self.heartbeats_stopped = False
        self.master_beat = False
        self.master_heard: float | None = None

    def connect(self, interface: str, channel: str) -> None:
        for drive in self.drives:
            self.network.add_node(drive.node)
        self.network.connect(interface=interface, channel=channel)
        self.network.subscribe(0x80, self._on_sync)
        self.network.subscribe(0, self._on_nmt)
        self.network.subscribe(0x700 + self.config.master_node_id, self._on_master_heartbeat)
        self.network.notifier.add_listener(GuardingListener(self))  # canopen's listener drops remote frames
        for drive in self.drives:
            drive.node.nmt.state = "PRE-OPERATIONAL"

    def disconnect(self) -> None:
        self.network.disconnect()

    def _on_nmt(self, can_id: int, data, timestamp: float) -> None:
        for drive in self.drives:
            if drive.node.nmt.state == "OPERATIONAL" and not drive.pdo_ready:
                self._configure_pdos(drive)

    def _configure_pdos(self, drive: EmulatedCyclicDrive) -> None:
        node = drive.node
        node.tpdo.read()
        node.rpdo.read()
        node.rpdo.subscribe()
        for pdo_map in node.rpdo.map.values():
            if pdo_map.enabled:
                pdo_map.add_callback(lambda received, drive=drive: self._on_rpdo(drive, received))
        drive.pdo_ready = True

    @staticmethod
    def _on_rpdo(drive: EmulatedCyclicDrive, pdo_map) -> None:
        for variable in pdo_map:
            if variable.index == profile.CONTROLWORD:
                drive.control(int(variable.raw))
            elif variable.index == standard.TARGET_POSITION:
                drive.target = int(variable.raw)
            elif variable.index == standard.INTERPOLATION_DATA_RECORD:
                drive.set_point(int(variable.raw))

    def _on_master_heartbeat(self, can_id: int, data, timestamp: float) -> None:
        self.master_beat = True

    def on_guarding(self, drive: EmulatedCyclicDrive) -> None:
        """A node guarding request (the remote frame on the drive's 0x700 + id): answered with the NMT state and
        the toggle bit; the master is alive."""
        drive.guarded = True
        state = NMT_STATE_BYTES.get(drive.node.nmt.state, 0x7F)
        self.network.send_message(0x700 + drive.node.id, bytes([state | drive.guard_toggle]))
        drive.guard_toggle ^= 0x80

    def _on_sync(self, can_id: int, data, timestamp: float) -> None:
        """Each enabled drive takes its set-point; every drive sends its synchronous TPDOs."""
        now = seconds_after(round(timestamp * 1e9), self.epoch_ns)  # as the bus timestamped it: when it was on the bus
        self.last_sync = now
        for drive in self.drives:
            with self.lock:
                taken = drive.take()
            if taken is not None:
                self.events.append((now, drive.axis, CyclicTarget(now, drive.units.metres(taken), drive.period)))
            if drive.pdo_ready and drive.node.nmt.state == "OPERATIONAL":
                values = drive.values(now)
                for pdo_map in drive.node.tpdo.map.values():
                    if pdo_map.enabled and pdo_map.trans_type is not None and 1 <= pdo_map.trans_type <= 240:
                        for variable in pdo_map:
                            variable.raw = values[variable.index]
                        pdo_map.transmit()

    def frontier(self, now: float) -> float:
        """s: how far the cell may be integrated: to the next SYNC after the newest one this process has heard (its
        set-points are taken at the SYNC's own instant, however late this process hears it), or to now once SYNC
        has been missing for SYNC_WAIT periods (a bus without SYNC: its drives hold)."""
        if self.last_sync is None or now - self.last_sync > SYNC_WAIT * self.config.sync_period:
            return now
        return min(now, self.last_sync + self.config.sync_period)

    def tick(self, now: float) -> None:
        """The loop's step at now (s): heartbeats, the master's heartbeat consumer."""
        if self.master_beat:
            self.master_beat, self.master_heard = False, now
        consumer = self.drives[0].stored(profile.CONSUMER_HEARTBEAT, 1, default=0)
        timeout = (consumer & 0xFFFF) * 1e-3 if consumer >> 16 == self.config.master_node_id else 0.0
        heartbeat_lost = timeout > 0 and self.master_heard is not None and now - self.master_heard > timeout
        for drive in self.drives:
            if drive.guarded:
                drive.guarded, drive.guard_heard = False, now
            life_time = drive.stored(standard.GUARD_TIME, default=0) * drive.stored(
                standard.LIFE_TIME_FACTOR, default=0
            )
            life_lost = life_time > 0 and drive.guard_heard is not None and now - drive.guard_heard > life_time * 1e-3
            lost = heartbeat_lost or life_lost
            if lost and not drive.heartbeat_lost and drive.state is PowerState.OPERATION_ENABLED:
                drive.node.emcy.send(profile.EMCY_HEARTBEAT, LOST_MASTER)
                option = drive.stored(standard.ABORT_CONNECTION_OPTION, default=standard.ABORT_QUICK_STOP)
                if option in QUICK_STOPPING_OPTIONS:
                    self._quick_stop(drive, now)
            drive.heartbeat_lost = lost
        if not self.heartbeats_stopped:
            self.network.tick(now)

    def _quick_stop(self, drive: EmulatedCyclicDrive, now: float) -> None:
        deceleration = drive.units.metres(drive.stored(standard.QUICK_STOP_DECELERATION, default=0))
        with self.lock:
            drive.state = PowerState.QUICK_STOP_ACTIVE
        self.events.append((now, drive.axis, QuickStop(now, deceleration or math.inf)))

    def due_events(self, cell: SimulatedCell, end: float) -> list[tuple[float, Callable[[float], None]]]:
        """What the bus delivered for instants up to end (s), for cell.advance: (s, action)."""
        due, later = [], []
        for _ in range(len(self.events)):
            event = self.events.popleft()
            (due if event[0] <= end else later).append(event)
        self.events.extendleft(reversed(later))
        return [(time, functools.partial(self._act, cell.drives[axis], event)) for time, axis, event in due]

    @staticmethod
    def _act(drive: CyclicPositionDrive, event, now: float) -> None:
        if isinstance(event, CyclicTarget):
            drive.take(event)
        else:
            drive.quick_stop(event)

    def report(self, cell: SimulatedCell, sample: CellSample) -> None:
        """Latch each drive's actual position, velocity and force of the newest step; a following error beyond the
        window (0x6065) sets statusword bit 13 and raises EMCY once."""
        p = self.positioner
        for k, drive in enumerate(self.drives):
            with self.lock:
                drive.position = float(sample.position[p, k])
                drive.velocity = float(sample.velocity[p, k])
                drive.force = float(sample.axis_force[p, k])
                drive.sampled = sample.time
            window = drive.stored(profile.FOLLOWING_ERROR_WINDOW)
            limit = drive.units.metres(window) if window is not None else math.inf
            error = float(sample.demand_position[p, k]) - drive.position
            beyond = abs(error) > limit and drive.state is PowerState.OPERATION_ENABLED
            if beyond and not drive.following_error:
                drive.node.emcy.send(profile.EMCY_FOLLOWING_ERROR, 0x20)
            drive.following_error = beyond
