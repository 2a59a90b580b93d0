"""Trajectory and path-stop messages as the ROS-free driver pieces hold them (SI units, times in s)."""

from __future__ import annotations

from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_interfaces.msg import PathStop as PathStopMsg

from .joint_trajectory import AxisState, JointTrajectory, accept_trajectory
from .path_stop import StopCommand, StopRamp


def seconds(stamp) -> float:
    """builtin_interfaces Time or Duration in s."""
    return stamp.sec + stamp.nanosec * 1e-9


def accept_message(
    msg: JointTrajectoryMsg, joint_names: list[str], stroke, now: float, state: AxisState
) -> JointTrajectory:
    """accept_trajectory of a message (raises RejectedTrajectoryError naming the value and the rule)."""
    return accept_trajectory(
        list(msg.joint_names),
        joint_names,
        seconds(msg.header.stamp),
        [seconds(p.time_from_start) for p in msg.points],
        [list(p.positions) for p in msg.points],
        [list(p.velocities) for p in msg.points],
        [list(p.accelerations) for p in msg.points],
        now,
        state,
        stroke,
        [list(p.effort) for p in msg.points],
    )


def stop_command(msg: PathStopMsg) -> StopCommand:
    """A heard PathStop; a request (path_deceleration 0) carries no ramp."""
    ramp = None
    if msg.path_deceleration > 0.0:
        ramp = StopRamp(seconds(msg.header.stamp), msg.path_deceleration, msg.path_jerk)
    return StopCommand(ramp, msg.origin, msg.reason)
