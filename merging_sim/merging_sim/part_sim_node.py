"""part_sim_node: the simulated cell (merging_sim.simulated_cell): the 12 drives, which execute what their drivers
grant them, and the part they hold. With the sim backend, per positioner it listens on drive/trajectory and
drive/command and publishes drive/state; with the cia402 backend its drives are CiA 402 drives on one CAN bus per
positioner (merging_sim.emulated_drives). For the cell it publishes the part's pose and ball-joint forces."""

from __future__ import annotations

import collections
import functools
import math
from collections.abc import Callable

import numpy as np
from geometry_msgs.msg import PoseStamped, Vector3, WrenchStamped
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_core import cia402_profile
from merging_core.authority_trajectory import AuthorityTrajectory
from merging_core.canopen_config import DriveProfile, load_canopen
from merging_core.common_clock import clock_epoch_ns, ns_at, seconds_after
from merging_core.joint_trajectory import AxisState, RejectedTrajectoryError
from merging_core.movement_authority import AuthorityGrant
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.msg import BallJointForces, DriveCommand, JointTrajectoryControllerState
from merging_ros.backends import BACKEND_HELP, DEFAULT_BACKEND, Backend, backend_of
from merging_ros.conversions import ball_joint_wrench, pose_to_msg, time_msg
from merging_ros.diagnostics import ERROR, OK, WARN, DiagnosticsReporter
from merging_ros.node_runner import PeriodicLoop, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    BALL_JOINT_FORCES_TOPIC,
    BALL_JOINT_WRENCH_TOPIC,
    DRIVE_COMMAND_TOPIC,
    DRIVE_STATE_TOPIC,
    DRIVE_TRAJECTORY_TOPIC,
    PART_POSE_TOPIC,
    STATE_QOS,
    TRAJECTORY_QOS,
    frame_of,
    positioner_topic,
)
from merging_ros.trajectory_messages import accept_message, drive_state, heard_command

from .calibration import calibrated_cell
from .emulated_cyclic_drives import CyclicPositionDrive, EmulatedCyclicDrives
from .emulated_drives import EmulatedPositionerDrives
from .sim_faults import CANOPEN_FAULTS, parse_sim_fault
from .simulated_cell import CellSample, SimulatedCell

MAX_STEP_GAP = 30.0  # s: a longer stall of this process is not caught up (it would take seconds to integrate)
# s: a longer stretch to integrate is a pause of this process being caught up: the cell integrates only as far as
# every live driver's commands have been taken from the queues (the executor takes them after the loop resumes),
# for at most CATCH_UP_WAIT s, so that its drives hear each command when it was sent, as real drives did
CATCH_UP_GAP, CATCH_UP_WAIT = 0.05, 0.1


PARAMETERS = (
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML"),
    NodeParameter("rate", 100.0, "Hz of the loop and of the part's pose and forces (integration: 1 ms sub-steps)"),
    NodeParameter("drive_state_divider", 2, "the drives report every this many loop steps (50 Hz by default)"),
    NodeParameter("stiffness", 1e7, "N/m per axis of each ball joint (10 N/um)"),
    NodeParameter("damping_ratio", 0.7, "of the ball-joint compliance"),
    NodeParameter("servo_bandwidth", 100.0, "rad/s of each simulated drive's position loop"),
    NodeParameter("initial_pose", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], "x y z m, qx qy qz qw of the part at start"),
    NodeParameter("faults", [""], "simulated drive faults, each stall|lag:<joint>@<s after the trajectory start>"),
    NodeParameter("realtime_priority", 0, "SCHED_FIFO priority of the loop, 0 = normal scheduling"),
    NodeParameter(
        "calibration_error", 0.0, "m: the simulated cell's ball joints and axis bases off the YAML's by up to this"
    ),
    NodeParameter("calibration_seed", 0, "of the calibration errors"),
    NodeParameter("backend", DEFAULT_BACKEND.value, BACKEND_HELP),
    NodeParameter("can_interface", "", "cia402: the python-can interface of the buses ('' = the system file's)"),
    NodeParameter("can_channels", [""], "cia402: one channel per positioner ('' = the system file's)"),
    NodeParameter("drive_profile", "", "cia402: table or csp ('' = the system file's canopen.profile)"),
)


