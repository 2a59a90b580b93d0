"""merging-can-bus: the emulated cell's CAN buses, one per positioner, for processes on this host (no ROS).

Each bus is python-can's in-process virtual bus, served to other processes by python-can-remote on 127.0.0.1 (one
port per bus; channel ws://127.0.0.1:<port>/ with interface remote): every frame a client sends reaches every other
client of that bus. Nothing is sent beyond the loopback interface. Every frame of a bus is logged in candump -L
format (python-can's CanutilsLogWriter) to <log_dir>/<positioner>.log; frames seen before log_dir exists (the
recorder creates the bag directory that holds it) are kept and written when it appears.
"""

from __future__ import annotations

import argparse
import os
import threading
from pathlib import Path

import can
from can_remote.server import RemoteServer

from merging_ros import process_signals

LOOPBACK = "127.0.0.1"
LOG_WAIT = 0.05  # s between looks for the log directory's parent


def remote_channel(port: int) -> str:
    """The python-can channel (interface 'remote') of the bus served on port."""
    return f"ws://{LOOPBACK}:{port}/"


class BusLog(can.Listener):
    """A bus's frames in candump -L format, kept in memory until the file can be opened."""

    def __init__(self, path: Path, channel: str):
        self.path, self.channel = path, channel
        self.lock = threading.Lock()
        self.pending: list[can.Message] = []
        self.writer: can.CanutilsLogWriter | None = None
        self.frames = 0

    def on_message_received(self, msg: can.Message) -> None:
        msg.channel = self.channel
        with self.lock:
            self.frames += 1
            if self.writer is None:
                self.pending.append(msg)
            else:
                self.writer.on_message_received(msg)

    def open(self) -> None:
        with self.lock:
            self.writer = can.CanutilsLogWriter(self.path, channel=self.channel)
            for msg in self.pending:
                self.writer.on_message_received(msg)
            self.pending.clear()

    def stop(self) -> None:
        with self.lock:
            if self.writer is None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.writer = can.CanutilsLogWriter(self.path, channel=self.channel)
                for msg in self.pending:
                    self.writer.on_message_received(msg)
            self.writer.stop()


def serve(names: list[str], ports: list[int], log_dir: Path, stop: threading.Event) -> dict[str, int]:
    """Serve one bus per name on its port until stop is set; returns the frames logged per bus."""
    servers, notifiers, logs, taps = [], [], [], []
    for name, port in zip(names, ports, strict=True):
        server = RemoteServer(LOOPBACK, port, bustype="virtual", channel=f"merging-{name}")
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        tap = can.Bus(interface="virtual", channel=f"merging-{name}")
        log = BusLog(log_dir / f"{name}.log", name)
        notifiers.append(can.Notifier(tap, [log], timeout=0.1))
        taps.append(tap)
        logs.append(log)
    while not stop.wait(LOG_WAIT):
        if log_dir.parent.exists() and logs[0].writer is None:
            log_dir.mkdir(exist_ok=True)
            for log in logs:
                log.open()
    for server in servers:
        server.shutdown()
        server.server_close()
    for notifier, tap, log in zip(notifiers, taps, logs, strict=True):
        notifier.stop()
        tap.shutdown()
        log.stop()
    return {name: log.frames for name, log in zip(names, logs, strict=True)}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="merging-can-bus", description=__doc__.splitlines()[0])
    parser.add_argument("--names", nargs="+", required=True, help="one bus per name (the positioners)")
    parser.add_argument("--ports", nargs="+", type=int, required=True, help="a TCP port on 127.0.0.1 per bus")
    parser.add_argument("--log-dir", type=Path, required=True, help="where <name>.log goes (inside the bag)")
    parser.add_argument(
        "--realtime-priority", type=int, default=0, help="SCHED_FIFO priority of every thread (0: normal scheduling)"
    )
    arguments = parser.parse_args(argv)
    if len(arguments.names) != len(arguments.ports):
        parser.error(f"{len(arguments.names)} names but {len(arguments.ports)} ports")
    process_signals.install()
    if arguments.realtime_priority > 0:  # before any thread starts: they inherit it (a bus does not stall)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(arguments.realtime_priority))
    frames = serve(arguments.names, arguments.ports, arguments.log_dir, process_signals.stop_requested)
    print("frames logged: " + ", ".join(f"{name} {count}" for name, count in frames.items()), flush=True)


if __name__ == "__main__":
    main()
