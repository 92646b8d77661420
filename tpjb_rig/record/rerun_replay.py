"""Replay a rig MCAP through `RigLogger` into an .rrd with the rig blueprint (`tpjb-rig view`)."""
from __future__ import annotations

import os
from pathlib import Path

import rerun as rr

from ..errors import TpjbRigError
from .mcap_reader import iter_messages
from .rerun_blueprint import make_blueprint
from .rerun_viewer import new_recording
from .rig_logger import RigLogger


def log_mcap(rec: rr.RecordingStream, mcap_path: str | os.PathLike, *, clearance: float | None = None,
             **logger_options) -> dict[str, int]:
    """Replay a rig MCAP through RigLogger; returns the number of messages handled per kind."""
    logger = RigLogger(rec, clearance=clearance, **logger_options)
    handlers = logger.handlers()
    for topic, _log_ns, msg in iter_messages(mcap_path, handlers):
        handlers[topic](msg)
    logger.flush()
    return logger.counts


def mcap_to_rrd(mcap_path: str | os.PathLike, out: str | os.PathLike, clearance: float | None = None) -> dict[str, int]:
    """Write `out` (.rrd, rig blueprint) from a rig MCAP; returns the counts per kind. Nothing is left on failure."""
    from mcap.exceptions import McapError

    mcap_path, out = Path(mcap_path), Path(out)
    if not mcap_path.is_file():
        raise TpjbRigError(f"MCAP file '{mcap_path}' does not exist")
    rec = new_recording()
    out.parent.mkdir(parents=True, exist_ok=True)
    rec.save(str(out), default_blueprint=make_blueprint())
    problem = None
    counts: dict[str, int] = {}
    try:
        counts = log_mcap(rec, mcap_path, clearance=clearance)
        if not counts:
            problem = f"{mcap_path}: no rig topics found (expected e.g. /rig/probes)"
    except (ValueError, McapError) as exc:
        problem = f"{mcap_path}: {exc}"
    finally:
        rec.flush()
        rec.disconnect()
    if problem:
        out.unlink(missing_ok=True)  # no half-made .rrd left behind
        raise TpjbRigError(problem)
    return counts
