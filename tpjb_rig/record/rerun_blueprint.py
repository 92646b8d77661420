"""The rig's rerun blueprint: timebase and orbits; spectra, full spectra, cascades, Poincare; status and alarms."""
from __future__ import annotations

import rerun.blueprint as rrb

from .rerun_log import BEARING_OF_CHANNEL, CHANNEL_TITLES, VIEW_ORDER, TIMELINE


def orbit_views(channel: str):
    """Orbit view of a probe pair, zoomed on the orbit; journals get a second tab inside the clearance circle."""
    name = f"Orbit {CHANNEL_TITLES[channel]} [um]"
    if channel not in BEARING_OF_CHANNEL:
        return rrb.Spatial2DView(origin=f"/orbit/{channel}", name=name)
    return rrb.Tabs(
        rrb.Spatial2DView(origin=f"/orbit/{channel}", contents=["+ $origin/**", "- $origin/clearance"], name=name),
        rrb.Spatial2DView(origin=f"/orbit/{channel}", name=f"{name} in clearance C_b"),
        active_tab=0,
    )


def make_blueprint(timebase_window: float = 0.05) -> rrb.Blueprint:
    """The rig layout: timebase + three orbits; spectra, full spectra, cascades, Poincare; status and alarms."""
    recent = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.cursor_relative(seconds=-timebase_window),
                                  end=rrb.TimeRangeBoundary.cursor_relative())

    def tabs(make, prefix: str):
        return rrb.Tabs(*[make(ch, f"{prefix} {CHANNEL_TITLES[ch]}") for ch in VIEW_ORDER], active_tab=0)

    top = rrb.Horizontal(
        rrb.TimeSeriesView(origin="/timebase", name="Timebase [um]", time_ranges=recent,
                           plot_legend=rrb.PlotLegend(visible=False)),
        *[orbit_views(ch) for ch in VIEW_ORDER],
        column_shares=[2, 1, 1, 1],
    )
    middle = rrb.Horizontal(
        tabs(lambda ch, n: rrb.BarChartView(origin=f"/spectrum/{ch}", name=n + " [um 0-pk]"), "Spectrum"),
        tabs(lambda ch, n: rrb.BarChartView(origin=f"/full_spectrum/{ch}", name=n + " [um] (-f reverse, +f forward)",
                                            plot_legend=rrb.PlotLegend(visible=False)), "Full spectrum"),
        tabs(lambda ch, n: rrb.Spatial2DView(origin=f"/cascade/{ch}", name=n + " (x: order)"), "Cascade"),
        tabs(lambda ch, n: rrb.Spatial2DView(origin=f"/poincare/{ch}", name=n + " [um]"), "Poincare"),
    )
    bottom = rrb.Horizontal(
        rrb.Tabs(
            rrb.TimeSeriesView(origin="/status/speed", name="Speed [rpm]"),
            rrb.TimeSeriesView(origin="/regime", name="Period / 0-1 test"),
            rrb.TimeSeriesView(origin="/truth", name="Ground truth contact"),
            rrb.TimeSeriesView(origin="/status", contents=["/status/real_time_factor", "/status/unbalance"],
                               name="Real-time factor, unbalance"),
            active_tab=0,
        ),
        rrb.TimeSeriesView(origin="/rub", name="Rub score / alarm",
                           axis_y=rrb.ScalarAxis(range=(0.0, 1.05), zoom_lock=True)),
        rrb.TextLogView(origin="/alarms", name="Alarms"),
        rrb.TextDocumentView(origin="/status/summary", name="Status"),
        column_shares=[2, 2, 3, 2],
    )
    return rrb.Blueprint(rrb.Vertical(top, middle, bottom, row_shares=[3, 3, 2]), collapse_panels=True)
