"""A rosbag2-layout recording written with the ``mcap`` library.

A bag is a directory with ``metadata.yaml`` (rosbag2 version 9, storage
``mcap``) and ``<name>_0.mcap`` (profile ``ros2``, ``ros2msg`` schemas with
the full definitions, ``cdr`` messages, zstd-compressed chunks, summary and
indexes written on close). Messages arrive already serialised (rclpy's raw
subscriptions): nothing here serialises by hand. ``flush`` closes the chunk
in progress, so a killed recorder loses at most what came after the last
flush.
"""
from __future__ import annotations

import dataclasses
import pathlib

import yaml
from mcap.writer import CompressionType, Writer

from .definitions import full_definition

ROSBAG2_VERSION = 9


class _NoAliases(yaml.SafeDumper):
    """Plain YAML without &anchors / *aliases (rosbag2 writes none)."""

    def ignore_aliases(self, data):
        return True


@dataclasses.dataclass
class Topic:
    name: str
    type: str
    qos: list[dict]
    type_hash: str
    channel: int
    count: int = 0


def qos_dict(history: str, depth: int, reliability: str, durability: str) -> dict:
    """One offered QoS profile as rosbag2 (v9) writes it."""
    inf = {"sec": 2147483647, "nsec": 4294967295}
    return {"history": history, "depth": depth, "reliability": reliability, "durability": durability,
            "deadline": inf, "lifespan": inf, "liveliness": "automatic",
            "liveliness_lease_duration": inf, "avoid_ros_namespace_conventions": False}


def _listed_hash(t: Topic) -> str:
    """The type hash metadata.yaml lists. Service event types get none:
    rosbags (0.11) renames pkg/srv/X to pkg/srv/msg/X when it parses ros2msg
    text and then fails its hash check on open; the hash stays in the MCAP
    channel's metadata (topic_type_hash)."""
    return "" if t.type.split("/")[1] == "srv" else t.type_hash


class BagWriter:
    """Write a bag into ``directory`` (created; must not exist or be empty)."""

    def __init__(self, directory: str | pathlib.Path, chunk_size: int = 256 * 1024):
        self.dir = pathlib.Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        if any(self.dir.iterdir()):
            raise FileExistsError(f"{self.dir} is not empty: a bag needs a directory of its own")
        self.file_name = f"{self.dir.name}_0.mcap"
        self._stream = open(self.dir / self.file_name, "wb")
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="coop_record")
        self.topics: dict[str, Topic] = {}
        self._schemas: dict[str, int] = {}
        self.first_ns = self.last_ns = None
        self.closed = False

    def add_topic(self, name: str, msgtype: str, qos: list[dict], type_hash: str = "") -> None:
        """Register a topic (its schema once per type)."""
        if name in self.topics:
            return
        if msgtype not in self._schemas:
            self._schemas[msgtype] = self._writer.register_schema(
                name=msgtype, encoding="ros2msg", data=full_definition(msgtype).encode())
        meta = {"offered_qos_profiles": yaml.dump(qos, Dumper=_NoAliases, sort_keys=False)}
        if type_hash:
            meta["topic_type_hash"] = type_hash
        channel = self._writer.register_channel(topic=name, message_encoding="cdr",
                                                schema_id=self._schemas[msgtype], metadata=meta)
        self.topics[name] = Topic(name, msgtype, qos, type_hash, channel)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Write one serialised (CDR) message of a registered topic."""
        t = self.topics[topic]
        self._writer.add_message(channel_id=t.channel, log_time=log_time_ns, data=bytes(data),
                                 publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
                                 sequence=t.count)
        t.count += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = log_time_ns if self.last_ns is None else max(self.last_ns, log_time_ns)

    def flush(self) -> None:
        """Close the chunk in progress and flush it to the file."""
        self._writer.flush()

    def close(self) -> None:
        """Write the summary and indexes, then metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        self._writer.finish()
        self._stream.close()
        (self.dir / "metadata.yaml").write_text(yaml.dump(self.metadata(), Dumper=_NoAliases, sort_keys=False))

    def metadata(self) -> dict:
        start = self.first_ns or 0
        duration = (self.last_ns - self.first_ns) if self.first_ns is not None else 0
        count = sum(t.count for t in self.topics.values())
        return {"rosbag2_bagfile_information": {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                    "offered_qos_profiles": t.qos,
                                    "type_description_hash": _listed_hash(t)},
                 "message_count": t.count} for t in self.topics.values()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{"path": self.file_name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": {"recorded_by": "coop_record"},
            "ros_distro": "jazzy",
        }}
