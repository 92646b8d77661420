"""Once-per-revolution Poincare sections from sampled probe signals, and period-n detection (P1..P12).

Recipe: condition-monitoring.md Sec 5 items 1-2 (exact keyphasor angle by interpolation, tolerance vs size).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

MAX_PERIOD = 12
MIN_REPEATS = 3  # a period-n claim needs the pattern seen at least this many times


def section_times(t_marks: np.ndarray, revolution: np.ndarray, angle: float = 0.0) -> np.ndarray:
    """Times at which the shaft angle equals `angle` (rad, 0 = keyphasor) in each revolution after a mark.

    The inverse shaft-angle curve t(Theta) is a not-a-knot cubic through the marks (exact for a speed ramp).
    Returns one time per mark except the last (whose revolution is not closed) when angle > 0.
    """
    t_marks = np.asarray(t_marks, dtype=float)
    rev = np.asarray(revolution, dtype=float)
    if not 0.0 <= angle < 2.0 * np.pi:
        raise ValueError(f"angle = {angle}: allowed 0 <= angle < 2 pi")
    if angle == 0.0:
        return t_marks.copy()
    if len(t_marks) < 2 or np.any(np.diff(rev) != 1):
        raise ValueError("need >= 2 consecutive keyphasor marks for a section at a non-zero angle")
    theta = 2.0 * np.pi * rev
    inv = CubicSpline(theta, t_marks) if len(t_marks) >= 4 else (lambda q: np.interp(q, theta, t_marks))
    return np.asarray(inv(theta[:-1] + angle))


def interpolate_cubic(t: np.ndarray, values: np.ndarray, t_query: np.ndarray) -> np.ndarray:
    """Values (n, d) sampled at increasing t, at t_query, by 4-point Lagrange (local cubic) interpolation.

    Error O(h^4): about (omega h)^4 / 24 of the amplitude for a tone, 1e-5 at 60 samples per period.
    Every query needs one sample on each side of it (t[0] <= tq <= t[-1]); near the ends the stencil shifts inward.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    tq = np.asarray(t_query, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    if len(t) < 4 or v.shape[0] != len(t):
        raise ValueError(f"{len(t)} samples for values of shape {v.shape}: need >= 4 matching samples")
    if len(tq) and (tq.min() < t[0] or tq.max() > t[-1]):
        raise ValueError("query times outside the sampled interval: interpolation would extrapolate")
    i = np.clip(np.searchsorted(t, tq, side="right") - 2, 0, len(t) - 4)
    out = np.zeros((len(tq), v.shape[1]))
    for a in range(4):
        la = np.ones(len(tq))
        for b in range(4):
            if b != a:
                la *= (tq - t[i + b]) / (t[i + a] - t[i + b])
        out += la[:, None] * v[i + a]
    return out


def poincare_section(t: np.ndarray, signals: np.ndarray, t_section: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poincare points (m, d) of sampled signals (n, d) at the section times that the samples cover.

    Returns (points, used): used[k] says whether t_section[k] lay inside the samples (others are skipped,
    never extrapolated).
    """
    t = np.asarray(t, dtype=float)
    t_section = np.asarray(t_section, dtype=float)
    used = (t_section >= t[0]) & (t_section <= t[-1])
    return interpolate_cubic(t, signals, t_section[used]), used


def attractor_size(points: np.ndarray) -> float:
    """Largest peak-to-peak extent of a point set over its coordinates (m for probe points)."""
    points = np.asarray(points, dtype=float)
    return float(np.max(np.ptp(points, axis=0))) if len(points) else 0.0


@dataclass
class PeriodResult:
    period: int          # smallest n <= max_period with |P_{k+n} - P_k| <= tolerance for all k; 0 = none
    tolerance: float     # absolute tolerance used (same unit as the points)
    residual: np.ndarray  # (max_period,) max_k |P_{k+n} - P_k| / tolerance for n = 1..max_period (inf: too short)


def as_points(points) -> np.ndarray:
    """Poincare points as a finite (N, d) float array (a 1-D sequence becomes (N, 1))."""
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2 or len(p) == 0:
        raise ValueError(f"points shape {p.shape}: expected (N, d) with N >= 1")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or inf")
    return p


def detect_period(points, tol_rel: float = 1e-3, max_period: int = MAX_PERIOD, scale: float | None = None,
                  tol_abs: float = 0.0) -> PeriodResult:
    """Period n of a Poincare sequence: the smallest n with max_k |P_{k+n} - P_k| <= eps (Sec 5 item 2).

    eps = max(tol_rel * size, tol_abs, round-off); size = `scale` (recommended: the peak-to-peak of the full orbit, so
    a P1 point with noise is judged against the motion and not against its own scatter) or, if None, the
    extent of the point set. At least MIN_REPEATS * n points are needed to claim period n.
    """
    p = as_points(points)
    if not 0.0 < tol_rel < 1.0:
        raise ValueError(f"tol_rel = {tol_rel}: allowed 0 < tol_rel < 1")
    if not 1 <= max_period <= 64:
        raise ValueError(f"max_period = {max_period}: allowed 1..64")
    size = attractor_size(p) if scale is None else float(scale)
    if not size >= 0.0:
        raise ValueError(f"scale = {scale}: must be >= 0")
    # floor at round-off of the coordinates, so an exact fixed point (size 0) is still P1
    eps = max(tol_rel * size, tol_abs, 64.0 * np.finfo(float).eps * float(np.max(np.abs(p))))
    residual = np.full(max_period, np.inf)
    for n in range(1, max_period + 1):
        if len(p) < MIN_REPEATS * n:
            break
        dist = float(np.max(np.linalg.norm(p[n:] - p[:-n], axis=1)))
        residual[n - 1] = dist / eps if eps > 0 else (0.0 if dist == 0.0 else np.inf)
    hits = np.nonzero(residual <= 1.0)[0]
    return PeriodResult(int(hits[0]) + 1 if len(hits) else 0, eps, residual)
