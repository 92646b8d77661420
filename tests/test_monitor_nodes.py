"""The three monitor nodes in-process (one Context and domain per test): synthetic ProbeBlocks/Keyphasors in,
Spectrum / PoincareSet / RubStatus / DiagnosticArray content out (known answers)."""
from array import array

import numpy as np
import pytest

pytestmark = pytest.mark.ros

FS, RPM = 10000.0, 10000.0
F1 = RPM / 60.0
CB = 98e-6


@pytest.fixture
def ctx(ros_context):
    """This file's name for the shared private ROS context (tests/conftest.py)."""
    return ros_context


def motion(t, kind):
    """Journal/disk X/Y signals: 'p2' = 1X ellipse + 1/2X (period 2); 'rub' = truncated orbit with 1/2X whirl."""
    th = 2 * np.pi * F1 * t
    if kind == "p2":
        z = 20e-6 * np.exp(1j * (th - np.radians(123.0))) + 5e-6 * np.exp(1j * th / 2)
        z = z - 4e-6 * np.exp(-1j * th) - 1j * 40e-6
    else:
        z = 60e-6 * np.exp(1j * th) + 20e-6 * np.exp(1j * (th / 2 + 0.4)) + 10e-6 * np.exp(-1j * th)
        z = z + 55e-6 * np.exp(1j * np.radians(306.0))
        for pivot in (18.0, 90.0, 162.0, 234.0, 306.0):
            u = np.exp(1j * np.radians(pivot))
            z = z - np.maximum((z * np.conj(u)).real - 0.97 * CB, 0.0) * u
    return z


class Rig:
    """Test-side node: publishes probe blocks and keyphasor marks, collects what the monitors publish."""

    def __init__(self, ctx, node_under_test):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from tpjb_rig_msgs.msg import Keyphasor, PoincareSet, ProbeBlock, RubStatus, Spectrum

        from tpjb_rig.nodes.common import KEYPHASOR_QOS, MONITOR_QOS, SENSOR_QOS

        self.node = Node("test_rig", context=ctx)
        self.pub_probes = self.node.create_publisher(ProbeBlock, "/rig/probes", SENSOR_QOS)
        self.pub_kp = self.node.create_publisher(Keyphasor, "/rig/keyphasor", KEYPHASOR_QOS)
        self.got = {k: [] for k in ("spectrum", "poincare", "rub", "diag")}
        for key, typ, topic in (("spectrum", Spectrum, "/monitor/spectrum"), ("poincare", PoincareSet,
                                "/monitor/poincare"), ("rub", RubStatus, "/monitor/rub"),
                                ("diag", DiagnosticArray, "/diagnostics")):
            self.node.create_subscription(typ, topic, lambda m, k=key: self.got[k].append(m), MONITOR_QOS)
        self.dut = node_under_test
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.ex.add_node(node_under_test)
        self.ProbeBlock, self.Keyphasor = ProbeBlock, Keyphasor

    def wait_matched(self, out_topic):
        from .ros_support import spin_until

        assert spin_until(self.ex, lambda: self.pub_probes.get_subscription_count() > 0
                          and self.pub_kp.get_subscription_count() > 0
                          and self.node.count_publishers(out_topic) > 0
                          and self.dut.count_subscribers(out_topic) > 0, timeout=10.0)

    def publish_run(self, n_blocks, kind="p2", n=100, t0=0.05):
        from tpjb_rig.nodes.common import time_msg

        for b in range(n_blocks):
            t = t0 + (b * n + np.arange(n)) / FS
            # marks in [t_block, t_block + n / fs): each one in exactly one block
            revs = np.arange(np.ceil(t[0] * F1 - 1e-9), np.ceil((t[0] + n / FS) * F1 - 1e-9)).astype(int)
            if len(revs):
                kp = self.Keyphasor()
                kp.header.stamp = time_msg(t[0])
                kp.marks = [time_msg(r / F1) for r in revs]
                kp.revolution = array("Q", revs.astype("<u8").tobytes())
                kp.speed_rpm = array("d", np.full(len(revs), RPM).tobytes())
                self.pub_kp.publish(kp)
            msg = self.ProbeBlock()
            msg.header.stamp = time_msg(t[0])
            msg.sample_rate, msg.speed_rpm = FS, RPM
            for ch, scale in (("journal_l", 1.0), ("journal_r", 0.8), ("disk", 3.0)):
                z = motion(t, kind) * (scale if kind == "p2" or ch == "journal_l" else 0.0) + \
                    (motion(t, "p2") * scale if kind != "p2" and ch != "journal_l" else 0.0)
                setattr(msg, f"{ch}_x", array("d", np.ascontiguousarray(z.real).tobytes()))
                setattr(msg, f"{ch}_y", array("d", np.ascontiguousarray(z.imag).tobytes()))
            self.pub_probes.publish(msg)
            for _ in range(4):  # let the node take the block before the next (best-effort, depth 5)
                self.ex.spin_once(timeout_sec=0.005)
        for _ in range(20):
            self.ex.spin_once(timeout_sec=0.01)

    def close(self):
        self.ex.shutdown()
        self.dut.destroy_node()
        self.node.destroy_node()


def subscribed_topics(node):
    return {s.topic_name for s in node.subscriptions}


