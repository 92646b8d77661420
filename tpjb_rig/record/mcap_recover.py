"""Recover an MCAP that was never finished (recorder killed, disk full): a valid indexed file with every complete
message, its schemas and channels, and the statistics, chunk/metadata indexes and `rosbag2` record rebuilt.

Kept as is: the bytes up to the last complete, CRC-checked chunk (and its message indexes). The complete messages
of a half-written trailing chunk are salvaged into a new chunk. Appended: metadata, DataEnd, the summary section,
the footer (MCAP spec, mcap.dev/spec). In place, only the unreadable tail is rewritten, so a full disk suffices.
"""
from __future__ import annotations

import errno
import io
import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Message, MessageIndex, Metadata,
                          MetadataIndex, Schema, Statistics, SummaryOffset)

from ..errors import RecordingError
from .mcap_writer import LIBRARY, bag_metadata, bag_metadata_record

MAGIC = b"\x89MCAP0\r\n"
RECORD_HEAD = struct.Struct("<BQ")
SUMMARY_OPCODES = {Opcode.DATA_END, Opcode.FOOTER, Opcode.CHUNK_INDEX, Opcode.STATISTICS, Opcode.SUMMARY_OFFSET,
                   Opcode.METADATA_INDEX, Opcode.ATTACHMENT_INDEX}


@dataclass
class ChunkGroup:
    """One chunk of the data section: where it is, what it holds, the message indexes that follow it."""

    offset: int
    length: int                                   # of the whole record, opcode and length included
    record: Chunk
    counts: dict[int, int]                        # channel id -> messages
    entries: dict[int, list[tuple[int, int]]]     # channel id -> [(log_time, offset in the uncompressed records)]
    index_offsets: dict[int, int] = field(default_factory=dict)
    index_end: int = 0                            # end of its last message index record (0: none read)

    @property
    def indexed(self) -> bool:
        """Every channel of the chunk has its message index record in the file."""
        return set(self.index_offsets) == set(self.entries)


@dataclass
class Scan:
    """What the data section of a file holds, up to its first unreadable byte."""

    size: int
    header: Header | None = None
    header_end: int = 0
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunks: list[ChunkGroup] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)   # other than rosbag2 (that one is rebuilt)
    salvage: list[Message] = field(default_factory=list)     # complete messages of a half-written chunk
    salvage_defs: list = field(default_factory=list)         # schemas/channels first defined in that chunk
    stop: str = ""                                           # why the scan ended
    finished: bool = False                                   # a summary section or footer was reached


def parse_records(data: bytes):
    """(opcode, body, offset) of each complete record in `data`; stops at a truncated one."""
    pos = 0
    while pos + RECORD_HEAD.size <= len(data):
        op, length = RECORD_HEAD.unpack_from(data, pos)
        end = pos + RECORD_HEAD.size + length
        if end > len(data):
            return
        yield op, data[pos + RECORD_HEAD.size:end], pos
        pos = end


def stream_of(body: bytes) -> ReadDataStream:
    return ReadDataStream(io.BytesIO(body))


