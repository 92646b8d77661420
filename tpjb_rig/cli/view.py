"""`tpjb-rig view run.mcap`: an .rrd with the rig blueprint from a recording."""
from __future__ import annotations

from pathlib import Path

from .common import DEFAULT_CONFIG


def add_parsers(sub) -> None:
    """The view subcommand."""
    p = sub.add_parser("view", help="turn a rig MCAP into an .rrd with the rig blueprint")
    p.add_argument("mcap")
    p.add_argument("--out", default=None, help="output .rrd (default: the MCAP path with .rrd)")
    p.add_argument("--config", default=None,
                   help=f"rig YAML whose bearing clearance is drawn around the journal orbits (default: {DEFAULT_CONFIG})")
    p.set_defaults(handler=run_view)


def run_view(args) -> int:
    """Write the .rrd (nothing left behind on failure) and say how to open it."""
    from ..model.params import PAPER_CONFIG
    from ..record.rerun_replay import mcap_to_rrd
    from ..record.rig_logger import bearing_clearance

    mcap_path = Path(args.mcap)
    out = Path(args.out) if args.out else mcap_path.with_suffix(".rrd")
    config = args.config if args.config is not None else (PAPER_CONFIG if PAPER_CONFIG.is_file() else None)
    if not mcap_path.is_file():
        from ..errors import TpjbRigError
        raise TpjbRigError(f"MCAP file '{mcap_path}' does not exist")
    counts = mcap_to_rrd(mcap_path, out, clearance=bearing_clearance(config))
    print(f"wrote {out} ({', '.join(f'{k} {v}' for k, v in sorted(counts.items()))}); open it with: rerun {out}")
    return 0
