"""Read a recorded bag back (mcap + mcap-ros2-support, independent of rclpy) into numpy series, SI units."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import CRCValidationError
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


MCAP_MAGIC = b"\x89MCAP0\r\n"  # the first and last 8 bytes of a complete MCAP file


class BagError(ValueError):
    """A bag the tools cannot read: the file and the problem."""


def mcap_file(bag: Path) -> Path:
    """The bag's MCAP file (bag is its directory or the file); BagError when there is none."""
    bag = Path(bag)
    if not bag.exists():
        raise BagError(f"{bag}: no such bag (a directory with metadata.yaml and an .mcap file, or an .mcap file)")
    if bag.is_file():
        return bag
    files = sorted(bag.glob("*.mcap"))
    if not files:
        raise BagError(f"{bag}: no .mcap file in it")
    return files[0]


def checked_mcap_file(bag: Path, complete: bool = True) -> Path:
    """mcap_file, and that it is an MCAP file (its magic) and, when complete is asked for, one that was closed (the
    magic at its end) whose every record reads back with its CRCs: BagError naming the file and what is wrong."""
    path = mcap_file(bag)
    with path.open("rb") as stream:
        head = stream.read(len(MCAP_MAGIC))
        stream.seek(max(0, path.stat().st_size - len(MCAP_MAGIC)))
        tail = stream.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise BagError(f"{path}: not an MCAP file (it starts with {head!r}, an MCAP file with {MCAP_MAGIC!r})")
    if complete and (tail != MCAP_MAGIC or path.stat().st_size < 2 * len(MCAP_MAGIC)):
        raise BagError(
            f"{path}: truncated, it has no footer (its recorder did not close it): "
            f"merging-bag-recover {path.parent} restores everything up to its last complete chunk"
        )
    if complete:
        try:
            with path.open("rb") as stream:
                for _ in make_reader(stream, validate_crcs=True).iter_messages():
                    pass
        except (McapError, CRCValidationError, EOFError) as error:
            raise BagError(f"{path}: corrupted, unreadable as MCAP ({error})") from None
    return path


def read_recording(bag: Path, namespace: str = "/") -> MergeRecording:
    """The recording of the cell in namespace (its topics are <namespace>/part/pose, ...; others are counted only)."""
    recording = MergeRecording(Path(bag))
    prefix = namespace.rstrip("/") + "/"
    with mcap_file(bag).open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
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