def decompress(chunk: Chunk) -> bytes:
    """The chunk's records; ValueError if they do not decompress to the announced size and CRC."""
    if chunk.compression == "zstd":
        import zstandard
        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame
        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise ValueError(f"unknown chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError(f"chunk decompresses to {len(data)} bytes, not {chunk.uncompressed_size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("chunk CRC mismatch")
    return data


def read_inner(records: bytes, scan: Scan, strict: bool):
    """Schemas and channels into `scan`; returns the chunk's messages as (record offset, Message)."""
    messages, defs, end = [], [], 0
    for op, body, pos in parse_records(records):
        if op == Opcode.SCHEMA:
            schema = Schema.read(stream_of(body))
            if schema.id not in scan.schemas:
                defs.append(schema)
            scan.schemas[schema.id] = schema
        elif op == Opcode.CHANNEL:
            channel = Channel.read(stream_of(body))
            if channel.id not in scan.channels:
                defs.append(channel)
            scan.channels[channel.id] = channel
        elif op == Opcode.MESSAGE:
            msg = Message.read(stream_of(body), len(body))
            if msg.channel_id not in scan.channels:
                raise ValueError(f"message on undefined channel {msg.channel_id}")
            messages.append((pos, msg))
        end = pos + RECORD_HEAD.size + len(body)
    if strict and end != len(records):
        raise ValueError("chunk records end in the middle of a record")
    return messages, defs


def add_chunk(scan: Scan, offset: int, length: int, body: bytes) -> None:
    """A complete chunk record: checked, its inner records read; ValueError if it is corrupt."""
    chunk = Chunk.read(stream_of(body))
    messages, _defs = read_inner(decompress(chunk), scan, strict=True)
    counts: dict[int, int] = {}
    entries: dict[int, list] = {}
    for pos, msg in messages:
        counts[msg.channel_id] = counts.get(msg.channel_id, 0) + 1
        entries.setdefault(msg.channel_id, []).append((msg.log_time, pos))
    scan.chunks.append(ChunkGroup(offset, length, chunk, counts, entries))


def salvage_chunk(scan: Scan, partial: bytes) -> None:
    """The complete messages at the start of a truncated chunk record (zstd or uncompressed chunks)."""
    try:
        head = stream_of(partial)
        for _ in range(3):
            head.read8()
        head.read4()
        compression = head.read_prefixed_string()
        head.read8()
        data = partial[head.count:]
        if compression == "zstd":
            import zstandard
            records = zstandard.ZstdDecompressor().decompressobj().decompress(data)
        elif compression == "":
            records = data
        else:
            return
        messages, defs = read_inner(records, scan, strict=False)
    except Exception:  # noqa: BLE001 - a damaged tail yields what it can, never an error
        return
    scan.salvage = [m for _pos, m in messages]
    scan.salvage_defs = defs


def scan_file(path: Path) -> Scan:
    """Read the data section record by record until the end, a summary, or the first damaged record."""
    size = path.stat().st_size
    scan = Scan(size=size)
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise RecordingError(f"{path}: not an MCAP file (no MCAP magic at the start)")
        pos = len(MAGIC)
        after_metadata = False
        while True:
            head = f.read(RECORD_HEAD.size)
            if len(head) < RECORD_HEAD.size:
                scan.stop = "end of file" if not head else "file ends inside a record header"
                break
            op, length = RECORD_HEAD.unpack(head)
            end = pos + RECORD_HEAD.size + length
            if end > size:
                scan.stop = f"file ends inside a {opcode_name(op)} record at byte {pos}"
                if op == Opcode.CHUNK and not after_metadata and length < 1 << 40:
                    salvage_chunk(scan, f.read())
                break
            body = f.read(length)
            if op in SUMMARY_OPCODES:
                scan.finished, scan.stop = True, f"{opcode_name(op)} record (the data section is complete)"
                break
            try:
                if op == Opcode.HEADER and scan.header is None:
                    scan.header, scan.header_end = Header.read(stream_of(body)), end
                elif after_metadata and op in (Opcode.CHUNK, Opcode.MESSAGE):
                    scan.stop = f"{opcode_name(op)} after a metadata record (not kept)"
                    break
                elif op == Opcode.CHUNK:
                    add_chunk(scan, pos, end - pos, body)
                elif op == Opcode.MESSAGE_INDEX and scan.chunks:
                    group = scan.chunks[-1]
                    index = MessageIndex.read(stream_of(body))
                    group.index_offsets[index.channel_id] = pos
                    group.index_end = end
                elif op == Opcode.METADATA:
                    meta = Metadata.read(stream_of(body))
                    after_metadata = True
                    if meta.name != "rosbag2":
                        scan.metadata.append(meta)
                elif op in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE):
                    scan.stop = f"{opcode_name(op)} record outside a chunk at byte {pos} (not supported)"
                    break
            except (ValueError, KeyError, struct.error, UnicodeDecodeError) as exc:
                scan.stop = f"damaged {opcode_name(op)} record at byte {pos}: {exc}"
                break
            pos = end
    return scan


def opcode_name(op: int) -> str:
    try:
        return Opcode(op).name.lower()
    except ValueError:
        return f"unknown (0x{op:02x})"


def is_complete(path: Path) -> bool:
    """True if the file already has a footer and a summary with statistics (nothing to recover)."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            f.seek(-len(MAGIC), os.SEEK_END)
            if f.read() != MAGIC:
                return False
            f.seek(0)
            summary = make_reader(f).get_summary()
            return summary is not None and summary.statistics is not None
    except Exception:  # noqa: BLE001 - any reader error means: not complete
        return False


def kept_end(scan: Scan) -> int:
    """Where the kept prefix of the file ends: after the last chunk's indexes if they are all there."""
    if not scan.chunks:
        return scan.header_end or len(MAGIC)
    last = scan.chunks[-1]
    return last.index_end if (last.indexed and last.index_end) else last.offset + last.length


def write_index(rb: RecordBuilder, base: int, group_entries: dict[int, list]) -> tuple[dict[int, int], int]:
    """Message index records (one per channel) at file offset base + rb.count; returns (offsets, length)."""
    start, offsets = rb.count, {}
    for cid, entries in group_entries.items():
        offsets[cid] = base + rb.count
        MessageIndex(cid, entries).write(rb)
    return offsets, rb.count - start


def chunk_index(group: ChunkGroup, offsets: dict[int, int], index_length: int, offset: int | None = None) -> ChunkIndex:
    c = group.record
    return ChunkIndex(chunk_length=group.length, chunk_start_offset=group.offset if offset is None else offset,
                      compression=c.compression, compressed_size=len(c.data), message_end_time=c.message_end_time,
                      message_index_length=index_length, message_index_offsets=offsets,
                      message_start_time=c.message_start_time, uncompressed_size=c.uncompressed_size)


def salvage_group(scan: Scan) -> ChunkGroup | None:
    """A new zstd chunk with the salvaged messages (and the definitions they need that were only in the tail)."""
    if not scan.salvage:
        return None
    import zstandard

    inner = RecordBuilder()
    for rec in scan.salvage_defs:
        rec.write(inner)
    entries: dict[int, list] = {}
    counts: dict[int, int] = {}
    for msg in scan.salvage:
        entries.setdefault(msg.channel_id, []).append((msg.log_time, inner.count))
        counts[msg.channel_id] = counts.get(msg.channel_id, 0) + 1
        msg.write(inner)
    data = inner.end()
    times = [m.log_time for m in scan.salvage]
    chunk = Chunk(compression="zstd", data=zstandard.compress(data), message_end_time=max(times),
                  message_start_time=min(times), uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data))
    rb = RecordBuilder()
    chunk.write(rb)
    return ChunkGroup(0, rb.count, chunk, counts, entries)


