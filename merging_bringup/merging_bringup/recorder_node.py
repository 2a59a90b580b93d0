"""recorder_node: records every topic of the graph into a rosbag2-compatible bag from raw (wire-byte) subscriptions."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from merging_ros.node_runner import run_node
from merging_ros.parameters import NodeParameter, declare_parameters

from .bag_writer import BagWriter, qos_to_dict
from .message_definitions import message_class

PARAMETERS = (
    NodeParameter("bag_root", "bags", "folder of the bags"),
    NodeParameter("run_name", "", "the bag's name; empty: merge_<UTC date and time>"),
    NodeParameter("discovery_period", 0.2, "s between looks for new topics"),
)


class RecorderNode(Node):
    def __init__(self):
        super().__init__("recorder")
        parameters = declare_parameters(self, PARAMETERS)
        run = parameters.run_name or datetime.utcnow().strftime("merge_%Y%m%d_%H%M%S")
        self.bag = BagWriter(Path(parameters.bag_root) / run)
        self.cell_prefix = self.get_namespace().rstrip("/") + "/"  # records its own cell's topics
        self.subscriptions_by_topic = {}
        self.skipped_topics = set()
        self.create_timer(float(parameters.discovery_period), self._discover)
        self.get_logger().info(f"ready: recording into {self.bag.directory}")

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or topic in self.skipped_topics or len(types) != 1:
                continue
            if not topic.startswith(self.cell_prefix):
                continue  # another cell's
            if any(name.startswith("_") for name in topic.split("/")):
                self.skipped_topics.add(topic)
                self.get_logger().info(f"not recording {topic}: a hidden topic, as ros2 bag record -a in Jazzy")
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            try:
                msg_type = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                self.skipped_topics.add(topic)
                self.get_logger().warning(f"not recording {topic}: type {types[0]} is not importable")
                continue
            profiles = [qos_to_dict(p.qos_profile) for p in publishers]
            hashes = {str(p.topic_type_hash) for p in publishers}
            type_hash = hashes.pop() if len(hashes) == 1 else ""
            reliable = all(p["reliability"] == "reliable" for p in profiles)
            latched = all(p["durability"] == "transient_local" for p in profiles)
            qos = QoSProfile(
                depth=1000,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
            )
            self.bag.add_topic(topic, types[0], profiles, "" if type_hash == "INVALID" else type_hash)
            self.subscriptions_by_topic[topic] = self.create_subscription(
                msg_type, topic, self._writer_for(topic), qos, raw=True
            )
            self.get_logger().info(f"recording {topic} [{types[0]}]")

    def _writer_for(self, topic: str):
        def write(data: bytes) -> None:
            now = self.get_clock().now().nanoseconds
            self.bag.write(topic, data, now, now)

        return write

    def destroy_node(self):
        self.bag.close()
        self.get_logger().info(f"bag closed: {self.bag.directory}")
        return super().destroy_node()


def main(args=None):
    run_node(RecorderNode, args)


if __name__ == "__main__":
    main()
