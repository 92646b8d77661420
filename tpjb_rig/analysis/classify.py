"""Motion classifier on Poincare samples: P1..P12, quasi-periodic, chaotic (0-1 test; Lyapunov exponent: lyapunov.py).

Recipes: condition-monitoring.md Sec 5 items 2, 4, 5; Gottwald & Melbourne, SIAM J. Appl. Dyn. Syst. 8 (2009) 129;
Benettin et al., Meccanica 15 (1980) 9.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from .poincare import MAX_PERIOD, as_points, attractor_size, detect_period

K_CHAOS = 0.5           # K above this: chaotic (0-1 test decision boundary, as ChaosTools.testchaos01)
LLE_TOL = 0.01          # per revolution: exponents within +-LLE_TOL are "zero" (finite-time estimates)
MIN_POINTS_01 = 100     # fewer Poincare points make the 0-1 test meaningless
MIN_POINTS_CURVE = 30   # fewer points cannot show a closed curve
CURVE_GAP_COVER = 0.95  # three-gap test: the 3 commonest index steps must cover this fraction of neighbours
CURVE_MAX_JUMP = 0.15   # closed curve: max radius jump between angular neighbours / mean radius
HIGH_PERIOD_MAX = 64    # non-periodic up to 12 but periodic up to this: "unknown" (long period), not QP


def zero_one_test(series, n_c: int = 100, c_range: tuple[float, float] = (np.pi / 5, 4 * np.pi / 5),
                  n_cut: int | None = None, seed: int = 0) -> float:
    """Gottwald-Melbourne 0-1 test for chaos, K in [-1, 1] (about 0 regular, about 1 chaotic).

    2009 implementation: translation variables p_c(n) = sum_{j<=n} phi_j cos(jc), q_c(n) = sum phi_j sin(jc);
    mean-square displacement M_c(n) for n <= n_cut = N/10; modified D_c(n) = M_c(n) - mean(phi)^2 (1 - cos nc)
    / (1 - cos c) (removes the bounded oscillatory term); K_c = corr(n, D_c(n)); K = median over n_c random c
    in c_range (avoids the resonances c = 0, pi). Feed Poincare samples, not oversampled waveforms.
    A constant series gives K = 0. The random c come from a fixed seed, so K is reproducible.
    """
    phi = np.asarray(series, dtype=float).ravel()
    N = len(phi)
    if N < 20:
        raise ValueError(f"0-1 test on {N} samples: need >= 20 (>= {MIN_POINTS_01} for a meaningful K)")
    if not np.all(np.isfinite(phi)):
        raise ValueError("0-1 test series contains NaN or inf")
    n_cut = max(2, N // 10) if n_cut is None else int(n_cut)
    if not 2 <= n_cut < N:
        raise ValueError(f"n_cut = {n_cut}: allowed 2 .. N-1 = {N - 1}")
    c = np.random.default_rng(seed).uniform(c_range[0], c_range[1], n_c)
    j = np.arange(1, N + 1)
    z = np.cumsum(phi[None, :] * np.exp(1j * np.outer(c, j)), axis=1)  # p + i q, shape (n_c, N)
    n = np.arange(1, n_cut + 1)
    # sum_j |z_{j+n} - z_j|^2 = sum |z_{j+n}|^2 + sum |z_j|^2 - 2 Re sum z_{j+n} conj(z_j); cross term by FFT
    S = np.concatenate([np.zeros((n_c, 1)), np.cumsum(np.abs(z) ** 2, axis=1)], axis=1)
    nfft = 1 << int(np.ceil(np.log2(2 * N)))
    Zf = np.fft.fft(z, nfft, axis=1)
    cross = np.fft.ifft(np.abs(Zf) ** 2, axis=1)[:, n]  # sum_j z_{j+n} conj(z_j)
    msd = (S[:, N][:, None] - S[:, n] + S[:, N - n] - 2.0 * cross.real) / (N - n)
    v_osc = np.mean(phi) ** 2 * (1.0 - np.cos(np.outer(c, n))) / (1.0 - np.cos(c))[:, None]
    D = msd - v_osc
    Dc = D - D.mean(axis=1, keepdims=True)
    nc = n - n.mean()
    ss = np.sum(Dc ** 2, axis=1)
    # D_c flat to round-off (e.g. a constant series): no growth, K_c = 0 instead of 0/0
    ok = ss > len(n) * (1e-10 * (np.max(np.abs(msd), axis=1) + 1e-300)) ** 2
    K_c = np.where(ok, (Dc @ nc) / np.sqrt(np.where(ok, ss, 1.0) * np.sum(nc ** 2)), 0.0)
    return float(np.median(K_c))


def closed_curve_test(points) -> dict:
    """Do 2-D Poincare points lie on a smooth closed curve traversed by a circle rotation (quasi-periodic)?

    Points are whitened (principal axes, unit variance) and ordered by angle about their centroid. On an
    invariant circle of an irrational rotation, the time-index step between angular neighbours takes at most
    three values (three-gap theorem, Sos 1958) whatever the smooth parametrisation; a chaotic cloud or a noisy
    high-period set gives many. Also the radius must vary smoothly along the curve.
    Returns {"closed_curve": bool, "gap_cover": fraction covered by the 3 commonest steps,
    "radius_jump": max radius jump / mean radius, "rotation_number": mean angle advance / 2 pi in [0, 1)}.
    """
    p = as_points(points)
    if p.shape[1] < 2 or len(p) < MIN_POINTS_CURVE:
        return {"closed_curve": False, "gap_cover": 0.0, "radius_jump": np.inf, "rotation_number": np.nan}
    q = p - p.mean(axis=0)
    _, s, vt = np.linalg.svd(q, full_matrices=False)
    if s[1] <= 1e-12 * max(s[0], 1e-300):
        return {"closed_curve": False, "gap_cover": 0.0, "radius_jump": np.inf, "rotation_number": np.nan}
    axes = vt[:2].copy()
    if p.shape[1] == 2 and np.linalg.det(axes) < 0:
        axes[1] *= -1.0  # keep the orientation of the plane, so the rotation number keeps its sense
    w = (q @ axes.T) / (s[:2] / np.sqrt(len(p)))
    ang = np.arctan2(w[:, 1], w[:, 0])
    r = np.hypot(w[:, 0], w[:, 1])
    order = np.argsort(ang)
    steps = np.diff(np.concatenate([order, order[:1]]))
    steps = np.mod(steps, len(p))
    cover = sum(c for _, c in Counter(steps.tolist()).most_common(3)) / len(steps)
    rs = r[order]
    jump = float(np.max(np.abs(np.diff(np.concatenate([rs, rs[:1]])))) / np.mean(r))
    dang = np.mod(np.diff(ang), 2.0 * np.pi)
    return {"closed_curve": bool(cover >= CURVE_GAP_COVER and jump <= CURVE_MAX_JUMP), "gap_cover": float(cover),
            "radius_jump": jump, "rotation_number": float(np.mean(dang) / (2.0 * np.pi))}


@dataclass
class Classification:
    regime: str       # "P1".."P12", "quasi-periodic", "chaotic" or "unknown"
    period: int       # 1..12, 0 if not periodic
    k_01: float       # 0-1 test K (nan if not computed: periodic, or too few points)
    details: dict = field(default_factory=dict)


def classify_poincare(points, tol_rel: float = 1e-3, max_period: int = MAX_PERIOD, scale: float | None = None,
                      lyapunov: float | None = None, lle_tol: float = LLE_TOL, k_chaos: float = K_CHAOS,
                      seed: int = 0) -> Classification:
    """Classify the motion from Poincare points (N, d), oldest first, transient already discarded.

    1. Period n <= max_period by detect_period(points, tol_rel, scale) -> "Pn".
    2. Periodic with max_period < n <= 64 -> "unknown" (long period; details["long_period"]).
    3. 0-1 test K on the first principal component (needs >= 100 points; else nan).
    4. Points on a smooth closed curve (closed_curve_test, 2-D or more) -> "quasi-periodic".
    5. Otherwise chaotic if the evidence says so: with `lyapunov` (largest exponent per revolution, e.g. from
       lyapunov.model_lyapunov) chaotic iff lyapunov > lle_tol, regular if it is <= lle_tol; without it
       chaotic iff K >= k_chaos. Regular, aperiodic motion -> "quasi-periodic".
       Too few points for the 0-1 test and no exponent -> "unknown".
    scale: peak-to-peak size of the full orbit (recommended, see detect_period); default the point extent.
    """
    p = as_points(points)
    pr = detect_period(p, tol_rel, max_period, scale)
    size = attractor_size(p) if scale is None else float(scale)
    details = {"tolerance": pr.tolerance, "size": size, "n_points": len(p),
               "period_residual": pr.residual.tolist()}
    if lyapunov is not None:
        details["lyapunov"] = float(lyapunov)
    if pr.period:
        return Classification(f"P{pr.period}", pr.period, float("nan"), details)
    long_pr = detect_period(p, tol_rel, min(HIGH_PERIOD_MAX, max(max_period, len(p) // 3)), scale)
    if long_pr.period:
        details["long_period"] = long_pr.period
        return Classification("unknown", 0, float("nan"), details)
    q = p - p.mean(axis=0)
    pc1 = q @ np.linalg.svd(q, full_matrices=False)[2][0] if p.shape[1] > 1 else q[:, 0]
    k = zero_one_test(pc1, seed=seed) if len(p) >= MIN_POINTS_01 else float("nan")
    curve = closed_curve_test(p)
    details.update(curve)
    if curve["closed_curve"]:
        return Classification("quasi-periodic", 0, k, details)
    if lyapunov is not None:
        chaotic = lyapunov > lle_tol
    elif np.isfinite(k):
        chaotic = k >= k_chaos
    else:
        return Classification("unknown", 0, k, details)
    return Classification("chaotic" if chaotic else "quasi-periodic", 0, k, details)


@dataclass
class PoincareUpdate:
    channel: str
    t_newest: float          # s, sim time of the newest point
    speed_rpm: float         # at the newest mark
    points: np.ndarray       # (N, 2) m, oldest first
    classification: Classification


class PoincareMonitor:
    """Streaming once-per-rev sections of probe pairs at the keyphasor marks, classified over a sliding window.

    Samples are buffered until a mark has two samples after it (cubic stencil), then the point is interpolated.
    Every `publish_every` new points of a channel with >= `min_points` in its window, an update is returned.
    The classifier's size scale is the peak-to-peak of the pair's samples over the buffered revolutions.
    """

    def __init__(self, channels=("journal_l", "journal_r", "disk"), window: int = 256, publish_every: int = 16,
                 min_points: int = 36, tol_rel: float = 1e-3, max_period: int = MAX_PERIOD, buffer: int = 8192):
        if not 12 <= window <= 100000 or not 1 <= publish_every <= window or not 3 <= min_points <= window:
            raise ValueError(f"window = {window}, publish_every = {publish_every}, min_points = {min_points}: need "
                             "12 <= window <= 1e5, 1 <= publish_every <= window, 3 <= min_points <= window")
        from .spectra import SampleWindow
        self.channels = tuple(channels)
        self.window, self.publish_every, self.min_points = window, publish_every, min_points
        self.tol_rel, self.max_period = tol_rel, max_period
        self.samples = SampleWindow(2 * len(self.channels), buffer)
        self.pending: list[tuple[float, float]] = []   # (mark time, speed) not yet sectioned
        self.points = {c: np.zeros((0, 2)) for c in self.channels}
        self.t_points = np.zeros(0)
        self._new = 0
        self.lost_marks = 0

    def add_marks(self, t, revolution, speed_rpm) -> None:
        seen = {tp for tp, _ in self.pending}
        for tm, s in zip(np.asarray(t, dtype=float), np.asarray(speed_rpm, dtype=float)):
            if tm not in seen and (len(self.t_points) == 0 or tm > self.t_points[-1]):
                self.pending.append((float(tm), float(s)))
        self.pending.sort()

    def add_block(self, t_first: float, sample_rate: float, columns: dict) -> list[PoincareUpdate]:
        """Feed one probe block; returns the updates due (one per channel) or []."""
        from .poincare import poincare_section
        from .spectra import block_matrix

        self.samples.append(t_first, sample_rate, block_matrix(columns, self.channels))
        t = self.samples.t
        if len(t) < 4:
            return []
        ready = [(tm, s) for tm, s in self.pending if tm <= t[-2]]
        self.pending = [(tm, s) for tm, s in self.pending if tm > t[-2]]
        usable = [(tm, s) for tm, s in ready if tm >= t[1]]
        self.lost_marks += len(ready) - len(usable)  # fell into a gap (dropped block) or before the first sample
        if not usable:
            return []
        tq = np.array([tm for tm, _ in usable])
        pts, _ = poincare_section(t, self.samples.data, tq)
        for i, ch in enumerate(self.channels):
            self.points[ch] = np.concatenate([self.points[ch], pts[:, 2 * i:2 * i + 2]])[-self.window:]
        self.t_points = np.concatenate([self.t_points, tq])[-self.window:]
        self._new += len(tq)
        n = len(self.t_points)
        if self._new < self.publish_every or n < self.min_points:
            return []
        self._new = 0
        data = self.samples.data
        out = []
        for i, ch in enumerate(self.channels):
            scale = float(max(np.ptp(data[:, 2 * i]), np.ptp(data[:, 2 * i + 1])))
            c = classify_poincare(self.points[ch], tol_rel=self.tol_rel, max_period=self.max_period, scale=scale)
            out.append(PoincareUpdate(ch, float(self.t_points[-1]), usable[-1][1], self.points[ch].copy(), c))
        return out
