"""`tpjb-rig run`: validate the command line and the config, launch the rig, print its summary."""
from __future__ import annotations

import sys

from ..errors import TpjbRigError
from .common import add_common


def add_parsers(sub) -> None:
    """The rig subcommand."""
    p = sub.add_parser("run", help="launch the rig: one process per node, record MCAP, view in rerun")
    add_common(p)
    p.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated seconds")
    p.add_argument("--record", default=None, metavar="PATH", help="MCAP path (default runs/<stamp>/rig.mcap)")
    p.add_argument("--viewer", choices=["web", "native", "rrd", "none"], default=None)
    p.add_argument("--domain-id", type=int, default=None)
    p.add_argument("--model", choices=["tpjb", "linear"], default=None,
                   help="physics behind the simulator (default tpjb; linear = fast stand-in rotor)")
    p.add_argument("--real-time-factor", type=float, default=None, metavar="RTF",
                   help="sim s per wall s (default 1.0; 0 = as fast as possible)")
    p.add_argument("--nodes", default=None, metavar="LIST",
                   help="comma-separated subset of nodes to start (simulator and recorder always run)")
    p.set_defaults(handler=run_rig)


def check_run_args(args) -> None:
    """Command-line values outside what the nodes accept: a clear error before anything starts."""
    checks = (("--duration", args.duration, 0.0, 1.0e6),
              ("--real-time-factor", args.real_time_factor, 0.0, 100.0),
              ("--domain-id", args.domain_id, 0, 101))
    for flag, value, lo, hi in checks:
        if value is not None and not lo <= value <= hi:
            raise TpjbRigError(f"{flag} = {value!r}: must be in [{lo:g}, {hi:g}]")


def run_rig(args) -> int:
    """Validate, launch, watch, stop, summarise; non-zero if a node failed."""
    from ..model.params import load_config
    from ..nodes.launcher import RunOptions, check_rig_ranges, launch, make_plan, summarize

    check_run_args(args)
    cfg = load_config(args.config, args.overrides)          # ConfigError names the key, before any node starts
    check_rig_ranges(cfg)
    plan = make_plan(RunOptions(duration=args.duration, record=args.record, viewer=args.viewer, nodes=args.nodes,
                                domain_id=args.domain_id, model=args.model,
                                real_time_factor=args.real_time_factor), cfg)
    outcome, problems = launch(plan, announce=lambda text: print(f"tpjb-rig run: {text}", flush=True))
    summary = summarize(plan, outcome)
    print_summary(summary, plan)
    for p in problems:
        print(f"tpjb-rig run: error: {p}", file=sys.stderr)
    if problems:
        return 1
    return 130 if outcome == "interrupted" else 0


def print_summary(s: dict, plan) -> None:
    """Human-readable run summary."""
    sim = s.get("simulator", {})
    print(f"\ntpjb-rig run: {s['outcome']}  (domain {s['domain_id']}, model {sim.get('model', '?')})")
    print(f"  simulated {sim.get('sim_time', 0.0):.3f} s, achieved real-time factor "
          f"{sim.get('real_time_factor', 0.0):.2f}")
    print(f"  {'topic':<20} {'type':<36} {'count':>7} {'rate Hz':>9} {'published':>10}")
    published = sim.get("counts", {})
    for topic, r in sorted(s.get("topics", {}).items()):
        pub = published.get(topic, "")
        print(f"  {topic:<20} {r['type']:<36} {r['count']:>7} {r['rate_hz']:>9.1f} {pub!s:>10}")
    reg, rub = s.get("regime"), s.get("rub")
    print(f"  regime: {reg['regime']} (period {reg['period']}, {reg['channel']})" if reg else "  regime: (no data)")
    print(f"  rub: {'ALARM' if rub['rub'] else 'no rub'} (score {rub['score']:.2f}"
          f"{', ' + ', '.join(rub['flags']) if rub['flags'] else ''})" if rub else "  rub: (no data)")
    for err in sim.get("qos_errors", []) + s.get("recorder", {}).get("errors", []):
        print(f"  WARNING: {err}")
    print(f"  recording: {plan.mcap}")
    if plan.rrd is not None:
        print(f"  rerun file: {plan.rrd}\n  view: .venv/bin/rerun {plan.rrd}   (or .venv/bin/rerun {plan.mcap})")
        if plan.viewer == "web":   # the served viewer stops with the run: say so, and how to get it back
            print(f"  web viewer: stopped with the run; reopen it with: .venv/bin/rerun {plan.rrd} --web-viewer")
    else:
        print(f"  view: .venv/bin/tpjb-rig view {plan.mcap}  then  .venv/bin/rerun <file>.rrd")