def build_tail(scan: Scan, cut: int, file_name: str) -> bytes:
    """Everything after the kept prefix: missing indexes, the salvage chunk, metadata, DataEnd, summary, footer."""
    rb = RecordBuilder()
    indexes = []
    if cut == len(MAGIC):
        Header(profile="ros2", library=LIBRARY).write(rb)
    for group in scan.chunks[:-1]:
        indexes.append(chunk_index(group, group.index_offsets, group.index_end - group.offset - group.length
                                   if group.index_end else 0))
    if scan.chunks:
        last = scan.chunks[-1]
        if last.indexed and last.index_end:
            indexes.append(chunk_index(last, last.index_offsets, last.index_end - last.offset - last.length))
        else:
            offsets, length = write_index(rb, cut, last.entries)
            indexes.append(chunk_index(last, offsets, length))
    groups = list(scan.chunks)
    extra = salvage_group(scan)
    if extra is not None:
        extra.offset = cut + rb.count
        extra.record.write(rb)
        offsets, length = write_index(rb, cut, extra.entries)
        indexes.append(chunk_index(extra, offsets, length))
        groups.append(extra)

    counts: dict[int, int] = {}
    for g in groups:
        for cid, n in g.counts.items():
            counts[cid] = counts.get(cid, 0) + n
    with_messages = [g for g in groups if g.counts]
    t_min = min((g.record.message_start_time for g in with_messages), default=None)
    t_max = max((g.record.message_end_time for g in with_messages), default=None)
    topics = [{"name": ch.topic, "type": scan.schemas[ch.schema_id].name if ch.schema_id in scan.schemas else "",
               "qos": yaml.safe_load(ch.metadata.get("offered_qos_profiles") or "[]") or [],
               "hash": ch.metadata.get("topic_type_hash", ""), "count": counts.get(cid, 0)}
              for cid, ch in sorted(scan.channels.items())]
    metas = scan.metadata + [Metadata("rosbag2", bag_metadata_record(bag_metadata(file_name, topics, t_min, t_max)))]
    meta_indexes = []
    for meta in metas:
        start = rb.count
        meta.write(rb)
        meta_indexes.append(MetadataIndex(offset=cut + start, length=rb.count - start, name=meta.name))
    DataEnd(0).write(rb)

    summary_start = cut + rb.count
    sb = RecordBuilder()
    offsets = []
    groups_of = ((Opcode.SCHEMA, [scan.schemas[k] for k in sorted(scan.schemas)]),
                 (Opcode.CHANNEL, [scan.channels[k] for k in sorted(scan.channels)]),
                 (Opcode.STATISTICS, [Statistics(attachment_count=0, channel_count=len(scan.channels),
                                                 channel_message_counts=counts, chunk_count=len(groups),
                                                 message_count=sum(counts.values()),
                                                 message_end_time=t_max or 0, message_start_time=t_min or 0,
                                                 metadata_count=len(metas), schema_count=len(scan.schemas))]),
                 (Opcode.CHUNK_INDEX, indexes), (Opcode.METADATA_INDEX, meta_indexes))
    for opcode, records in groups_of:
        if not records:
            continue
        start = sb.count
        for rec in records:
            rec.write(sb)
        offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                     group_length=sb.count - start))
    summary_offset_start = summary_start + sb.count
    for off in offsets:
        off.write(sb)
    summary = sb.end()
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start), zlib.crc32(summary))
    Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(sb)
    return rb.end() + summary + sb.end() + MAGIC


