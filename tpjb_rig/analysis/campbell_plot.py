"""Campbell diagram (damped frequency vs speed, forward solid / backward dashed, 1X and 2X lines, critical speeds)
and stability map (damping ratio vs speed) of `model.eigen.campbell` results, as PNG + JSON."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

WHIRL_STYLE = {"forward": "-", "backward": "--", "mixed": ":"}
WHIRL_MARKER = {"forward": "^", "backward": "v", "mixed": "d"}


def write_campbell(res: dict, crit: list[dict], operating: tuple[float, float], out, payload: dict) -> list[Path]:
    """campbell.png, stability.png and campbell.json in `out` (written to temp names, then renamed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    speeds = np.asarray(res["speeds_rpm"])
    n = min(len(r) for r in res["modes"])
    files = []
    fig, ax = plt.subplots(figsize=(9, 6))
    for i, s in enumerate(speeds):
        for m in res.get("pad_modes", [[]] * len(speeds))[i]:
            ax.plot(s, m.frequency_hz, ".", color="0.8", ms=4)
    for m in range(n):
        f = np.array([r[m].frequency_hz for r in res["modes"]])
        z = np.array([r[m].damping_ratio for r in res["modes"]])
        whirl = [r[m].whirl for r in res["modes"]]
        ax.plot(speeds, f, "-", color="0.6", lw=0.6)
        for i in range(len(speeds)):
            ax.plot(speeds[i], f[i], WHIRL_MARKER[whirl[i]], color=_zeta_colour(z[i]), ms=6)
    for order, style in ((1.0, "k-"), (2.0, "k-.")):
        ax.plot(speeds, order * speeds / 60.0, style, lw=0.8, label=f"{order:g}X")
    for c in crit:
        ax.plot(c["speed_rpm"], c["frequency_hz"], "o", mfc="none", mec="tab:red", ms=9)
    ax.axvspan(operating[0] - 1e-9, operating[1] + 1e-9, color="tab:green", alpha=0.12, label="operating range")
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("damped natural frequency [Hz]")
    f_top = max(max(r[m].frequency_hz for r in res["modes"]) for m in range(n))
    ax.set_ylim(0, min(f_top * 1.05, 2.2 * speeds[-1] / 60.0))
    ax.set_title("Campbell diagram (^ forward, v backward, d mixed whirl; colour: damping ratio, red < 0 unstable;\n"
                 "grey dots: pad modes; circles: critical speeds on 1X)", fontsize=10)
    ax.legend(loc="upper left")
    fig.tight_layout()
    files.append(_save(fig, out / "campbell.png", plt))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for m in range(n):
        z = np.array([r[m].damping_ratio for r in res["modes"]])
        ax.plot(speeds, z, "-o", ms=3, label=f"branch {m + 1}")
    ax.axhline(0.0, color="tab:red", lw=1.0)
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("damping ratio zeta [-]")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_title("Stability map (zeta < 0: unstable)")
    ax.legend(ncol=4, fontsize=8)
    fig.tight_layout()
    files.append(_save(fig, out / "stability.png", plt))
    tmp = out / ".campbell.json.tmp"
    tmp.write_text(json.dumps(payload, indent=1) + "\n")
    tmp.replace(out / "campbell.json")
    files.append(out / "campbell.json")
    return files


def _zeta_colour(z: float):
    if z < 0:
        return "tab:red"
    return (0.1, 0.2 + 0.6 * min(z / 0.1, 1.0), 0.9 - 0.6 * min(z / 0.1, 1.0))


def _save(fig, path: Path, plt) -> Path:
    tmp = path.with_name("." + path.name)
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    tmp.replace(path)
    return path
