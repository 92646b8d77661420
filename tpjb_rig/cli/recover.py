"""`tpjb-rig recover F.mcap`: make an unfinished recording (recorder killed, disk full) a valid indexed MCAP."""
from __future__ import annotations

from pathlib import Path


def add_parsers(sub) -> None:
    """The recover subcommand."""
    p = sub.add_parser("recover", help="recover an unfinished MCAP (no footer): every complete message, indexed")
    p.add_argument("mcap")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--out", default=None, metavar="G.mcap",
                       help="recovered file (default: F.recovered.mcap next to F; F itself is left as it is)")
    where.add_argument("--in-place", action="store_true",
                       help="repair F itself: keep its complete chunks, rewrite only the unfinished tail "
                            "(needs no free space beyond a few KiB)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(handler=run_recover)


def default_out(path: Path) -> Path:
    """run/rig.mcap -> run/rig.recovered.mcap."""
    return path.with_name(path.stem + ".recovered" + (path.suffix or ".mcap"))


def run_recover(args) -> int:
    """Recover, then say what the file holds and how to look at it."""
    from ..errors import TpjbRigError
    from ..record.atomic import release_reserve
    from ..record.mcap_recover import is_complete, recover
    from .common import emit

    src = Path(args.mcap)
    if not src.is_file():
        raise TpjbRigError(f"MCAP file '{src}' does not exist")
    out = src if args.in_place else (Path(args.out) if args.out else default_out(src))
    if args.out is None and is_complete(src):
        out = src                                   # nothing to recover, nothing to copy
    rec = recover(src, out)
    release_reserve(src)                            # the dead recorder's disk reserve, if it left one
    if rec.already_complete:
        lines = [f"{src}: already complete (has its summary and footer); "
                 + ("nothing to do" if out == src else f"copied to {out}")]
    else:
        span = f"{rec.start_s:.3f}..{rec.end_s:.3f} s" if rec.end_s is not None else "no messages"
        lines = [f"recovered {out}: {sum(rec.messages.values())} messages in {rec.chunks} chunks, log time {span}",
                 *(f"  {topic:<20} {n:>8}" for topic, n in rec.messages.items()),
                 f"  cut: the unfinished tail of {src} ({rec.tail_bytes} bytes; {rec.stop})"
                 + (f", {rec.salvaged_messages} of its messages salvaged" if rec.salvaged_messages else ""),
                 *([f"  dropped {rec.dropped_chunks} complete chunk(s) to fit the summary on the full disk"]
                   if rec.dropped_chunks else []),
                 f"  view: tpjb-rig view {out}"]
    emit(args, rec.to_dict(), lines)
    return 0
