"""The cia402 backend's standard profiles: one positioner's three off-the-shelf CiA 402 drives in cyclic
synchronous position (csp, mode 8) or interpolated position (ip, mode 7), brought up from their own EDS
(merging_core.cia402_standard), ROS-free; SI units inside, times in ns of the common clock.

- bring_up: identity and device type, the EDS checked before anything is written (the objects the mode needs,
  mappable and writable, PDOs that fit), the mode checked against 0x6502; then the drive-side protection the EDS
  offers (heartbeat consumer 0x1016 or else node guarding 0x100C/0x100D, following error 0x6065/0x6066, software
  limits 0x607D from the stroke, quick stop 0x605A/0x6085 at a_stop, abort connection 0x6007 = quick stop) and,
  logged, what the drive cannot protect against; PDOs (the other PDOs disabled), the set-point at the actual
  position, NMT start, OPERATION ENABLED (ip: and controlword bit 4), and SYNC as the interface's cyclic
  transmission (python-canopen's sync.start: python-can send_periodic).
- the trajectory stays in this master: its generator (merging_core.authority_trajectory) runs under the authority
  the driver grants, as a table drive's would. Its cycle runs on the bus's own SYNC frames, received back with the
  timestamps the bus gave them (the kernel's on SocketCAN, the bus host's here: when the drives took them, which is
  jittery where SYNC comes from a thread, up to +-20 ms on this 2-core machine under load): after each SYNC
  (the bus thread, not the control loop) it sends each drive the set-points up to its buffer's depth ahead, the
  position to reach one interpolation period after the SYNC that takes it. The drives' answers do not enter the
  timing; the master's own latency must stay below a period (csp) or the buffer's depth less one (ip).
- a lost master leaves the drives without set-points: they hold the last one (ip: after their buffer runs out), and
  the heartbeat consumer or life guarding makes them quick-stop (0x6007) on their own, off the path; their peers
  stop on the path when they hear of it.
"""

from __future__ import annotations

import collections
import math
import threading

import canopen
import numpy as np

from merging_core import cia402_profile as profile
from merging_core import cia402_standard as standard
from merging_core.authority_trajectory import AuthorityTrajectory
from merging_core.common_clock import seconds_after
from merging_core.joint_trajectory import JointTrajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp

from .cia402_bus import Cia402Bus, Cia402Error, map_pdo
from .cia402_master import DriveReport

FOLLOWING_ERROR_TIME = 0.05  # s a following error beyond the window lasts before the drive faults (0x6066)
ANSWERS_KEPT = 8  # of each drive's TPDOs and of the SYNCs, for pairing answers with the SYNC they answer


