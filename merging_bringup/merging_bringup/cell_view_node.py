"""cell_view_node: the cell for 3D viewers that read ROS 2 (Foxglove, RViz, a recorded bag opened later), from
what is measured, never from a model of the motion: /tf with world -> part (the measured part pose) and
world -> <positioner>_tip (each positioner's tip, its axis base plus its measured axis positions), /tf_static with
part -> <positioner>_ball_joint (the ball-joint centres on the part), and cell/markers (visualization_msgs/
MarkerArray, frame-locked): the part's outline, each positioner's column under its tip and the ball joints."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped, TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from merging_core.system_model import default_model_path, load_model
from merging_ros.node_runner import run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    CELL_MARKERS_TOPIC,
    JOINT_STATES_TOPIC,
    PART_FRAME,
    PART_POSE_TOPIC,
    STATE_QOS,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    frame_of,
    positioner_topic,
)
from tf2_msgs.msg import TFMessage

LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
MARKER_PERIOD = 1.0  # s: markers are frame-locked, they follow /tf between publications
BALL_JOINT_DIAMETER = 0.2  # m, drawn
OUTLINE_MARGIN = 0.25  # m around the ball joints
COLUMN = (0.3, 0.3, 1.0)  # m: a positioner's column drawn under its tip (x, y, height)

PARAMETERS = (
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML (ball joints, axis bases)"),
    NodeParameter("rate", 10.0, "Hz of /tf, from the newest measured part pose and axis positions"),
)


def part_outline(model) -> tuple[np.ndarray, np.ndarray]:
    """(centre, size) m in the part frame of the box drawn as the part: around the ball joints in x and y (plus
    OUTLINE_MARGIN), from the lowest ball joint up as far above the CoM (the cell YAML has no part geometry)."""
    joints = model.ball_joints
    low, high = joints.min(axis=0) - OUTLINE_MARGIN, joints.max(axis=0) + OUTLINE_MARGIN
    low[2], high[2] = joints[:, 2].min(), max(-joints[:, 2].min(), joints[:, 2].max())
    return (low + high) / 2, high - low


def transform(stamp, parent: str, child: str, translation, quaternion=(0.0, 0.0, 0.0, 1.0)) -> TransformStamped:
    msg = TransformStamped()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, parent, child
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in translation)
    r.x, r.y, r.z, r.w = (float(v) for v in quaternion)
    return msg


class CellViewNode(Node):
    def __init__(self):
        super().__init__("cell_view")
        parameters = declare_parameters(self, PARAMETERS)
        self.model = load_model(parameters.system_file)
        self.names = [p.name for p in self.model.positioners]
        self.part_pose: PoseStamped | None = None
        self.axis_positions: dict[str, JointState] = {}
        self.tf_publisher = self.create_publisher(TFMessage, TF_TOPIC, STATE_QOS)
        self.static_publisher = self.create_publisher(TFMessage, TF_STATIC_TOPIC, LATCHED_QOS)
        self.marker_publisher = self.create_publisher(MarkerArray, CELL_MARKERS_TOPIC, LATCHED_QOS)
        self.create_subscription(PoseStamped, PART_POSE_TOPIC, self._on_part_pose, STATE_QOS)
        for name in self.names:
            self.create_subscription(
                JointState, positioner_topic(name, JOINT_STATES_TOPIC), self._joint_state_callback(name), STATE_QOS
            )
        self._publish_static()
        self.create_timer(1.0 / float(parameters.rate), self._publish_tf)
        self.create_timer(MARKER_PERIOD, self._publish_markers)
        self._publish_markers()
        self.get_logger().info(f"ready: /tf and markers of {len(self.names)} positioners")

    def _on_part_pose(self, msg: PoseStamped) -> None:
        self.part_pose = msg

    def _joint_state_callback(self, name: str):
        def on_joint_state(msg: JointState) -> None:
            self.axis_positions[name] = msg

        return on_joint_state

    def _publish_static(self) -> None:
        stamp = self.get_clock().now().to_msg()
        transforms = [
            transform(stamp, PART_FRAME, frame_of(p.name, "ball_joint"), p.ball_joint) for p in self.model.positioners
        ]
        self.static_publisher.publish(TFMessage(transforms=transforms))

    def _publish_tf(self) -> None:
        """world -> part at the pose's stamp, world -> each tip at its joint state's stamp (what was measured when)."""
        transforms = []
        if self.part_pose is not None:
            p, q = self.part_pose.pose.position, self.part_pose.pose.orientation
            transforms.append(
                transform(self.part_pose.header.stamp, WORLD_FRAME, PART_FRAME, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
            )
        for index, name in enumerate(self.names):
            state = self.axis_positions.get(name)
            if state is not None and len(state.position) == 3:
                tip = self.model.axis_bases[index] + np.asarray(state.position)
                transforms.append(transform(state.header.stamp, WORLD_FRAME, frame_of(name, "tip"), tip))
        if transforms:
            self.tf_publisher.publish(TFMessage(transforms=transforms))

    def _publish_markers(self) -> None:
        stamp = self.get_clock().now().to_msg()
        centre, size = part_outline(self.model)
        markers = [self._marker(0, "part", PART_FRAME, Marker.CUBE, centre, size, (0.6, 0.7, 0.9, 0.35), stamp)]
        for k, p in enumerate(self.model.positioners):
            ball = (BALL_JOINT_DIAMETER,) * 3
            markers.append(
                self._marker(
                    k, "ball_joints", PART_FRAME, Marker.SPHERE, p.ball_joint, ball, (0.9, 0.3, 0.2, 1.0), stamp
                )
            )
            column_centre = (0.0, 0.0, -COLUMN[2] / 2 - BALL_JOINT_DIAMETER / 2)
            markers.append(
                self._marker(
                    k,
                    "positioners",
                    frame_of(p.name, "tip"),
                    Marker.CUBE,
                    column_centre,
                    COLUMN,
                    (0.4, 0.4, 0.4, 1.0),
                    stamp,
                )
            )
        self.marker_publisher.publish(MarkerArray(markers=markers))

    @staticmethod
    def _marker(marker_id, namespace, frame, shape, centre, size, rgba, stamp) -> Marker:
        marker = Marker(ns=namespace, id=marker_id, type=shape, action=Marker.ADD, frame_locked=True)
        marker.header.stamp, marker.header.frame_id = stamp, frame
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = (float(v) for v in centre)
        marker.pose.orientation.w = 1.0
        marker.scale.x, marker.scale.y, marker.scale.z = (float(v) for v in size)
        marker.color.r, marker.color.g, marker.color.b, marker.color.a = (float(v) for v in rgba)
        return marker


def main(args=None):
    run_node(CellViewNode, args)


if __name__ == "__main__":
    main()
