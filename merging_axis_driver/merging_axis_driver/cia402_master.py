"""The cia402 backend's table profile: one positioner's three CiA 402 drives seen from its driver over CANopen
(merging_axis_driver.cia402_bus), ROS-free; SI units inside, merging_core.cia402_profile on the bus, times in ns of
the common clock. It drives drives that implement the profile's buffered-table position mode (this project's;
merging_sim's emulated drives here); any other CiA 402 drive takes the csp profile (merging_axis_driver.cyclic_master).

- bring_up: identity (device type), heartbeat producer and consumer times, following error window, rated force,
  mode (interpolated position, buffered table), PDO mapping (the shared authority RPDOs, TPDOs on SYNC and on
  change), NMT start, the power state machine to OPERATION ENABLED (a fault reset first).
- load: the accepted trajectory as one table per drive (SDO download), before its start.
- the master heartbeat (merging_axis_driver.cia402_bus) tells the drives whether their master's host and bus are
  alive (a driver held off inside a DDS publish, ~300-450 ms when a participant joins or leaves, made the drives
  raise 0x8130 under a 400 ms consumer time when it came from the loop). That the control loop runs is what the
  movement authority proves: the drives keep to the ramp they hold when it is no longer extended.
- step, once per control step: the grant's RPDOs when it changed, SYNC when due; it returns the drives' answers to
  the previous SYNC as a DriveReport stamped at that SYNC.
- what the driver supervises: EMCY, the statusword's fault and following-error bits, each drive's heartbeat, and
  the authority each drive acknowledged (the ramp its drives keep to when they can no longer be reached).
"""

from __future__ import annotations

import concurrent.futures
import math
import threading
import time
from dataclasses import dataclass

import canopen
import numpy as np

from merging_core import cia402_profile as profile
from merging_core.common_clock import ns_at
from merging_core.joint_trajectory import JointTrajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp

from .cia402_bus import CONNECT_RETRY, Cia402Bus, Cia402Error, map_pdo

BRING_UP_ATTEMPTS = 5
ACKNOWLEDGED_WITHIN = 1e-9  # s: an acknowledged ramp start matches the one granted within this
SENT_RAMPS_KEPT = 64  # grants remembered for matching the drives' acknowledgements (3.2 s of 50 ms steps)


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


class Cia402Master(Cia402Bus):
    """One positioner's bus in the table profile: its three drives (x, y, z) and this driver as NMT master."""

    def __init__(self, positioner, node_ids, config, heartbeat_timeout: float, path_tolerance: float, now_ns):
        """positioner: merging_core.system_model.Positioner; config: its Canopen; now_ns: the common clock (ns)."""
        super().__init__(positioner, node_ids, config, profile.EDS_FILE, now_ns)
        self.heartbeat_timeout, self.path_tolerance = heartbeat_timeout, path_tolerance
        self.answers: dict[tuple[int, int], tuple[int, dict]] = {}  # (drive, tpdo) -> (ns received, values)
        self.held: dict[int, float] = {}  # drive -> AUTHORITY_HELD it acknowledged
        self.sent_ramps: dict[float, StopRamp] = {}  # ramp start s after the trajectory start -> the ramp granted
        self.sent: tuple | None = None
        self.trajectory_start: float | None = None  # s of the loaded trajectory (the driver's epoch)
        self.sync_ns: int | None = None
        self.latest_report: DriveReport | None = None
        self.reported_sync_ns: int | None = None  # the SYNC the latest report answers

    def subscribe(self) -> None:
        for k, node in enumerate(self.nodes):
            for number, layout in enumerate(profile.TPDOS, start=1):
                node.tpdo[number].add_callback(self._answer_callback(k, number, [index for index, _ in layout]))

    def check_device_type(self, k: int, device_type: int) -> None:
        if device_type != profile.DEVICE_TYPE_SERVO:
            raise Cia402Error(
                f"{self.name(k)}: device type 0x{device_type:08X} is not this profile's buffered-table servo drive "
                f"(0x{profile.DEVICE_TYPE_SERVO:08X}): use the csp profile"
            )

    def on_path_emergency(self, code: int) -> bool:
        """A drive that lost this master's heartbeat keeps to its authority, as after a drive fault with a
        controlled stop (ON_PATH_EMERGENCIES)."""
        return code == profile.EMCY_HEARTBEAT or code in profile.ON_PATH_EMERGENCIES

    def bring_up(self, epoch_ns: int, stop: threading.Event) -> None:
        """Configure and enable the three drives; waits for drives that do not answer yet until stop is set, and
        retries a bring-up that an unanswered SDO interrupted (BRING_UP_ATTEMPTS). epoch_ns: the driver's epoch
        (its times in s count from it). Raises Cia402Error naming the drive."""
        self.epoch_ns = epoch_ns
        if not self.identify(stop):
            return
        for attempt in range(1, BRING_UP_ATTEMPTS + 1):
            try:
                for k, node in enumerate(self.nodes):
                    self._configure(k, node)
                self.network.nmt.state = "OPERATIONAL"
                for k in range(len(self.nodes)):
                    self.enable(k)
                break
            except (canopen.SdoCommunicationError, canopen.SdoAbortedError) as error:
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
            map_pdo(node.rpdo[number], _with_subindex(layout), 0x100 + 0x100 * number + first, profile.ON_CHANGE)
        node.tpdo.read(from_od=True)
        tpdos = zip(profile.TPDOS, profile.TPDO_TRANSMISSION, profile.TPDO_COB_BASES, strict=True)
        for number, (layout, kind, base) in enumerate(tpdos, start=1):
            map_pdo(node.tpdo[number], _with_subindex(layout), base + node.id, kind)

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


def _with_subindex(layout):
    """A table PDO layout ((object, bits), ...) as map_pdo takes it (sub-index 0)."""
    return [(index, 0, bits) for index, bits in layout]
