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
from merging_planner_node.node_runner import PeriodicLoop, run_node
from merging_planner_node.planning.system_model import default_model_path, load_model

from .backend import SimServoBackend
from .joint_trajectory import AxisState, RejectedTrajectoryError, accept_trajectory

MAX_LOOP_GAP = 0.25  # s: a longer stall of this process is not caught up by the simulated servo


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
        self.declare_parameter("servo_bandwidth", 30.0)  # rad/s of the simulated position loop
        self.declare_parameter("initial_position", [0.0, 0.0, 0.0])  # m, axis coordinates of the simulated axes
        self.declare_parameter("realtime_priority", 0)  # SCHED_FIFO priority of the loop, 0 = normal scheduling
        self.positioner = self.get_parameter("positioner").value
        model = load_model(self.get_parameter("system_file").value)
        index = [p.name for p in model.positioners].index(self.positioner)
        axes = model.positioners[index].axes
        self.slider_masses = np.diag(model.positioners[index].slider_mass_matrix)
        self.slider_weight = -axes[2].slider_mass * model.gravity
        self.ball_joint_force = np.zeros(3)
        self.stroke = (np.array([a.stroke_min for a in axes]), np.array([a.stroke_max for a in axes]))
        self.joint_names = [f"{self.positioner}_{axis}" for axis in "xyz"]
        self.period = 1.0 / float(self.get_parameter("loop_rate").value)
        self.backend = SimServoBackend(
            np.array(self.get_parameter("initial_position").value, dtype=float),
            bandwidth=float(self.get_parameter("servo_bandwidth").value),
        )
        self.trajectory = None
        self.hold_position = self.backend.read().position
        self.last_loop_time = None
        self.sequence = 0
        self.status = (DriverStatus.IDLE, "no trajectory")
        self.joint_state_publisher = self.create_publisher(JointState, "joint_states", 10)
        self.controller_state_publisher = self.create_publisher(JointTrajectoryControllerState, "controller_state", 10)
        self.status_publisher = self.create_publisher(DriverStatus, "driver_status", 10)
        self.create_subscription(JointTrajectoryMsg, "joint_trajectory", self._on_trajectory, 10)
        self.create_subscription(WrenchStamped, "ball_joint_wrench", self._on_ball_joint_wrench, 10)
        self.loop = PeriodicLoop(
            self, self.period, self._control_step, int(self.get_parameter("realtime_priority").value)
        )
        self.loop.start()
        self.get_logger().info(f"ready: {self.positioner} at {1.0 / self.period:.0f} Hz")

    def _on_ball_joint_wrench(self, msg: WrenchStamped) -> None:
        force = msg.wrench.force
        self.ball_joint_force = np.array([force.x, force.y, force.z])

    def _on_trajectory(self, msg: JointTrajectoryMsg) -> None:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        try:
            self.trajectory = accept_trajectory(
                list(msg.joint_names),
                self.joint_names,
                stamp,
                [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points],
                [list(p.positions) for p in msg.points],
                [list(p.velocities) for p in msg.points],
                [list(p.accelerations) for p in msg.points],
                self.get_clock().now().nanoseconds * 1e-9,
                self.backend.read(),
                self.stroke,
            )
        except RejectedTrajectoryError as error:
            self.get_logger().error(f"trajectory rejected: {error}")
            self.status = (self.status[0], f"trajectory rejected: {error}")
            return
        self.status = (DriverStatus.FOLLOWING, f"trajectory of {self.trajectory.times[-1]:.3f} s accepted")

    def _control_step(self) -> None:
        clock_now = self.get_clock().now()
        now = clock_now.nanoseconds * 1e-9
        if self.trajectory is None:
            reference = AxisState(self.hold_position, np.zeros(3), np.zeros(3))
        else:
            reference = self.trajectory.sample(now)
            self.hold_position = reference.position
            if now >= self.trajectory.end_time:
                self.trajectory = None
                self.status = (DriverStatus.IDLE, "trajectory finished")
        # The simulated servo advances by the real elapsed time, so that it keeps pace with the wall clock.
        elapsed = self.period if self.last_loop_time is None else min(max(now - self.last_loop_time, 0.0), MAX_LOOP_GAP)
        self.last_loop_time = now
        self.backend.write(reference, elapsed)
        measured = self.backend.read()
        stamp = clock_now.to_msg()
        state = JointState(
            name=self.joint_names, position=measured.position.tolist(), velocity=measured.velocity.tolist()
        )
        # Axis drive force (eq. 8): slider inertia, the ram's weight, and the force the part sim reports at the joint.
        state.effort = (
            self.slider_masses * measured.acceleration + self.slider_weight + self.ball_joint_force
        ).tolist()
        state.header.stamp = stamp
        self.joint_state_publisher.publish(state)
        controller = JointTrajectoryControllerState(joint_names=self.joint_names, speed_scaling_factor=1.0)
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
            positioner=self.positioner, sequence=self.sequence, state=self.status[0], message=self.status[1]
        )
        self.sequence += 1
        status.header.stamp = stamp
        status.trajectory_time = -1.0 if self.trajectory is None else now - self.trajectory.start_time
        self.status_publisher.publish(status)

    def destroy_node(self):
        self.loop.stop()
        return super().destroy_node()


def main(args=None):
    run_node(AxisDriverNode, args)


if __name__ == "__main__":
    main()
