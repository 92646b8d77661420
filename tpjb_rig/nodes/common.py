"""Shared wiring of the rig nodes: topic table and QoS (docs/INTERFACES.md), parameter helpers, sim time, QoS checks."""
from __future__ import annotations

import math
import signal

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

from ..record.messages import msg_class, seconds, time_msg  # noqa: F401 (the nodes' wiring)
from .env import ensure_ament_prefix

ensure_ament_prefix()

CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
SENSOR_QOS = qos_profile_sensor_data
KEYPHASOR_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
STATUS_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
TRUTH_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
MONITOR_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# What the recorder subscribes with: sensor_data (best effort accepts every publisher) with a deep history,
# so a burst is not cut to 5 while the writer is busy.
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)

# topic -> (type "pkg/msg/Type", publisher QoS); the rig's topic table of docs/INTERFACES.md
TOPICS: dict[str, tuple[str, QoSProfile]] = {
    "/clock": ("rosgraph_msgs/msg/Clock", CLOCK_QOS),
    "/rig/probes": ("tpjb_rig_msgs/msg/ProbeBlock", SENSOR_QOS),
    "/rig/housing": ("tpjb_rig_msgs/msg/HousingVelocity", SENSOR_QOS),
    "/rig/keyphasor": ("tpjb_rig_msgs/msg/Keyphasor", KEYPHASOR_QOS),
    "/rig/status": ("tpjb_rig_msgs/msg/RigStatus", STATUS_QOS),
    "/truth/bearing/L": ("tpjb_rig_msgs/msg/BearingState", TRUTH_QOS),
    "/truth/bearing/R": ("tpjb_rig_msgs/msg/BearingState", TRUTH_QOS),
    "/truth/probes": ("tpjb_rig_msgs/msg/ProbeBlock", SENSOR_QOS),
    "/truth/keyphasor": ("tpjb_rig_msgs/msg/Keyphasor", KEYPHASOR_QOS),
    "/truth/labels": ("tpjb_rig_msgs/msg/Labels", TRUTH_QOS),
    "/monitor/spectrum": ("tpjb_rig_msgs/msg/Spectrum", MONITOR_QOS),
    "/monitor/poincare": ("tpjb_rig_msgs/msg/PoincareSet", MONITOR_QOS),
    "/monitor/rub": ("tpjb_rig_msgs/msg/RubStatus", MONITOR_QOS),
    "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", MONITOR_QOS),
}
SIMULATOR_TOPICS = ("/clock", "/rig/probes", "/rig/keyphasor", "/rig/housing", "/rig/status", "/truth/bearing/L",
                    "/truth/bearing/R", "/truth/labels", "/truth/probes", "/truth/keyphasor")


def sim_time_override() -> Parameter:
    """use_sim_time = true: every node but the simulator follows /clock."""
    return Parameter("use_sim_time", Parameter.Type.BOOL, True)


def declare_float(node, name: str, default: float, lo: float, hi: float, description: str) -> float:
    """Declare a float parameter with its range (rclpy rejects out-of-range sets with a reason)."""
    desc = ParameterDescriptor(description=f"{description} [{lo:g}, {hi:g}]",
                               floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                        step=0.0)])
    return node.declare_parameter(name, float(default), desc).value


def declare_int(node, name: str, default: int, lo: int, hi: int, description: str) -> int:
    """Declare an integer parameter with its range."""
    desc = ParameterDescriptor(description=f"{description} [{lo}, {hi}]",
                               integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)])
    return node.declare_parameter(name, int(default), desc).value


def declare_string(node, name: str, default: str, description: str, choices=None) -> str:
    """Declare a string parameter; its allowed values (if any) are checked by `check_choices`."""
    text = description + (f" (one of {', '.join(choices)})" if choices else "")
    return node.declare_parameter(name, str(default), ParameterDescriptor(description=text)).value


def declare_bool(node, name: str, default: bool, description: str) -> bool:
    """Declare a boolean parameter."""
    return node.declare_parameter(name, bool(default), ParameterDescriptor(description=description)).value


