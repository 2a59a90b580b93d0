"""Helpers for system tests: real node processes on an isolated DDS domain, and an in-process test node."""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor


class NodeProcess:
    """A node started as its own process, output to files; stop() sends SIGINT and returns the exit code."""

    def __init__(self, name: str, command: list[str], log_dir: Path):
        self.name = name
        self.stdout_path = log_dir / f"{name}.out"
        self.stderr_path = log_dir / f"{name}.err"
        self._stdout = self.stdout_path.open("w")
        self._stderr = self.stderr_path.open("w")
        self.process = subprocess.Popen(command, stdout=self._stdout, stderr=self._stderr, env=os.environ.copy())

    def stop(self, timeout: float = 15.0) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._stdout.close()
        self._stderr.close()
        return self.process.returncode

    def output(self) -> str:
        return self.stdout_path.read_text() + self.stderr_path.read_text()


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
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = predicate()
            if value:
                return value
            time.sleep(0.02)
        raise TimeoutError(f"timed out after {timeout} s waiting for {what}")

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
