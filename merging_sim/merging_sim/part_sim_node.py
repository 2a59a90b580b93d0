"""part_sim_node: the simulated part held by the four positioner tips; publishes its pose and the ball-joint forces."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped, Vector3, WrenchStamped
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_core.dynamics import slider_loads
from merging_core.joint_trajectory import AxisState, RejectedTrajectoryError
from merging_core.kinematics import ball_joint_positions
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_core.watchdog_clock import WatchdogClock
from merging_interfaces.msg import BallJointForces, JointTrajectoryControllerState
from merging_interfaces.msg import PathStop as PathStopMsg
from merging_ros.conversions import pose_to_msg, seconds
from merging_ros.node_runner import PeriodicLoop, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    BALL_JOINT_FORCES_TOPIC,
    BALL_JOINT_WRENCH_TOPIC,
    CONTROLLER_STATE_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    STATE_QOS,
    TRAJECTORY_WATCH_QOS,
    positioner_topic,
)
from merging_ros.trajectory_messages import accept_message, stop_command

from .part_dynamics import CompliantPart
from .tip_extrapolation import DriveWatchdog, SimulatedDrives

MAX_STEP_GAP = 30.0  # s: a longer stall of this process is not caught up (it would take seconds to integrate)
# s: a longer step follows a pause of this process (SIGSTOP, a debugger), longer than the VM's own pauses of up
# to ~0.1 s (after which the reports extrapolate well): it is caught up through the gap
PAUSE = 0.2
RESUME_WAIT = 0.1  # s after a pause that the step waits for every driver's fresh report


PARAMETERS = (
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML"),
    NodeParameter("rate", 100.0, "Hz of integration steps and publishing"),
    NodeParameter("stiffness", 1e7, "N/m per axis of each ball joint (10 N/um)"),
    NodeParameter("damping_ratio", 0.7, "of the ball-joint compliance"),
    NodeParameter("initial_pose", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], "x y z m, qx qy qz qw of the part at start"),
    NodeParameter("realtime_priority", 0, "SCHED_FIFO priority of the loop, 0 = normal scheduling"),
)


class PartSimNode(Node):
    def __init__(self):
        super().__init__("part_sim")
        parameters = declare_parameters(self, PARAMETERS)
        self.model = load_model(parameters.system_file)
        values = list(parameters.initial_pose)
        initial = Pose.from_position_quaternion(values[:3], values[3:], "initial_pose")
        self.part = CompliantPart(
            self.model,
            initial,
            stiffness=float(parameters.stiffness),
            damping_ratio=float(parameters.damping_ratio),
        )
        self.names = [p.name for p in self.model.positioners]
        # Per tip (stamp s, position m, velocity m/s, acceleration m/s^2), each replaced whole by one assignment:
        # the loop thread reads them while the executor thread writes.
        zero = np.zeros(3)
        self.tip_states = [(np.nan, tip, zero, zero) for tip in ball_joint_positions(self.model, initial)]
        self.period = 1.0 / float(parameters.rate)
        watchdog = DriveWatchdog(self.model.supervision.heartbeat_timeout)  # the drivers' timeout, from the cell
        quick_stop = self.model.axis_limit("a_stop").reshape(-1, 3)
        self.drives = SimulatedDrives(watchdog, quick_stop)
        self.watchdog_clock = WatchdogClock(self.period)
        self.last_step = None
        self.last_tips = None  # (4, 3) m, the tips at the end of the last step
        self.resumed_at = None  # s: when this process resumed from a pause not yet caught up
        self.drives_alone = [False] * len(self.model.positioners)  # per positioner: its drives go on by themselves
        self.sequence = 0
        for index, (name, positioner) in enumerate(zip(self.names, self.model.positioners, strict=True)):
            self.create_subscription(
                JointTrajectoryControllerState,
                positioner_topic(name, CONTROLLER_STATE_TOPIC),
                self._tip_callback(index),
                10,
            )
            self.create_subscription(
                JointTrajectoryMsg,
                positioner_topic(name, JOINT_TRAJECTORY_TOPIC),
                self._trajectory_callback(index, positioner),
                TRAJECTORY_WATCH_QOS,
            )
        self.create_subscription(PathStopMsg, PATH_STOP_TOPIC, self._on_path_stop, 10)
        self.pose_publisher = self.create_publisher(PoseStamped, PART_POSE_TOPIC, STATE_QOS)
        self.forces_publisher = self.create_publisher(BallJointForces, BALL_JOINT_FORCES_TOPIC, STATE_QOS)
        self.wrench_publishers = [
            self.create_publisher(WrenchStamped, positioner_topic(n, BALL_JOINT_WRENCH_TOPIC), STATE_QOS)
            for n in self.names
        ]
        self.loop = PeriodicLoop(self, self.period, self._step, int(parameters.realtime_priority))
        self.loop.start()
        self.get_logger().info(f"ready: part of {self.model.part_mass:.0f} kg on {len(self.names)} ball joints")

    def _tip_callback(self, index: int):
        base = self.model.axis_bases[index]

        def on_controller_state(msg: JointTrajectoryControllerState) -> None:
            feedback = msg.feedback
            self.tip_states[index] = (
                seconds(msg.header.stamp),
                base + np.asarray(feedback.positions[:3]),
                np.asarray(feedback.velocities[:3]),
                np.asarray(feedback.accelerations[:3]),
            )

        return on_controller_state

    def _trajectory_callback(self, index: int, positioner):
        """The drives of a positioner buffer its trajectory, as their driver accepts it."""
        joints, stroke = positioner.joint_names, positioner.stroke

        def on_trajectory(msg: JointTrajectoryMsg) -> None:
            _, position, _, _ = self.tip_states[index]
            rest = AxisState(position - self.model.axis_bases[index], np.zeros(3), np.zeros(3))
            try:
                trajectory = accept_message(msg, joints, stroke, self.get_clock().now().nanoseconds * 1e-9, rest)
            except RejectedTrajectoryError as error:
                self.get_logger().warning(f"simulated drives of {positioner.name}: trajectory rejected: {error}")
                return
            self.drives.followers[index].follow(trajectory)

        return on_trajectory

    def _on_path_stop(self, msg: PathStopMsg) -> None:
        command = stop_command(msg)
        now = self.get_clock().now().nanoseconds * 1e-9
        for follower in self.drives.followers:
            follower.hear(command, now)

    def _reports_fresh(self, seconds: float, stamps: np.ndarray) -> bool:
        """After a pause: True once every driver has reported since this process resumed, or RESUME_WAIT later (a
        dead driver never does; its drives go on by themselves)."""
        if self.resumed_at is None:
            self.resumed_at = seconds
        return bool(np.all(stamps >= self.resumed_at - self.period)) or seconds - self.resumed_at > RESUME_WAIT

    def _step(self) -> None:
        now = self.get_clock().now()
        seconds = now.nanoseconds * 1e-9
        elapsed = self.period if self.last_step is None else min(max(seconds - self.last_step, 0.0), MAX_STEP_GAP)
        self.watchdog_clock.tick(seconds)
        # Each driver samples at its own instants: carry every measured tip state to the start of this step. A
        # pause of this machine is no lost driver: the drive watchdog counts this node's running time.
        stamps, positions, velocities, accelerations = (
            np.array(column) for column in zip(*self.tip_states, strict=True)
        )
        heard = ~np.isnan(stamps)
        paused = elapsed > PAUSE and self.last_tips is not None
        if paused and not self._reports_fresh(seconds, stamps[heard]):
            return  # after a pause of this process: wait (briefly) for the reports sent meanwhile
        self.last_step, self.resumed_at = seconds, None

        def tips_at(t: float):
            silence = np.array(
                [
                    self.watchdog_clock.silence(name, stamp, t) if known else 0.0
                    for name, stamp, known in zip(self.names, stamps, heard, strict=True)
                ]
            )
            age = np.where(heard, t - stamps, 0.0)
            return self.drives.tips(
                stamps, positions, velocities, accelerations, age, silence, t, self.model.axis_bases
            )

        tips, tip_velocities = tips_at(seconds - elapsed)
        if paused:
            # The tips are where the drives are now: step the whole cell through the gap, each tip moving evenly
            # from where it was before the pause.
            tips, tip_velocities = self.last_tips, (tips_at(seconds)[0] - self.last_tips) / elapsed
        self.part.step(tips, tip_velocities, elapsed)
        self.last_tips = tips + tip_velocities * elapsed
        stamp = now.to_msg()
        pose = PoseStamped(pose=pose_to_msg(self.part.state.pose))
        pose.header.stamp, pose.header.frame_id = stamp, "world"
        self.pose_publisher.publish(pose)
        forces = self.part.joint_forces
        for publisher, force in zip(self.wrench_publishers, forces, strict=True):
            wrench = WrenchStamped()
            wrench.header.stamp, wrench.header.frame_id = stamp, "world"
            wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = (float(v) for v in force)
            publisher.publish(wrench)
        moving, internal = self.part.internal_forces()
        msg = BallJointForces(
            positioners=self.names, sequence=self.sequence, peak_internal_force=float(np.abs(internal).max())
        )
        self.sequence += 1
        msg.header.stamp, msg.header.frame_id = stamp, "world"
        msg.force = [Vector3(x=float(f[0]), y=float(f[1]), z=float(f[2])) for f in forces]
        ram_weight = slider_loads(self.model, np.zeros(12))[0]  # the sliders at rest: their weight
        msg.axis_force = (forces + ram_weight).reshape(12).tolist()
        msg.min_norm_axis_force = (moving + ram_weight.reshape(12)).tolist()
        msg.internal_force = internal.tolist()
        self.forces_publisher.publish(msg)

    def destroy_node(self):
        self.loop.stop()
        return super().destroy_node()


def main(args=None):
    run_node(PartSimNode, args)


if __name__ == "__main__":
    main()
