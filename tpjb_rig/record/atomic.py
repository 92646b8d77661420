"""Files written whole or not at all: a temporary file in the same directory, fsync, then rename over the target."""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write `text` to `path` atomically; on any OSError (e.g. ENOSPC) the temporary file is removed and it re-raises,
    so `path` is either its old content or the whole new text, never 0 bytes or half a file."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json_atomic(path: str | Path, payload) -> None:
    """JSON (indented, newline-terminated) written with `write_text_atomic`."""
    write_text_atomic(path, json.dumps(payload, indent=2) + "\n")


def free_space_text(path: str | Path) -> str:
    """'12.0 KiB free of 3.0 MiB on /mnt/x' for the file system holding `path` (or its nearest existing parent)."""
    p = Path(path)
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        usage = shutil.disk_usage(p)
    except OSError as exc:
        return f"free space unknown ({exc.strerror or exc})"
    return f"{human_bytes(usage.free)} free of {human_bytes(usage.total)} on {p}"


def human_bytes(n: float) -> str:
    """1536 -> '1.5 KiB'."""
    for unit in ("B", "KiB", "MiB", "GiB"):
        if abs(n) < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"


RESERVE_BYTES = 256 << 10   # kept free next to a recording: room for its summary and the run's JSON on a full disk


def reserve_path(path: str | Path) -> Path:
    """run/rig.mcap -> run/.rig.mcap.reserve"""
    path = Path(path)
    return path.with_name(f".{path.name}.reserve")


def make_reserve(path: str | Path, size: int = RESERVE_BYTES) -> Path | None:
    """A file of `size` real (not sparse) bytes to delete when the disk fills up; None if even that does not fit."""
    reserve = reserve_path(path)
    try:
        with open(reserve, "wb") as f:
            f.write(b"\0" * size)
            f.flush()
            os.fsync(f.fileno())
        return reserve
    except OSError:
        reserve.unlink(missing_ok=True)
        return None


def release_reserve(path: str | Path) -> None:
    """Delete the reserve of a recording (frees its space), if there is one."""
    try:
        reserve_path(path).unlink(missing_ok=True)
    except OSError:
        pass
