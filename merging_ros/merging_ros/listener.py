"""Subscriptions at the cell's rates for a node whose own executor is a MultiThreadedExecutor: there rclpy spends
~0.65 ms of CPU per message (the planner's four joint_states at 50 Hz, part pose and forces at 100 Hz cost it ~25 %
of a core at rest, on the CPU the recorder, the panel and the clients share). Here they are on a node of their own,
spun by an EventsExecutor on a thread of its own (~0.12 ms per message); the callbacks run on that thread."""

from __future__ import annotations

import threading

from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from .node_runner import spin_once


class Listener:
    """A node named name (in the process's namespace, no parameter services, no rosout) carrying subscriptions."""

    def __init__(self, name: str):
        self.node = Node(name, start_parameter_services=False, enable_rosout=False)
        self.executor = EventsExecutor()
        self.executor.add_node(self.node)
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=name, daemon=True)

    def subscribe(self, kind, topic: str, callback, qos) -> None:
        self.node.create_subscription(kind, topic, callback, qos)

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        """Stop the thread (within SPIN_TIMEOUT of run_node, after its current callback), then the executor and the node."""
        self._closing.set()
        if self._thread.is_alive():
            self._thread.join()
        self.executor.shutdown()
        self.node.destroy_node()

    def _spin(self) -> None:
        while not self._closing.is_set():
            spin_once(self.executor, self.node)
