"""Malformed messages (issue 8, item 4): the validators name the field; every subscriber callback of every node
survives arbitrary field values (hypothesis), counts what it drops and still processes the good messages; a
foreign rclpy participant publishing malformed ProbeBlocks into a running `tpjb-rig run` does not stop it."""
from __future__ import annotations

import copy
import json
import math
import time
from array import array

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tpjb_rig.errors import MalformedMessage
from tpjb_rig.record import messages as M

pytestmark = pytest.mark.ros

FS, RPM, N = 10000.0, 10000.0, 100
F1 = RPM / 60.0


# ------------------------------------------------------------------------------------------ good messages
def good_messages(n_blocks: int, t0: float = 0.05) -> list[tuple[str, object]]:
    """(topic, rclpy message) of a clean period-2 run: a Keyphasor (when the block holds a mark) then its block."""
    from tpjb_rig_msgs.msg import Keyphasor, ProbeBlock

    out = []
    for b in range(n_blocks):
        t = t0 + (b * N + np.arange(N)) / FS
        revs = np.arange(np.ceil(t[0] * F1 - 1e-9), np.ceil((t[0] + N / FS) * F1 - 1e-9)).astype(int)
        if len(revs):
            kp = Keyphasor()
            kp.header.stamp = M.time_msg(t[0])
            kp.marks = [M.time_msg(r / F1) for r in revs]
            kp.revolution = array("Q", revs.astype("<u8").tobytes())
            kp.speed_rpm = M.f64(np.full(len(revs), RPM))
            out.append(("/rig/keyphasor", kp))
        th = 2 * np.pi * F1 * t
        z = 20e-6 * np.exp(1j * (th - 2.1)) + 5e-6 * np.exp(1j * th / 2) - 40e-6j
        msg = ProbeBlock()
        msg.header.stamp = M.time_msg(t[0])
        msg.sample_rate, msg.speed_rpm = FS, RPM
        for ch, scale in (("journal_l", 1.0), ("journal_r", 0.8), ("disk", 3.0)):
            setattr(msg, f"{ch}_x", M.f64(scale * z.real))
            setattr(msg, f"{ch}_y", M.f64(scale * z.imag))
        out.append(("/rig/probes", msg))
    return out


# ------------------------------------------------------------------------------------------ validators
def block():
    return copy.deepcopy(next(m for t, m in good_messages(1) if t == "/rig/probes"))


@pytest.mark.parametrize("field, value, kind", [
    ("sample_rate", 0.0, "out-of-range"), ("sample_rate", -10000.0, "out-of-range"),
    ("sample_rate", math.nan, "non-finite"), ("sample_rate", math.inf, "non-finite"),
    ("speed_rpm", -1.0, "out-of-range"), ("journal_l_x", array("d", []), "empty"),
    ("disk_y", array("d", [0.0] * 99), "length-mismatch"), ("journal_r_x", array("d", [math.nan] * 100), "non-finite"),
    ("journal_l_y", array("d", [1e300] * 100), "out-of-range"),
    ("disk_x", array("d", bytes(8 * (M.MAX_BLOCK_SAMPLES + 1))), "too-long"),
])
def test_probe_block_validator_names_the_field_and_the_reason(field, value, kind):
    msg = block()
    setattr(msg, field, value)
    with pytest.raises(MalformedMessage) as err:
        M.validate_probe_block(msg)
    assert err.value.field == field and err.value.kind == kind and field in str(err.value)


def test_a_good_message_of_each_type_passes_and_bad_names_are_rejected():
    from tpjb_rig_msgs.msg import BearingState, PoincareSet, Spectrum

    assert M.validate_probe_block(block()).stamp == pytest.approx(0.05)
    kp = next(m for t, m in good_messages(5) if t == "/rig/keyphasor")
    assert M.validate_keyphasor(kp).stamp == pytest.approx(kp.header.stamp.sec + kp.header.stamp.nanosec * 1e-9)
    kp.speed_rpm = M.f64([RPM] * (len(kp.marks) + 1))
    with pytest.raises(MalformedMessage, match="Keyphasor.speed_rpm.*marks has"):
        M.validate_keyphasor(kp)
    bs = BearingState(bearing="L", pad_tilt=[0.0] * 5, h_min=[1e-5] * 5, hydro_force=[1.0] * 5,
                      asperity_force=[0.0] * 5, asperity_force_max=[0.0] * 5, friction_force=[0.0] * 5,
                      contact=[False] * 5)
    assert M.validate_bearing_state(bs, "L").stream == "L"
    with pytest.raises(MalformedMessage, match="BearingState.bearing"):
        M.validate_bearing_state(bs, "R")
    bs.bearing = "X"
    with pytest.raises(MalformedMessage) as err:
        M.validate_bearing_state(bs)
    assert err.value.kind == "unknown-name"
    with pytest.raises(MalformedMessage, match="Spectrum.channel"):
        M.validate_spectrum(Spectrum(channel="bogus"))
    with pytest.raises(MalformedMessage, match="PoincareSet.y"):
        M.validate_poincare(PoincareSet(channel="disk", x=[0.0, 1e-5], y=[0.0]))


