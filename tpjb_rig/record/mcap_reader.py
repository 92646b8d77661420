"""Read rig MCAP files back: per-topic summary, the rosbag2 metadata record, decoded messages (no rclpy needed)."""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ..errors import RecordingError

MAGIC = b"\x89MCAP0\r\n"


def check_mcap(path: str | Path) -> None:
    """A readable, finished MCAP, or RecordingError naming the file and what is wrong (nothing else raised)."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such file")
    if not path.is_file():
        raise RecordingError(f"{path}: not a regular file")
    size = path.stat().st_size
    if size == 0:
        raise RecordingError(f"{path}: empty file (0 bytes), not an MCAP recording")
    try:
        with open(path, "rb") as f:
            head = f.read(len(MAGIC))
            if head != MAGIC:
                raise RecordingError(f"{path}: not an MCAP file (it does not start with the MCAP magic)")
            if size <= len(MAGIC):
                raise RecordingError(f"{path}: only the MCAP magic ({size} bytes): nothing was recorded")
            f.seek(size - len(MAGIC))
            if f.read(len(MAGIC)) != MAGIC:
                raise RecordingError(f"{path}: truncated MCAP (no footer: its writer did not finish); "
                                     f"recover it with `tpjb-rig recover {path}`")
            f.seek(0)
            if make_reader(f).get_summary() is None:
                raise RecordingError(f"{path}: MCAP without a summary section (not indexed)")
    except RecordingError:
        raise
    except Exception as exc:  # noqa: BLE001 - on garbage the mcap reader raises McapError, OSError, struct.error, ...
        raise RecordingError(f"{path}: corrupt MCAP ({type(exc).__name__}: {exc})") from None


def topic_summary(path: str | Path) -> dict[str, dict]:
    """topic -> {type, count, first_ns, last_ns, rate_hz} from the summary (statistics + chunk indexes)."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise ValueError(f"{path}: no MCAP summary/statistics (file not finished?)")
        out = {}
        for cid, ch in summary.channels.items():
            out[ch.topic] = {"type": summary.schemas[ch.schema_id].name, "count": 0, "first_ns": None,
                             "last_ns": None, "metadata": dict(ch.metadata)}
        counts = summary.statistics.channel_message_counts
        for cid, ch in summary.channels.items():
            out[ch.topic]["count"] = int(counts.get(cid, 0))
        for _schema, ch, msg in reader.iter_messages():
            rec = out[ch.topic]
            rec["first_ns"] = msg.log_time if rec["first_ns"] is None else min(rec["first_ns"], msg.log_time)
            rec["last_ns"] = msg.log_time if rec["last_ns"] is None else max(rec["last_ns"], msg.log_time)
    for rec in out.values():
        span = ((rec["last_ns"] - rec["first_ns"]) * 1e-9) if rec["count"] > 1 else 0.0
        rec["rate_hz"] = (rec["count"] - 1) / span if span > 0 else 0.0
    return out


def rosbag2_metadata(path: str | Path) -> dict | None:
    """The decoded `rosbag2` / serialized_metadata record (BagMetadata), or None if the file has none."""
    with open(path, "rb") as f:
        for rec in make_reader(f).iter_metadata():
            if rec.name == "rosbag2" and "serialized_metadata" in rec.metadata:
                return yaml.safe_load(rec.metadata["serialized_metadata"])
    return None


def iter_messages(path: str | Path, topics=None) -> Iterator[tuple[str, int, object]]:
    """(topic, log_time_ns, decoded message) in log-time order; messages decoded from the embedded schemas."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=list(topics) if topics is not None else None, log_time_order=True):
            yield channel.topic, message.log_time, decoded
