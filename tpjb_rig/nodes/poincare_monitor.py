"""Poincare monitor node: /rig/probes + /rig/keyphasor -> /monitor/poincare (PoincareSet per probe pair).

Run: python -m tpjb_rig.nodes.poincare_monitor --ros-args -p window:=256 -p tol_rel:=0.03
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult

from ..analysis.classify import PoincareMonitor as PoincareStream
from ..analysis.poincare import MAX_PERIOD
from ..record.messages import poincare_msg
from .common import declare_float, declare_int, run_node
from .probe_monitor import ProbeMonitorNode, check_channels, parse_channels


class PoincareMonitorNode(ProbeMonitorNode):
    """Once-per-rev points at the exact keyphasor angle and their motion class over a sliding window."""

    def __init__(self, **kwargs):
        super().__init__("poincare_monitor", **kwargs)
        declare_int(self, "window", 256, 12, 100000, "Poincare points kept and classified (revolutions)")
        declare_int(self, "publish_every", 16, 1, 100000, "new points between published sets")
        declare_int(self, "min_points", 36, 3, 100000, "points needed before the first set")
        # measured points carry probe noise and keyphasor jitter (about 1 % of the pk-pk): the tolerance sits above it
        declare_float(self, "tol_rel", 0.03, 1e-6, 0.5, "period tolerance relative to the orbit peak-to-peak")
        declare_int(self, "max_period", MAX_PERIOD, 1, 64, "largest period n reported as Pn")
        self.declare_channels()
        self.add_on_set_parameters_callback(self.on_set)
        self.add_post_set_parameters_callback(lambda params: self.rebuild())
        self.pub = self.rig_publisher("/monitor/poincare")
        self.subscribe_probes()
        self.rebuild()

    def on_set(self, params) -> SetParametersResult:
        res = check_channels(params)
        if not res.successful:
            return res
        values = {n: self.get_parameter(n).value for n in ("window", "publish_every", "min_points")}
        values.update({p.name: p.value for p in params if p.name in values})
        if not values["publish_every"] <= values["window"] or not values["min_points"] <= values["window"]:
            return SetParametersResult(successful=False, reason=f"publish_every and min_points must be <= window "
                                                                f"(got {values})")
        return SetParametersResult(successful=True)

    def rebuild(self) -> None:
        """New stream from the current parameters (points restart)."""
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        self.stream = PoincareStream(parse_channels(g("channels")), g("window"), g("publish_every"),
                                     g("min_points"), g("tol_rel"), g("max_period"))

    def publish_result(self, result, msg) -> None:
        for update in result:
            self.pub.publish(poincare_msg(update))
            self.published += 1


def main(args=None) -> int:
    return run_node(PoincareMonitorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
