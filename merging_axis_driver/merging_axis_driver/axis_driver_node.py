"""axis_driver_node: one positioner's driver, the ROS adapter of its DriverSupervisor and its DriveBackend. It
accepts /positioner_<i>/joint_trajectory with joint_trajectory_controller semantics, hands it to the drives, sends
them every loop step the supervisor's grant of movement authority (published on drive/command, which is also its
heartbeat for the peers), publishes the stops the supervisor decides, and bridges the drives' reports to
joint_states and controller_state. The drives execute; the driver never moves an axis by itself, so a stall of this
process shorter than the heartbeat timeout changes nothing in the motion."""

from __future__ import annotations

import threading

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_core.common_clock import clock_epoch_ns, ns_at, seconds_after
from merging_core.joint_trajectory import AxisState, RejectedTrajectoryError
from merging_core.movement_authority import AUTHORITY_MARGIN
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.msg import DriveCommand, DriverStatus, JointTrajectoryControllerState
from merging_interfaces.msg import PathStop as PathStopMsg
from merging_ros.backends import BACKEND_HELP, DEFAULT_BACKEND
from merging_ros.conversions import seconds, time_msg
from merging_ros.diagnostics import ERROR, OK, WARN, DiagnosticsReporter
from merging_ros.node_runner import PeriodicLoop, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    CONTROLLER_STATE_TOPIC,
    DIAGNOSTICS_TOPIC,
    DRIVE_COMMAND_TOPIC,
    DRIVER_STATUS_TOPIC,
    JOINT_STATES_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PATH_STOP_TOPIC,
    STATE_QOS,
    TRAJECTORY_WATCH_QOS,
    cell_name,
    positioner_topic,
)
from merging_ros.trajectory_messages import accept_message, drive_command, heard_command, stop_command

from .drive_backends import DriveLoadError, drive_backend
from .driver_supervisor import Announcement, Condition, DriverState, DriverSupervisor, DriveSample

CONNECTION_CHECK = 0.1  # s between looks, at start-up, for the drives listening
LEVELS = {DriverState.STOPPING: ERROR, DriverState.HOLDING: WARN}  # diagnostics level by state, else OK

PARAMETERS = (
    NodeParameter("positioner", "positioner_1", "the positioner this driver drives (its namespace is <cell>/<it>)"),
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML (limits, supervision)"),
    NodeParameter("loop_rate", 50.0, "Hz of the supervision loop and of the movement-authority grants"),
    NodeParameter("realtime_priority", 0, "SCHED_FIFO priority of the loop, 0 = normal scheduling"),
    NodeParameter("backend", DEFAULT_BACKEND.value, BACKEND_HELP),
    NodeParameter("can_interface", "", "cia402: the python-can interface ('' = the system file's, e.g. socketcan)"),
    NodeParameter("can_channel", "", "cia402: this positioner's CAN channel ('' = the system file's, e.g. can0)"),
    NodeParameter("drive_profile", "", "cia402: table or csp ('' = the system file's canopen.profile)"),
)