def test_stamp_order_drops_old_and_repeated_stamps_and_resyncs_after_a_stale_future():
    order = M.StampOrder(resync_after=3)
    order.check("ProbeBlock", ("/rig/probes", ""), 1.0)
    for t in (1.0, 0.5):
        with pytest.raises(MalformedMessage, match="not after") as err:
            order.check("ProbeBlock", ("/rig/probes", ""), t)
        assert err.value.kind == "non-monotonic"
    order.check("ProbeBlock", ("/rig/probes", ""), 0.9)   # third in a row behind: the stream restarted
    order.check("ProbeBlock", ("/rig/probes", ""), 1.1)
    order.check("DiagnosticArray", ("/diagnostics", "a"), 2.0, strict=False)
    order.check("DiagnosticArray", ("/diagnostics", "a"), 2.0, strict=False)


# ------------------------------------------------------------------------------------------ nodes under test
@pytest.fixture
def nodes(ros_context, tmp_path):
    """The four subscribing nodes, in-process, small windows so that a few blocks give results."""
    from rclpy.parameter import Parameter

    from tpjb_rig.nodes.fft_monitor import FftMonitorNode
    from tpjb_rig.nodes.poincare_monitor import PoincareMonitorNode
    from tpjb_rig.nodes.rerun_bridge import RerunBridgeNode
    from tpjb_rig.nodes.rub_detector import RubDetectorNode

    made = [FftMonitorNode(context=ros_context, parameter_overrides=[Parameter("n_fft", value=512)]),
            PoincareMonitorNode(context=ros_context, parameter_overrides=[
                Parameter("window", value=32), Parameter("publish_every", value=8),
                Parameter("min_points", value=16)]),
            RubDetectorNode(context=ros_context, parameter_overrides=[Parameter("window", value=1024),
                                                                       Parameter("hop", value=512)]),
            RerunBridgeNode(context=ros_context, parameter_overrides=[
                Parameter("viewer", value="rrd"), Parameter("rrd_path", value=str(tmp_path / "fuzz.rrd"))])]
    yield made
    for n in made:
        if hasattr(n, "close") and n.get_name() == "rerun_bridge":
            n.close()
        n.destroy_node()


def guard_of(node):
    return node.input if node.get_name() == "rerun_bridge" else node.guard


def callbacks(node) -> dict[str, object]:
    """topic -> the subscription callback rclpy calls (the real one, validation included)."""
    return {s.topic_name: s.callback for s in node.subscriptions}


# ------------------------------------------------------------------------------------------ message fuzzing
FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, math.nan, math.inf, -math.inf, FS, RPM]))
NAMES = st.one_of(st.sampled_from(["journal_l", "journal_r", "disk", "L", "R", "", "bogus", "P1", "x" * 5000]),
                  st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12))


def int_strategy(type_name: str):
    bits = {"octet": 8, "uint8": 8, "int8": 8, "uint16": 16, "int16": 16, "uint32": 32, "int32": 32,
            "uint64": 64, "int64": 64}[type_name]
    lo, hi = (0, 2 ** bits - 1) if type_name.startswith(("uint", "octet")) else (-2 ** (bits - 1), 2 ** (bits - 1) - 1)
    return st.one_of(st.integers(lo, hi), st.sampled_from([lo, hi, 0, 1]))


def value_strategy(type_name: str, msg_field):
    """Arbitrary values of a rosidl field type (sequences: empty, short, long, over the size limits)."""
    if type_name.startswith("sequence<"):
        inner = type_name[len("sequence<"):-1]
        if inner == "double":
            return st.one_of(st.lists(FLOATS, max_size=40).map(lambda v: array("d", v)),
                             st.integers(0, 300).map(lambda n: array("d", np.random.default_rng(n).normal(0, 1e-5, n))),
                             st.just(array("d", bytes(8 * (M.MAX_BLOCK_SAMPLES + 1)))))
        if inner == "float":
            return st.lists(st.floats(width=32), max_size=40).map(lambda v: array("f", v))
        if inner in ("uint64", "uint32", "int32"):
            return st.lists(int_strategy(inner), max_size=20).map(lambda v: array({"uint64": "Q", "uint32": "I",
                                                                                  "int32": "i"}[inner], v))
        if inner == "boolean":
            return st.lists(st.booleans(), max_size=20)
        if inner == "string":
            return st.lists(NAMES, max_size=8)
        return st.lists(message_strategy(type(msg_field[0]) if msg_field else None, inner), max_size=4)
    if type_name == "double":
        return FLOATS
    if type_name == "boolean":
        return st.booleans()
    if type_name == "string":
        return NAMES
    if type_name in ("octet",):
        return int_strategy("octet").map(lambda v: bytes([v]))
    if "/" in type_name:
        return message_strategy(None, type_name)
    return int_strategy(type_name)