def test_fft_monitor_publishes_keyphasor_referenced_vectors_and_full_spectrum(ctx):
    from rclpy.parameter import Parameter

    from tpjb_rig.nodes.fft_monitor import FftMonitorNode

    node = FftMonitorNode(context=ctx, parameter_overrides=[Parameter("n_fft", value=2048),
                                                        Parameter("overlap", value=0.5)])
    rig = Rig(ctx, node)
    try:
        rig.wait_matched("/monitor/spectrum")
        rig.publish_run(60)
        got = [m for m in rig.got["spectrum"] if m.channel == "journal_l"]
        assert len(got) >= 2 and {m.channel for m in rig.got["spectrum"]} == {"journal_l", "journal_r", "disk"}
        m = got[-1]
        orders = np.asarray(m.orders)
        i1, ih = int(np.argmin(abs(orders - 1))), int(np.argmin(abs(orders - 0.5)))
        # x = 20 cos(th - 123 deg) - 4 cos(th) + 5 cos(th/2): 1X phasor 20 e^{-j123} - 4
        c1 = 20e-6 * np.exp(-1j * np.radians(123.0)) - 4e-6
        assert m.amplitude_x[i1] == pytest.approx(abs(c1), rel=0.01)
        assert (m.phase_x_deg[i1] - np.degrees(-np.angle(c1)) % 360 + 180) % 360 - 180 == pytest.approx(0, abs=1)
        assert m.amplitude_x[ih] == pytest.approx(5e-6, rel=0.01)
        assert m.speed_rpm == pytest.approx(RPM, rel=1e-6) and m.n_fft == 2048 and m.df == pytest.approx(FS / 2048)
        k1 = int(round(F1 / m.df))
        fwd, rev = np.asarray(m.full_forward), np.asarray(m.full_reverse)
        assert np.argmax(fwd[1:]) + 1 in (k1 - 1, k1, k1 + 1) and fwd[k1 - 1:k1 + 2].max() > 5 * rev[k1 - 1:k1 + 2].max()
        assert not any(t.startswith("/truth") for t in subscribed_topics(node))
    finally:
        rig.close()


def test_fft_monitor_rejects_out_of_range_parameters_with_a_reason(ctx):
    from rclpy.parameter import Parameter

    from tpjb_rig.nodes.fft_monitor import FftMonitorNode

    node = FftMonitorNode(context=ctx)
    try:
        res = node.set_parameters([Parameter("window", value="kaiser")])[0]
        assert not res.successful and "window" in res.reason
        assert not node.set_parameters([Parameter("n_fft", value=10)])[0].successful
        assert not node.set_parameters([Parameter("channels", value="journal_l,bogus")])[0].successful
        assert node.set_parameters([Parameter("n_fft", value=1024)])[0].successful and node.stream.n_fft == 1024
    finally:
        node.destroy_node()


def test_poincare_monitor_finds_period_2_at_the_exact_keyphasor_points(ctx):
    from rclpy.parameter import Parameter

    from tpjb_rig.nodes.poincare_monitor import PoincareMonitorNode

    node = PoincareMonitorNode(context=ctx, parameter_overrides=[Parameter("window", value=64),
                                                             Parameter("publish_every", value=16),
                                                             Parameter("min_points", value=36)])
    rig = Rig(ctx, node)
    try:
        rig.wait_matched("/monitor/poincare")
        rig.publish_run(90)  # 150 revolutions
        got = [m for m in rig.got["poincare"] if m.channel == "journal_l"]
        assert got, "no PoincareSet"
        m = got[-1]
        assert m.regime == "P2" and m.period == 2 and m.speed_rpm == pytest.approx(RPM)
        # points at the marks (th = 2 pi k): z = 20 e^{-j123} + 5 (-1)^k - 4 - 40j
        base = 20e-6 * np.exp(-1j * np.radians(123.0)) - 4e-6 - 40e-6j
        x = np.asarray(m.x)
        assert sorted({round(v * 1e8) for v in x}) == sorted({round((base.real + s * 5e-6) * 1e8) for s in (1, -1)})
        assert not any(t.startswith("/truth") for t in subscribed_topics(node))
    finally:
        rig.close()


def test_rub_detector_stays_ok_on_clean_motion_and_alarms_on_a_truncated_orbit(ctx):
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.parameter import Parameter

    from tpjb_rig.nodes.rub_detector import RubDetectorNode

    node = RubDetectorNode(context=ctx, parameter_overrides=[Parameter("window", value=2048),
                                                         Parameter("hop", value=1024)])
    rig = Rig(ctx, node)
    try:
        rig.wait_matched("/monitor/rub")
        rig.publish_run(50, "p2")
        clean, clean_diag = list(rig.got["rub"]), list(rig.got["diag"])
        assert clean and not any(m.rub for m in clean)
        assert clean_diag and all(d.status[0].level == DiagnosticStatus.OK for d in clean_diag)
        rig.got["rub"].clear()
        rig.got["diag"].clear()
        rig.publish_run(50, "rub", t0=0.05 + 50 * 100 / FS)
        m = rig.got["rub"][-1]
        assert m.rub and m.score > 0.9 and "journal_l.clip_index" in m.flags
        names = list(m.feature_names)
        assert names and len(names) == len(m.feature_values)
        assert m.feature_values[names.index("journal_l.clearance_use")] == pytest.approx(0.97, rel=0.01)
        assert rig.got["diag"][-1].status[0].level == DiagnosticStatus.ERROR
        assert not any(t.startswith("/truth") for t in subscribed_topics(node))
    finally:
        rig.close()
