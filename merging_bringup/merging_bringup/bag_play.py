"""merging-bag-play: republish a recorded bag onto its topics, as `ros2 bag play` does (no rosbag2 wheel exists).

The messages go out as recorded, raw CDR bytes, at their recorded log times (scaled by --rate) from --start s into
the bag, with the QoS rosbag2 plays them with: the recorded offers' reliability and durability (reliable or
transient local only when every recorded publisher offered it), keep last. --clock publishes /clock
(rosgraph_msgs/Clock) with the playback time, so that nodes started with use_sim_time follow the bag's time.
"""

from __future__ import annotations

import argparse
import gc
import sys
import threading
import time
from pathlib import Path

import yaml
from mcap.reader import make_reader
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock

from merging_ros import process_signals
from merging_ros.node_runner import run_node

from .bag_reader import checked_mcap_file, mcap_file
from .message_definitions import message_class

VOLATILE_DEPTH = 500  # kept per topic when the middleware reported no depth (as STATE_QOS): a burst is not lost
LATCHED_DEPTH = 1  # a transient-local topic keeps its newest message for late joiners, as its publisher did
CLOCK_TOPIC = "/clock"
DELAY = 2.0  # s between creating the publishers and the first message: subscribers discover them meanwhile


def playback_qos(offered_qos_profiles: str) -> QoSProfile:
    """The QoS a recorded channel is played with, from its offered_qos_profiles metadata (rosbag2 v9 YAML)."""
    profiles = yaml.safe_load(offered_qos_profiles) or []
    reliable = bool(profiles) and all(p["reliability"] == "reliable" for p in profiles)
    latched = bool(profiles) and all(p["durability"] == "transient_local" for p in profiles)
    recorded_depth = max((int(p.get("depth", 0)) for p in profiles), default=0)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=recorded_depth or (LATCHED_DEPTH if latched else VOLATILE_DEPTH),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="merging-bag-play", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", type=Path, help="a bag directory (or its .mcap file)")
    parser.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    parser.add_argument("--topics", nargs="+", default=None, help="play only these topics (default: all)")
    parser.add_argument("--start", type=float, default=0.0, help="s into the bag to start from (default 0)")
    parser.add_argument(
        "--delay", type=float, default=DELAY, help=f"s before the first message, for discovery (default {DELAY:g})"
    )
    parser.add_argument("--loop", action="store_true", help="play again from --start at the end, until Ctrl-C")
    parser.add_argument(
        "--clock", type=float, nargs="?", const=100.0, default=0.0, help="publish /clock at this rate Hz (100)"
    )
    return parser


class BagPlayerNode(Node):
    """Plays the bag of the parsed arguments on its own thread; at the end it asks the process to stop (as SIGINT
    does), so that run_node shuts down cleanly."""

    def __init__(self, args: argparse.Namespace):
        super().__init__("bag_player")
        self.args = args
        self.path = mcap_file(args.bag)
        self.publishers_by_channel = {}
        with self.path.open("rb") as stream:
            summary = make_reader(stream).get_summary()
        if summary is None or summary.statistics is None:
            raise ValueError(f"{self.path}: no MCAP summary (recover a truncated bag with merging-bag-recover)")
        self.first_ns = summary.statistics.message_start_time
        self.last_ns = summary.statistics.message_end_time
        topics = {channel.topic for channel in summary.channels.values()}
        unknown = sorted(set(args.topics or []) - topics)
        if unknown:
            raise ValueError(f"--topics {unknown}: not in the bag (it has {sorted(topics)})")
        for channel_id, channel in summary.channels.items():
            if args.topics is not None and channel.topic not in args.topics:
                continue
            msg_type = message_class(summary.schemas[channel.schema_id].name)
            qos = playback_qos(channel.metadata.get("offered_qos_profiles", ""))
            self.publishers_by_channel[channel_id] = self.create_publisher(msg_type, channel.topic, qos)
        self.clock_publisher = self.create_publisher(Clock, CLOCK_TOPIC, 10) if args.clock > 0.0 else None
        self.played = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._play, name="bag_player")
        self._thread.start()

    def _play(self) -> None:
        """From --start to the end of the bag (again and again with --loop), then the process stops."""
        if not self._stop.wait(self.args.delay):
            start_ns = self.first_ns + round(self.args.start * 1e9)
            gc.disable()  # a full collection pauses for milliseconds; what playback allocates is freed by refcount
            try:
                while self._play_once(start_ns) and self.args.loop:
                    pass
            finally:
                gc.enable()
            self.get_logger().info(f"played {self.played} messages of {self.path.name}")
        process_signals.stop_requested.set()

    def destroy_node(self):
        self._stop.set()
        self._thread.join(5.0)
        return super().destroy_node()

    def _play_once(self, start_ns: int) -> bool:
        """One pass; False when stopped on the way."""
        began = time.monotonic()
        next_clock = began

        def wait_until(bag_ns: int) -> bool:
            """Sleep until bag_ns is due, publishing /clock on its way; False when stopped meanwhile."""
            nonlocal next_clock
            due = began + (bag_ns - start_ns) * 1e-9 / self.args.rate
            while True:
                now = time.monotonic()
                if self.clock_publisher is not None and now >= next_clock:
                    played_ns = start_ns + round((now - began) * self.args.rate * 1e9)
                    self.clock_publisher.publish(Clock(clock=Time(nanoseconds=played_ns).to_msg()))
                    next_clock += 1.0 / self.args.clock
                if now >= due:
                    return True
                wake = due if self.clock_publisher is None else min(due, next_clock)
                if self._stop.wait(max(0.0, wake - now)):
                    return False

        with self.path.open("rb") as stream:
            reader = make_reader(stream)
            for _, channel, message in reader.iter_messages(start_time=start_ns, log_time_order=True):
                publisher = self.publishers_by_channel.get(channel.id)
                if publisher is None:
                    continue
                if not wait_until(message.log_time):
                    return False
                publisher.publish(message.data)
                self.played += 1
        return wait_until(self.last_ns)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.rate <= 0.0:
        print(f"merging-bag-play: --rate {args.rate}: must be > 0", file=sys.stderr)
        return 2
    for name in ("start", "delay"):
        if getattr(args, name) < 0.0:
            print(f"merging-bag-play: --{name} {getattr(args, name)}: must be >= 0 s", file=sys.stderr)
            return 2

    try:
        checked_mcap_file(args.bag)
        run_node(lambda: BagPlayerNode(args))
    except ValueError as error:  # BagError too
        print(f"merging-bag-play: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
