"""FFT monitor node: /rig/probes + /rig/keyphasor -> /monitor/spectrum (one Spectrum per probe pair per hop).

Run: python -m tpjb_rig.nodes.fft_monitor --ros-args -p n_fft:=4096 -p overlap:=0.5 -p window:=hann
"""
from __future__ import annotations

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

from ..analysis.spectra import DEFAULT_ORDERS, WINDOWS, SpectrumMonitor
from ..record.messages import spectrum_msg
from .common import check_choices, declare_float, declare_int, declare_string, run_node
from .probe_monitor import ProbeMonitorNode, check_channels, parse_channels

CHOICES = {"window": WINDOWS}


class FftMonitorNode(ProbeMonitorNode):
    """Hann spectra, keyphasor-referenced nX vectors and full spectrum of each probe pair."""

    def __init__(self, **kwargs):
        super().__init__("fft_monitor", **kwargs)
        declare_int(self, "n_fft", 4096, 64, 65536, "samples per FFT window (bin spacing = sample_rate / n_fft)")
        declare_float(self, "overlap", 0.5, 0.0, 0.95, "fraction of overlap between consecutive windows")
        declare_string(self, "window", "hann", "FFT window", WINDOWS)
        self.declare_channels()
        self.declare_parameter("orders", list(DEFAULT_ORDERS),
                               ParameterDescriptor(description="nX orders to report (> 0, distinct)"))
        self.add_on_set_parameters_callback(self.on_set)
        self.add_post_set_parameters_callback(lambda params: self.rebuild())
        self.pub = self.rig_publisher("/monitor/spectrum")
        self.subscribe_probes()
        self.rebuild()

    def on_set(self, params) -> SetParametersResult:
        for check in (lambda ps: check_choices(ps, CHOICES), check_channels):
            res = check(params)
            if not res.successful:
                return res
        for p in params:
            if p.name == "orders":
                o = np.asarray(p.value, dtype=float)
                if len(o) == 0 or np.any(o <= 0) or len(np.unique(o)) != len(o):
                    return SetParametersResult(successful=False, reason=f"orders = {list(p.value)}: need distinct "
                                                                        "values > 0")
        return SetParametersResult(successful=True)

    def rebuild(self) -> None:
        """New monitor from the current parameters (history restarts)."""
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        self.stream = SpectrumMonitor(parse_channels(g("channels")), g("n_fft"), g("overlap"), g("window"),
                                       tuple(g("orders")))

    def publish_result(self, result, msg) -> None:
        for channel, t_end, ps in result:
            self.pub.publish(spectrum_msg(channel, t_end, msg.sample_rate, self.stream.n_fft, ps))
            self.published += 1


def main(args=None) -> int:
    return run_node(FftMonitorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
