"""The cia402 backend: one positioner's three CiA 402 drives seen from its driver over CANopen (python-canopen on
python-can), ROS-free; SI units inside, merging_core.cia402_profile on the bus, times in ns of the common clock.
The same code drives real drives on SocketCAN (interface socketcan, channel can0) that implement the profile's
buffered-table position mode; here it runs against merging_sim's emulated drives.

- bring_up: identity (device type), heartbeat producer and consumer times, following error window, rated force,
  mode (interpolated position, buffered table), PDO mapping (the shared authority RPDOs, TPDOs on SYNC and on
  change), NMT start, the power state machine to OPERATION ENABLED (a fault reset first).
- load: the accepted trajectory as one table per drive (SDO download), before its start.
- the master heartbeat: the interface's cyclic transmission from connect to close (python-can send_periodic: the
  kernel's broadcast manager on SocketCAN, the bus host's server here), as real masters produce it, so that it
  tells the drives whether their master's host and bus are alive, independently of this process's scheduling
  (a driver held off inside a DDS publish, ~300-450 ms when a participant joins or leaves, made the drives raise
  0x8130 under a 400 ms consumer time). That the control loop runs is what the movement authority proves: the
  drives keep to the ramp they hold when it is no longer extended.
- step, once per control step: the grant's RPDOs when it changed, SYNC when due; it returns the drives' answers to
  the previous SYNC as a DriveReport stamped at that SYNC.
- what the driver supervises: EMCY, the statusword's fault and following-error bits, each drive's heartbeat, and
  the authority each drive acknowledged (the ramp its drives keep to when they can no longer be reached).
"""

from __future__ import annotations

import collections
import concurrent.futures
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import canopen
import numpy as np

from merging_core import cia402_profile as profile
from merging_core.common_clock import ns_at
from merging_core.joint_trajectory import JointTrajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp

STATE_TIMEOUT = 1.0  # s for a drive to reach a power state it was commanded to
CONNECT_RETRY = 0.5  # s between attempts to reach drives that do not answer yet
SDO_TIMEOUT, SDO_RETRIES = 1.0, 3  # s per SDO response and retries (the emulated drives share a loaded core)
BRING_UP_ATTEMPTS = 5
ACKNOWLEDGED_WITHIN = 1e-9  # s: an acknowledged ramp start matches the one granted within this
SENT_RAMPS_KEPT = 64  # grants remembered for matching the drives' acknowledgements (3.2 s of 50 ms steps)


class Cia402Error(RuntimeError):
    """A drive that cannot be brought up or loaded; the message names the drive and the value."""


@dataclass(frozen=True)
class DriveReport:
    """The three drives as they answered one SYNC, sampled at stamp (ns, their SAMPLE_TIME): (3,) demand position m,
    velocity m/s, acceleration m/s^2, actual position m and velocity m/s, axis force N, and their statuswords."""

    stamp_ns: int
    demand: np.ndarray
    demand_velocity: np.ndarray
    demand_acceleration: np.ndarray
    actual: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    statuswords: tuple[int, ...]