class AxisDriverNode(Node):
    def __init__(self):
        super().__init__("axis_driver")
        parameters = declare_parameters(self, PARAMETERS)
        self.positioner = parameters.positioner
        self.epoch_ns = clock_epoch_ns(self.get_clock().now().nanoseconds)
        model = load_model(parameters.system_file)
        names = [p.name for p in model.positioners]
        index = names.index(self.positioner)
        self.supervisor = DriverSupervisor(
            model, self.positioner, 1.0 / float(parameters.loop_rate), self.epoch_ns, self.get_fully_qualified_name()
        )
        self.joint_names = self.supervisor.joint_names
        self.drive_state = None  # the drives' newest report (JointTrajectoryControllerState), replaced whole
        self.sequence = 0
        self.command_sequence = 0
        self.lock = threading.Lock()  # a new trajectory replaces the old one between two control steps
        self.joint_state_publisher = self.create_publisher(JointState, JOINT_STATES_TOPIC, STATE_QOS)
        self.controller_state_publisher = self.create_publisher(
            JointTrajectoryControllerState, CONTROLLER_STATE_TOPIC, STATE_QOS
        )
        self.status_publisher = self.create_publisher(DriverStatus, DRIVER_STATUS_TOPIC, STATE_QOS)
        self.drive_command_publisher = self.create_publisher(DriveCommand, DRIVE_COMMAND_TOPIC, STATE_QOS)
        path_stop_topic = cell_name(self.get_namespace(), PATH_STOP_TOPIC)
        self.stop_publisher = self.create_publisher(PathStopMsg, path_stop_topic, STATE_QOS)
        self.backend = drive_backend(
            parameters.backend,
            self,
            model,
            parameters.system_file,
            index,
            parameters.drive_profile,
            parameters.can_interface,
            parameters.can_channel,
            self.epoch_ns,
            self._on_drive_state,
            self.supervisor.not_brought_up,
        )
        # The trajectory topic is subscribed once the drives listen: the planner (and clients) see a driver as
        # available only then, so no trajectory is published that its drives could miss.
        self.trajectory_subscription = None
        self.connection_timer = self.create_timer(CONNECTION_CHECK, self._connect_when_drives_listen)
        self.create_subscription(PathStopMsg, path_stop_topic, self._on_path_stop, 10)
        for peer, positioner in zip(names, model.positioners, strict=True):
            if peer != self.positioner:
                self.create_subscription(
                    DriveCommand,
                    cell_name(self.get_namespace(), positioner_topic(peer, DRIVE_COMMAND_TOPIC)),
                    self._peer_command_callback(peer),
                    STATE_QOS,
                )
                self.create_subscription(
                    JointTrajectoryMsg,
                    cell_name(self.get_namespace(), positioner_topic(peer, JOINT_TRAJECTORY_TOPIC)),
                    self._peer_trajectory_callback(positioner),
                    TRAJECTORY_WATCH_QOS,
                )
        diagnostics_topic = cell_name(self.get_namespace(), DIAGNOSTICS_TOPIC)
        self.diagnostics = DiagnosticsReporter(self, self.positioner, diagnostics_topic)
        self.loop = PeriodicLoop(self, self.supervisor.period, self._control_step, int(parameters.realtime_priority))
        self.loop.start()
        self.get_logger().info(f"ready: {self.positioner} at {1.0 / self.supervisor.period:.0f} Hz")

    def _connect_when_drives_listen(self) -> None:
        if self.trajectory_subscription is None and self.drive_state is not None and self.backend.listening():
            self.trajectory_subscription = self.create_subscription(
                JointTrajectoryMsg, JOINT_TRAJECTORY_TOPIC, self._on_trajectory, 10
            )
            self.connection_timer.cancel()
            self.get_logger().info("drives connected: accepting trajectories")

    def _now(self) -> float:
        return seconds_after(self.get_clock().now().nanoseconds, self.epoch_ns)

    # -- what is heard (executor thread; the cia402 reports on the loop thread)

    def _on_drive_state(self, msg: JointTrajectoryControllerState) -> None:
        """Bridge the drives' report to the public topics, stamped when the drives sampled it."""
        self.drive_state = msg
        feedback = msg.feedback
        self.supervisor.drive_sample = DriveSample(
            seconds(msg.header.stamp, self.epoch_ns),
            np.asarray(feedback.positions, dtype=float),
            np.asarray(msg.error.positions, dtype=float),
            np.asarray(feedback.effort, dtype=float),
        )
        state = JointState(name=self.joint_names, position=feedback.positions, velocity=feedback.velocities)
        state.effort = feedback.effort
        state.header.stamp = msg.header.stamp
        self.joint_state_publisher.publish(state)
        msg.speed_scaling_factor = self.supervisor.speed_scaling
        self.controller_state_publisher.publish(msg)

    def _peer_command_callback(self, peer: str):
        def on_peer_command(msg: DriveCommand) -> None:
            self.supervisor.peer_commands[peer] = heard_command(msg, self.epoch_ns)

        return on_peer_command

    def _on_path_stop(self, msg: PathStopMsg) -> None:
        self.supervisor.hear_stop(stop_command(msg, self.epoch_ns))

    def _accept(self, msg: JointTrajectoryMsg, joint_names: list[str], stroke, state: AxisState):
        # A trajectory stamped 0 ("start now") starts AUTHORITY_MARGIN after receipt: the time its drives need to
        # buffer it and hear their first authority.
        return accept_message(msg, joint_names, stroke, self._now() + AUTHORITY_MARGIN, state, self.epoch_ns)

    def _peer_trajectory_callback(self, positioner):
        peer, joints, stroke = positioner.name, positioner.joint_names, positioner.stroke

        def on_peer_trajectory(msg: JointTrajectoryMsg) -> None:
            rest = AxisState(np.zeros(3), np.zeros(3), np.zeros(3))
            try:
                self.supervisor.peer_trajectories[peer] = self._accept(msg, joints, stroke, rest)
            except RejectedTrajectoryError:
                self.supervisor.peer_trajectories.pop(peer, None)  # its own driver rejects it too; stops use the others

        return on_peer_trajectory

    def _on_trajectory(self, msg: JointTrajectoryMsg) -> None:
        supervisor = self.supervisor
        try:
            trajectory = self._accept(msg, self.joint_names, supervisor.stroke, supervisor.measured())
            forwarded = JointTrajectoryMsg(joint_names=list(msg.joint_names), points=list(msg.points))
            forwarded.header = msg.header
            forwarded.header.stamp = time_msg(ns_at(trajectory.start_time, self.epoch_ns))
            self.backend.load(trajectory, forwarded)
        except (RejectedTrajectoryError, DriveLoadError) as error:
            self.get_logger().error(f"trajectory rejected: {error}")
            supervisor.reject(str(error))
            return
        with self.lock:
            supervisor.accept(trajectory)

    # -- the control step (loop thread)

    def _control_step(self) -> None:
        with self.lock:
            supervisor = self.supervisor
            clock_now = self.get_clock().now()
            grant = supervisor.command(clock_now.nanoseconds)
            if grant is not None:
                command = drive_command(grant, self.command_sequence, clock_now.nanoseconds, self.epoch_ns)
            else:
                command = DriveCommand(sequence=self.command_sequence)  # no trajectory: a heartbeat granting nothing
                command.header.stamp = clock_now.to_msg()
            self.drive_command_publisher.publish(command)
            self.command_sequence += 1
            self.backend.step(grant)
            for announcement in supervisor.supervise(clock_now.nanoseconds, self.backend):
                self._publish_stop(announcement)
            for stop in supervisor.adopted:
                self.get_logger().warning(
                    f"coordinated stop ({stop.ramp.duration * 1e3:.0f} ms from {stop.ramp.start:.3f} s): "
                    f"{stop.origin}: {stop.reason}"
                )
            self._publish_status(clock_now)

    def _publish_stop(self, announcement: Announcement) -> None:
        ramp = announcement.ramp
        msg = PathStopMsg(
            origin=self.supervisor.origin,
            reason=announcement.reason,
            stop_duration=ramp.duration,
            path_deceleration=ramp.deceleration,
            path_jerk=ramp.jerk,
            trajectory_acceleration=ramp.trajectory_acceleration,
        )
        msg.header.stamp = time_msg(ns_at(ramp.start, self.epoch_ns))
        self.stop_publisher.publish(msg)

    def _publish_status(self, clock_now) -> None:
        supervisor = self.supervisor
        state, message, condition = supervisor.status.state, supervisor.status.message, supervisor.status.condition
        status = DriverStatus(
            positioner=self.positioner,
            sequence=self.sequence,
            state=state,
            message=message,
            longest_silence=supervisor.longest_silence,
            trajectory_time=supervisor.trajectory_time(clock_now.nanoseconds),
        )
        self.sequence += 1
        status.header.stamp = clock_now.to_msg()
        self.status_publisher.publish(status)
        # ERROR while a coordinated stop runs or when the drives were not brought up; WARN when holding after a
        # stop, after a rejected trajectory or with less than half the heartbeat timeout left; else OK
        timeout = supervisor.limits.heartbeat_timeout
        margin = timeout - status.longest_silence
        level = LEVELS.get(state, OK)
        if condition is Condition.NOT_BROUGHT_UP:
            level = ERROR
        elif level == OK and condition is Condition.REJECTED:
            level = WARN
        text = f"{state.name}: {message}"
        if margin < 0.5 * timeout:
            level = max(level, WARN)
            text += f"; heartbeat margin {margin * 1e3:.0f} ms"
        drive_state = self.drive_state
        following_error = 0.0 if drive_state is None else float(np.abs(drive_state.error.positions).max(initial=0.0))
        self.diagnostics.update(
            level,
            text,
            {
                "backend": self.backend.name.value,
                "state": state.name,
                "heartbeat_margin_s": f"{margin:.3f}",
                "following_error_m": f"{following_error:.3e}",
                "loop_overruns": self.loop.overruns,
                "trajectory_time_s": f"{status.trajectory_time:.3f}",
            },
        )

    def destroy_node(self):
        self.loop.stop()
        self.backend.close()
        return super().destroy_node()


def main(args=None):
    run_node(AxisDriverNode, args)


if __name__ == "__main__":
    main()