class CyclicMaster(Cia402Bus):
    """One positioner's bus in a standard profile (config.profile: csp or ip): its three drives (x, y, z) and this
    driver as NMT master."""

    def __init__(self, positioner, node_ids, config, heartbeat_timeout: float, path_tolerance: float, now_ns):
        """positioner: merging_core.system_model.Positioner; config: its Canopen; now_ns: the common clock (ns)."""
        super().__init__(positioner, node_ids, config, config.eds_file(), now_ns)
        self.positioner, self.mode = positioner, config.profile.mode
        self.heartbeat_timeout, self.path_tolerance = heartbeat_timeout, path_tolerance
        self.period_ns = round(config.sync_period * 1e9)
        self.generator: AuthorityTrajectory | None = None  # from bring-up, at the drives' actual positions
        self.answers: dict[tuple[int, int], collections.deque] = {}  # (drive, tpdo) -> its (ns sent, values)
        self.syncs: collections.deque[int] = collections.deque(maxlen=ANSWERS_KEPT)  # ns of the newest SYNCs
        self.sync_ns: int | None = None  # the newest SYNC on the bus (its timestamp)
        self.reported_sync_ns: int | None = None
        self.queued = 0  # ip: set-points in the drives' buffers (sent, less one per SYNC answered)
        self.next_set_point_ns = 0  # ip: when the next set-point to send is to be reached
        self.layouts: list[standard.CyclicLayout] = []
        self.out_of_range: list[str] = []  # protection values the EDS's limits refuse, for the bring-up's log
        self.controlword = profile.ENABLE_OPERATION | (standard.ENABLE_IP_MODE if self.ip else 0)
        self.epoch_ns = 0

    @property
    def ip(self) -> bool:
        return self.mode == standard.INTERPOLATED_POSITION

    hears_own_frames = True

    def subscribe(self) -> None:
        for k, node in enumerate(self.nodes):
            for number in (1, 2):
                node.tpdo[number].add_callback(self._answer_callback(k, number))
        self.network.subscribe(0x80, self._on_sync)

    def _on_sync(self, can_id: int, data, timestamp: float) -> None:
        """A SYNC of this bus, as the bus timestamped it: the drives in ip took one set-point each; the set-points
        for the next."""
        sync_ns = round(timestamp * 1e9)
        with self.lock:
            self.sync_ns = sync_ns
            self.syncs.append(sync_ns)
            self.queued -= 1
        if self.ready:
            self._send_set_points(sync_ns)

    def bring_up(self, epoch_ns: int, stop: threading.Event) -> None:
        """Check, configure and enable the three drives, then start SYNC; Cia402Error naming the drive, the object
        and why, with nothing enabled, when one cannot serve the profile."""
        self.epoch_ns = epoch_ns
        try:
            self.layouts = [standard.cyclic_layout(n.object_dictionary, n.id, self.eds, self.mode) for n in self.nodes]
        except standard.EdsError as error:
            raise Cia402Error(str(error)) from None
        if not self.identify(stop):
            return
        try:
            actual = np.array([self.units[k].metres(self._configure(k)) for k in range(len(self.nodes))])
            self.generator = AuthorityTrajectory(actual)
            self.network.nmt.state = "OPERATIONAL"
            for k, node in enumerate(self.nodes):
                self.enable(k)
                if self.ip:
                    node.sdo[profile.CONTROLWORD].raw = self.controlword
                if self.layouts[k].guarding:
                    node.nmt.start_node_guarding(self.config.heartbeat_period)
        except (canopen.SdoAbortedError, canopen.SdoCommunicationError) as error:
            raise Cia402Error(f"drives {[n.id for n in self.nodes]}: bring-up failed: {error}") from error
        self.network.sync.start(self.config.sync_period)
        self.ready_ns, self.ready = self.now_ns(), True

    def unprotected(self) -> list[str]:
        gaps = [f"{self.name(k)}: {why}" for k, layout in enumerate(self.layouts) for why in layout.unprotected]
        return gaps + self.out_of_range

    def _configure(self, k: int) -> int:
        """Configure drive k; returns its actual position (increments), which its set-point starts at."""
        node, units, layout = self.nodes[k], self.units[k], self.layouts[k]
        axis = self.positioner.axes[k]
        supported = node.sdo[standard.SUPPORTED_DRIVE_MODES].raw
        if not standard.supports_mode(supported, self.mode):
            raise Cia402Error(
                f"{self.name(k)}: supported drive modes 0x6502 = 0x{supported:08X} lack "
                f"{standard.MODE_NAMES[self.mode]} (mode {self.mode}, bit {self.mode - 1})"
            )
        node.nmt.state = "PRE-OPERATIONAL"
        heartbeat_ms = round(self.config.heartbeat_period * 1e3)
        writes = {
            profile.PRODUCER_HEARTBEAT: ((None, heartbeat_ms),),
            profile.CONSUMER_HEARTBEAT: ((1, self.config.master_node_id << 16 | round(self.heartbeat_timeout * 1e3)),),
            profile.FOLLOWING_ERROR_WINDOW: ((None, units.increments(self.path_tolerance)),),
            standard.FOLLOWING_ERROR_TIMEOUT: ((None, round(FOLLOWING_ERROR_TIME * 1e3)),),
            standard.SOFTWARE_POSITION_LIMIT: (
                (1, units.increments(axis.stroke_min)),
                (2, units.increments(axis.stroke_max)),
            ),
            standard.QUICK_STOP_OPTION: ((None, standard.QUICK_STOP_RAMP),),
            standard.QUICK_STOP_DECELERATION: ((None, units.increments(axis.a_stop)),),
            standard.ABORT_CONNECTION_OPTION: ((None, standard.ABORT_QUICK_STOP),),
        }
        if layout.guarding:  # life time = guard time x life time factor: the heartbeat timeout
            writes[standard.GUARD_TIME] = ((None, heartbeat_ms),)
            writes[standard.LIFE_TIME_FACTOR] = ((None, math.ceil(self.heartbeat_timeout * 1e3 / heartbeat_ms)),)
        od = node.object_dictionary
        for index, values in writes.items():
            if index in layout.protections:
                for subindex, value in values:
                    if standard.within_limits(od, index, subindex or 0, value):
                        (node.sdo[index] if subindex is None else node.sdo[index][subindex]).raw = value
                    else:
                        self.out_of_range.append(
                            f"{self.name(k)}: 0x{index:04X} sub {subindex or 0} = {value} is outside the range its "
                            "EDS gives: not written"
                        )
        node.sdo[profile.MODES_OF_OPERATION].raw = self.mode
        units_ms, index = standard.interpolation_period(self.config.sync_period)
        node.sdo[standard.INTERPOLATION_TIME_PERIOD][1].raw = units_ms
        node.sdo[standard.INTERPOLATION_TIME_PERIOD][2].raw = index
        if self.ip and standard.writable(od, standard.INTERPOLATION_SUBMODE):
            node.sdo[standard.INTERPOLATION_SUBMODE].raw = 0  # linear
        if self.ip and standard.writable(od, standard.INTERPOLATION_DATA_CONFIGURATION, 6):
            buffer = node.sdo[standard.INTERPOLATION_DATA_CONFIGURATION]
            if standard.writable(od, standard.INTERPOLATION_DATA_CONFIGURATION, 3):
                buffer[3].raw = 0  # FIFO
            buffer[6].raw = 0  # cleared
            buffer[6].raw = 1  # and enabled
        actual = node.sdo[profile.POSITION_ACTUAL].raw
        if not self.ip:  # csp takes its target at every SYNC from enabling on (ip: the buffer, empty, holds)
            node.sdo[standard.TARGET_POSITION].raw = actual
        node.rpdo.read(from_od=True)
        node.tpdo.read(from_od=True)
        for pdo_map in [*node.rpdo.map.values(), *node.tpdo.map.values()]:
            if pdo_map.enabled:
                pdo_map.enabled = False
                pdo_map.save()
        map_pdo(node.rpdo[1], layout.rpdo, standard.RPDO_COB_BASE + node.id, profile.SYNCHRONOUS)
        for number, tpdo in enumerate(layout.tpdos, start=1):
            map_pdo(node.tpdo[number], tpdo, standard.TPDO_COB_BASES[number - 1] + node.id, profile.SYNCHRONOUS)
        return actual

    def _answer_callback(self, k: int, number: int):
        def on_answer(pdo_map) -> None:
            received = round(pdo_map.timestamp * 1e9)  # as the bus timestamped it
            values = {variable.index: variable.raw for variable in pdo_map}
            with self.lock:
                self.answers.setdefault((k, number), collections.deque(maxlen=ANSWERS_KEPT)).append((received, values))

        return on_answer

    def _send_set_points(self, sync_ns: int) -> None:
        """After the SYNC at sync_ns, the set-points the drives are missing; the one the next SYNC takes is reached
        one period after it. csp: that one (each SYNC takes the newest). ip: as many as keep the buffers at their
        depth, counted (each SYNC answered took one), at consecutive periods after the newest sent, so that the
        buffer's order is the drives' own whatever the estimate of the grid does; with the buffers run empty (the
        drives held), from the next SYNC on again."""
        depth = min(layout.buffer_depth for layout in self.layouts)
        with self.lock:
            if not self.ip:
                times = [sync_ns + 2 * self.period_ns]
            else:
                if self.queued <= 0:
                    self.next_set_point_ns, self.queued = sync_ns + 2 * self.period_ns, 0
                times = [self.next_set_point_ns + n * self.period_ns for n in range(depth - self.queued)]
                if not times:
                    return
                self.queued += len(times)
                self.next_set_point_ns = times[-1] + self.period_ns
            positions = self.generator.demand(np.array([seconds_after(t, self.epoch_ns) for t in times]))[0]
        for position in positions:
            for k, node in enumerate(self.nodes):
                rpdo = node.rpdo[1]
                rpdo[profile.CONTROLWORD].raw = self.controlword
                rpdo[1].raw = self.units[k].increments(float(position[k]))  # the set-point, second in the map
                rpdo.transmit()

    def load(self, trajectory: JointTrajectory) -> None:
        """The trajectory stays here: the generator takes it (it moves once authority for it is granted)."""
        with self.lock:
            self.generator.load(trajectory)

    def step(self, grant: AuthorityGrant | None) -> DriveReport | None:
        """One control step: the grant for the generator (if any), and the drives' answers to the newest SYNC."""
        if grant is not None and self.ready:
            with self.lock:
                self.generator.grant(grant, seconds_after(self.now_ns(), self.epoch_ns))
        return self._report()

    def _report(self) -> DriveReport | None:
        """The answers to the SYNC before the newest, once: each drive's TPDOs sent between it and the newest, one
        each, and one each between it and the one before (otherwise an answer late by a period could be taken for
        the next one's: such a SYNC is not reported). The demand is this master's reference at that SYNC; velocity
        and force NaN where the drives do not report them."""
        with self.lock:
            if len(self.syncs) < 3 or self.syncs[-2] == self.reported_sync_ns:
                return None
            before, sync_ns, after = self.syncs[-3], self.syncs[-2], self.syncs[-1]
            self.reported_sync_ns = sync_ns
            values = []
            for k, layout in enumerate(self.layouts):
                merged = {}
                for number in range(1, len(layout.tpdos) + 1):
                    answers = self.answers.get((k, number), ())
                    these = [answer for t, answer in answers if sync_ns <= t < after]
                    if len(these) != 1 or sum(1 for t, _ in answers if before <= t < sync_ns) != 1:
                        return None
                    merged.update(these[0])
                values.append(merged)
            position, velocity, acceleration = (
                x[0] for x in self.generator.demand(np.array([seconds_after(sync_ns, self.epoch_ns)]))
            )

        def metres(index: int) -> np.ndarray:
            return np.array(
                [u.metres(v[index]) if index in v else math.nan for u, v in zip(self.units, values, strict=True)]
            )

        force = np.array(
            [
                u.force(v[profile.FORCE_ACTUAL]) if profile.FORCE_ACTUAL in v else math.nan
                for u, v in zip(self.units, values, strict=True)
            ]
        )
        self.latest_report = DriveReport(
            sync_ns,
            position,
            velocity,
            acceleration,
            metres(profile.POSITION_ACTUAL),
            metres(profile.VELOCITY_ACTUAL),
            force,
            tuple(int(v[profile.STATUSWORD]) for v in values),
        )
        return self.latest_report

    def held_ramp(self) -> StopRamp | None:
        """None: the drives hold nothing ahead of the next SYNC."""
        return None

    def unarmed(self) -> list[str]:
        """None: this master holds the authority its drives execute."""
        return []