class Cia402Master:
    """One positioner's bus: its three drives (x, y, z) and this driver as NMT master (master_node_id)."""

    def __init__(self, positioner, node_ids, config, heartbeat_timeout: float, path_tolerance: float, now_ns):
        """positioner: merging_core.system_model.Positioner; config: its Canopen; now_ns: the common clock (ns)."""
        self.joint_names = positioner.joint_names
        self.config, self.heartbeat_timeout, self.path_tolerance = config, heartbeat_timeout, path_tolerance
        self.now_ns: Callable[[], int] = now_ns
        self.units = profile.axis_units(positioner, config.increments_per_metre)
        self.network = canopen.Network()
        self.nodes = [canopen.RemoteNode(node_id, str(profile.EDS_FILE)) for node_id in node_ids]
        self.lock = threading.Lock()
        self.answers: dict[tuple[int, int], tuple[int, dict]] = {}  # (drive, tpdo) -> (ns received, values)
        self.heartbeats: dict[int, int] = {}  # drive -> ns of its newest heartbeat
        self.held: dict[int, float] = {}  # drive -> AUTHORITY_HELD it acknowledged
        self.emergencies: collections.deque[tuple[str, bool]] = collections.deque()  # (why, on the path)
        self.warnings: collections.deque[str] = collections.deque()  # emergencies that need no stop, for the log
        self.sent_ramps: dict[float, StopRamp] = {}  # ramp start s after the trajectory start -> the ramp granted
        self.sent: tuple | None = None
        self.trajectory_start: float | None = None  # s of the loaded trajectory (the driver's epoch)
        self.sync_ns: int | None = None
        self.latest_report: DriveReport | None = None
        self.reported_sync_ns: int | None = None  # the SYNC the latest report answers
        self.heartbeat_task = None  # the master heartbeat's cyclic transmission, from connect to close
        self.ready_ns = 0  # when the drives were enabled
        self.ready = False

    def connect(self, interface: str, channel: str) -> None:
        for k, node in enumerate(self.nodes):
            self.network.add_node(node)
            node.nmt.add_heartbeat_callback(self._heartbeat_callback(k))
            node.emcy.add_callback(self._emcy_callback(k))
            for number, layout in enumerate(profile.TPDOS, start=1):
                node.tpdo[number].add_callback(self._answer_callback(k, number, [index for index, _ in layout]))
        self.network.connect(interface=interface, channel=channel)
        self.heartbeat_task = self.network.send_periodic(
            0x700 + self.config.master_node_id, bytes([profile.NMT_OPERATIONAL]), self.config.heartbeat_period
        )

    def close(self) -> None:
        if self.heartbeat_task is not None:
            self.heartbeat_task.stop()
        self.network.disconnect()

    def _heartbeat_callback(self, k: int):
        def on_heartbeat(state: int) -> None:
            self.heartbeats[k] = self.now_ns()

        return on_heartbeat

    def _emcy_callback(self, k: int):
        def on_emcy(error) -> None:
            if error.code == profile.EMCY_HEARTBEAT:  # it lost this master's heartbeat and keeps to its authority
                self.warnings.append(f"{self.joint_names[k]}: drive {self.nodes[k].id} missed this master's heartbeat")
                return
            self.emergencies.append(
                (
                    f"{self.joint_names[k]}: drive {self.nodes[k].id} EMCY 0x{error.code:04X} "
                    f"({error.get_desc() or 'manufacturer'})",
                    error.code in profile.ON_PATH_EMERGENCIES,
                )
            )

        return on_emcy

    def bring_up(self, epoch_ns: int, stop: threading.Event) -> None:
        """Configure and enable the three drives; waits for drives that do not answer yet until stop is set, and
        retries a bring-up that an unanswered SDO interrupted (BRING_UP_ATTEMPTS). epoch_ns: the driver's epoch
        (its times in s count from it). Raises Cia402Error naming the drive."""
        self.epoch_ns = epoch_ns
        for k, node in enumerate(self.nodes):
            node.sdo.RESPONSE_TIMEOUT, node.sdo.MAX_RETRIES = SDO_TIMEOUT, SDO_RETRIES
            while not stop.is_set():
                try:
                    device_type = node.sdo[profile.DEVICE_TYPE].raw
                    break
                except canopen.SdoCommunicationError:
                    time.sleep(CONNECT_RETRY)
            if stop.is_set():
                return
            if device_type != profile.DEVICE_TYPE_SERVO:
                raise Cia402Error(
                    f"drive {node.id} ({self.joint_names[k]}): device type 0x{device_type:08X} is not a CiA 402 servo "
                    f"drive (0x{profile.DEVICE_TYPE_SERVO:08X})"
                )
        for attempt in range(1, BRING_UP_ATTEMPTS + 1):
            try:
                for k, node in enumerate(self.nodes):
                    self._configure(k, node)
                self.network.nmt.state = "OPERATIONAL"
                for k, node in enumerate(self.nodes):
                    self._enable(k, node)
                break
            except canopen.SdoCommunicationError as error:
                if attempt == BRING_UP_ATTEMPTS or stop.is_set():
                    raise Cia402Error(
                        f"drives {[n.id for n in self.nodes]}: bring-up failed {attempt} times: {error}"
                    ) from error
                time.sleep(CONNECT_RETRY)
        self._control(profile.ENABLE_OPERATION)
        self.ready_ns, self.ready = self.now_ns(), True

    def _configure(self, k: int, node) -> None:
        config, units = self.config, self.units[k]
        node.nmt.state = "PRE-OPERATIONAL"
        heartbeat_ms = round(config.heartbeat_period * 1e3)
        node.sdo[profile.PRODUCER_HEARTBEAT].raw = heartbeat_ms
        node.sdo[profile.CONSUMER_HEARTBEAT][1].raw = config.master_node_id << 16 | round(self.heartbeat_timeout * 1e3)
        node.sdo[profile.FOLLOWING_ERROR_WINDOW].raw = units.increments(self.path_tolerance)
        node.sdo[profile.RATED_FORCE].raw = round(units.rated_force * 1e3)
        node.sdo[profile.MODES_OF_OPERATION].raw = profile.INTERPOLATED_POSITION
        node.sdo[profile.INTERPOLATION_SUBMODE].raw = profile.BUFFERED_TABLE
        first = self.nodes[0].id
        node.rpdo.read(from_od=True)  # the EDS's defaults: every mapping used is written below
        for number, layout in enumerate(profile.RPDOS, start=1):
            self._map(node.rpdo[number], layout, 0x100 + 0x100 * number + first, profile.ON_CHANGE)
        node.tpdo.read(from_od=True)
        tpdos = zip(profile.TPDOS, profile.TPDO_TRANSMISSION, profile.TPDO_COB_BASES, strict=True)
        for number, (layout, kind, base) in enumerate(tpdos, start=1):
            self._map(node.tpdo[number], layout, base + node.id, kind)

    @staticmethod
    def _map(pdo_map, layout, cob_id: int, transmission: int) -> None:
        pdo_map.clear()
        for index, bits in layout:
            pdo_map.add_variable(index, 0, bits)
        pdo_map.cob_id, pdo_map.trans_type, pdo_map.enabled = cob_id, transmission, True
        pdo_map.save()

    def _answer_callback(self, k: int, number: int, indices: list[int]):
        layout = profile.pdo_struct(indices)

        def on_answer(pdo_map) -> None:
            values = dict(zip(indices, layout.unpack(pdo_map.data), strict=True))
            received = self.now_ns()
            with self.lock:
                self.answers[(k, number)] = (received, values)
                if profile.AUTHORITY_HELD in values:
                    self.held[k] = float(values[profile.AUTHORITY_HELD])

        return on_answer

    def _enable(self, k: int, node) -> None:
        """The power state machine to OPERATION ENABLED."""
        if profile.power_state(node.sdo[profile.STATUSWORD].raw) in profile.FAULT_STATES:
            node.sdo[profile.CONTROLWORD].raw = 0
            node.sdo[profile.CONTROLWORD].raw = profile.FAULT_RESET
        for command, state in profile.ENABLE_SEQUENCE:
            node.sdo[profile.CONTROLWORD].raw = command
            deadline = time.monotonic() + STATE_TIMEOUT
            while (reached := profile.power_state(node.sdo[profile.STATUSWORD].raw)) != state:
                if time.monotonic() > deadline:
                    raise Cia402Error(
                        f"drive {node.id} ({self.joint_names[k]}): in {reached} {STATE_TIMEOUT:.1f} s after "
                        f"controlword 0x{command:04X}, expected {state}"
                    )
                time.sleep(0.01)

    def load(self, trajectory: JointTrajectory) -> None:
        """Download each axis's table (the three drives at once); raises Cia402Error naming the drive."""
        start_ns = ns_at(trajectory.start_time, self.epoch_ns)

        def download(k: int) -> None:
            table = profile.encode_table(
                start_ns,
                trajectory.times,
                trajectory.positions[:, k],
                trajectory.velocities[:, k],
                trajectory.accelerations[:, k],
                self.units[k],
            )
            try:
                with self.nodes[k].sdo.open(
                    profile.TRAJECTORY_TABLE, 0, "wb", size=len(table), block_transfer=True, request_crc_support=False
                ) as stream:
                    stream.write(table)
            except (canopen.SdoAbortedError, canopen.SdoCommunicationError) as error:
                raise Cia402Error(
                    f"drive {self.nodes[k].id} ({self.joint_names[k]}): table refused: {error}"
                ) from error

        with concurrent.futures.ThreadPoolExecutor(len(self.nodes)) as pool:
            list(pool.map(download, range(len(self.nodes))))
        with self.lock:
            self.trajectory_start, self.sent, self.held = trajectory.start_time, None, {}
            self.sent_ramps.clear()

    def _control(self, controlword: int) -> None:
        rpdo = self.nodes[0].rpdo[1]
        rpdo[profile.CONTROLWORD].raw = controlword
        rpdo.transmit()

    def _send_grant(self, grant: AuthorityGrant) -> None:
        offset = grant.ramp.start - grant.trajectory_start
        key = (offset, grant.ramp.shape, grant.stopping)
        if key == self.sent:
            return
        if self.sent is None or grant.stopping != self.sent[2]:
            self._control(profile.ENABLE_OPERATION | (profile.HALT if grant.stopping else 0))
        rpdo = self.nodes[0].rpdo
        shape, start, trajectory = rpdo[2], rpdo[3], rpdo[4]
        shape[profile.AUTHORITY_DECELERATION].raw = grant.ramp.deceleration
        shape[profile.AUTHORITY_JERK].raw = grant.ramp.jerk
        shape.transmit()
        trajectory[profile.AUTHORITY_TRAJECTORY_ACCELERATION].raw = grant.ramp.trajectory_acceleration
        trajectory.transmit()
        start[profile.AUTHORITY_RAMP_START].raw = offset
        start.transmit()  # last: the drives apply the grant on it
        with self.lock:
            self.sent_ramps[offset] = StopRamp(grant.ramp.start, *profile.ramp_shape(rpdo))
            while len(self.sent_ramps) > SENT_RAMPS_KEPT:
                self.sent_ramps.pop(next(iter(self.sent_ramps)))
        self.sent = key

    def step(self, grant: AuthorityGrant | None) -> DriveReport | None:
        """One control step: the answers to the previous SYNC, then the grant (if any, and changed) and SYNC when
        due."""
        now_ns = self.now_ns()
        report = self._report()
        if grant is not None and self.ready:
            self._send_grant(grant)
        if self.sync_ns is None or now_ns - self.sync_ns >= round(self.config.sync_period * 1e9) * 0.75:
            self.sync_ns = now_ns
            self.network.sync.transmit()
        return report

    def _report(self) -> DriveReport | None:
        """The answers to the newest SYNC, once, when every drive has sent them."""
        sync_ns = self.sync_ns
        if sync_ns is None or sync_ns == self.reported_sync_ns:
            return None
        synchronous = [n for n, kind in enumerate(profile.TPDO_TRANSMISSION, start=1) if kind == profile.SYNCHRONOUS]
        values = []
        with self.lock:
            for k in range(len(self.nodes)):
                answers = [self.answers.get((k, number)) for number in synchronous]
                if any(answer is None or answer[0] < sync_ns for answer in answers):
                    return None
                values.append({index: value for answer in answers for index, value in answer[1].items()})

        def metres(index: int) -> np.ndarray:
            return np.array([u.metres(v[index]) for u, v in zip(self.units, values, strict=True)])

        self.reported_sync_ns = sync_ns
        stamp_ns = profile.sample_time_ns(int(values[0][profile.SAMPLE_TIME]), sync_ns)
        if self.latest_report is not None and stamp_ns <= self.latest_report.stamp_ns:
            return None  # the drives have not sampled since their last answer
        self.latest_report = DriveReport(
            stamp_ns,
            metres(profile.POSITION_DEMAND),
            metres(profile.VELOCITY_DEMAND),
            metres(profile.ACCELERATION_DEMAND),
            metres(profile.POSITION_ACTUAL),
            metres(profile.VELOCITY_ACTUAL),
            np.array([u.force(v[profile.FORCE_ACTUAL]) for u, v in zip(self.units, values, strict=True)]),
            tuple(int(v[profile.STATUSWORD]) for v in values),
        )
        return self.latest_report

    def heartbeat_times(self) -> list[int]:
        """ns of each drive's newest heartbeat (of the bring-up for one never heard)."""
        return [self.heartbeats.get(k, self.ready_ns) for k in range(len(self.nodes))]

    def drive_fault(self) -> tuple[str, bool] | None:
        """(why, on_path): an emergency heard, or a drive whose newest report's statusword shows a fault or a
        following error; on_path when the drives still follow the path (an emergency of ON_PATH_EMERGENCIES: they
        keep to their authority). None if none."""
        if self.emergencies:
            return self.emergencies.popleft()
        report = self.latest_report
        if report is None:
            return None
        for k, word in enumerate(report.statuswords):
            state = profile.power_state(word)
            if state is not profile.PowerState.OPERATION_ENABLED or word & profile.FOLLOWING_ERROR_BIT:
                what = "following error" if word & profile.FOLLOWING_ERROR_BIT else state
                return (
                    f"{self.joint_names[k]}: drive {self.nodes[k].id} reports {what} (statusword 0x{word:04X})",
                    False,
                )
        return None

    def unarmed(self) -> list[str]:
        """The drives (named for the log) that have not acknowledged any authority granted over the loaded
        trajectory."""
        with self.lock:
            return [
                f"drive {node.id} ({name})"
                for k, (node, name) in enumerate(zip(self.nodes, self.joint_names, strict=True))
                if self._sent_ramp(self.held.get(k, math.nan)) is None
            ]

    def _sent_ramp(self, held: float) -> StopRamp | None:
        """The ramp granted whose start (s after the trajectory start) a drive acknowledged as held: within
        ACKNOWLEDGED_WITHIN, since a drive computes it by its own arithmetic (start + offset - start is not always
        offset in doubles). Call with the lock held."""
        return next((ramp for key, ramp in self.sent_ramps.items() if abs(key - held) <= ACKNOWLEDGED_WITHIN), None)

    def held_ramp(self) -> StopRamp | None:
        """The earliest authority ramp the three drives acknowledged holding (None before any)."""
        with self.lock:
            ramps = [self._sent_ramp(self.held.get(k, math.nan)) for k in range(len(self.nodes))]
        ramps = [ramp for ramp in ramps if ramp is not None]
        return min(ramps, key=lambda ramp: ramp.standstill, default=None)
