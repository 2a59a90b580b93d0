"""The whole cell in simulation, as `make demo` runs it: separate node processes, a merge from the measured pose,
the bag read back by three independent readers (rosbags, mcap-ros2-support, pymcap-cli doctor), clean exits.
A machine that holds a driver off for longer than the heartbeat timeout stops a merge: see tests/conftest.py."""

import signal
import subprocess
import sys
import time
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
from merging_bringup.report import executed_plan, planned_axis_values, write_report
from merging_core.system_model import default_model_path, load_model
from merging_ros.conversions import seconds
from merging_ros.diagnostics import PERIOD_NS
from tests.bag_checks import (
    LIVE_TOPICS,
    assert_reference_within_limits,
    assert_strict_mcap,
    dynamic_force_deviation,
    newton_residual,
    raw_messages,
    replay_deviation,
)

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
        "ball_joint_wrench",
    )
}
DIAGNOSTICS_GAP = 5  # periods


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


def test_bag_passes_the_strict_mcap_doctor(merge_run):
    assert_strict_mcap(merge_run[1])


def test_the_bag_shows_the_cell_in_3d_and_every_node_reports_its_diagnostics(merge_run):
    """/tf, /tf_static and the markers as rosbags' standard Jazzy types decode them (the definitions and hashes are
    the originals); /tf holds what was measured, at the stamps it was measured; every node reports OK at ~1 Hz."""
    _, bag = merge_run
    model = load_model(default_model_path())
    names = [p.name for p in model.positioners]
    poses, joints, tf, static, markers, diagnostics = {}, {}, [], [], [], {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == "/part/pose":
                poses[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = msg.pose.position
            elif connection.topic.endswith("/joint_states"):
                stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
                joints[(connection.topic.split("/")[1], stamp)] = np.array(msg.position)
            elif connection.topic == "/tf":
                tf += msg.transforms
            elif connection.topic == "/tf_static":
                static += msg.transforms
            elif connection.topic == "/cell/markers":
                markers += msg.markers
            elif connection.topic == "/diagnostics":
                stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                for status in msg.status:
                    diagnostics.setdefault(status.name, []).append((stamp, status.level))
    # every transform stamped after the recorder's first message of its source is that measurement, exactly
    first = {"part": min(poses)} | {name: min(stamp for joint, stamp in joints if joint == name) for name in names}
    # and before its last: a source stopping at shutdown may deliver its last message to the viewer but not to the
    # recorder (asynchronous publishing: its participant is gone between the two sends)
    last = {"part": max(poses)} | {name: max(stamp for joint, stamp in joints if joint == name) for name in names}
    checked = {"part": 0, "tip": 0}
    for t in tf:
        stamp, moved = (t.header.stamp.sec, t.header.stamp.nanosec), t.transform.translation
        translation = np.array([moved.x, moved.y, moved.z])
        assert t.header.frame_id == "world"
        name = t.child_frame_id.removesuffix("_tip")
        if stamp < first[name] or stamp > last[name]:
            continue  # measured before the recorder subscribed to it, or sent as its source stopped
        if name == "part":
            p = poses[stamp]
            np.testing.assert_allclose(translation, [p.x, p.y, p.z], rtol=0, atol=1e-12)
        else:
            expected = model.axis_bases[names.index(name)] + joints[(name, stamp)]
            np.testing.assert_allclose(translation, expected, rtol=0, atol=1e-12)
        checked["part" if name == "part" else "tip"] += 1
    assert checked["part"] > 50 and checked["tip"] > 200, checked
    assert {t.child_frame_id: t.header.frame_id for t in static} == {f"{n}_ball_joint": "part" for n in names}
    for t in static:
        ball = model.positioners[names.index(t.child_frame_id.removesuffix("_ball_joint"))].ball_joint
        np.testing.assert_allclose(
            [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z], ball
        )
    shown = {(m.ns, m.id, m.header.frame_id) for m in markers}
    assert ("part", 0, "part") in shown and all(m.frame_locked for m in markers)
    assert {(ns, frame) for ns, _, frame in shown} >= {("ball_joints", "part")} | {
        ("positioners", f"{n}_tip") for n in names
    }
    components = {"/merging_planner", "/part_sim", *(f"/{n}/axis_driver" for n in names)}
    assert set(diagnostics) >= components, set(diagnostics)
    event = executed_plan(read_recording(bag))
    start = seconds(event.plan.start_time)
    end = start + event.plan.alignment_duration + event.plan.docking_duration + 0.5  # then the cell shuts down
    for name in components:
        during = [(stamp, level) for stamp, level in diagnostics[name] if start <= stamp < end]
        assert during and all(level == 0 for _, level in during), (name, during)
        # reported all along (each second; a gap of DIAGNOSTICS_GAP periods is a node that stopped reporting)
        gaps = np.diff([start, *(stamp for stamp, _ in during), end])
        assert gaps.max() <= DIAGNOSTICS_GAP * PERIOD_NS * 1e-9, (name, gaps.max())
    report = (bag / "report.md").read_text()
    assert "## Diagnostics" in report and all(f"| {name} |" in report for name in components)


def test_each_ball_joint_force_is_recorded_as_a_standard_wrench_stamped(merge_run):
    """rosbags (Jazzy's own geometry_msgs/WrenchStamped) and mcap-ros2 read each positioner's ball_joint_wrench: in
    its ball joint's frame (the part's axes), no torque, the same force as BallJointForces at the same stamp."""
    _, bag = merge_run
    names = [p.name for p in load_model(default_model_path()).positioners]
    world, attitude, wrenches = {}, {}, {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic.endswith("/ball_joint_wrench"):
                assert connection.msgtype == "geometry_msgs/msg/WrenchStamped"
                msg = reader.deserialize(raw, connection.msgtype)
                name = connection.topic.split("/")[1]
                assert msg.header.frame_id == f"{name}_ball_joint"
                assert (msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z) == (0.0, 0.0, 0.0)
                stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
                wrenches[(name, stamp)] = [msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z]
            elif connection.topic in ("/part/ball_joint_forces", "/part/pose"):
                msg = reader.deserialize(raw, connection.msgtype)
                stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
                if connection.topic == "/part/pose":
                    q = msg.pose.orientation
                    attitude[stamp] = Rotation.from_quat([q.x, q.y, q.z, q.w])
                else:
                    world[stamp] = {n: [f.x, f.y, f.z] for n, f in zip(msg.positioners, msg.force, strict=True)}
    assert {name for name, _ in wrenches} == set(names)
    both = [(name, stamp) for name, stamp in wrenches if stamp in world and stamp in attitude]
    assert len(both) > 0.9 * len(wrenches) > 1000
    for name, stamp in both:
        expected = attitude[stamp].inv().apply(world[stamp][name])
        np.testing.assert_allclose(wrenches[(name, stamp)], expected, rtol=0, atol=1e-9)
    with next(bag.glob("*.mcap")).open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [m for _, c, _, m in reader.iter_decoded_messages(topics=["/positioner_1/ball_joint_wrench"])]
    assert len(decoded) == sum(1 for name, _ in wrenches if name == "positioner_1")
    assert decoded[0].header.frame_id == "positioner_1_ball_joint"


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


def test_a_replayed_bag_recorded_again_is_the_same_bag_and_its_report_is_written(merge_run, tmp_path):
    """merging-bag-play at rate 1 while a recorder records: every message of every topic again, byte for byte and in
    its order, spread over the recorded span at rate 1 (within 2 %), and merging-report works on the recording of the
    replay. How precisely each message keeps its time is the replay benchmark's figure
    (tests/benchmarks/bench_replay.py, against a bare sleep loop)."""
    _, bag = merge_run
    recorder = subprocess.Popen(
        ["recorder_node", "--ros-args", "-p", f"bag_root:={tmp_path}", "-p", "run_name:=replay"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert "recording into" in recorder.stdout.readline()
        play = subprocess.run(
            ["merging-bag-play", str(bag), "--delay", "6"], capture_output=True, text=True, timeout=120
        )
        assert play.returncode == 0, play.stdout + play.stderr
        time.sleep(1.0)  # the last messages reach the recorder
    finally:
        recorder.send_signal(signal.SIGINT)
        recorder.wait(20)
    assert recorder.returncode == 0
    original, replayed = raw_messages(bag), raw_messages(tmp_path / "replay")
    topics = set(original) - LIVE_TOPICS
    assert topics >= EXPECTED_TOPICS and set(replayed) - LIVE_TOPICS == topics
    for topic in sorted(topics):
        assert [data for _, data in replayed[topic]] == [data for _, data in original[topic]], topic
    deviation = replay_deviation(original, replayed, topics)
    print(
        f"replay timing: median {np.median(deviation) * 1e3:.2f} ms, 99 % {np.percentile(deviation, 99) * 1e3:.2f} ms"
    )

    def span(messages) -> float:
        times = [t for topic in topics for t, _ in messages[topic]]
        return (max(times) - min(times)) * 1e-9

    assert span(replayed) == pytest.approx(span(original), rel=0.02), (span(replayed), span(original))
    report = write_report(tmp_path / "replay").read_text()
    assert "## Result" in report and "final position error" in report