def message_class(type_name: str):
    pkg, name = type_name.split("/")
    return M.msg_class(f"{pkg}/msg/{name}")


@st.composite
def message_strategy(draw, cls, type_name=None):
    """A message with every field drawn arbitrarily."""
    cls = cls or message_class(type_name)
    msg = cls()
    for name, typ in msg.get_fields_and_field_types().items():
        setattr(msg, name, draw(value_strategy(typ, getattr(msg, name))))
    return msg


@st.composite
def mutated(draw, template):
    """A good message with a few of its fields (nested ones too: header.stamp) replaced by arbitrary values."""
    msg = copy.deepcopy(template)
    fields = list(msg.get_fields_and_field_types().items())
    for name, typ in draw(st.lists(st.sampled_from(fields), min_size=1, max_size=3, unique=True)):
        if name == "header":
            msg.header.stamp.sec = draw(int_strategy("int32"))
            msg.header.stamp.nanosec = draw(int_strategy("uint32"))
        else:
            setattr(msg, name, draw(value_strategy(typ, getattr(msg, name))))
    return msg


def wire(msg):
    """The message as a subscriber gets it: serialised by the publisher, deserialised by rclpy."""
    from rclpy.serialization import deserialize_message, serialize_message

    return deserialize_message(serialize_message(msg), type(msg))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_every_subscriber_callback_survives_arbitrary_field_values(nodes, data):
    from tpjb_rig.nodes.common import TOPICS

    good = good_messages(8, t0=0.05 + 1000.0 * data.draw(st.integers(0, 10 ** 5)) / FS)
    for node in nodes:
        guard = guard_of(node)
        for topic, callback in callbacks(node).items():
            cls = message_class(TOPICS[topic][0].replace("/msg/", "/"))
            templates = [m for t, m in good if t == topic]
            strategy = st.one_of(message_strategy(cls), mutated(templates[0])) if templates else message_strategy(cls)
            for msg in data.draw(st.lists(strategy, min_size=1, max_size=3)):
                before = seen(guard)
                callback(wire(msg))          # no exception may leave the callback
                assert seen(guard) == before + 1   # each message either accepted or counted as dropped
            assert guard.handler_errors() == 0, dict(guard.dropped)


def seen(guard) -> int:
    return sum(guard.accepted.values()) + guard.total_dropped()


BREAKERS = {
    "/rig/probes": [("sample_rate", 0.0), ("sample_rate", -FS), ("sample_rate", math.nan), ("sample_rate", math.inf),
                    ("disk_y", array("d", [0.0] * (N - 1))), ("journal_l_x", array("d", [math.nan] * N)),
                    ("journal_r_y", array("d", [])), ("speed_rpm", -RPM),
                    ("disk_x", array("d", bytes(8 * (M.MAX_BLOCK_SAMPLES + 1)))), ("stamp", -1)],
    "/rig/keyphasor": [("speed_rpm", array("d", [])), ("speed_rpm", array("d", [math.nan])), ("stamp", -1)],
}


def breaking(topic: str, msg, how):
    """A copy of a good message broken in one way (each a real reason to drop it)."""
    field, value = how
    bad = copy.deepcopy(msg)
    if field == "stamp":            # an earlier stamp than the newest one of the stream
        bad.header.stamp.sec = 0
        bad.header.stamp.nanosec = 0
    elif field == "speed_rpm" and topic == "/rig/keyphasor" and len(value) == 1:
        bad.speed_rpm = array("d", [math.nan] * len(bad.marks))
    else:
        setattr(bad, field, value)
    return bad


