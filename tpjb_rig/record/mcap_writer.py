"""MCAP written the rosbag2 (Jazzy) way: profile ros2, ros2msg full-text schemas, cdr channels with QoS metadata.

Follows ros2-stack.md Sec 3.1/3.3: the schema text is built like rosbag2's LocalMessageDefinitionSource, channels
carry `offered_qos_profiles` (metadata v9 YAML) and `topic_type_hash`, and a complete `rosbag2` metadata record
(serialized BagMetadata v9) is written at close. No rclpy import: readable from any Python.
"""
from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

import yaml
from mcap.writer import CompressionType, IndexType, Writer

PRIMITIVE_TYPES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                             "int32", "uint32", "int64", "uint64", "string", "wstring", "time", "duration"})
# the field type at the start of a line, optionally followed by an array suffix (rosbag2's MSG_FIELD_TYPE_REGEX)
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
DELIMITER = "=" * 80
LIBRARY = "tpjb-rig recorder (mcap-python)"


class MessageDefinitionMissing(LookupError):
    """No .msg file for a type under any ament prefix."""


def ament_prefixes() -> list[Path]:
    """AMENT_PREFIX_PATH entries, then this interpreter's prefix (where the wheels install share/)."""
    paths = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return paths + [Path(sys.prefix)]


def msg_file(pkg: str, name: str) -> Path:
    """<prefix>/share/<pkg>/msg/<name>.msg of the first prefix that has it."""
    for prefix in ament_prefixes():
        path = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path
    raise MessageDefinitionMissing(f"{pkg}/msg/{name}.msg not found under {', '.join(map(str, ament_prefixes()))}")


def split_type(type_name: str, package_context: str = "") -> tuple[str, str]:
    """('pkg', 'Type') of 'pkg/msg/Type', 'pkg/Type' or a bare 'Type' of the current package."""
    parts = type_name.split("/")
    if len(parts) == 1:
        return package_context, parts[0]
    return parts[0], parts[-1]


def msg_dependencies(text: str, package_context: str) -> list[str]:
    """Sorted set of the non-primitive field types of a .msg text, as 'pkg/Type' (rosbag2 parse_msg_dependencies)."""
    deps = set()
    for m in FIELD_TYPE.finditer(text):
        token = m.group(1)
        if token in PRIMITIVE_TYPES:
            continue
        pkg, name = split_type(token, package_context)
        deps.add(f"{pkg}/{name}" if "/" not in token else token)
    return sorted(deps)


def message_definition(type_name: str) -> str:
    """rosbag2 full text: the root .msg, then depth-first each unseen dependency after an 80-'=' line and 'MSG: pkg/Type'."""
    seen: set[str] = set()

    def expand(pkg: str, name: str) -> str:
        text = msg_file(pkg, name).read_text()
        out = text
        for dep in msg_dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                dpkg, dname = split_type(dep, pkg)
                out += f"\n{DELIMITER}\nMSG: {dep}\n" + expand(dpkg, dname)
        return out

    return expand(*split_type(type_name))


def qos_yaml(entries: list[dict]) -> str:
    """offered_qos_profiles channel value: YAML list of v9 QoS mappings (enum names as strings)."""
    return yaml.safe_dump(entries, sort_keys=False, default_flow_style=False) if entries else ""


CHUNK_SPAN_NS = 250_000_000    # a chunk holds at most 0.25 s of log (= sim) time: what a kill -9 can lose
CHUNK_MAX_BYTES = 4 << 20      # and at most 4 MiB uncompressed (bounds the recorder's memory at high rates)


def bag_metadata(file_name: str, topics: list[dict], t_min: int | None, t_max: int | None) -> dict:
    """The complete BagMetadata (v9) of one file, as rosbag2 serialises it (without the wrapper key).

    `topics`: [{name, type, qos (offered_qos_profiles entries), hash, count}] in channel order.
    """
    start = t_min or 0
    duration = (t_max - t_min) if t_min is not None and t_max is not None else 0
    count = sum(t["count"] for t in topics)
    return {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t["name"], "type": t["type"], "serialization_format": "cdr",
                                "offered_qos_profiles": t["qos"], "type_description_hash": t["hash"]},
             "message_count": t["count"]}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": None,
        "ros_distro": "jazzy",
    }


def bag_metadata_record(metadata: dict) -> dict[str, str]:
    """The `rosbag2` metadata record's content: {serialized_metadata: YAML of the BagMetadata}."""
    return {"serialized_metadata": yaml.safe_dump(metadata, sort_keys=False, default_flow_style=False)}


class WholeWriteFile:
    """Unbuffered output file whose write() writes everything or raises (mcap's Writer ignores short writes).

    Nothing is held in a user-space buffer, so a kill -9 loses only what the mcap Writer itself holds (the open
    chunk); `good_offset` is the end of the last fully written chunk group, where the file can be cut back to.
    """

    def __init__(self, path: Path):
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self.offset = 0
        self.good_offset = 0

    def write(self, data) -> int:
        view = memoryview(data).cast("B")
        while view.nbytes:
            n = os.write(self.fd, view)      # OSError (ENOSPC, EIO, ...) propagates; a short write continues
            self.offset += n
            view = view[n:]
        return len(data)

    def tell(self) -> int:
        return self.offset

    def flush(self) -> None:
        pass

    def mark_good(self) -> None:
        self.good_offset = self.offset

    def cut_back(self) -> None:
        """Drop a half-written chunk (frees its space on a full disk)."""
        os.ftruncate(self.fd, self.good_offset)
        self.offset = self.good_offset

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


