"""merging-bag-recover: make a bag whose recorder was killed readable again.

A killed recorder leaves an MCAP file without its summary and footer. Everything up to the last complete chunk is
read back record by record, written into a complete MCAP file, and metadata.yaml is rebuilt. The original is kept
as <file>.mcap.truncated.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from .bag_reader import BagError, checked_mcap_file
from .bag_writer import BagWriter


def recover(bag: Path) -> tuple[Path, int]:
    """Rewrite bag/<name>_0.mcap from its readable records; returns (bag, messages kept)."""
    bag = Path(bag)
    source = bag / f"{bag.name}_0.mcap"
    truncated = source.with_suffix(".mcap.truncated")
    source.rename(truncated)
    (bag / "metadata.yaml").unlink(missing_ok=True)
    staging = bag.with_name(bag.name + ".recovering")
    writer = BagWriter(staging)
    schemas, channels, kept = {}, {}, 0
    with truncated.open("rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.id not in channels:
                    schema = schemas[record.schema_id]
                    qos = yaml.safe_load(record.metadata.get("offered_qos_profiles", "[]")) or []
                    writer.add_topic(
                        record.topic, schema.name, qos, record.metadata.get("topic_type_hash", ""), schema.data
                    )
                    channels[record.id] = record.topic
                elif isinstance(record, Message) and record.channel_id in channels:
                    writer.write(channels[record.channel_id], record.data, record.log_time, record.publish_time)
                    kept += 1
        except (McapError, EOFError, ValueError, KeyError, OSError):
            pass  # the truncated (or corrupted) tail: stop at the last complete record whose CRC checks
    writer.close()
    (staging / f"{staging.name}_0.mcap").rename(source)
    metadata = yaml.safe_load((staging / "metadata.yaml").read_text())
    information = metadata["rosbag2_bagfile_information"]
    information["relative_file_paths"] = [source.name]
    information["files"][0]["path"] = source.name
    (bag / "metadata.yaml").write_text(yaml.safe_dump(metadata, sort_keys=False))
    (staging / "metadata.yaml").unlink()
    staging.rmdir()
    return bag, kept


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="merging-bag-recover", description=__doc__)
    parser.add_argument("bag", type=Path, help="bag directory whose recorder was killed")
    args = parser.parse_args(argv)
    source = args.bag / f"{args.bag.name}_0.mcap"
    try:
        if not source.exists():
            raise BagError(f"{args.bag}: no {source.name} in it (a bag directory its recorder wrote)")
        checked_mcap_file(source, complete=False)
    except BagError as error:
        print(f"merging-bag-recover: {error}; nothing written", file=sys.stderr)
        return 2
    bag, kept = recover(args.bag)
    print(f"recovered {kept} messages into {bag} (original kept as .mcap.truncated)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
