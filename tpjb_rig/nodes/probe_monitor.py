"""Shared base of the probe monitors (FFT, Poincare, rub): /rig/probes + /rig/keyphasor in, a stream object fed.

A subclass declares its parameters, builds `self.stream` (an analysis object with `add_marks(t, rev, rpm)` and
`add_block(t0, sample_rate, columns)`) in `rebuild()`, and publishes what `add_block` returns in `publish_result()`.
Every message is validated first (`InputGuard`): a malformed one is dropped and counted on /diagnostics.
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..model.blocks import CHANNELS
from ..record.messages import keyphasor_arrays, probe_columns, seconds
from .common import KEYPHASOR_QOS, TOPICS, InputGuard, QosGuard, declare_string, msg_class, sim_time_override

# sensor_data (best effort, volatile) with a deep reader history: a block burst that arrives while a window is
# being analysed waits in the queue instead of being dropped (a drop restarts the analysis window)
PROBE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)


def parse_channels(text: str) -> tuple[str, ...]:
    """Comma-separated probe pairs, each one of CHANNELS."""
    chans = tuple(c.strip() for c in text.split(",") if c.strip())
    bad = [c for c in chans if c not in CHANNELS]
    if not chans or bad:
        raise ValueError(f"channels = {text!r}: comma-separated subset of {', '.join(CHANNELS)}")
    return chans


def check_channels(params) -> SetParametersResult:
    """on-set check of a 'channels' parameter."""
    for p in params:
        if p.name == "channels":
            try:
                parse_channels(p.value)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)


class ProbeMonitorNode(Node):
    """A node on sim time that feeds probe blocks and keyphasor marks to `self.stream` and publishes the results."""

    def __init__(self, node_name: str, **kwargs):
        overrides = [sim_time_override()] + list(kwargs.pop("parameter_overrides", []))
        super().__init__(node_name, parameter_overrides=overrides, **kwargs)
        self.qos = QosGuard(self)
        self.guard = InputGuard(self)
        self.published = 0

    def declare_channels(self) -> None:
        """The `channels` parameter: which probe pairs this monitor analyses."""
        declare_string(self, "channels", ",".join(CHANNELS), "comma-separated probe pairs")

    def rig_publisher(self, topic: str, type_name: str | None = None):
        """A QoS-guarded publisher on a rig topic (type and QoS from the topic table)."""
        type_name_, qos = TOPICS[topic]
        return self.create_publisher(msg_class(type_name or type_name_), topic, qos,
                                     event_callbacks=self.qos.publisher(topic))

    def subscribe_probes(self) -> None:
        """/rig/probes (on_probes) and /rig/keyphasor (on_keyphasor) subscriptions, QoS-guarded and validated."""
        self.create_subscription(msg_class(TOPICS["/rig/probes"][0]), "/rig/probes",
                                 self.guard.wrap("/rig/probes", self.on_probes), PROBE_QOS,
                                 event_callbacks=self.qos.subscription("/rig/probes"))
        self.create_subscription(msg_class(TOPICS["/rig/keyphasor"][0]), "/rig/keyphasor",
                                 self.guard.wrap("/rig/keyphasor", self.on_keyphasor), KEYPHASOR_QOS,
                                 event_callbacks=self.qos.subscription("/rig/keyphasor"))

    def on_keyphasor(self, msg) -> None:
        self.stream.add_marks(*keyphasor_arrays(msg))

    def on_probes(self, msg) -> None:
        self.publish_result(self.stream.add_block(seconds(msg.header.stamp), msg.sample_rate, probe_columns(msg)), msg)

    def publish_result(self, result, msg) -> None:
        """Publish what the stream returned for one probe block (subclass)."""
        raise NotImplementedError

    def close(self) -> None:
        """At exit: the input status once more (while the recorder still runs) and a line in the log."""
        self.guard.publish_if_changed()
        print(self.guard.summary(), flush=True)