class PartSimNode(Node):
    def __init__(self):
        super().__init__("part_sim")
        parameters = declare_parameters(self, PARAMETERS)
        # the cell as it really is: the planner's cell with calibration errors (none by default)
        self.model = calibrated_cell(
            load_model(parameters.system_file), float(parameters.calibration_error), int(parameters.calibration_seed)
        )
        values = list(parameters.initial_pose)
        initial = Pose.from_position_quaternion(values[:3], values[3:], "initial_pose")
        self.canopen = backend_of(parameters.backend) is Backend.CIA402
        self.canopen_config = load_canopen(parameters.system_file).with_profile(parameters.drive_profile)
        self.cyclic = self.canopen and self.canopen_config.profile is not DriveProfile.TABLE
        self.cell = SimulatedCell(
            self.model,
            initial,
            stiffness=float(parameters.stiffness),
            damping_ratio=float(parameters.damping_ratio),
            bandwidth=float(parameters.servo_bandwidth),
            axes_per_drive=1 if self.canopen else 3,
            drive_type=CyclicPositionDrive if self.cyclic else AuthorityTrajectory,
        )
        self.faults = [parse_sim_fault(text, self.model.joint_names) for text in parameters.faults if text]
        for fault in self.faults:
            if fault.kind in CANOPEN_FAULTS and not self.canopen:
                raise ValueError(f"fault {fault.text!r} needs the cia402 backend (backend is {parameters.backend!r})")
            if self.cyclic:
                raise ValueError(f"fault {fault.text!r}: simulated faults are injected in the table profile only")
        self.injected = set()
        self.epoch_ns = clock_epoch_ns(self.get_clock().now().nanoseconds)
        self.names = [p.name for p in self.model.positioners]
        self.period = 1.0 / float(parameters.rate)
        # (s when sent, positioner index, what was heard) in the order heard: the executor appends, the loop takes
        self.events = collections.deque()
        self.heard = {}  # positioner index -> s: the stamp of the newest command of its driver
        self.catching_up_since = None  # s: when the loop found a gap to catch up, until it is caught up
        self.started = False
        self.sequence = 0
        self.drive_state_divider = int(parameters.drive_state_divider)
        self.state_publishers = []
        self.buses = self._connect_buses(parameters) if self.canopen else []
        if not self.canopen:
            self._subscribe_drive_topics()
        self.pose_publisher = self.create_publisher(PoseStamped, PART_POSE_TOPIC, STATE_QOS)
        self.forces_publisher = self.create_publisher(BallJointForces, BALL_JOINT_FORCES_TOPIC, STATE_QOS)
        self.wrench_publishers = [
            self.create_publisher(WrenchStamped, positioner_topic(name, BALL_JOINT_WRENCH_TOPIC), STATE_QOS)
            for name in self.names
        ]
        self.backend = parameters.backend
        self.diagnostics = DiagnosticsReporter(self, "simulated cell")
        self.longest_gap = 0.0  # s: the longest stretch caught up at once (a pause of this process)
        self.loop = PeriodicLoop(self, self.period, self._step, int(parameters.realtime_priority))
        self.loop.start()
        self.get_logger().info(f"ready: part of {self.model.part_mass:.0f} kg on {len(self.names)} ball joints")

    def _subscribe_drive_topics(self) -> None:
        """The sim backend: per positioner, drive/trajectory and drive/command in, drive/state out."""
        for index, (name, positioner) in enumerate(zip(self.names, self.model.positioners, strict=True)):
            self.create_subscription(
                JointTrajectoryMsg,
                positioner_topic(name, DRIVE_TRAJECTORY_TOPIC),
                self._trajectory_callback(index, positioner),
                TRAJECTORY_QOS,
            )
            self.create_subscription(
                DriveCommand,
                positioner_topic(name, DRIVE_COMMAND_TOPIC),
                self._command_callback(index),
                STATE_QOS,
            )
            self.state_publishers.append(
                self.create_publisher(
                    JointTrajectoryControllerState, positioner_topic(name, DRIVE_STATE_TOPIC), STATE_QOS
                )
            )

    def _connect_buses(self, parameters) -> list[EmulatedPositionerDrives] | list[EmulatedCyclicDrives]:
        """The emulated CiA 402 drives of the profile, one bus per positioner."""
        config = self.canopen_config
        interface = parameters.can_interface or config.interface
        channels = [channel for channel in parameters.can_channels if channel] or list(config.channels)
        if len(channels) != len(self.names):
            raise ValueError(f"can_channels {channels}: expected one per positioner ({len(self.names)})")
        buses = []
        for index, (positioner, node_ids) in enumerate(zip(self.model.positioners, config.node_ids, strict=True)):
            units = cia402_profile.axis_units(positioner, config.increments_per_metre)
            if self.cyclic:
                eds = str(config.eds_file())
                positions = self.cell.servos.position[3 * index : 3 * index + 3]
                bus = EmulatedCyclicDrives(index, node_ids, units, config, eds, positions, self.epoch_ns)
            else:
                bus = EmulatedPositionerDrives(index, node_ids, units, config, self.epoch_ns)
            bus.connect(interface, channels[index])
            buses.append(bus)
        return buses

    def _now(self) -> float:
        return seconds_after(self.get_clock().now().nanoseconds, self.epoch_ns)

    def _trajectory_callback(self, index: int, positioner):
        """A positioner's drives buffer the trajectory its driver accepted and forwarded."""
        joints, stroke = positioner.joint_names, positioner.stroke

        def on_trajectory(msg: JointTrajectoryMsg) -> None:
            rest = AxisState(self.cell.servos.position[3 * index : 3 * index + 3].copy(), np.zeros(3), np.zeros(3))
            try:
                trajectory = accept_message(msg, joints, stroke, self._now(), rest, self.epoch_ns)
            except RejectedTrajectoryError as error:
                self.get_logger().warning(f"simulated drives of {positioner.name}: trajectory rejected: {error}")
                return
            # sent after its driver's newest command heard: it goes before the grants that refer to it
            self.events.append((self.heard.get(index, 0.0), index, trajectory))

        return on_trajectory

    def _command_callback(self, index: int):
        def on_command(msg: DriveCommand) -> None:
            heard = heard_command(msg, self.epoch_ns)
            self.heard[index] = heard.stamp
            grant = heard.grant()
            if grant is not None:
                self.events.append((heard.stamp, index, grant))

        return on_command

    def _due_events(self, end: float) -> list[tuple[float, Callable[[float], None]]]:
        """What the drivers sent up to end (s): (s, hand it to the drives then). While a gap is caught up, in the
        order sent, each heard at the next loop instant after it was sent; else in the order heard, at the step's
        start."""
        catching_up = self.catching_up_since is not None
        due, later = [], []
        for _ in range(len(self.events)):
            event = self.events.popleft()
            (due if event[0] <= end or not catching_up else later).append(event)
        self.events.extendleft(reversed(later))
        if not catching_up:
            return [(self.cell.time, functools.partial(self._hand_over, index, event)) for _, index, event in due]
        due.sort(key=lambda event: event[0])
        return [
            (math.ceil(sent / self.period) * self.period, functools.partial(self._hand_over, index, event))
            for sent, index, event in due
        ]

    def _hand_over(self, index: int, event, now: float) -> None:
        """A drive takes what its driver sent, heard at now (s)."""
        drive = self.cell.drives[index]
        if isinstance(event, AuthorityGrant):
            refused = drive.refused
            drive.grant(event, now)
            if drive.refused != refused:
                self.get_logger().warning(f"simulated drives of {self.names[index]}: {drive.refused}")
        else:
            drive.load(event)

    def _catch_up_end(self, now: float) -> float:
        """s: how far to integrate. now, unless a gap is being caught up: then no further than every driver heard
        from within heartbeat_timeout before the gap has been taken from the queues, for up to CATCH_UP_WAIT."""
        if now - self.cell.time <= CATCH_UP_GAP:
            self.catching_up_since = None
            return now
        if self.catching_up_since is None:
            self.catching_up_since = now
        if now - self.catching_up_since > CATCH_UP_WAIT:
            return now
        since = self.cell.time - self.model.supervision.heartbeat_timeout
        return min([now, *(sent for sent in self.heard.values() if sent >= since)])

    def _inject_faults(self, now: float) -> None:
        for fault in self.faults:
            trajectory = self.cell.drive_of(3 * fault.positioner).trajectory
            if fault in self.injected or trajectory is None or now - trajectory.start_time < fault.time:
                continue
            if fault.kind == "drive_fault":
                self.buses[fault.positioner].drives[fault.axis].fault(cia402_profile.EMCY_DRIVE_FAULT)
            elif fault.kind == "drive_heartbeat":
                self.buses[fault.positioner].heartbeats_stopped = True
            elif fault.kind == "bus_silence":
                self.buses[fault.positioner].network.silent = True
            else:
                self.cell.servos.inject(fault.kind, 3 * fault.positioner + fault.axis)
            self.injected.add(fault)
            self.get_logger().warning(f"simulated drive fault injected: {fault.text}")

    def _step(self) -> None:
        now = self._now()
        if not self.started:
            self.cell.start(now)
            self.started = True
        start = max(self.cell.time, now - MAX_STEP_GAP)
        if start > self.cell.time:
            self.cell.start(start)  # a stall this long is not caught up
        self.longest_gap = max(self.longest_gap, now - self.cell.time)
        end = self._catch_up_end(now)
        if self.cyclic:
            end = min([end, *(bus.frontier(now) for bus in self.buses)])
            events = sorted(
                (event for bus in self.buses for event in bus.due_events(self.cell, end)), key=lambda event: event[0]
            )
        else:
            events = self._due_events(end)
            for bus in self.buses:
                for refusal in bus.hand_over(self.cell, self.cell.time):
                    self.get_logger().warning(f"emulated {refusal}")
        self._inject_faults(self.cell.time)
        sample = self.cell.advance(end, events)
        if sample is not None:
            self._publish(sample)
            for bus in self.buses:
                bus.report(self.cell, sample)
            self._report_diagnostics(float(np.abs(sample.internal_force).max()))
        for bus in self.buses:
            bus.tick(now)

    def _report_diagnostics(self, internal_force: float) -> None:
        """ERROR above the internal-force alarm, WARN above half of it or once a simulated fault is injected."""
        alarm = self.model.supervision.internal_force_alarm
        level = ERROR if internal_force > alarm else WARN if internal_force > 0.5 * alarm or self.injected else OK
        faults = ", ".join(sorted(fault.text for fault in self.injected))
        self.diagnostics.update(
            level,
            f"internal force {internal_force:.0f} N (alarm {alarm:.0f} N)"
            + (f"; injected: {faults}" if faults else ""),
            {
                "backend": self.backend,
                "internal_force_n": f"{internal_force:.1f}",
                "loop_overruns": self.loop.overruns,
                "longest_caught_up_gap_s": f"{self.longest_gap:.3f}",
            },
        )

    def _publish(self, sample: CellSample) -> None:
        stamp_ns = ns_at(sample.time, self.epoch_ns)
        stamp = time_msg(stamp_ns)
        if self.sequence % self.drive_state_divider == 0:
            for index, publisher in enumerate(self.state_publishers):
                demand = (
                    sample.demand_position[index],
                    sample.demand_velocity[index],
                    sample.demand_acceleration[index],
                )
                actual = (sample.position[index], sample.velocity[index], sample.acceleration[index])
                joints = self.model.positioners[index].joint_names
                publisher.publish(drive_state(joints, stamp_ns, demand, actual, sample.axis_force[index]))
        pose = PoseStamped(pose=pose_to_msg(sample.pose))
        pose.header.stamp, pose.header.frame_id = stamp, "world"
        self.pose_publisher.publish(pose)
        msg = BallJointForces(
            positioners=self.names,
            sequence=self.sequence,
            peak_internal_force=float(np.abs(sample.internal_force).max()),
        )
        self.sequence += 1
        msg.header.stamp, msg.header.frame_id = stamp, "world"
        msg.force = [Vector3(x=float(f[0]), y=float(f[1]), z=float(f[2])) for f in sample.joint_forces]
        msg.axis_force = sample.axis_force.reshape(12).tolist()
        msg.min_norm_axis_force = (sample.moving_force + sample.slider_force.reshape(12)).tolist()
        msg.internal_force = sample.internal_force.tolist()
        self.forces_publisher.publish(msg)
        for name, force, publisher in zip(self.names, sample.joint_forces, self.wrench_publishers, strict=True):
            publisher.publish(ball_joint_wrench(force, sample.pose.rotation, stamp, frame_of(name, "ball_joint")))

    def destroy_node(self):
        self.loop.stop()
        for bus in self.buses:
            bus.disconnect()
        return super().destroy_node()


def main(args=None):
    run_node(PartSimNode, args)


if __name__ == "__main__":
    main()
