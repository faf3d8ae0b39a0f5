"""Reading a recording back with the definitions stored in it (``mcap`` and
``mcap-ros2-support``; no rclpy). A recording is a rosbag2 directory
(metadata.yaml + .mcap) or an .mcap file."""
from __future__ import annotations

import pathlib

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory


class RecordingError(ValueError):
    """A recording that cannot be read: missing, truncated or corrupt."""


def mcap_path(path: str | pathlib.Path) -> pathlib.Path:
    """The .mcap file of a bag directory (from its metadata.yaml) or the file itself."""
    p = pathlib.Path(path)
    if p.is_dir():
        meta = p / "metadata.yaml"
        if meta.is_file():
            try:
                info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
                return p / info["relative_file_paths"][0]
            except (yaml.YAMLError, KeyError, IndexError, TypeError) as e:
                raise RecordingError(f"{meta}: not a rosbag2 metadata file ({e})") from None
        files = sorted(p.glob("*.mcap"))
        if not files:
            raise RecordingError(f"{p}: no metadata.yaml and no .mcap file")
        return files[0]
    if not p.is_file():
        raise RecordingError(f"{p}: no such recording")
    return p


MAGIC = b"\x89MCAP0\r\n"


def is_complete(path) -> bool:
    """True if the .mcap file ends with its closing magic (closed cleanly)."""
    f = mcap_path(path)
    with open(f, "rb") as stream:
        stream.seek(0, 2)
        if stream.tell() < 2 * len(MAGIC):
            return False
        stream.seek(-len(MAGIC), 2)
        return stream.read() == MAGIC


def _damaged(f, e):
    return RecordingError(f"{f}: damaged or not an MCAP recording ({type(e).__name__}: {e}); a recording "
                          "cut short (recorder killed) can be read with recover=True or repaired with "
                          "`mcap recover` (the mcap CLI)")


def raw_messages(path, topics: set[str] | None = None, recover: bool = False):
    """(topic, type, log_time_ns, cdr bytes, qos yaml) of every message. A
    complete file is read through its index in log-time order; with
    ``recover`` a file cut short (no summary) is read from the start, in
    write order, up to its last complete chunk. Raises RecordingError when
    the file is damaged (or cut short and not ``recover``)."""
    f = mcap_path(path)
    complete = is_complete(f)
    if not complete and not recover:
        raise _damaged(f, EOFError("no closing magic: the file is cut short"))
    try:
        with open(f, "rb") as stream:
            if complete:
                for schema, channel, msg in make_reader(stream).iter_messages(
                        topics=list(topics) if topics else None, log_time_order=True):
                    yield (channel.topic, schema.name if schema else "", msg.log_time, msg.data,
                           channel.metadata.get("offered_qos_profiles", ""))
            else:
                yield from _recovered(stream, topics)
    except (McapError, EOFError, ValueError, OSError, KeyError) as e:
        raise _damaged(f, e) from None


def _recovered(stream, topics):
    """The messages of a file cut short, record by record up to the cut."""
    schemas, channels = {}, {}
    records = StreamReader(stream, skip_magic=False).records
    while True:
        try:
            r = next(records)
        except (StopIteration, McapError, EOFError, ValueError):
            return                              # the cut: everything before it has been read
        if isinstance(r, Schema):
            schemas[r.id] = r
        elif isinstance(r, Channel):
            channels[r.id] = r
        elif isinstance(r, Message) and r.channel_id in channels:
            ch = channels[r.channel_id]
            if topics and ch.topic not in topics:
                continue
            sc = schemas.get(ch.schema_id)
            yield (ch.topic, sc.name if sc else "", r.log_time, r.data, ch.metadata.get("offered_qos_profiles", ""))


def decoded(path, topics: set[str]):
    """(topic, log_time_ns, message object) of the given topics (complete files only)."""
    f = mcap_path(path)
    if not is_complete(f):
        raise _damaged(f, EOFError("no closing magic: the file is cut short"))
    try:
        with open(f, "rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for _, channel, msg, obj in reader.iter_decoded_messages(topics=list(topics), log_time_order=True):
                yield channel.topic, msg.log_time, obj
    except (McapError, EOFError, ValueError, OSError, KeyError) as e:
        raise _damaged(f, e) from None
