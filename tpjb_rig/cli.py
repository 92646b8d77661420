"""The `tpjb-rig` command: argument parsing only; each subcommand's work lives in its own module.

Handlers are imported lazily ("module:function") so `tpjb-rig modes` never imports rclpy or rerun.
Every handler takes the parsed `argparse.Namespace` and returns a process exit code.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from .errors import TpjbRigError

DEFAULT_CONFIG = "config/paper.yaml"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default=None, help=f"YAML config (default: {DEFAULT_CONFIG} of the package)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value by dotted path, e.g. --set bearing.preload=0.3 (repeatable)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tpjb-rig", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    # --- physics core (tpjb_rig.model) -------------------------------------------------------
    p = sub.add_parser("modes", help="natural frequencies of the rotor (first 8, Hz)")
    _common(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--support-stiffness", type=float, default=None, metavar="K_N_per_m",
                   help="linear isotropic undamped supports of K at both journals")
    g.add_argument("--speed", type=float, default=None, metavar="RPM", help="supports = linearised TPJBs at this speed")
    p.add_argument("--n", type=int, default=8, help="number of frequencies to print")
    p.set_defaults(handler="tpjb_rig.model.commands:cmd_modes")

    p = sub.add_parser("bearing", help="one bearing's static equilibrium, K and C")
    _common(p)
    p.add_argument("--speed", type=float, required=True, metavar="RPM")
    p.add_argument("--load", type=float, default=None, metavar="N",
                   help="static load towards -Y (default: half the rotor weight)")
    p.add_argument("--isoviscous", action="store_true", help="THD off, viscosity at the reference temperature")
    p.set_defaults(handler="tpjb_rig.model.commands:cmd_bearing")

    p = sub.add_parser("simulate", help="time integration at one speed and unbalance -> file + summary")
    _common(p)
    p.add_argument("--speed", type=float, required=True, metavar="RPM")
    p.add_argument("--unbalance", type=float, required=True, metavar="ME_kg_m")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--revolutions", type=float, default=None)
    g.add_argument("--duration", type=float, default=None, metavar="S")
    p.add_argument("--sample-rate", type=float, default=None, metavar="HZ")
    p.add_argument("--transient-revolutions", type=float, default=None,
                   help="revolutions discarded before the summary (default from config)")
    p.add_argument("--isoviscous", action="store_true")
    p.add_argument("--out", required=True, help="output file (.npz or .h5)")
    p.set_defaults(handler="tpjb_rig.model.commands:cmd_simulate")

    # --- ROS 2 rig (tpjb_rig.nodes / tpjb_rig.record) -----------------------------------------
    p = sub.add_parser("run", help="launch the rig: one process per node, record MCAP, view in rerun")
    _common(p)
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
    p.set_defaults(handler="tpjb_rig.nodes.launcher:cmd_run")

    p = sub.add_parser("view", help="turn a rig MCAP into an .rrd with the rig blueprint")
    p.add_argument("mcap")
    p.add_argument("--out", default=None, help="output .rrd (default: the MCAP path with .rrd)")
    p.add_argument("--config", default=None,
                   help=f"rig YAML whose bearing clearance is drawn around the journal orbits (default: {DEFAULT_CONFIG})")
    p.set_defaults(handler="tpjb_rig.record.rerun_log:cmd_view")

    p = sub.add_parser("score", help="precision/recall of the rub detector against recorded ground truth")
    p.add_argument("mcap")
    p.add_argument("--json", action="store_true")
    p.add_argument("--rerun", action="store_true",
                   help="replay the recorded probes through the detector even if /monitor/rub was recorded")
    p.add_argument("--window", type=int, default=4096, metavar="SAMPLES", help="detector window (default 4096)")
    p.add_argument("--hop", type=int, default=2048, metavar="SAMPLES", help="samples between decisions (replay)")
    p.add_argument("--min-force", type=float, default=0.0, metavar="N",
                   help="truth = a pad's peak asperity force above N (default: any asperity contact)")
    p.set_defaults(handler="tpjb_rig.analysis.rub:cmd_score")

    # --- studies (tpjb_rig.analysis.sweeps) ----------------------------------------------------
    p = sub.add_parser("sweep", help="bifurcation sweep over speed or unbalance (Dask)")
    sp = p.add_subparsers(dest="parameter", required=True)
    for name, unit in (("speed", "RPM"), ("unbalance", "KG_M")):
        q = sp.add_parser(name)
        _common(q)
        q.add_argument("--from", dest="start", type=float, required=True, metavar=unit)
        q.add_argument("--to", dest="stop", type=float, required=True, metavar=unit)
        q.add_argument("--step", type=float, required=True, metavar=unit)
        if name == "speed":
            q.add_argument("--unbalance", type=float, default=None, metavar="KG_M")
        else:
            q.add_argument("--speed", type=float, default=None, metavar="RPM")
        q.add_argument("--out", required=True, metavar="DIR")
        q.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT")
        q.add_argument("--workers", type=int, default=None,
                       help="LocalCluster processes (default: the cores); 0 = run in this process without Dask")
        q.add_argument("--chains", type=int, default=None,
                       help="continuation chains per direction (default 1; part of the stored spec)")
        q.add_argument("--system-factory", default=None, metavar="MODULE:CALLABLE",
                       help="(config, overrides) -> system with .stepper() (default RotorBearingSystem.from_config)")
        q.add_argument("--lyapunov-renorms", type=int, default=None, metavar="N",
                       help="aperiodic points: model largest Lyapunov exponent over N revolutions (0 = off)")
        q.add_argument("--excerpt-revolutions", type=int, default=None,
                       help="steady-state revolutions of waveform stored per point (default 20)")
        q.add_argument("--seed", type=int, default=None, help="base seed of every random choice (default fixed)")
        q.add_argument("--transient-revolutions", type=int, default=None)
        q.add_argument("--sampled-revolutions", type=int, default=None)
        q.add_argument("--direction", choices=["up", "down", "both"], default="both")
        q.set_defaults(handler="tpjb_rig.analysis.sweeps:cmd_sweep")

    p = sub.add_parser("figures", help="regenerate the paper's figures from a sweep store")
    p.add_argument("dir", help="a sweep store, or a directory holding sweep stores")
    p.add_argument("--out", default=None, help="figure directory (default DIR/figures)")
    p.add_argument("--no-compute", action="store_true",
                   help="do not run the two 6000 rpm points (smooth/rough) of Fig 4 if they are missing")
    p.set_defaults(handler="tpjb_rig.analysis.figures:cmd_figures")

    # --- periodic orbits (tpjb_rig.analysis.periodic / continuation) ---------------------------
    from .cli_periodic import add_parsers as add_periodic_parsers   # "tpjb_rig.cli_periodic:..." handlers
    add_periodic_parsers(sub, _common)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    module, func = args.handler.split(":")
    try:
        handler = getattr(importlib.import_module(module), func)
        return int(handler(args) or 0)
    except TpjbRigError as exc:
        print(f"tpjb-rig {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
