"""axis_driver_node: one positioner's driver. Follows /positioner_<i>/joint_trajectory with
joint_trajectory_controller semantics, streams setpoints to a backend at loop_rate, publishes joint_states."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg
from trajectory_msgs.msg import JointTrajectoryPoint

from merging_interfaces.msg import DriverStatus, JointTrajectoryControllerState
from merging_interfaces.msg import PathStop as PathStopMsg
from merging_planner_node.node_runner import PeriodicLoop, run_node
from merging_planner_node.planning.system_model import default_model_path, load_model
from merging_planner_node.qos import PATH_STOP_TOPIC, STATE_QOS
from merging_planner_node.watchdog_clock import WatchdogClock

from .backend import SimServoBackend
from .faults import LAG_FACTOR, parse_fault
from .joint_trajectory import AxisState, RejectedTrajectoryError, accept_trajectory
from .path_stop import PathStop
from .supervision import SupervisionLimits, detect_fault

MAX_LOOP_GAP = 0.25  # s: a longer stall of this process is not caught up by the simulated servo


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _point(state: AxisState) -> JointTrajectoryPoint:
    return JointTrajectoryPoint(
        positions=state.position.tolist(), velocities=state.velocity.tolist(), accelerations=state.acceleration.tolist()
    )


class AxisDriverNode(Node):
    def __init__(self):
        super().__init__("axis_driver")
        self.declare_parameter("positioner", "positioner_1")
        self.declare_parameter("system_file", str(default_model_path()))
        self.declare_parameter("loop_rate", 100.0)  # Hz
        self.declare_parameter("servo_bandwidth", 100.0)  # rad/s of the simulated position loop
        self.declare_parameter("initial_position", [0.0, 0.0, 0.0])  # m, axis coordinates of the simulated axes
        self.declare_parameter("realtime_priority", 0)  # SCHED_FIFO priority of the loop, 0 = normal scheduling
        self.declare_parameter("path_tolerance", 2e-4)  # m of following error that starts a coordinated stop
        # s of silence of a peer's status or of the force feed, counted on this driver's own running time
        self.declare_parameter("heartbeat_timeout", 0.05)
        self.declare_parameter("internal_force_alarm", 1000.0)  # N of axis force beyond the planned one
        self.declare_parameter("stop_duration", 0.05)  # s from full speed to standstill in a coordinated stop
        self.declare_parameter("fault", "")  # simulation only: stall|lag:<x|y|z>@<s after the trajectory start>
        self.positioner = self.get_parameter("positioner").value
        model = load_model(self.get_parameter("system_file").value)
        names = [p.name for p in model.positioners]
        index = names.index(self.positioner)
        axes = model.positioners[index].axes
        self.slider_masses = np.diag(model.positioners[index].slider_mass_matrix)
        self.slider_weight = -axes[2].slider_mass * model.gravity
        self.stroke = (np.array([a.stroke_min for a in axes]), np.array([a.stroke_max for a in axes]))
        self.joint_names = [f"{self.positioner}_{axis}" for axis in "xyz"]
        self.period = 1.0 / float(self.get_parameter("loop_rate").value)
        self.stop_duration = float(self.get_parameter("stop_duration").value)
        self.limits = SupervisionLimits(
            path_tolerance=float(self.get_parameter("path_tolerance").value),
            heartbeat_timeout=float(self.get_parameter("heartbeat_timeout").value),
            force_limits=np.array([a.f_max for a in axes]),
            internal_force_alarm=float(self.get_parameter("internal_force_alarm").value),
        )
        self.fault = parse_fault(self.get_parameter("fault").value)
        self.backend = SimServoBackend(
            np.array(self.get_parameter("initial_position").value, dtype=float),
            bandwidth=float(self.get_parameter("servo_bandwidth").value),
        )
        self.trajectory = None
        self.path_stop = None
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
        self.joint_state_publisher = self.create_publisher(JointState, "joint_states", STATE_QOS)
        self.controller_state_publisher = self.create_publisher(
            JointTrajectoryControllerState, "controller_state", STATE_QOS
        )
        self.status_publisher = self.create_publisher(DriverStatus, "driver_status", STATE_QOS)
        self.stop_publisher = self.create_publisher(PathStopMsg, PATH_STOP_TOPIC, STATE_QOS)
        self.create_subscription(JointTrajectoryMsg, "joint_trajectory", self._on_trajectory, 10)
        self.create_subscription(WrenchStamped, "ball_joint_wrench", self._on_ball_joint_wrench, 10)
        self.create_subscription(PathStopMsg, PATH_STOP_TOPIC, self._on_path_stop, 10)
        for peer in names:
            if peer != self.positioner:
                self.create_subscription(DriverStatus, f"/{peer}/driver_status", self._on_peer_status, 10)
        self.loop = PeriodicLoop(
            self, self.period, self._control_step, int(self.get_parameter("realtime_priority").value)
        )
        self.loop.start()
        self.get_logger().info(f"ready: {self.positioner} at {1.0 / self.period:.0f} Hz")

    def _on_ball_joint_wrench(self, msg: WrenchStamped) -> None:
        force = msg.wrench.force
        self.ball_joint_force = np.array([force.x, force.y, force.z])
        self.force_feed_time = _seconds(msg.header.stamp)

    def _on_peer_status(self, msg: DriverStatus) -> None:
        self.peer_heartbeats[msg.positioner] = _seconds(msg.header.stamp)

    def _on_path_stop(self, msg: PathStopMsg) -> None:
        if self.trajectory is not None and self.path_stop is None:
            self._begin_stop(PathStop(_seconds(msg.header.stamp), msg.stop_duration, f"{msg.origin}: {msg.reason}"))

    def _begin_stop(self, stop: PathStop) -> None:
        self.path_stop = stop
        self.status = (DriverStatus.STOPPING, f"coordinated stop: {stop.reason}")
        self.get_logger().warning(f"coordinated stop: {stop.reason}")

    def _on_trajectory(self, msg: JointTrajectoryMsg) -> None:
        try:
            trajectory = accept_trajectory(
                list(msg.joint_names),
                self.joint_names,
                _seconds(msg.header.stamp),
                [_seconds(p.time_from_start) for p in msg.points],
                [list(p.positions) for p in msg.points],
                [list(p.velocities) for p in msg.points],
                [list(p.accelerations) for p in msg.points],
                self.get_clock().now().nanoseconds * 1e-9,
                self.backend.read(),
                self.stroke,
                [list(p.effort) for p in msg.points],
            )
        except RejectedTrajectoryError as error:
            self.get_logger().error(f"trajectory rejected: {error}")
            self.status = (self.status[0], f"trajectory rejected: {error}")
            return
        self.path_stop = None
        self.trajectory = trajectory
        self.status = (DriverStatus.FOLLOWING, f"trajectory of {trajectory.times[-1]:.3f} s accepted")

    def _reference(self, now: float) -> AxisState:
        trajectory, stop = self.trajectory, self.path_stop
        if trajectory is None:
            return AxisState(self.hold_position, np.zeros(3), np.zeros(3))
        if self.fault is not None and not self.fault_injected and now - trajectory.start_time >= self.fault.time:
            self.backend.inject(self.fault.kind, self.fault.axis, LAG_FACTOR)
            self.fault_injected = True
            self.get_logger().warning(f"simulated fault injected: {self.fault}")
        if stop is not None:
            reference = stop.sample(trajectory, now)
            if stop.stopped(now):
                self.trajectory = None
                self.status = (DriverStatus.HOLDING, f"stopped on the path: {stop.reason}")
                reference = AxisState(reference.position, np.zeros(3), np.zeros(3))
        else:
            reference = trajectory.sample(now)
            if now >= trajectory.end_time:
                self.trajectory = None
                self.status = (DriverStatus.IDLE, "trajectory finished")
        self.hold_position = reference.position
        return reference

    def _control_step(self) -> None:
        clock_now = self.get_clock().now()
        now = clock_now.nanoseconds * 1e-9
        self.watchdog_clock.tick(now)
        reference = self._reference(now)
        # The simulated servo advances by the real elapsed time, so that it keeps pace with the wall clock.
        elapsed = self.period if self.last_loop_time is None else min(max(now - self.last_loop_time, 0.0), MAX_LOOP_GAP)
        self.last_loop_time = now
        self.backend.write(reference, elapsed)
        measured = self.backend.read()
        # Axis drive force (eq. 8): slider inertia, the ram's weight, and the force the part sim reports at the joint.
        axis_force = self.slider_masses * measured.acceleration + self.slider_weight + self.ball_joint_force
        clock = self.watchdog_clock
        peer_silence = {peer: clock.silence(peer, heard, now) for peer, heard in self.peer_heartbeats.items()}
        feed = self.force_feed_time
        feed_silence = None if feed is None else clock.silence("ball_joint_wrench", feed, now)
        self.longest_silence = max([*peer_silence.values(), feed_silence or 0.0])
        trajectory = self.trajectory
        # Supervision guards the motion: it is armed from the trajectory's common start, before which all axes hold.
        if trajectory is not None and self.path_stop is None and now >= trajectory.start_time:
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
                self._request_stop(clock_now, reason)
        self._publish(clock_now.to_msg(), now, reference, measured, axis_force)

    def _request_stop(self, clock_now, reason: str) -> None:
        msg = PathStopMsg(origin=self.get_fully_qualified_name(), reason=reason, stop_duration=self.stop_duration)
        msg.header.stamp = clock_now.to_msg()
        self.stop_publisher.publish(msg)
        self._begin_stop(PathStop(clock_now.nanoseconds * 1e-9, self.stop_duration, f"{msg.origin}: {reason}"))

    def _publish(self, stamp, now: float, reference: AxisState, measured: AxisState, axis_force: np.ndarray) -> None:
        state = JointState(
            name=self.joint_names,
            position=measured.position.tolist(),
            velocity=measured.velocity.tolist(),
            effort=axis_force.tolist(),
        )
        state.header.stamp = stamp
        self.joint_state_publisher.publish(state)
        stop = self.path_stop
        rate = stop.clock(now)[1] if stop is not None and self.trajectory is not None else 1.0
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
