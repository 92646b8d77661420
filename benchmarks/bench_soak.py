"""Soak benchmark: a long linear run at real time; RSS of every node process sampled, slope (MB/min) fitted per node.

Usage: .venv/bin/python benchmarks/bench_soak.py --minutes 10 --json [--viewer rrd|web|none] [--interval S]
           [--keep DIR] [-- more `tpjb-rig run` args, e.g. --nodes simulator,recorder]
Nodes are the launcher's children whose command line holds `tpjb_rig.nodes.<name>`; a rerun server started by
the bridge is reported as `rerun_server`. The slope is a least-squares line over the samples after --warmup s.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_rig import machine, node_name  # noqa: E402
from tpjb_rig.nodes.env import default_domain_id, ros_env  # noqa: E402


def process_name(proc: psutil.Process) -> str | None:
    """Rig node name, 'rerun_server' for the bridge's `rerun --serve-web` child, else None."""
    name = node_name(proc)
    if name is not None:
        return name
    try:
        cmd = proc.cmdline()
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        return None
    return "rerun_server" if cmd and Path(cmd[0]).name == "rerun" and "--serve-web" in cmd else None


def sample_rss(launcher: subprocess.Popen, interval: float) -> dict[str, list[tuple[float, float]]]:
    """name -> [(wall s since start, RSS MB)] sampled every `interval` s until the launcher exits."""
    samples: dict[str, list[tuple[float, float]]] = {}
    parent = psutil.Process(launcher.pid)
    t0 = time.monotonic()
    while launcher.poll() is None:
        try:
            children = parent.children(recursive=True)
        except psutil.NoSuchProcess:
            break
        now = time.monotonic() - t0
        for child in children:
            name = process_name(child)
            if name is None:
                continue
            try:
                samples.setdefault(name, []).append((now, child.memory_info().rss / 2**20))
            except psutil.NoSuchProcess:
                pass
        time.sleep(interval)
    return samples


def slope_mb_per_min(points: list[tuple[float, float]], warmup: float) -> float | None:
    """Least-squares RSS slope after the warm-up (None with fewer than 3 samples)."""
    pts = np.array([p for p in points if p[0] >= warmup])
    if len(pts) < 3:
        return None
    return float(np.polyfit(pts[:, 0] / 60.0, pts[:, 1], 1)[0])


def run(minutes: float, viewer: str, interval: float, warmup: float, out_dir: Path, extra: list[str]) -> dict:
    mcap = out_dir / "rig.mcap"
    duration = 60.0 * minutes
    domain = default_domain_id()
    cmd = [sys.executable, "-m", "tpjb_rig.cli", "run", "--model", "linear", "--duration", f"{duration:g}",
           "--real-time-factor", "1", "--viewer", viewer, "--record", str(mcap), "--domain-id", str(domain), *extra]
    load_start = os.getloadavg()
    t0 = time.monotonic()
    launcher = subprocess.Popen(cmd, env=ros_env(domain), cwd=str(ROOT), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    rss = sample_rss(launcher, interval)
    stdout, stderr = launcher.communicate()
    wall = time.monotonic() - t0
    sim = {}
    try:
        sim = json.loads((out_dir / "simulator.json").read_text())
    except (OSError, ValueError):
        pass
    sim_time = float(sim.get("sim_time") or 0.0)
    files = {}
    for p in (mcap, out_dir / "rig.rrd"):
        if p.is_file():
            size = p.stat().st_size / 2**20
            files[p.name] = {"MB": round(size, 2), "MB_per_sim_s": round(size / sim_time, 3) if sim_time else None}
    nodes = {}
    for name, pts in sorted(rss.items()):
        values = [v for _, v in pts]
        nodes[name] = {"rss_first_MB": round(values[0], 1), "rss_last_MB": round(values[-1], 1),
                       "rss_max_MB": round(max(values), 1), "samples": len(pts),
                       "slope_MB_per_min": (None if (s := slope_mb_per_min(pts, warmup)) is None else round(s, 3))}
    return {"benchmark": "bench_soak", "command": " ".join(cmd[1:]), "minutes": minutes, "viewer": viewer,
            "exit_code": launcher.returncode, "wall_s": round(wall, 1), "sim_time_s": sim_time,
            "real_time_factor_achieved": sim.get("real_time_factor"), "warmup_s": warmup, "interval_s": interval,
            "nodes": nodes, "files": files,
            "max_slope_MB_per_min": max((n["slope_MB_per_min"] for n in nodes.values()
                                         if n["slope_MB_per_min"] is not None), default=None),
            "load_avg_start": load_start, "load_avg_end": os.getloadavg(),
            "stdout_tail": stdout.strip().splitlines()[-6:],
            "stderr_tail": stderr.strip().splitlines()[-5:] if launcher.returncode else []}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="simulated (= wall) minutes at real time")
    ap.add_argument("--json", action="store_true", help="print JSON (the only output; kept for the Makefile)")
    ap.add_argument("--viewer", choices=["rrd", "web", "none"], default="rrd")
    ap.add_argument("--interval", type=float, default=5.0, help="wall s between RSS samples")
    ap.add_argument("--warmup", type=float, default=60.0, help="wall s left out of the slope fit (start-up, JIT)")
    ap.add_argument("--keep", default=None, metavar="DIR", help="run directory to keep (default: a temp dir)")
    ap.add_argument("extra", nargs=argparse.REMAINDER, help="after --: more `tpjb-rig run` arguments")
    args = ap.parse_args()
    extra = args.extra[1:] if args.extra[:1] == ["--"] else args.extra
    if args.keep:
        Path(args.keep).mkdir(parents=True, exist_ok=True)
        result = run(args.minutes, args.viewer, args.interval, args.warmup, Path(args.keep), extra)
    else:
        with tempfile.TemporaryDirectory(prefix="bench_soak_") as tmp:
            result = run(args.minutes, args.viewer, args.interval, args.warmup, Path(tmp), extra)
    result["machine"] = machine()
    print(json.dumps(result, indent=2))
    return 0 if result["exit_code"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
