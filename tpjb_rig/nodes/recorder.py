"""Recorder node: raw (CDR) best-effort subscriptions to every rig topic -> one rosbag2-style MCAP file.

Log time = sim time (node clock with use_sim_time), publish time = the DDS source timestamp, like rosbag2.
Run: python -m tpjb_rig.nodes.recorder --ros-args -p path:=runs/x/rig.mcap -p use_sim_time:=true
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from rclpy.node import Node

from ..record.mcap_writer import Rosbag2McapWriter
from .common import RECORD_QOS, TOPICS, declare_string, msg_class, qos_yaml_entries, run_node, type_hash_text
from .common import guard_sim_clock  # issue 8.4: a malformed /clock must not end the node

REPORT_PREFIX = "TPJB_RECORDER_REPORT "


class RecorderNode(Node):
    """One raw subscription per topic; the channel is registered with its publishers' QoS on the first message."""

    def __init__(self, **node_kwargs):
        super().__init__("rig_recorder", **node_kwargs)
        guard_sim_clock(self)
        self.path = declare_string(self, "path", "rig.mcap", "MCAP file to write")
        topics = declare_string(self, "topics", ",".join(TOPICS), "comma-separated topics ('' = all rig topics)")
        self.report_path = declare_string(self, "report_path", "", "JSON file for the final counts ('' = stdout)")
        self.writer = Rosbag2McapWriter(self.path)
        self.latency_ns: list[int] = []
        self.errors: list[str] = []
        self.subs = []
        for topic in [t.strip() for t in (topics or ",".join(TOPICS)).split(",") if t.strip()]:
            if topic not in TOPICS:
                raise ValueError(f"recorder: unknown topic '{topic}' (rig topics: {', '.join(TOPICS)})")
            self.subs.append(self.create_subscription(
                msg_class(TOPICS[topic][0]), topic, lambda data, info, t=topic: self.on_message(t, data, info),
                RECORD_QOS, raw=True))
        self.get_logger().info(f"recording {len(self.subs)} topics to {self.path}")

    def on_message(self, topic: str, data: bytes, info) -> None:
        """Write the CDR bytes: log time = sim time now, publish time = source timestamp."""
        if topic not in self.writer.channels:
            self.register(topic)
        sent, received = int(info["source_timestamp"]), int(info["received_timestamp"])
        self.writer.write(topic, data, self.get_clock().now().nanoseconds, sent)
        if sent > 0 and received >= sent:
            self.latency_ns.append(received - sent)

    def register(self, topic: str) -> None:
        """Channel with the offered QoS and type hash of the publishers seen now; flag a type mismatch."""
        infos = self.get_publishers_info_by_topic(topic)
        expected = TOPICS[topic][0]
        for i in infos:
            if i.topic_type != expected:
                text = f"{topic}: publisher {i.node_name} offers {i.topic_type}, the rig expects {expected}"
                self.errors.append(text)
                self.get_logger().error(text)
        self.writer.add_channel(topic, expected, qos_yaml_entries(infos), type_hash_text(infos))

    def report(self) -> dict:
        """Messages written per topic and the DDS latency (source -> receive, wall clock)."""
        lat = np.asarray(self.latency_ns, dtype=float) * 1e-6
        stats = ({"mean_ms": float(lat.mean()), "p50_ms": float(np.percentile(lat, 50)),
                  "p99_ms": float(np.percentile(lat, 99)), "max_ms": float(lat.max())} if lat.size else {})
        return {"path": str(self.path), "counts": {t: ch["count"] for t, ch in self.writer.channels.items()},
                "latency": stats, "errors": self.errors}

    def close(self) -> None:
        """Finish the MCAP with everything received so far; print/write the report."""
        self.writer.close()
        text = json.dumps(self.report())
        if self.report_path:
            Path(self.report_path).write_text(text + "\n")
        print(REPORT_PREFIX + text, flush=True)


def main(args=None) -> int:
    return run_node(RecorderNode, args)


if __name__ == "__main__":
    sys.exit(main())