@dataclass
class Recovery:
    """What `recover` did: kept, salvaged and dropped, per topic and in time."""

    source: str
    path: str
    already_complete: bool
    stop: str = ""
    chunks: int = 0
    messages: dict[str, int] = field(default_factory=dict)
    salvaged_messages: int = 0
    dropped_chunks: int = 0            # complete chunks given up to make room for the summary on a full disk
    tail_bytes: int = 0                # bytes of the original after the kept prefix (salvaged from, then replaced)
    start_s: float | None = None
    end_s: float | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def recovery_result(scan: Scan, source: Path, out: Path, dropped_chunks: int, cut: int) -> Recovery:
    counts: dict[int, int] = {}
    for g in scan.chunks:
        for cid, n in g.counts.items():
            counts[cid] = counts.get(cid, 0) + n
    for m in scan.salvage:
        counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
    times = [t for g in scan.chunks if g.counts for t in (g.record.message_start_time, g.record.message_end_time)]
    times += [m.log_time for m in scan.salvage]
    return Recovery(source=str(source), path=str(out), already_complete=False, stop=scan.stop,
                    chunks=len(scan.chunks) + (1 if scan.salvage else 0),
                    messages={scan.channels[c].topic: n for c, n in sorted(counts.items())},
                    salvaged_messages=len(scan.salvage), dropped_chunks=dropped_chunks,
                    tail_bytes=max(0, scan.size - cut),
                    start_s=min(times) * 1e-9 if times else None, end_s=max(times) * 1e-9 if times else None)


def recover(source: str | Path, out: str | Path | None = None) -> Recovery:
    """Make `out` (default: `source` itself, in place) a valid indexed MCAP with every complete message of `source`.

    A file that already has its summary is left alone (or copied to `out`). In place, a write that finds the
    disk full gives up the last complete chunk and tries again, so the summary always fits.
    """
    source = Path(source)
    if not source.is_file():
        raise RecordingError(f"{source}: no such file")
    target = Path(out) if out is not None else source
    in_place = target.resolve() == source.resolve() if target.exists() else False
    if is_complete(source):
        if not in_place:
            import shutil
            shutil.copyfile(source, target)
        return Recovery(source=str(source), path=str(target), already_complete=True, stop="complete")
    scan = scan_file(source)            # without a readable header: an empty recording with a new one
    dropped = 0
    while True:
        cut = kept_end(scan)
        tail = build_tail(scan, cut, target.name)
        try:
            if in_place:
                write_in_place(source, cut, tail)
            else:
                write_copy(source, target, cut, tail)
            break
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT) or not in_place or not (scan.chunks or scan.salvage):
                raise RecordingError(f"cannot write {target}: {exc.strerror or exc}") from exc
            if scan.salvage:
                scan.salvage, scan.salvage_defs = [], []
            else:
                scan.chunks.pop()
                dropped += 1
    return recovery_result(scan, source, target, dropped, cut)


def write_in_place(path: Path, cut: int, tail: bytes) -> None:
    """Cut the file at `cut`, append `tail`, sync; on failure the file is left cut (and still recoverable)."""
    with open(path, "r+b") as f:
        f.truncate(cut)
        f.seek(cut)
        try:
            f.write(tail)
            f.flush()
            os.fsync(f.fileno())
        except OSError:
            f.truncate(cut)
            raise


def write_copy(source: Path, target: Path, cut: int, tail: bytes) -> None:
    """target = source[:cut] + tail, written to a temporary file and renamed (nothing half-written is left)."""
    tmp = target.with_name(f".{target.name}.part")
    try:
        with open(source, "rb") as src, open(tmp, "wb") as dst:
            left = cut
            while left > 0:
                block = src.read(min(left, 1 << 20))
                if not block:
                    raise RecordingError(f"{source}: shorter than expected while copying")
                dst.write(block)
                left -= len(block)
            dst.write(tail)
            dst.flush()
            os.fsync(dst.fileno())
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
