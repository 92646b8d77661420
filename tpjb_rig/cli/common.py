"""Pieces every `tpjb-rig` command shares: the common options and text-or-JSON output."""
from __future__ import annotations

import argparse
import json
import sys

DEFAULT_CONFIG = "config/paper.yaml"


def add_common(p: argparse.ArgumentParser) -> None:
    """--config, --set KEY=VALUE (repeatable) and --json."""
    p.add_argument("--config", default=None, help=f"YAML config (default: {DEFAULT_CONFIG} of the package)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value by dotted path, e.g. --set bearing.preload=0.3 (repeatable)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")


def emit(args, payload: dict, text_lines: list[str]) -> None:
    """Print the payload as JSON with --json, else the human-readable lines."""
    if args.json:
        json.dump(payload, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print("\n".join(text_lines))


def load_cfg(args):
    """The validated config of a command line (--config, --set, --isoviscous)."""
    from ..model.params import load_config
    overrides = list(args.overrides or [])
    if getattr(args, "isoviscous", False):
        overrides.append("thd.enabled=false")
    return load_config(args.config, overrides)
