"""Helper for system tests: an in-process test node on the isolated DDS domain (processes: merging_bringup)."""

from __future__ import annotations

import threading

import rclpy
from rclpy.executors import SingleThreadedExecutor

from merging_ros.node_runner import poll_until


class GraphClient:
    """An rclpy context and node for the test process. Create subscriptions and clients, then start() spins them in
    a non-daemon thread (entities added later are not seen by the running wait); close() shuts down cleanly."""

    def __init__(self, name: str = "system_test"):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin)

    def start(self) -> None:
        self.thread.start()

    def wait_for(self, predicate, timeout: float, what: str):
        value = poll_until(predicate, timeout, 0.02)
        if not value:
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
        return value

    def call(self, client, request, timeout: float = 30.0):
        future = client.call_async(request)
        self.wait_for(future.done, timeout, f"a response from {client.srv_name}")
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        if self.thread.is_alive():
            self.thread.join(10.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.context.destroy()  # and its DDS participant, which would otherwise live as long as the test process
