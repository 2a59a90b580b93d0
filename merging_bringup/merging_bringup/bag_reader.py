"""Read a recorded bag back (mcap + mcap-ros2-support, independent of rclpy) into numpy series, SI units."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from merging_ros.conversions import seconds
from merging_ros.diagnostics import level_value
from merging_ros.topics import (
    ALIGNMENT_ITERATIONS_TOPIC,
    BALL_JOINT_FORCES_TOPIC,
    CONTROLLER_STATE_TOPIC,
    DIAGNOSTICS_TOPIC,
    DRIVE_COMMAND_TOPIC,
    DRIVER_STATUS_TOPIC,
    JOINT_STATES_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    PLAN_EVENTS_TOPIC,
)

FOLLOWING = 1  # DriverStatus.FOLLOWING; the decoded messages do not carry the constants


@dataclass
class MergeRecording:
    """Series keyed by topic; times in s since the epoch from the message headers."""

    path: Path
    message_counts: dict[str, int] = field(default_factory=dict)
    part_time: list = field(default_factory=list)
    part_position: list = field(default_factory=list)
    part_quaternion: list = field(default_factory=list)
    force_time: list = field(default_factory=list)
    axis_force: list = field(default_factory=list)
    joint_force_sum: list = field(default_factory=list)  # (3,) N per message: the sum of the four ball-joint forces
    internal_force: list = field(default_factory=list)
    joint_time: dict[str, list] = field(default_factory=dict)
    joint_position: dict[str, list] = field(default_factory=dict)
    joint_velocity: dict[str, list] = field(default_factory=dict)
    plan_events: list = field(default_factory=list)
    path_stops: list = field(default_factory=list)  # (ramp start s, origin, reason) of stops with a ramp
    sequences: dict[str, list] = field(default_factory=dict)
    following_silence: dict[str, list] = field(default_factory=dict)  # positioner -> longest silences s, following
    authority_lead: dict[str, list] = field(default_factory=dict)  # positioner -> s from each grant to its ramp
    # positioner -> controller_state references: stamps in integer ns (exact differences), velocities, accelerations
    reference_time_ns: dict[str, list] = field(default_factory=dict)
    reference_velocity: dict[str, list] = field(default_factory=dict)
    reference_acceleration: dict[str, list] = field(default_factory=dict)
    # component (DiagnosticStatus.name) -> (stamp s, level, message, hardware_id) of each status it published
    diagnostics: dict[str, list] = field(default_factory=dict)
    alignment_iterations: list = field(default_factory=list)  # AlignmentIteration of each move of a measured merge


def mcap_file(bag: Path) -> Path:
    bag = Path(bag)
    return bag if bag.suffix == ".mcap" else next(iter(sorted(bag.glob("*.mcap"))))


def read_recording(bag: Path, namespace: str = "/") -> MergeRecording:
    """The recording of the cell in namespace (its topics are <namespace>/part/pose, ...; others are counted only)."""
    recording = MergeRecording(Path(bag))
    prefix = namespace.rstrip("/") + "/"
    with mcap_file(bag).open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            topic = channel.topic
            recording.message_counts[topic] = recording.message_counts.get(topic, 0) + 1
            if not topic.startswith(prefix):
                continue
            relative = topic[len(prefix) :]
            name, _, leaf = relative.partition("/")  # a positioner's name and its topic (e.g. drive/command)
            if relative == PART_POSE_TOPIC:
                recording.part_time.append(seconds(msg.header.stamp))
                p, q = msg.pose.position, msg.pose.orientation
                recording.part_position.append([p.x, p.y, p.z])
                recording.part_quaternion.append([q.x, q.y, q.z, q.w])
            elif relative == BALL_JOINT_FORCES_TOPIC:
                recording.force_time.append(seconds(msg.header.stamp))
                recording.axis_force.append(list(msg.axis_force))
                recording.joint_force_sum.append([sum(getattr(f, c) for f in msg.force) for c in "xyz"])
                recording.internal_force.append(list(msg.internal_force))
            elif leaf == JOINT_STATES_TOPIC:
                recording.joint_time.setdefault(name, []).append(seconds(msg.header.stamp))
                recording.joint_position.setdefault(name, []).append(list(msg.position))
                recording.joint_velocity.setdefault(name, []).append(list(msg.velocity))
            elif leaf == CONTROLLER_STATE_TOPIC:
                stamp = msg.header.stamp
                recording.reference_time_ns.setdefault(name, []).append(stamp.sec * 1_000_000_000 + stamp.nanosec)
                recording.reference_velocity.setdefault(name, []).append(list(msg.reference.velocities))
                recording.reference_acceleration.setdefault(name, []).append(list(msg.reference.accelerations))
            elif relative == PLAN_EVENTS_TOPIC:
                recording.plan_events.append(msg)
            elif relative == ALIGNMENT_ITERATIONS_TOPIC:
                recording.alignment_iterations.append(msg)
            elif relative == PATH_STOP_TOPIC and msg.path_deceleration > 0.0:  # requests are not stops
                recording.path_stops.append((seconds(msg.header.stamp), msg.origin, msg.reason))
            elif leaf == DRIVE_COMMAND_TOPIC and msg.path_deceleration > 0.0 and not msg.stopping:
                lead = seconds(msg.ramp_start) - seconds(msg.header.stamp)
                recording.authority_lead.setdefault(name, []).append(lead)
            elif relative == DIAGNOSTICS_TOPIC:
                for status in msg.status:
                    entry = (seconds(msg.header.stamp), level_value(status.level), status.message, status.hardware_id)
                    recording.diagnostics.setdefault(status.name, []).append(entry)
            elif leaf == DRIVER_STATUS_TOPIC and msg.state == FOLLOWING:
                recording.following_silence.setdefault(msg.positioner, []).append(msg.longest_silence)
            if relative == BALL_JOINT_FORCES_TOPIC or leaf in (DRIVER_STATUS_TOPIC, DRIVE_COMMAND_TOPIC):
                recording.sequences.setdefault(topic, []).append(msg.sequence)
    return recording
