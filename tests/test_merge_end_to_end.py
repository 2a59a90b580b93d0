"""The whole cell in simulation, as `make demo` runs it: separate node processes, a merge from the measured pose,
the bag read back by two independent readers (rosbags, mcap-ros2-support), clean exits.
A machine that holds a driver off for longer than the heartbeat timeout stops a merge: see tests/conftest.py."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from merging_bringup.bag_reader import read_recording
from merging_bringup.report import executed_plan, planned_axis_values
from merging_core.system_model import default_model_path, load_model
from merging_ros.conversions import seconds
from tests.bag_checks import assert_reference_within_limits, dynamic_force_deviation, newton_residual

pytestmark = pytest.mark.system

EXPECTED_TOPICS = {"/part/pose", "/part/ball_joint_forces", "/plan_merge/events"} | {
    f"/positioner_{i}/{topic}"
    for i in range(1, 5)
    for topic in (
        "joint_states",
        "joint_trajectory",
        "drive/command",
        "drive/state",
        "controller_state",
        "driver_status",
    )
}


@pytest.fixture(scope="module")
def merge_run(tmp_path_factory):
    bags = tmp_path_factory.mktemp("bags")
    result = subprocess.run(
        [sys.executable, "-m", "merging_bringup.demo", "--bags", str(bags)],
        capture_output=True,
        text=True,
        timeout=240,
    )
    bag = next(p for p in bags.iterdir() if (p / "metadata.yaml").exists())
    return result, bag


def test_demo_merges_within_tolerance_and_exits_cleanly(merge_run):
    result, bag = merge_run
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "within 0.1 mm / 0.001 deg" in result.stdout
    logs = bag.parent / f"{bag.name}_logs"
    for log in logs.glob("*.log"):
        assert "terminate called" not in log.read_text(), log
    assert (bag / "report.md").exists() and (bag / "forces.png").exists()
    assert_reference_within_limits(read_recording(bag), load_model(default_model_path()))


def test_bag_is_read_by_rosbags_with_every_topic_decodable(merge_run):
    _, bag = merge_run
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["version"] == 9 and metadata["storage_identifier"] == "mcap"
    counts = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    assert set(counts) >= EXPECTED_TOPICS
    listed = {t["topic_metadata"]["name"]: t["message_count"] for t in metadata["topics_with_message_count"]}
    assert all(listed[topic] == count for topic, count in counts.items())


def test_bag_is_read_by_mcap_ros2_and_the_motion_is_right(merge_run):
    _, bag = merge_run
    with next(bag.glob("*.mcap")).open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        assert all(s.encoding == "ros2msg" for s in summary.schemas.values())
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        decoded = sum(1 for _ in reader.iter_decoded_messages())
    assert decoded == summary.statistics.message_count
    recording = read_recording(bag)
    event = executed_plan(recording)
    assert event is not None and event.request.use_measured_pose
    position = np.array(recording.part_position[-1])
    rotation = Rotation.from_quat(recording.part_quaternion[-1])
    assert np.linalg.norm(position) < 1e-4
    assert np.degrees(rotation.magnitude()) < 0.001
    start = seconds(event.plan.start_time)
    align = event.plan.alignment_duration
    times = np.array(recording.force_time)
    steady = (times > start + 0.5) & (times < start + align - 0.5)
    simulated = np.array(recording.axis_force)[steady]
    planned = planned_axis_values(event, times[steady])
    model = load_model(default_model_path())
    static_load = model.part_mass * abs(model.gravity[2]) / 4
    assert np.abs(simulated - planned).max() < 0.02 * static_load


ASYMMETRIC_CELL = Path(__file__).parent / "asymmetric_cell.yaml"


@pytest.fixture(scope="module")
def asymmetric_run(tmp_path_factory):
    bags = tmp_path_factory.mktemp("asymmetric")
    result = subprocess.run(
        [sys.executable, "-m", "merging_bringup.demo", "--bags", str(bags), "--config", str(ASYMMETRIC_CELL)],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return next(p for p in bags.iterdir() if (p / "metadata.yaml").exists())


@pytest.mark.parametrize("run, config", [("merge_run", default_model_path()), ("asymmetric_run", ASYMMETRIC_CELL)])
def test_the_simulated_forces_obey_newton_and_follow_the_plan(request, run, config):
    """From the bag alone: the recorded ball-joint forces are m (a - g) of the recorded part motion within 1 N over
    100 ms (measured 0.15 N on the default cell), and the dynamic part of every recorded axis force follows the
    planned one within 10 % of its peak while the plan accelerates (measured 8.5 %, 1.75 N of 20.6 N), on the
    default cell and on one with every symmetry broken."""
    bag = request.getfixturevalue(run)
    bag = bag[1] if isinstance(bag, tuple) else bag
    recording, model = read_recording(bag), load_model(config)
    assert newton_residual(recording, model) < 1.0
    deviation, peak = dynamic_force_deviation(recording, model)
    assert deviation < 0.1 * peak, (deviation, peak)
