"""A rosbag2-compatible bag directory: <run>/<run>_0.mcap plus a version 9 metadata.yaml (Jazzy).

MCAP profile ros2, schemas ros2msg built as rosbag2 builds them, message encoding cdr with the wire bytes as
received, channel metadata offered_qos_profiles and topic_type_hash, sequence numbers per channel, and the rosbag2
metadata record at close. The summary indexes chunks and metadata only: a bag holds no attachments, and a summary
offset to an empty group is an error for strict readers (pymcap-cli doctor: SUMMARY_OFFSET_WITHOUT_GROUP).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.writer import CompressionType, IndexType, Writer

from .message_definitions import schema_text

INFINITE = {"sec": 9223372036, "nsec": 854775807}
VERSION = 9
CHUNK_SIZE = 64 * 1024  # bytes: small chunks lose little when the recorder is killed
INDEXES = IndexType.MESSAGE | IndexType.CHUNK | IndexType.METADATA


@dataclass
class TopicRecord:
    name: str
    type: str
    qos_profiles: list[dict]
    type_hash: str
    definition: bytes
    channel_id: int | None = None  # registered with the first message
    message_count: int = 0


@dataclass
class BagWriter:
    """Write messages as they arrive; close() completes the MCAP summary and writes metadata.yaml."""

    directory: Path
    topics: dict[str, TopicRecord] = field(default_factory=dict)
    _schemas: dict[str, int] = field(default_factory=dict)
    start_time: int | None = None
    end_time: int = 0

    def __post_init__(self):
        self.directory = Path(self.directory)
        self.directory.mkdir(parents=True, exist_ok=False)
        self.file_name = f"{self.directory.name}_0.mcap"
        self._stream = (self.directory / self.file_name).open("wb")
        self._writer: Writer | None = None  # started with the first message, or at close

    def _start(self, empty: bool) -> Writer:
        """The MCAP writer; for a bag without messages one whose summary has no empty groups (no chunks, no
        schemas, no channels), which strict readers require."""
        if empty:
            options = {"index_types": IndexType.METADATA, "repeat_schemas": False, "repeat_channels": False}
        else:
            options = {"index_types": INDEXES}
        self._writer = Writer(self._stream, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE, **options)
        self._writer.start(profile="ros2", library="merging_bringup recorder")
        return self._writer

    def add_topic(
        self, name: str, type_name: str, qos_profiles: list[dict], type_hash: str, definition: bytes | None = None
    ) -> None:
        """definition: the ros2msg schema text; built from the installed .msg files when not given. The topic
        enters the MCAP with its first message (a channel without one would be in the summary only, which strict
        readers refuse) and metadata.yaml in any case."""
        self.topics[name] = TopicRecord(
            name, type_name, qos_profiles, type_hash, definition or schema_text(type_name).encode()
        )

    def _register(self, record: TopicRecord) -> int:
        if self._writer is None:
            self._start(empty=False)
        if record.type not in self._schemas:
            self._schemas[record.type] = self._writer.register_schema(
                name=record.type, encoding="ros2msg", data=record.definition
            )
        record.channel_id = self._writer.register_channel(
            topic=record.name,
            message_encoding="cdr",
            schema_id=self._schemas[record.type],
            metadata={
                "offered_qos_profiles": yaml.safe_dump(record.qos_profiles, sort_keys=False),
                "topic_type_hash": record.type_hash,
            },
        )
        return record.channel_id

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """data: CDR bytes with the encapsulation header; times in ns since the epoch (never 0)."""
        record = self.topics[topic]
        channel_id = self._register(record) if record.channel_id is None else record.channel_id
        self._writer.add_message(
            channel_id, log_time=log_time, data=data, publish_time=publish_time, sequence=record.message_count
        )
        self._stream.flush()  # a finished chunk goes to disk at once: a killed recorder loses only the open chunk
        record.message_count += 1
        self.start_time = log_time if self.start_time is None else min(self.start_time, log_time)
        self.end_time = max(self.end_time, log_time)

    def metadata(self) -> dict:
        start = self.start_time or 0
        duration = max(0, self.end_time - start)
        count = sum(record.message_count for record in self.topics.values())
        return {
            "version": VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "message_count": record.message_count,
                    "topic_metadata": {
                        "name": record.name,
                        "type": record.type,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": record.qos_profiles,
                        "type_description_hash": record.type_hash,
                    },
                }
                for record in self.topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [
                {
                    "path": self.file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": {},
            "ros_distro": "jazzy",
        }

    def close(self) -> Path:
        metadata = self.metadata()
        if self._writer is None:
            self._start(empty=True)
        self._writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(metadata, sort_keys=False)})
        self._writer.finish()
        self._stream.close()
        (self.directory / "metadata.yaml").write_text(
            yaml.safe_dump({"rosbag2_bagfile_information": metadata}, sort_keys=False)
        )
        return self.directory


def qos_to_dict(qos) -> dict:
    """rosbag2 v9 QoS map of an rclpy QoSProfile."""

    def duration(value) -> dict:
        nanoseconds = value.nanoseconds
        if nanoseconds <= 0 or nanoseconds >= 9223372036854775807:
            return dict(INFINITE)
        return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}

    return {
        "history": qos.history.name.lower(),
        "depth": int(qos.depth),
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": duration(qos.deadline),
        "lifespan": duration(qos.lifespan),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": duration(qos.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions),
    }
