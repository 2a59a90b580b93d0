"""Replay benchmark: how precisely merging-bag-play keeps each message's recorded time, recorded again by a recorder,
against a bare Python sleep loop waking at the same instants in the same run (the peer: what this machine allows a
Python process). Records a demo bag first unless one is given. Prints figures; asserts nothing.
Run: source env.sh && python tests/benchmarks/bench_replay.py [bag]"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root: tests.bag_checks

from merging_ros.dds_environment import dds_environment
from tests.bag_checks import LIVE_TOPICS, raw_messages, replay_deviation

DELAY = 6.0  # s: merging-bag-play's --delay, the recorder discovers its publishers meanwhile


def demo_bag(root: Path) -> Path:
    subprocess.run([sys.executable, "-m", "merging_bringup.demo", "--bags", str(root)], check=True, timeout=300)
    return next(p for p in root.iterdir() if (p / "metadata.yaml").exists())


def replayed(bag: Path, root: Path) -> Path:
    """The bag played at rate 1 while a recorder records it into root/replay."""
    recorder = subprocess.Popen(
        ["recorder_node", "--ros-args", "-p", f"bag_root:={root}", "-p", "run_name:=replay"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        recorder.stdout.readline()
        subprocess.run(["merging-bag-play", str(bag), "--delay", str(DELAY)], check=True, timeout=300)
        time.sleep(1.0)
    finally:
        recorder.send_signal(signal.SIGINT)
        recorder.wait(30)
    return root / "replay"


def peer_lateness(log_times_ns: list[int]) -> np.ndarray:
    """s: how late a bare loop wakes at the recorded instants (shifted to now), sleeping until each."""
    origin, begin = log_times_ns[0], time.monotonic_ns()
    lateness = []
    for t in log_times_ns:
        due = begin + (t - origin)
        time.sleep(max(0.0, (due - time.monotonic_ns()) * 1e-9))
        lateness.append((time.monotonic_ns() - due) * 1e-9)
    lateness = np.array(lateness)
    return np.abs(lateness - np.median(lateness))


def main() -> None:
    os.environ.update(dds_environment(os.environ))
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    root = Path(tempfile.mkdtemp(prefix="merging_replay_"))
    bag = Path(sys.argv[1]) if len(sys.argv) > 1 else demo_bag(root / "demo")
    original = raw_messages(bag)
    replay = raw_messages(replayed(bag, root))
    topics = set(original) - LIVE_TOPICS
    deviation = replay_deviation(original, replay, topics)
    instants = sorted(t for topic in topics for t, _ in original[topic])
    peer = peer_lateness(instants)
    print(f"replay benchmark: {len(deviation)} messages on {len(topics)} topics, {os.cpu_count()} cores")
    print(f"{'figure':<44}{'replay ms':>12}{'peer ms':>12}{'ratio':>10}")
    for name, q in (("median", 50), ("p99", 99), ("max", 100)):
        mine, theirs = np.percentile(deviation, q) * 1e3, np.percentile(peer, q) * 1e3
        print(f"{'deviation from the recorded time, ' + name:<44}{mine:>12.2f}{theirs:>12.2f}{mine / theirs:>10.2f}")
    print(f"bags: {root}")


if __name__ == "__main__":
    main()
