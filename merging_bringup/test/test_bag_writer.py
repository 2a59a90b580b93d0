"""The bag writer's MCAP, read back by readers other than the one it is written with."""

import json
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import String

from merging_bringup.bag_writer import BagWriter, qos_to_dict
from merging_ros.topics import STATE_QOS

QOS = [qos_to_dict(STATE_QOS)]
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"  # std_msgs/msg/String, Jazzy


def write_bag(directory: Path, counts: dict[str, int]) -> Path:
    writer = BagWriter(directory)
    for topic in counts:
        writer.add_topic(topic, "std_msgs/msg/String", QOS, STRING_HASH)
    time_ns = 1_700_000_000_000_000_000
    for topic, count in counts.items():
        for k in range(count):
            time_ns += 1_000_000
            writer.write(topic, bytes(serialize_message(String(data=f"{topic} {k}"))), time_ns, time_ns)
    return writer.close()


def doctor(path: Path) -> list[dict]:
    run = subprocess.run(
        [str(Path(sys.executable).parent / "pymcap-cli"), "doctor", "--format", "jsonl", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]


def test_the_strict_reader_finds_no_error_or_warning_and_sequences_count_per_channel(tmp_path):
    bag = write_bag(tmp_path / "bag", {"/a": 3000, "/b": 5})
    path = next(bag.glob("*.mcap"))
    records = doctor(path)
    problems = [r for r in records if r["type"] == "finding" and r["severity"] in ("error", "warning")]
    assert not problems, problems
    assert [r["messages"] for r in records if r["type"] == "summary"] == [3005]
    with path.open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        sequences = {}
        for _, channel, message in reader.iter_messages():
            sequences.setdefault(channel.topic, []).append(message.sequence)
    assert sequences == {"/a": list(range(3000)), "/b": list(range(5))}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as rosbags_reader:
        texts = [rosbags_reader.deserialize(raw, c.msgtype).data for c, _, raw in rosbags_reader.messages()]
    assert texts[0] == "/a 0" and texts[-1] == "/b 4" and len(texts) == 3005


def test_a_bag_without_messages_is_clean_too(tmp_path):
    bag = write_bag(tmp_path / "empty", {"/a": 0})
    records = doctor(next(bag.glob("*.mcap")))
    assert not [r for r in records if r["type"] == "finding" and r["severity"] in ("error", "warning")], records
