"""axis_driver_node: one positioner's driver. Follows /positioner_<i>/joint_trajectory with
joint_trajectory_controller semantics, streams setpoints to a backend at loop_rate, publishes joint_states."""

from __future__ import annotations

import collections

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg
from trajectory_msgs.msg import JointTrajectoryPoint

from merging_core.dynamics import slider_load
from merging_core.joint_trajectory import AxisState, RejectedTrajectoryError
from merging_core.path_stop import StopCommand, StoppingClock, StopRamp, design_stop, ramp_start_ns, trajectory_sampler
from merging_core.system_model import default_model_path, load_model
from merging_core.watchdog_clock import WatchdogClock
from merging_interfaces.msg import DriverStatus, JointTrajectoryControllerState
from merging_interfaces.msg import PathStop as PathStopMsg
from merging_ros.conversions import seconds
from merging_ros.node_runner import PeriodicLoop, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    BALL_JOINT_WRENCH_TOPIC,
    CONTROLLER_STATE_TOPIC,
    DRIVER_STATUS_TOPIC,
    JOINT_STATES_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PATH_STOP_TOPIC,
    STATE_QOS,
    TRAJECTORY_WATCH_QOS,
    cell_name,
    positioner_topic,
)
from merging_ros.trajectory_messages import accept_message, stop_command

from .backend import SimServoBackend
from .faults import LAG_FACTOR, parse_fault
from .supervision import SupervisionLimits, detect_fault

EPOCH_NS = 1000 * 1_000_000_000
MAX_LOOP_GAP = 0.25  # s: a longer stall of this process is not caught up by the simulated servo


def _point(state: AxisState) -> JointTrajectoryPoint:
    return JointTrajectoryPoint(
        positions=state.position.tolist(), velocities=state.velocity.tolist(), accelerations=state.acceleration.tolist()
    )


PARAMETERS = (
    NodeParameter("positioner", "positioner_1", "the positioner this driver drives (its namespace is <cell>/<it>)"),
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML (limits, supervision)"),
    NodeParameter("loop_rate", 100.0, "Hz of the control loop"),
    NodeParameter("servo_bandwidth", 100.0, "rad/s of the simulated position loop (SimServoBackend)"),
    NodeParameter("initial_position", [0.0, 0.0, 0.0], "m, axis coordinates of the simulated axes at start"),
    NodeParameter("realtime_priority", 0, "SCHED_FIFO priority of the control loop, 0 = normal scheduling"),
    NodeParameter("fault", "", "simulation only: stall|lag:<x|y|z>@<s after the trajectory start>"),
)