REFERENCE: dict[int, dict[str, int]] = {}   # results of the clean run, per nodes fixture


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow])
@given(data=st.data())
def test_bad_messages_are_counted_and_the_good_ones_still_give_the_same_results(nodes, data):
    good = good_messages(60)
    monitors = [n for n in nodes if n.get_name() != "rerun_bridge"]
    reference = REFERENCE.setdefault(id(nodes), {})
    for node in monitors:
        if node.get_name() in reference:
            continue
        node.rebuild(), node.guard.reset()
        node.published = 0
        for topic, msg in good:
            callbacks(node)[topic](msg)
        reference[node.get_name()] = node.published
        assert node.published > 0 and node.guard.total_dropped() == 0
    # the same run with bad messages slipped in between (never before the first good one of a stream)
    stream, n_bad = [], 0
    for i, (topic, msg) in enumerate(good):
        stream.append((topic, msg))
        if i >= 2 and data.draw(st.booleans()):
            stream.append((topic, breaking(topic, msg, data.draw(st.sampled_from(BREAKERS[topic])))))
            n_bad += 1
    for node in monitors:
        node.rebuild(), node.guard.reset()
        node.published = 0
        for topic, msg in stream:
            callbacks(node)[topic](wire(msg))
        assert node.guard.total_dropped() == n_bad, dict(node.guard.dropped)
        assert sum(node.guard.accepted.values()) == len(good)
        assert node.published == reference[node.get_name()]
        assert node.guard.handler_errors() == 0
        status = M.diagnostics_fields(node.guard.status_msg())[0]
        assert status["name"] == f"tpjb_rig/{node.get_name()}/input"
        assert status["level"] == (M.DIAGNOSTIC_WARN if n_bad else M.DIAGNOSTIC_OK)
        assert status["values"]["dropped total"] == str(n_bad)


# ------------------------------------------------------------------------------------------ a real run
def test_malformed_probe_blocks_from_a_foreign_participant_do_not_stop_a_run(ros_context, tmp_path):
    """A foreign rclpy node floods /rig/probes with zero-rate, unequal-length and NaN blocks during a real run."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from tpjb_rig_msgs.msg import ProbeBlock

    from tpjb_rig.nodes.common import SENSOR_QOS
    from tpjb_rig.record.mcap_reader import iter_messages

    from .ros_support import popen_cli

    domain = ros_context.get_domain_id()
    mcap = tmp_path / "rig.mcap"
    proc = popen_cli(["run", "--model", "linear", "--duration", "4", "--viewer", "rrd", "--record", str(mcap),
                      "--domain-id", str(domain)], domain)
    node = Node("intruder", context=ros_context)
    pub = node.create_publisher(ProbeBlock, "/rig/probes", SENSOR_QOS)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    bad = []
    for field, value in (("sample_rate", 0.0), ("disk_y", array("d", [0.0] * 7)),
                         ("journal_l_x", array("d", [math.nan] * 100))):
        b = block()
        b.header.stamp = M.time_msg(1.0)
        setattr(b, field, value)
        bad.append(b)
    sent = 0
    try:
        deadline = time.monotonic() + 240.0
        while proc.poll() is None and time.monotonic() < deadline:
            for b in bad:
                pub.publish(b)
                sent += 1
            ex.spin_once(timeout_sec=0.02)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        ex.shutdown()
        node.destroy_node()
    assert sent > 0
    assert proc.returncode == 0, out[-2000:] + err[-3000:]
    reports = {}
    for _topic, _t, msg in iter_messages(mcap, ["/diagnostics"]):
        for s in M.diagnostics_fields(msg):
            if s["name"].endswith("/input"):
                reports[s["name"]] = s
    for name in ("fft_monitor", "poincare_monitor", "rub_detector", "rerun_bridge"):
        status = reports.get(f"tpjb_rig/{name}/input")
        assert status is not None, sorted(reports)
        assert status["level"] == M.DIAGNOSTIC_WARN and int(status["values"]["dropped total"]) > 0
        assert any(k.startswith("dropped /rig/probes sample_rate") for k in status["values"]), status["values"]
    print("\nforeign participant: sent", sent, "malformed blocks; dropped per node:",
          {n: reports[f"tpjb_rig/{n}/input"]["values"]["dropped total"] for n in
           ("fft_monitor", "poincare_monitor", "rub_detector", "rerun_bridge")})
    summary = json.loads((tmp_path / "summary.json").read_text())
    print("simulator published /rig/probes", summary["simulator"].get("counts", {}).get("/rig/probes"),
          "recorded", summary["topics"]["/rig/probes"]["count"], "(the recorder also keeps the malformed ones)")
    assert summary["outcome"] == "finished"
    assert summary["topics"]["/rig/probes"]["count"] > 0
    for topic in ("/monitor/spectrum", "/monitor/poincare", "/monitor/rub"):   # the good blocks still analysed
        assert summary["topics"].get(topic, {}).get("count", 0) > 0, topic
    # the recording holds the malformed blocks too: `tpjb-rig view` skips them and writes a valid .rrd
    from .ros_support import rerun_bin, run_cli

    view = run_cli(["view", str(mcap), "--out", str(tmp_path / "view.rrd")], domain)
    assert view.returncode == 0 and "malformed (skipped)" in view.stdout, view.stdout + view.stderr
    import subprocess
    assert subprocess.run([rerun_bin(), "rrd", "verify", str(tmp_path / "view.rrd")], capture_output=True,
                          timeout=120).returncode == 0
