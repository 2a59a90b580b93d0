"""How a driver reaches its positioner's drives: one DriveBackend per kind (merging_ros.backends.Backend), chosen
once by drive_backend(). Each brings its drives up, hands them an accepted trajectory, sends them every control
step's grant, delivers their reports (as JointTrajectoryControllerState, to on_report) and tells the supervisor what
it knows of them beyond the reports (DriveMonitor)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Protocol

from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_core.canopen_config import Canopen, DriveProfile, load_canopen
from merging_core.joint_trajectory import JointTrajectory
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp
from merging_core.system_model import SystemModel
from merging_interfaces.msg import JointTrajectoryControllerState
from merging_ros.backends import Backend, backend_of
from merging_ros.topics import DRIVE_COMMAND_TOPIC, DRIVE_STATE_TOPIC, DRIVE_TRAJECTORY_TOPIC, STATE_QOS, TRAJECTORY_QOS
from merging_ros.trajectory_messages import drive_state

from .cia402_bus import Cia402Error
from .cia402_master import Cia402Master, DriveReport
from .cyclic_master import CyclicMaster
from .driver_supervisor import DriveMonitor

ReportCallback = Callable[[JointTrajectoryControllerState], None]


class DriveLoadError(RuntimeError):
    """The drives did not take a trajectory (the message says why)."""


class DriveBackend(DriveMonitor, Protocol):
    name: Backend

    def listening(self) -> bool:
        """True once the drives report and listen: the driver accepts trajectories only then."""

    def load(self, trajectory: JointTrajectory, message: JointTrajectoryMsg) -> None:
        """Hand the drives an accepted trajectory (message: as received, stamped with its start); DriveLoadError."""

    def step(self, grant: AuthorityGrant | None) -> None:
        """One control step's grant (None: no trajectory), after the driver's own command went out."""

    def close(self) -> None: ...


class SimulatedDrives:
    """The simulated cell's drives over ROS topics: drive/trajectory, drive/state (drive/command is the driver's
    own, published for drives and peers alike)."""

    name = Backend.SIM
    watches_bus = False

    def __init__(self, node: Node, on_report: ReportCallback):
        self.node = node
        self.reported = False
        self.trajectory_publisher = node.create_publisher(JointTrajectoryMsg, DRIVE_TRAJECTORY_TOPIC, TRAJECTORY_QOS)

        def report(msg: JointTrajectoryControllerState) -> None:
            self.reported = True
            on_report(msg)

        node.create_subscription(JointTrajectoryControllerState, DRIVE_STATE_TOPIC, report, STATE_QOS)

    def listening(self) -> bool:
        """The drives report, and the node that reports for them subscribes to drive/trajectory and drive/command
        (discovery takes seconds, and may complete topic by topic)."""
        if not self.reported:
            return False
        node = self.node
        drives = {
            (i.node_name, i.node_namespace)
            for i in node.get_publishers_info_by_topic(node.resolve_topic_name(DRIVE_STATE_TOPIC))
        }
        return all(
            drives
            & {
                (i.node_name, i.node_namespace)
                for i in node.get_subscriptions_info_by_topic(node.resolve_topic_name(topic))
            }
            for topic in (DRIVE_TRAJECTORY_TOPIC, DRIVE_COMMAND_TOPIC)
        )

    def load(self, trajectory: JointTrajectory, message: JointTrajectoryMsg) -> None:
        self.trajectory_publisher.publish(message)

    def step(self, grant: AuthorityGrant | None) -> None:
        """The drives hear the grant on drive/command; their reports arrive on drive/state."""

    def drive_fault(self) -> tuple[str, bool] | None:
        return None  # the simulated drives report faults through their following error and forces

    def heartbeat_times(self) -> dict[str, int]:
        return {}  # their reports are their heartbeat (the drive feed)

    def held_ramp(self) -> StopRamp | None:
        return None

    def unarmed(self) -> list[str]:
        return []

    def close(self) -> None:
        pass


class Cia402Drives:
    """CiA 402 drives on this positioner's CAN bus, the driver as NMT master of its profile (cia402_master for table,
    cyclic_master for csp), brought up in the background."""

    name = Backend.CIA402
    watches_bus = True

    def __init__(self, node: Node, model: SystemModel, config: Canopen, index: int, interface: str, channel: str,
                 epoch_ns: int, on_report: ReportCallback, on_failure: Callable[[str], None]):  # fmt: skip
        supervision = model.supervision
        self.node, self.on_report, self.on_failure = node, on_report, on_failure
        self.joint_names = model.positioners[index].joint_names
        master = Cia402Master if config.profile is DriveProfile.TABLE else CyclicMaster
        self.master = master(
            model.positioners[index],
            config.node_ids[index],
            config,
            supervision.heartbeat_timeout,
            supervision.path_tolerance,
            lambda: node.get_clock().now().nanoseconds,
        )
        self.master.connect(interface or config.interface, channel or config.channels[index])
        self.closing = threading.Event()
        self.epoch_ns = epoch_ns
        threading.Thread(target=self._bring_up, daemon=True).start()

    def _bring_up(self) -> None:
        try:
            self.master.bring_up(self.epoch_ns, self.closing)
        except Cia402Error as error:
            self.node.get_logger().error(f"drives not brought up: {error}")
            self.on_failure(str(error))
            return
        for why in self.master.unprotected():
            self.node.get_logger().warning(f"cannot protect against {why}")
        self.node.get_logger().info(
            f"drives {[node.id for node in self.master.nodes]} operation enabled ({self.master.config.profile} profile)"
        )

    def listening(self) -> bool:
        return self.master.ready

    def load(self, trajectory: JointTrajectory, message: JointTrajectoryMsg) -> None:
        loading = time.perf_counter()
        try:
            self.master.load(trajectory)
        except Cia402Error as error:
            raise DriveLoadError(str(error)) from None
        self.node.get_logger().info(
            f"tables of {len(trajectory.times)} points loaded in {(time.perf_counter() - loading) * 1e3:.0f} ms"
        )

    def step(self, grant: AuthorityGrant | None) -> None:
        report = self.master.step(grant)
        while self.master.warnings:
            self.node.get_logger().warning(self.master.warnings.popleft())
        if report is not None:
            self.on_report(self.controller_state(report))

    def controller_state(self, report: DriveReport) -> JointTrajectoryControllerState:
        """The drives' answers to a SYNC as the report the simulated drives send on drive/state."""
        demand = (report.demand, report.demand_velocity, report.demand_acceleration)
        return drive_state(self.joint_names, report.stamp_ns, demand, (report.actual, report.velocity), report.force)

    def drive_fault(self) -> tuple[str, bool] | None:
        return self.master.drive_fault()

    def heartbeat_times(self) -> dict[str, int]:
        times = self.master.heartbeat_times()
        return {f"drive {node.id}": heard for node, heard in zip(self.master.nodes, times, strict=True)}

    def held_ramp(self) -> StopRamp | None:
        return self.master.held_ramp()

    def unarmed(self) -> list[str]:
        return self.master.unarmed()

    def close(self) -> None:
        self.closing.set()
        self.master.close()


def drive_backend(name: str, node: Node, model: SystemModel, system_file: str, index: int, drive_profile: str,
                  interface: str, channel: str, epoch_ns: int, on_report: ReportCallback,
                  on_failure: Callable[[str], None]) -> DriveBackend:  # fmt: skip
    """The backend named name (ValueError naming it and the choices otherwise); cia402 reads its bus settings from
    system_file (the canopen section), its profile from drive_profile ('' = the file's)."""
    if backend_of(name) is Backend.CIA402:
        config = load_canopen(system_file).with_profile(drive_profile)
        return Cia402Drives(node, model, config, index, interface, channel, epoch_ns, on_report, on_failure)
    return SimulatedDrives(node, on_report)
