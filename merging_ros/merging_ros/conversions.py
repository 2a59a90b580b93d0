"""Conversions between ROS messages and the ROS-free core's types (SI both sides; times in s or integer ns)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import WrenchStamped
from scipy.spatial.transform import Rotation

from merging_core.common_clock import seconds_after
from merging_core.pose import Pose


def pose_from_msg(msg: PoseMsg, name: str) -> Pose:
    """Validated pose (finite, unit quaternion) from geometry_msgs/Pose."""
    p, q = msg.position, msg.orientation
    return Pose.from_position_quaternion([p.x, p.y, p.z], [q.x, q.y, q.z, q.w], name)


def pose_to_msg(pose: Pose) -> PoseMsg:
    msg = PoseMsg()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in pose.position)
    x, y, z, w = (float(v) for v in pose.quaternion)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    return msg


def seconds(stamp, epoch_ns: int = 0) -> float:
    """builtin_interfaces Time (or Duration) in s after epoch_ns (ns), exact in integers before the conversion: a
    clock near 1.8e9 s is resolved to ~0.2 us in a float, an epoch-relative one to ~1e-14 s."""
    return seconds_after(stamp.sec * 1_000_000_000 + stamp.nanosec, epoch_ns)


def duration_msg(seconds: float) -> Duration:
    nanoseconds = round(seconds * 1e9)
    return Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def time_msg(nanoseconds: int) -> Time:
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def ball_joint_wrench(force_world: np.ndarray, part_rotation: Rotation, stamp: Time, frame: str) -> WrenchStamped:
    """A ball joint's force on the part (N, world frame) as a WrenchStamped in the joint's frame, whose axes are the
    part's (f = R^T f_world); a ball joint transmits no torque."""
    msg = WrenchStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    force = part_rotation.inv().apply(force_world)
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in force)
    return msg
