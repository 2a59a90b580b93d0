"""The cia402 backend's csp profile: one positioner's three off-the-shelf CiA 402 drives in cyclic synchronous
position (mode 8), brought up from their own EDS (merging_core.cia402_standard), ROS-free; SI units inside, times
in ns of the common clock.

- bring_up: identity and device type, the EDS checked before anything is written (the objects the profile needs,
  mappable and writable, PDOs that fit), the mode checked against 0x6502; then the drive-side protection the EDS
  offers (heartbeat consumer 0x1016, following error 0x6065/0x6066, software limits 0x607D from the stroke, quick
  stop 0x605A/0x6085 at a_stop, abort connection 0x6007 = quick stop) and, logged, what the drive cannot protect
  against; PDOs (the other PDOs disabled), the target set to the actual position, NMT start, OPERATION ENABLED, and
  SYNC as the interface's cyclic transmission (python-canopen's sync.start: python-can send_periodic).
- the trajectory stays in this master: its generator (merging_core.authority_trajectory) runs under the authority
  the driver grants, as a table drive's would. On the drives' answers to each SYNC (the bus thread, not the control
  loop) it sends every drive the position to reach one interpolation period after the next SYNC.
- a lost master leaves the drives without targets: they hold the last one, and the heartbeat consumer makes them
  quick-stop (0x6007) on their own, off the path; their peers stop on the path when they hear of it.
"""

from __future__ import annotations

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
from merging_core.sync_estimate import SyncEstimate

from .cia402_bus import Cia402Bus, Cia402Error, map_pdo
from .cia402_master import DriveReport

FOLLOWING_ERROR_TIME = 0.05  # s a following error beyond the window lasts before the drive faults (0x6066)


class CspMaster(Cia402Bus):
    """One positioner's bus in the csp profile: its three drives (x, y, z) and this driver as NMT master."""

    def __init__(self, positioner, node_ids, config, heartbeat_timeout: float, path_tolerance: float, now_ns):
        """positioner: merging_core.system_model.Positioner; config: its Canopen; now_ns: the common clock (ns)."""
        super().__init__(positioner, node_ids, config, config.eds_file(), now_ns)
        self.positioner = positioner
        self.heartbeat_timeout, self.path_tolerance = heartbeat_timeout, path_tolerance
        self.period_ns = round(config.sync_period * 1e9)
        self.sync = SyncEstimate(self.period_ns)
        self.generator: AuthorityTrajectory | None = None  # from bring-up, at the drives' actual positions
        self.answers: dict[tuple[int, int], tuple[int, dict]] = {}  # (drive, tpdo) -> (ns received, values)
        self.sync_ns: int | None = None  # the newest SYNC answered by drive 0
        self.reported_sync_ns: int | None = None
        self.layouts: list[standard.CspLayout] = []
        self.epoch_ns = 0

    def subscribe(self) -> None:
        for k, node in enumerate(self.nodes):
            for number in (1, 2):
                node.tpdo[number].add_callback(self._answer_callback(k, number))

    def bring_up(self, epoch_ns: int, stop: threading.Event) -> None:
        """Check, configure and enable the three drives, then start SYNC; Cia402Error naming the drive, the object
        and why, with nothing enabled, when one cannot serve the profile."""
        self.epoch_ns = epoch_ns
        try:
            self.layouts = [standard.csp_layout(n.object_dictionary, n.id, self.eds) for n in self.nodes]
        except standard.EdsError as error:
            raise Cia402Error(str(error)) from None
        if not self.identify(stop):
            return
        try:
            actual = np.array([self.units[k].metres(self._configure(k)) for k in range(len(self.nodes))])
            self.generator = AuthorityTrajectory(actual)
            self.network.nmt.state = "OPERATIONAL"
            for k in range(len(self.nodes)):
                self.enable(k)
        except (canopen.SdoAbortedError, canopen.SdoCommunicationError) as error:
            raise Cia402Error(f"drives {[n.id for n in self.nodes]}: bring-up failed: {error}") from error
        self.network.sync.start(self.config.sync_period)
        self.ready_ns, self.ready = self.now_ns(), True

    def unprotected(self) -> list[str]:
        """What each drive cannot protect against, for the bring-up's log."""
        return [f"{self.name(k)}: {why}" for k, layout in enumerate(self.layouts) for why in layout.unprotected]

    def _configure(self, k: int) -> int:
        """Configure drive k; returns its actual position (increments), which its target starts at."""
        node, units, layout = self.nodes[k], self.units[k], self.layouts[k]
        axis = self.positioner.axes[k]
        supported = node.sdo[standard.SUPPORTED_DRIVE_MODES].raw
        if not standard.supports_mode(supported, standard.CYCLIC_SYNCHRONOUS_POSITION):
            raise Cia402Error(
                f"{self.name(k)}: supported drive modes 0x6502 = 0x{supported:08X} lack cyclic synchronous position "
                "(mode 8, bit 7)"
            )
        node.nmt.state = "PRE-OPERATIONAL"
        writes = {
            profile.PRODUCER_HEARTBEAT: ((None, round(self.config.heartbeat_period * 1e3)),),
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
        for index, values in writes.items():
            if index in layout.protections:
                for subindex, value in values:
                    (node.sdo[index] if subindex is None else node.sdo[index][subindex]).raw = value
        node.sdo[profile.MODES_OF_OPERATION].raw = standard.CYCLIC_SYNCHRONOUS_POSITION
        units_ms, index = standard.interpolation_period(self.config.sync_period)
        node.sdo[standard.INTERPOLATION_TIME_PERIOD][1].raw = units_ms
        node.sdo[standard.INTERPOLATION_TIME_PERIOD][2].raw = index
        actual = node.sdo[profile.POSITION_ACTUAL].raw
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
            received = self.now_ns()
            values = {variable.index: variable.raw for variable in pdo_map}
            with self.lock:
                self.answers[(k, number)] = (received, values)
            if k == 0 and number == 1 and self.ready:
                self._send_targets(self.sync.heard(received))

        return on_answer

    def _send_targets(self, sync_ns: int) -> None:
        """After the SYNC at sync_ns: each drive's target for the next SYNC, the position to reach one period after
        it (the bus thread)."""
        when = seconds_after(sync_ns + 2 * self.period_ns, self.epoch_ns)
        with self.lock:
            self.sync_ns = sync_ns
            position = self.generator.demand(np.array([when]))[0][0]
        for k, node in enumerate(self.nodes):
            rpdo = node.rpdo[1]
            rpdo[profile.CONTROLWORD].raw = profile.ENABLE_OPERATION
            rpdo[standard.TARGET_POSITION].raw = self.units[k].increments(float(position[k]))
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
        """The answers to the newest SYNC, once, when every drive has sent them; the demand is this master's
        reference at that SYNC, velocity and force NaN where the drives do not report them."""
        with self.lock:
            sync_ns = self.sync_ns
            if sync_ns is None or sync_ns == self.reported_sync_ns:
                return None
            values = []
            for k, layout in enumerate(self.layouts):
                answers = [self.answers.get((k, number)) for number in range(1, len(layout.tpdos) + 1)]
                if any(answer is None or answer[0] < sync_ns - self.period_ns // 2 for answer in answers):
                    return None
                values.append({index: value for answer in answers for index, value in answer[1].items()})
            self.reported_sync_ns = sync_ns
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
