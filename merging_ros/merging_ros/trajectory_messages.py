"""Trajectory and path-stop messages as the ROS-free execution pieces of merging_core hold them (SI units, times
in s)."""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_core.common_clock import ns_at
from merging_core.joint_trajectory import AxisState, JointTrajectory, ReceivedTrajectory, accept_trajectory
from merging_core.movement_authority import AuthorityGrant, HeardCommand
from merging_core.path_stop import StopCommand, StopRamp
from merging_interfaces.msg import DriveCommand
from merging_interfaces.msg import JointTrajectoryControllerState as ControllerState
from merging_interfaces.msg import PathStop as PathStopMsg

from .conversions import seconds, time_msg


def accept_message(
    msg: JointTrajectoryMsg, joint_names: list[str], stroke, now: float, state: AxisState, epoch_ns: int = 0
) -> JointTrajectory:
    """accept_trajectory of a message, times in s after epoch_ns (raises RejectedTrajectoryError naming the value
    and the rule)."""
    stamp = msg.header.stamp
    received = ReceivedTrajectory(
        joint_names=list(msg.joint_names),
        stamp=0.0 if stamp.sec == 0 and stamp.nanosec == 0 else seconds(stamp, epoch_ns),
        times=[seconds(p.time_from_start) for p in msg.points],
        positions=[list(p.positions) for p in msg.points],
        velocities=[list(p.velocities) for p in msg.points],
        accelerations=[list(p.accelerations) for p in msg.points],
        efforts=[list(p.effort) for p in msg.points],
    )
    return accept_trajectory(received, joint_names, stroke, now, state)


def stop_command(msg: PathStopMsg, epoch_ns: int = 0) -> StopCommand:
    """A heard PathStop, times in s after epoch_ns; a request (path_deceleration 0) carries no ramp."""
    ramp = None
    if msg.path_deceleration > 0.0:
        ramp = StopRamp(
            seconds(msg.header.stamp, epoch_ns), msg.path_deceleration, msg.path_jerk, msg.trajectory_acceleration
        )
    return StopCommand(ramp, msg.origin, msg.reason)


def drive_command(grant: AuthorityGrant, sequence: int, stamp_ns: int, epoch_ns: int = 0) -> DriveCommand:
    """The DriveCommand of a grant (times in s after epoch_ns), sent at stamp_ns."""
    msg = DriveCommand(
        sequence=sequence,
        trajectory_start=time_msg(ns_at(grant.trajectory_start, epoch_ns)),
        ramp_start=time_msg(ns_at(grant.ramp.start, epoch_ns)),
        path_deceleration=grant.ramp.deceleration,
        path_jerk=grant.ramp.jerk,
        trajectory_acceleration=grant.ramp.trajectory_acceleration,
        stopping=grant.stopping,
        origin=grant.origin,
        reason=grant.reason,
    )
    msg.header.stamp = time_msg(stamp_ns)
    return msg


def heard_command(msg: DriveCommand, epoch_ns: int = 0) -> HeardCommand:
    """A heard DriveCommand, times in s after epoch_ns."""
    return HeardCommand(
        seconds(msg.header.stamp, epoch_ns),
        seconds(msg.trajectory_start, epoch_ns),
        seconds(msg.ramp_start, epoch_ns),
        msg.path_deceleration,
        msg.path_jerk,
        msg.trajectory_acceleration,
        msg.stopping,
        msg.origin,
        msg.reason,
    )


def drive_state(joint_names: list[str], stamp_ns: int, demand: tuple, actual: tuple, force) -> ControllerState:
    """A positioner's drives as a CiA 402 drive reports itself, on drive/state: demand (position demand value) as
    reference and output, actual (position, velocity and, where measured, acceleration) with the axis force
    (torque actual, in N) as feedback, and the following error. demand: (3,) m, m/s, m/s^2; force (3,) N."""
    state = ControllerState(joint_names=joint_names, speed_scaling_factor=1.0)
    state.header.stamp = time_msg(stamp_ns)
    fields = ("positions", "velocities", "accelerations")
    for point in (state.reference, state.output):
        for field, values in zip(fields, demand, strict=True):
            setattr(point, field, np.asarray(values, dtype=float).tolist())
    for field, values, wanted in zip(fields, actual, demand, strict=False):
        setattr(state.feedback, field, np.asarray(values, dtype=float).tolist())
        setattr(state.error, field, (np.asarray(wanted, dtype=float) - values).tolist())
    state.feedback.effort = np.asarray(force, dtype=float).tolist()
    return state