def check_choices(params, choices: dict[str, tuple]) -> SetParametersResult:
    """on-set callback body: reject a string parameter outside its choices, or a non-finite float, with a reason."""
    for p in params:
        if p.name in choices and p.value not in choices[p.name]:
            return SetParametersResult(successful=False,
                                       reason=f"{p.name} = {p.value!r}: must be one of {', '.join(choices[p.name])}")
        if isinstance(p.value, float) and not math.isfinite(p.value):
            return SetParametersResult(successful=False, reason=f"{p.name} = {p.value!r}: must be finite")
    return SetParametersResult(successful=True)


class QosGuard:
    """Turns DDS 'incompatible QoS' events into logged errors a node can report (instead of silent no data)."""

    def __init__(self, node):
        self.node = node
        self.errors: list[str] = []

    def _report(self, topic: str, side: str, status) -> None:
        policy = getattr(status.last_policy_kind, "name", str(status.last_policy_kind))
        text = (f"incompatible QoS on {topic}: {side} rejected by {status.total_count} endpoint(s), "
                f"policy {policy} (e.g. a BEST_EFFORT publisher cannot serve a RELIABLE subscriber)")
        self.errors.append(text)
        self.node.get_logger().error(text)

    def subscription(self, topic: str) -> SubscriptionEventCallbacks:
        """event_callbacks= for create_subscription."""
        return SubscriptionEventCallbacks(incompatible_qos=lambda s: self._report(topic, "subscription", s))

    def publisher(self, topic: str) -> PublisherEventCallbacks:
        """event_callbacks= for create_publisher."""
        return PublisherEventCallbacks(incompatible_qos=lambda s: self._report(topic, "publisher", s))


def qos_yaml_entries(infos) -> list[dict]:
    """offered_qos_profiles entries (rosbag2 metadata v9) of the publishers in get_publishers_info_by_topic()."""
    def duration(d) -> dict:
        ns = d.nanoseconds if hasattr(d, "nanoseconds") else int(d)
        if ns <= 0 or ns >= 9223372036854775807:
            return {"sec": 9223372036, "nsec": 854775807}
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    out = []
    for info in infos:
        q = info.qos_profile
        out.append({
            "history": {HistoryPolicy.KEEP_LAST: "keep_last", HistoryPolicy.KEEP_ALL: "keep_all"}.get(q.history,
                                                                                                     "unknown"),
            "depth": int(q.depth) if q.history in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL) else 0,
            "reliability": {ReliabilityPolicy.RELIABLE: "reliable",
                            ReliabilityPolicy.BEST_EFFORT: "best_effort"}.get(q.reliability, "system_default"),
            "durability": {DurabilityPolicy.VOLATILE: "volatile",
                           DurabilityPolicy.TRANSIENT_LOCAL: "transient_local"}.get(q.durability, "system_default"),
            "deadline": duration(q.deadline),
            "lifespan": duration(q.lifespan),
            "liveliness": {1: "automatic", 3: "manual_by_topic"}.get(int(q.liveliness), "system_default"),
            "liveliness_lease_duration": duration(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
        })
    return out


def type_hash_text(infos) -> str:
    """RIHS01_<hex> topic type hash of the first publisher ("" if unknown)."""
    for info in infos:
        h = getattr(info, "topic_type_hash", None)
        if h is not None and str(h):
            return str(h)
    return ""


def run_node(node_factory, args=None, executor_factory=None) -> int:
    """main() body of every node: init, spin, shut down on Ctrl-C / SIGTERM; returns the node's exit code.

    SIGINT/SIGTERM only set a flag that the spin loop checks between callbacks, so a signal never cuts a
    callback in half (e.g. a message published but not yet counted, or a file half written).
    """
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: stop.append(signum))
    signal.signal(signal.SIGTERM, lambda signum, frame: stop.append(signum))
    node = None
    try:
        node = node_factory()
        executor = executor_factory() if executor_factory else rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # closing writes the node's files: a second Ctrl-C/SIGTERM must not cut that short
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        code = int(getattr(node, "exit_code", 0)) if node is not None else 1
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code