class Rosbag2McapWriter:
    """One bare .mcap file, chunked, with schemas/channels registered on first use and rosbag2 metadata at close."""

    def __init__(self, path: str | Path, compression: str = "zstd"):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = WholeWriteFile(self.path)
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        self._writer = Writer(self._file, compression=comp, chunk_size=CHUNK_MAX_BYTES,
                              index_types=IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA)
        self._writer.start(profile="ros2", library=LIBRARY)
        self._file.mark_good()
        self.chunk_start_ns: int | None = None       # log time of the open chunk's first message
        self.chunk_opened_wall: float | None = None  # monotonic time of the open chunk's first message
        self.chunks_written = 0
        self.chunk_messages = 0                      # messages in the open chunk
        self.chunk_end_ns: int | None = None         # newest log time in the open chunk
        self._schemas: dict[str, int] = {}
        self.channels: dict[str, dict] = {}   # topic -> {id, type, qos, hash, count, sequence}
        self.t_min: int | None = None
        self.t_max: int | None = None
        self.closed = False
        self.metadata: dict[str, dict[str, str]] = {}   # name -> {key: text}: written at close, before rosbag2

    def add_channel(self, topic: str, type_name: str, qos_entries: list[dict] | None = None,
                    type_hash: str = "") -> int:
        """Register the topic's schema (once per type) and cdr channel; returns the channel id."""
        if topic in self.channels:
            return self.channels[topic]["id"]
        if type_name not in self._schemas:
            text = message_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(type_name, "ros2msg", text.encode())
        metadata = {"offered_qos_profiles": qos_yaml(qos_entries or []), "topic_type_hash": type_hash}
        cid = self._writer.register_channel(topic, "cdr", self._schemas[type_name], metadata=metadata)
        self.channels[topic] = {"id": cid, "type": type_name, "qos": list(qos_entries or []), "hash": type_hash,
                                "count": 0}
        return cid

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """One CDR message on a registered topic; sequence = per-channel count."""
        ch = self.channels[topic]
        if self.chunk_start_ns is not None and log_time_ns - self.chunk_start_ns >= CHUNK_SPAN_NS:
            self.flush_chunk()
        if self.chunk_start_ns is None:
            self.chunk_start_ns, self.chunk_opened_wall = int(log_time_ns), time.monotonic()
        self.chunk_messages += 1
        self.chunk_end_ns = max(int(log_time_ns), self.chunk_end_ns or 0)
        ch["count"] += 1
        before = self._file.offset
        self._writer.add_message(ch["id"], log_time=int(log_time_ns), data=data,
                                 publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                                 sequence=ch["count"])
        if self._file.offset != before:     # the byte cap closed the chunk (this message included)
            self._file.mark_good()
            self.chunks_written += 1
            self.chunk_start_ns = self.chunk_opened_wall = self.chunk_end_ns = None
            self.chunk_messages = 0
        self.t_min = log_time_ns if self.t_min is None else min(self.t_min, log_time_ns)
        self.t_max = log_time_ns if self.t_max is None else max(self.t_max, log_time_ns)

    def flush_chunk(self) -> None:
        """Write the open chunk and its message indexes now (the recorder also calls this on a wall-time timer)."""
        self._writer.flush()
        self._file.mark_good()
        if self.chunk_start_ns is not None:
            self.chunks_written += 1
        self.chunk_start_ns = self.chunk_opened_wall = self.chunk_end_ns = None
        self.chunk_messages = 0

    def open_chunk(self) -> dict:
        """What the open (not yet written) chunk holds: messages and log-time span, s."""
        return {"messages": self.chunk_messages,
                "first_s": self.chunk_start_ns * 1e-9 if self.chunk_start_ns is not None else None,
                "last_s": self.chunk_end_ns * 1e-9 if self.chunk_end_ns is not None else None}

    def chunk_age(self) -> float:
        """Wall seconds since the open chunk got its first message (0 when none is open)."""
        return time.monotonic() - self.chunk_opened_wall if self.chunk_opened_wall is not None else 0.0

    def bag_metadata(self) -> dict:
        """The complete BagMetadata (v9) of this file, as rosbag2 serialises it (without the wrapper key)."""
        topics = [{"name": topic, "type": ch["type"], "qos": ch["qos"], "hash": ch["hash"], "count": ch["count"]}
                  for topic, ch in self.channels.items()]
        return bag_metadata(self.path.name, topics, self.t_min, self.t_max)

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary (statistics, indexes) and the footer."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.flush()   # every chunk before the metadata record: a file cut during close keeps them
            for name, record in self.metadata.items():
                self._writer.add_metadata(name, {str(k): str(v) for k, v in record.items()})
            self._writer.add_metadata("rosbag2", bag_metadata_record(self.bag_metadata()))
            self._writer.finish()
        finally:
            self._file.close()

    def abort(self) -> None:
        """After a failed write (e.g. ENOSPC): cut the file back to its last complete chunk and close it, unfinished.

        The file then ends at a chunk boundary; `mcap_recover.recover` adds the summary and footer.
        """
        if self.closed:
            return
        self.closed = True
        try:
            self._file.cut_back()
        finally:
            self._file.close()

    def __enter__(self) -> "Rosbag2McapWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
