"""`tpjb-rig report run.mcap --out DIR`: Bode, polar, centreline, orbits, spectrum, cascade, trends and zone PNGs
plus a one-page index.html, from the recording alone (analysis/cm_report.py)."""
from __future__ import annotations

from pathlib import Path

from .common import DEFAULT_CONFIG


def add_parsers(sub) -> None:
    """The report subcommand."""
    p = sub.add_parser("report", help="condition-monitoring report of a rig MCAP: PNGs and index.html")
    p.add_argument("mcap")
    p.add_argument("--out", required=True, metavar="DIR", help="report directory (replaced if it holds a report)")
    p.add_argument("--config", default=None,
                   help=f"rig YAML for the clearance circle and the monitoring: zones and alarms (default: the "
                        f"run's config.yaml next to the MCAP, else {DEFAULT_CONFIG})")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set monitoring.rated_speed_rpm=3600 (repeatable)")
    p.add_argument("--slow-roll-rpm", type=float, default=None, metavar="RPM",
                   help="subtract the mean 1X/2X vectors at speeds <= RPM from every vector (default: none)")
    p.add_argument("--channels", default=None, metavar="LIST",
                   help="comma-separated probe channels (default: journal_l,journal_r,disk)")
    p.set_defaults(handler=run_report)


def report_config(mcap: Path, config: str | None, overrides) -> tuple:
    """(Config, source text): --config, else config.yaml beside the MCAP, else the paper's."""
    from ..model.params import PAPER_CONFIG, load_config
    if config is not None:
        path = Path(config)
    elif (mcap.parent / "config.yaml").is_file():
        path = mcap.parent / "config.yaml"
    else:
        path = PAPER_CONFIG
    return load_config(path, list(overrides or [])), str(path)


def run_report(args) -> int:
    """Check the MCAP and the config, analyse, write DIR atomically, print what was written."""
    from ..analysis.cm_report import analyse, load_run, summary_rows, write_report
    from ..errors import TpjbRigError
    from ..model.blocks import CHANNELS

    mcap = Path(args.mcap)
    channels = CHANNELS
    if args.channels:
        channels = tuple(c.strip() for c in args.channels.split(",") if c.strip())
        bad = [c for c in channels if c not in CHANNELS]
        if bad or not channels:
            raise TpjbRigError(f"--channels {args.channels}: allowed {', '.join(CHANNELS)}")
    if args.slow_roll_rpm is not None and not args.slow_roll_rpm > 0:
        raise TpjbRigError(f"--slow-roll-rpm {args.slow_roll_rpm:g}: must be > 0 rpm")
    data = load_run(mcap)
    cfg, source = report_config(mcap, args.config, args.overrides)
    clearance = None
    if cfg.bearing is not None:
        clearance = 0.5 * (cfg.bearing.diameter - cfg.journal_diameter)
    rep = analyse(data, channels, clearance, source, cfg.monitoring, args.slow_roll_rpm)
    files = write_report(rep, args.out)
    rows = summary_rows(rep)
    print(f"wrote {len(files)} files to {args.out} (open {Path(args.out) / 'index.html'})")
    for r in rows:
        print(f"  {r['probe']:<12} 1X max {r['one_x_max_um']:7.2f} um pp at {r['one_x_peak_rpm']:7.0f} rpm  "
              f"direct max {r['direct_max_um']:7.2f} um  zone {r['zone_final']} (worst {r['zone_worst']})  "
              f"alarms: {r['alarms']}")
    return 0
