"""Simulator node (linear stand-in model): parameter ranges, run-time speed ramp and unbalance step, divergence."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tpjb_rig.errors import IntegrationDiverged
from tpjb_rig.model.linear_rotor import LinearRotorSystem

from .ros_support import next_domain_id, spin_until

pytestmark = pytest.mark.ros


@pytest.fixture
def rig():
    """A simulator (linear model, as fast as possible) and a probe node in one private context."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from tpjb_rig.nodes.simulator import SimulatorNode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=next_domain_id())
    sim = SimulatorNode(context=ctx, parameter_overrides=[
        Parameter("model", value="linear"), Parameter("real_time_factor", value=0.0),
        Parameter("wait_for_node", value="test_probe"), Parameter("speed_rpm", value=6000.0)])
    probe = rclpy.create_node("test_probe", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(sim)
    ex.add_node(probe)
    try:
        yield sim, probe, ex
    finally:
        ex.shutdown()
        sim.destroy_node()
        probe.destroy_node()
        ctx.try_shutdown()


def subscribe_all(probe, store: dict):
    """Subscribe the probe node to every simulator topic, appending messages to store[topic]."""
    from tpjb_rig.nodes.common import RECORD_QOS, SIMULATOR_TOPICS, TOPICS, msg_class

    for topic in SIMULATOR_TOPICS:
        store[topic] = []
        probe.create_subscription(msg_class(TOPICS[topic][0]), topic, store[topic].append, RECORD_QOS)


def set_params(probe, ex, values: dict):
    """Set simulator parameters through the parameter service; returns the SetParametersResult list."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(probe, "rig_simulator")
    assert spin_until(ex, client.services_are_ready, 15.0)
    fut = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
    ex.spin_until_future_complete(fut, timeout_sec=15.0)
    return fut.result().results


def stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_out_of_range_and_unknown_choice_parameters_are_rejected_with_a_reason(rig):
    sim, probe, ex = rig
    res = set_params(probe, ex, {"speed_rpm": 99999.0})
    assert not res[0].successful and res[0].reason
    res = set_params(probe, ex, {"surface": "wet"})
    assert not res[0].successful and "rough" in res[0].reason and "smooth" in res[0].reason
    res = set_params(probe, ex, {"block_size": 0})
    assert not res[0].successful and res[0].reason
    res = set_params(probe, ex, {"config": "/nonexistent/rig.yaml"})
    assert not res[0].successful and "no such file" in res[0].reason
    assert sim.get_parameter("speed_rpm").value == 6000.0 and sim.get_parameter("surface").value == "rough"
    assert set_params(probe, ex, {"unbalance": 0.01})[0].successful


def test_speed_ramp_at_run_time_shows_in_probe_blocks_and_keyphasor(rig):
    sim, probe, ex = rig
    got = {}
    subscribe_all(probe, got)
    assert spin_until(ex, lambda: len(got["/rig/probes"]) >= 20, 30.0)
    n0 = len(got["/rig/probes"])
    assert all(r.successful for r in set_params(probe, ex, {"ramp_rpm_per_s": 1000.0, "speed_rpm": 7200.0}))
    assert spin_until(ex, lambda: got["/rig/probes"][-1].speed_rpm == 7200.0, 60.0)
    assert spin_until(ex, lambda: len(got["/truth/keyphasor"][-1].marks) and
                      got["/truth/keyphasor"][-1].speed_rpm[0] == 7200.0 and len(got["/rig/probes"]) > n0 + 150, 60.0)
    blocks = got["/rig/probes"][n0:]
    t = np.array([stamp(m) for m in blocks])
    v = np.array([m.speed_rpm for m in blocks])
    ramp = (v > 6000.0) & (v < 7199.0)
    assert ramp.sum() > 50                             # 1.2 s of ramp = 120 blocks, all delivered
    slope = np.polyfit(t[ramp], v[ramp], 1)[0]
    assert slope == pytest.approx(1000.0, rel=0.01)
    assert v[-1] == pytest.approx(7200.0)
    # once-per-rev marks after the ramp are 60/7200 s apart
    marks = [mk.sec + mk.nanosec * 1e-9 for m in got["/truth/keyphasor"][-3:] for mk in m.marks]
    assert np.diff(marks) == pytest.approx(60.0 / 7200.0, rel=1e-6)
    assert any(s.state == "ramping" for s in got["/rig/status"])


def test_unbalance_step_at_run_time_scales_the_disk_orbit_linearly(rig):
    sim, probe, ex = rig
    got = {}
    subscribe_all(probe, got)

    def orbit_radius(msgs) -> float:
        """Mean radius of the disk orbit about its centre over the last 50 blocks."""
        x = np.concatenate([np.asarray(m.disk_x) for m in msgs[-50:]])
        y = np.concatenate([np.asarray(m.disk_y) for m in msgs[-50:]])
        return float(np.mean(np.hypot(x - x.mean(), y - y.mean())))

    # 3 simulated s per level: the slowest mode decays with tau = 0.32 s, so the transient is < 1e-3
    assert spin_until(ex, lambda: len(got["/truth/probes"]) >= 300, 60.0)
    r1 = orbit_radius(got["/truth/probes"])
    assert set_params(probe, ex, {"unbalance": 0.0346 * 2.5})[0].successful
    n0 = len(got["/truth/probes"])
    assert spin_until(ex, lambda: len(got["/truth/probes"]) >= n0 + 300, 60.0)
    r2 = orbit_radius(got["/truth/probes"])
    assert r2 / r1 == pytest.approx(2.5, rel=0.01)
    assert got["/rig/status"][-1].unbalance == pytest.approx(0.0865)
    # and the level is the analytic Jeffcott response: |Q_disk| = m e w^2 / |k_dyn|
    sys_ = LinearRotorSystem.from_config(None)
    assert r2 == pytest.approx(abs(sys_.steady_response(6000.0, 0.0865)[4]), rel=0.01)


def test_published_counts_and_status_agree_with_what_arrived(rig):
    sim, probe, ex = rig
    got = {}
    subscribe_all(probe, got)
    assert spin_until(ex, lambda: len(got["/rig/probes"]) >= 55, 60.0)
    sim.done = True                                        # stop stepping; let in-flight messages arrive
    spin_until(ex, lambda: False, 1.0)
    report = sim.report()
    assert {t: len(v) for t, v in got.items()} == report["counts"]
    last = got["/rig/status"][-1]
    assert last.blocks_published <= report["blocks"] and last.samples_published == 100 * last.blocks_published
    dt = np.diff([stamp(m) for m in got["/rig/probes"]])
    assert dt == pytest.approx(0.01, abs=1e-9)           # 100-sample blocks at 10 kHz
    assert all(len(m.disk_x) == 100 and m.sample_rate == 10000.0 for m in got["/rig/probes"])


class DivergingStepper:
    """A stepper whose next block diverges (what the real model raises on film collapse)."""

    t, speed_rpm, revolution = 0.5, 6000.0, 50

    def advance(self, n):
        raise IntegrationDiverged("journal beyond 1.5 C_p", self.t, self.speed_rpm)

    def state(self):
        return np.zeros(12)


def test_integration_divergence_publishes_an_error_status_and_stops(rig):
    sim, probe, ex = rig
    got = {}
    subscribe_all(probe, got)
    assert spin_until(ex, lambda: len(got["/rig/probes"]) >= 5, 30.0)
    sim.runner.stepper = DivergingStepper()              # the runner drives whatever stepper it holds
    assert spin_until(ex, lambda: sim.done, 10.0)
    published = dict(sim.counts)
    spin_until(ex, lambda: any(s.state.startswith("error") for s in got["/rig/status"]), 5.0)
    spin_until(ex, lambda: False, 1.0)                    # timers keep firing: nothing more may go out
    errors = [s for s in got["/rig/status"] if s.state.startswith("error")]
    assert len(errors) == 1 and "1.5 C_p" in errors[0].state and math.isclose(errors[0].sim_time, 0.5)
    assert sim.exit_code == 1 and sim.counts == published
    assert len(got["/rig/probes"]) == published["/rig/probes"] and got["/rig/status"][-1] is errors[0]