class AxisDriverNode(Node):
    def __init__(self):
        super().__init__("axis_driver")
        parameters = declare_parameters(self, PARAMETERS)
        self.positioner = parameters.positioner
        # Times inside this driver are s after this epoch (the clock at start-up, down to 1000 s, so that drivers
        # share it): a reference computed at 1.8e9 s would be off by up to ~0.1 us, its jerk over a loop period by
        # ~2e-5 relative; after the epoch, by ~1e-13 s.
        self.epoch_ns = self.get_clock().now().nanoseconds // EPOCH_NS * EPOCH_NS
        model = load_model(parameters.system_file)
        names = [p.name for p in model.positioners]
        index = names.index(self.positioner)
        axes = model.positioners[index].axes
        self.positioner_model, self.gravity = model.positioners[index], model.gravity
        self.stroke = model.positioners[index].stroke
        self.joint_names = model.positioners[index].joint_names
        self.period = 1.0 / float(parameters.loop_rate)
        # e-stop limits of all 12 axes, in model.joint_names order: a coordinated stop keeps every axis within them
        self.a_stop, self.j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
        self.positioner_names = names
        self.limits = SupervisionLimits.of(model.supervision, np.array([a.f_max for a in axes]))
        self.fault = parse_fault(parameters.fault)
        self.backend = SimServoBackend(
            np.array(parameters.initial_position, dtype=float),
            bandwidth=float(parameters.servo_bandwidth),
        )
        self.trajectory = None
        self.peer_trajectories = {}  # positioner -> its accepted JointTrajectory, for designing stops of all 12 axes
        self.clock = StoppingClock()
        self.heard_stops = collections.deque()  # StopCommands heard, not yet adopted (executor thread appends)
        self.fault_injected = False
        self.hold_position = self.backend.read().position
        self.ball_joint_force = np.zeros(3)
        self.force_feed_time = None
        self.peer_heartbeats = {}
        self.last_loop_time = None
        self.watchdog_clock = WatchdogClock(self.period)
        self.longest_silence = 0.0
        self.sequence = 0
        self.status = (DriverStatus.IDLE, "no trajectory")
        self.joint_state_publisher = self.create_publisher(JointState, JOINT_STATES_TOPIC, STATE_QOS)
        self.controller_state_publisher = self.create_publisher(
            JointTrajectoryControllerState, CONTROLLER_STATE_TOPIC, STATE_QOS
        )
        self.status_publisher = self.create_publisher(DriverStatus, DRIVER_STATUS_TOPIC, STATE_QOS)
        path_stop_topic = cell_name(self.get_namespace(), PATH_STOP_TOPIC)
        self.stop_publisher = self.create_publisher(PathStopMsg, path_stop_topic, STATE_QOS)
        self.create_subscription(JointTrajectoryMsg, JOINT_TRAJECTORY_TOPIC, self._on_trajectory, 10)
        self.create_subscription(WrenchStamped, BALL_JOINT_WRENCH_TOPIC, self._on_ball_joint_wrench, 10)
        self.create_subscription(PathStopMsg, path_stop_topic, self._on_path_stop, 10)
        for peer, positioner in zip(names, model.positioners, strict=True):
            if peer != self.positioner:
                status_topic = cell_name(self.get_namespace(), positioner_topic(peer, DRIVER_STATUS_TOPIC))
                self.create_subscription(DriverStatus, status_topic, self._on_peer_status, 10)
                self.create_subscription(
                    JointTrajectoryMsg,
                    cell_name(self.get_namespace(), positioner_topic(peer, JOINT_TRAJECTORY_TOPIC)),
                    self._peer_trajectory_callback(positioner),
                    TRAJECTORY_WATCH_QOS,
                )
        self.loop = PeriodicLoop(self, self.period, self._control_step, int(parameters.realtime_priority))
        self.loop.start()
        self.get_logger().info(f"ready: {self.positioner} at {1.0 / self.period:.0f} Hz")

    def _now(self) -> float:
        return (self.get_clock().now().nanoseconds - self.epoch_ns) * 1e-9

    def _on_ball_joint_wrench(self, msg: WrenchStamped) -> None:
        force = msg.wrench.force
        self.ball_joint_force = np.array([force.x, force.y, force.z])
        self.force_feed_time = seconds(msg.header.stamp, self.epoch_ns)

    def _on_peer_status(self, msg: DriverStatus) -> None:
        self.peer_heartbeats[msg.positioner] = seconds(msg.header.stamp, self.epoch_ns)

    def _on_path_stop(self, msg: PathStopMsg) -> None:
        self.heard_stops.append(stop_command(msg, self.epoch_ns))

    def _accept(self, msg: JointTrajectoryMsg, joint_names: list[str], stroke, state: AxisState):
        return accept_message(msg, joint_names, stroke, self._now(), state, self.epoch_ns)

    def _peer_trajectory_callback(self, positioner):
        peer, joints, stroke = positioner.name, positioner.joint_names, positioner.stroke

        def on_peer_trajectory(msg: JointTrajectoryMsg) -> None:
            rest = AxisState(np.zeros(3), np.zeros(3), np.zeros(3))
            try:
                self.peer_trajectories[peer] = self._accept(msg, joints, stroke, rest)
            except RejectedTrajectoryError:
                self.peer_trajectories.pop(peer, None)  # its own driver rejects it too; stops use the others

        return on_peer_trajectory

    def _on_trajectory(self, msg: JointTrajectoryMsg) -> None:
        try:
            trajectory = self._accept(msg, self.joint_names, self.stroke, self.backend.read())
        except RejectedTrajectoryError as error:
            self.get_logger().error(f"trajectory rejected: {error}")
            self.status = (self.status[0], f"trajectory rejected: {error}")
            return
        self.clock = StoppingClock()
        self.trajectory = trajectory
        self.status = (DriverStatus.FOLLOWING, f"trajectory of {trajectory.times[-1]:.3f} s accepted")

    def _stop_sampler(self, trajectory):
        """The velocity, acceleration and jerk of every axis whose trajectory shares this one's start, on the
        trajectory clock, and their e-stop limits: what design_stop needs."""
        held = {self.positioner: trajectory}
        held.update(
            {name: peer for name, peer in self.peer_trajectories.items() if peer.start_time == trajectory.start_time}
        )
        names = [name for name in self.positioner_names if name in held]
        columns = np.concatenate([3 * self.positioner_names.index(name) + np.arange(3) for name in names])
        sample = trajectory_sampler([held[name] for name in names])
        return sample, self.a_stop[columns], self.j_stop[columns]

    def _follow_stops(self, now: float, clock_now) -> None:
        """Adopt what was heard since the last step; a request becomes a stop this driver designs and announces."""
        heard = [self.heard_stops.popleft() for _ in range(len(self.heard_stops))]
        if self.trajectory is None:
            return
        for command in heard:
            if command.ramp is None:
                self._request_stop(now, clock_now, f"{command.origin}: {command.reason}")
            elif self.clock.adopt(command, now):
                self._report_stop(command)

    def _report_stop(self, command: StopCommand) -> None:
        reason = f"{command.origin}: {command.reason}"
        self.status = (DriverStatus.STOPPING, f"coordinated stop: {reason}")
        self.get_logger().warning(
            f"coordinated stop ({command.ramp.duration * 1e3:.0f} ms from {command.ramp.start:.3f} s): {reason}"
        )

    def _reference(self, now: float) -> AxisState:
        trajectory = self.trajectory
        if trajectory is None:
            return AxisState(self.hold_position, np.zeros(3), np.zeros(3))
        if self.fault is not None and not self.fault_injected and now - trajectory.start_time >= self.fault.time:
            self.backend.inject(self.fault.kind, self.fault.axis, LAG_FACTOR)
            self.fault_injected = True
            self.get_logger().warning(f"simulated fault injected: {self.fault}")
        tau, rate, rate_change = self.clock.state(now)
        state = trajectory.sample(tau)
        reference = AxisState(
            state.position, state.velocity * rate, state.acceleration * rate**2 + state.velocity * rate_change
        )
        if self.clock.stopped(now):
            self.trajectory = None
            command = self.clock.command
            self.status = (DriverStatus.HOLDING, f"stopped on the path: {command.origin}: {command.reason}")
            reference = AxisState(reference.position, np.zeros(3), np.zeros(3))
        elif tau >= trajectory.end_time:
            self.trajectory = None
            self.status = (DriverStatus.IDLE, "trajectory finished")
        self.hold_position = reference.position
        return reference

    def _control_step(self) -> None:
        clock_now = self.get_clock().now()
        now = (clock_now.nanoseconds - self.epoch_ns) * 1e-9
        self.watchdog_clock.tick(now)
        self._follow_stops(now, clock_now)
        reference = self._reference(now)
        # The simulated servo advances by the real elapsed time, so that it keeps pace with the wall clock.
        elapsed = self.period if self.last_loop_time is None else min(max(now - self.last_loop_time, 0.0), MAX_LOOP_GAP)
        self.last_loop_time = now
        self.backend.write(reference, elapsed)
        measured = self.backend.read()
        # Axis drive force (eq. 8): slider inertia, the ram's weight, and the force the part sim reports at the joint.
        axis_force = slider_load(self.positioner_model, self.gravity, measured.acceleration) + self.ball_joint_force
        clock = self.watchdog_clock
        peer_silence = {peer: clock.silence(peer, heard, now) for peer, heard in self.peer_heartbeats.items()}
        feed = self.force_feed_time
        feed_silence = None if feed is None else clock.silence("ball_joint_wrench", feed, now)
        self.longest_silence = max([*peer_silence.values(), feed_silence or 0.0])
        trajectory = self.trajectory
        # Supervision guards the motion: it is armed from the trajectory's common start, before which all axes hold.
        if trajectory is not None and self.clock.command is None and now >= trajectory.start_time:
            reason = detect_fault(
                self.limits,
                self.joint_names,
                reference.position - measured.position,
                axis_force,
                peer_silence,
                feed_silence,
                trajectory.planned_effort(now),
            )
            if reason is not None:
                self._request_stop(now, clock_now, reason)
        self._publish(clock_now.to_msg(), now, reference, measured, axis_force)

    def _request_stop(self, now: float, clock_now, reason: str) -> None:
        """Design the shortest stop within every known axis' e-stop limits, to begin at ramp_start_ns (STOP_LEAD
        from now, on the common grid); announce it and follow it."""
        if self.clock.command is not None:
            return
        start_ns = ramp_start_ns(clock_now.nanoseconds)
        sample, a_stop, j_stop = self._stop_sampler(self.trajectory)
        ramp = design_stop((start_ns - self.epoch_ns) * 1e-9, sample, a_stop, j_stop)
        msg = PathStopMsg(
            origin=self.get_fully_qualified_name(),
            reason=reason,
            stop_duration=ramp.duration,
            path_deceleration=ramp.deceleration,
            path_jerk=ramp.jerk,
        )
        msg.header.stamp = Time(nanoseconds=start_ns).to_msg()
        self.stop_publisher.publish(msg)
        start = seconds(msg.header.stamp, self.epoch_ns)
        command = StopCommand(StopRamp(start, ramp.deceleration, ramp.jerk), msg.origin, reason)
        if self.clock.adopt(command, now):
            self._report_stop(command)

    def _publish(self, stamp, now: float, reference: AxisState, measured: AxisState, axis_force: np.ndarray) -> None:
        state = JointState(
            name=self.joint_names,
            position=measured.position.tolist(),
            velocity=measured.velocity.tolist(),
            effort=axis_force.tolist(),
        )
        state.header.stamp = stamp
        self.joint_state_publisher.publish(state)
        rate = self.clock.state(now)[1] if self.trajectory is not None else 1.0
        controller = JointTrajectoryControllerState(joint_names=self.joint_names, speed_scaling_factor=rate)
        controller.header.stamp = stamp
        controller.reference = _point(reference)
        controller.feedback = _point(measured)
        controller.output = _point(reference)
        controller.error = _point(
            AxisState(
                reference.position - measured.position,
                reference.velocity - measured.velocity,
                reference.acceleration - measured.acceleration,
            )
        )
        self.controller_state_publisher.publish(controller)
        status = DriverStatus(
            positioner=self.positioner,
            sequence=self.sequence,
            state=self.status[0],
            message=self.status[1],
            longest_silence=self.longest_silence,
        )
        self.sequence += 1
        status.header.stamp = stamp
        trajectory = self.trajectory
        status.trajectory_time = -1.0 if trajectory is None else now - trajectory.start_time
        self.status_publisher.publish(status)

    def destroy_node(self):
        self.loop.stop()
        return super().destroy_node()


def main(args=None):
    run_node(AxisDriverNode, args)


if __name__ == "__main__":
    main()
