"""Pseudo-arclength continuation of periodic orbits in a parameter (speed, unbalance), bifurcation detection and
branch switching at period doubling; branch store (JSON) and the bifurcation diagram (stable solid, unstable dashed).

Keller's pseudo-arclength method (e.g. Seydel 2010, Ch. 4; Allgower & Georg 1990): unknowns z = (x0, lam),
equations F(x0, lam) - x0 = 0 (shooting, n periods) and t . (z - z_pred) = 0 (t: unit tangent), solved by Newton
in scaled coordinates (x / x_scale, lam / lam_scale), so folds are passed. Bifurcations are bracketed by sign
changes of test functions (periodic.test_functions; folds also by the lam-component of the tangent) and located
by secant iterations on the arclength. At a period doubling the period-2n branch is started along the eigenvector
of the multiplier -1, orthogonal to the old branch's tangent.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import IntegrationDiverged, ShootingNotConverged
from ..model.variational import DEFAULT_STEPS_PER_PERIOD, period_map
from .periodic import NEUTRAL_TOL, floquet, newton_step, shoot, test_functions, weighted_norm


@dataclass
class BranchPoint:
    parameter: float
    x0: np.ndarray
    multipliers: np.ndarray
    stable: bool
    poincare: np.ndarray          # (n, k) section values of the problem's `section` channels, one row per revolution
    corrector_iterations: int = 0


@dataclass
class Bifurcation:
    kind: str                     # fold | branch_point | period_doubling | neimark_sacker
    parameter: float
    after_point: int              # index of the branch point just before it
    multiplier: complex
    x0: np.ndarray
    period: int


@dataclass
class Branch:
    parameter_name: str
    period: int
    points: list = field(default_factory=list)
    bifurcations: list = field(default_factory=list)
    parent: int | None = None     # index of the branch it was switched from
    stop_reason: str = ""
    seconds: float = 0.0
    corrector_maps: int = 0


class _Corrector:
    """Map evaluations and Newton corrections of z = (x0, lam) for one period n, in scaled coordinates."""

    def __init__(self, factory, period, steps, x_scale, lam_scale, tol, max_iter, dlam):
        self.factory, self.period, self.steps = factory, period, steps
        self.xs, self.ls, self.tol, self.max_iter, self.dlam = x_scale, lam_scale, tol, max_iter, dlam
        self.n_maps = 0

    def jacobian(self, x, lam):
        """(residual H, dH/dx0 = M - I, dH/dlam, M, problem) at (x0, lam)."""
        prob = self.factory(lam)
        m = period_map(prob, x, self.period, self.steps, sensitivities=True)
        mp = period_map(self.factory(lam + self.dlam), x, self.period, self.steps, sensitivities=False)
        self.n_maps += 2
        H = m.x_end - x
        return H, m.monodromy - np.eye(x.size), (mp.x_end - m.x_end) / self.dlam, m, prob

    def scaled(self, A, b):
        """Scaled Jacobian [diag(1/xs) A diag(xs), diag(1/xs) b ls]."""
        return np.hstack([(A * self.xs[None, :]) / self.xs[:, None], (b * self.ls / self.xs)[:, None]])

    def tangent(self, x, lam, t_prev):
        H, A, b, m, prob = self.jacobian(x, lam)
        return self.null_vector(A, b, t_prev), m, prob

    def null_vector(self, A, b, t_prev):
        Js = self.scaled(A, b)
        K = np.vstack([Js, t_prev[None, :]])
        rhs = np.zeros(K.shape[0])
        rhs[-1] = 1.0
        t = newton_step(K, rhs)
        t /= np.linalg.norm(t)
        return t if t @ t_prev >= 0 else -t

    def correct(self, z_pred, t):
        """Newton on [H = 0, t . (u - u_pred) = 0] from the predictor; returns (x, lam, M, prob, iterations)."""
        u = z_pred.copy()
        for it in range(1, self.max_iter + 1):
            x, lam = u[:-1] * self.xs, u[-1] * self.ls
            H, A, b, m, prob = self.jacobian(x, lam)
            if not np.all(np.isfinite(H)):
                raise ShootingNotConverged("non-finite residual in the corrector", [], it)
            K = np.vstack([self.scaled(A, b), t[None, :]])
            g = np.concatenate([H / self.xs, [t @ (u - z_pred)]])
            du = newton_step(K, -g)
            u = u + du
            if weighted_norm(H, prob.atol) <= self.tol and np.max(np.abs(du[:-1] * self.xs) / prob.atol) <= 10 * self.tol:
                x, lam = u[:-1] * self.xs, u[-1] * self.ls
                H, A, b, m, prob = self.jacobian(x, lam)
                if weighted_norm(H, prob.atol) <= 10 * self.tol:
                    return x, lam, A, b, m, prob, it
        raise ShootingNotConverged(f"corrector: no convergence in {self.max_iter} iterations", [], self.max_iter)


def _section(prob, traj, period, steps):
    """The problem's section channels at t0 + k T, k = 0..n-1 (Poincare points of the orbit)."""
    rows = traj[np.arange(period) * steps]
    sec = getattr(prob, "section", None)
    return sec(rows) if sec is not None else rows[:, :2]


def _point(prob, x, lam, m, period, steps, it) -> BranchPoint:
    fl = floquet(m.monodromy)
    return BranchPoint(parameter=float(lam), x0=x.copy(), multipliers=fl.multipliers, stable=fl.stable,
                       poincare=_section(prob, m.trajectory, period, steps), corrector_iterations=int(it))


def continue_orbits(factory, lam_start: float, lam_end: float, x0=None, period: int = 1,
                    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD, ds: float = 0.02, ds_min: float = 1e-4,
                    ds_max: float = 0.1, max_steps: int = 200, tol: float = 1.0, max_corrector: int = 6,
                    switch_period_doubling: bool = True, max_branches: int = 4, max_period: int = 12,
                    warmup_periods: int = 0, parameter_name: str = "lambda", x_scale=None,
                    progress=None) -> list[Branch]:
    """Branches of periodic orbits from lam_start towards lam_end (pseudo-arclength, step control, switching).

    factory(lam) -> PeriodicProblem at that parameter value (same state layout for every lam). ds, ds_min, ds_max:
    arclength steps in scaled units (lam scaled by |lam_end - lam_start|, x0 by x_scale, default the orbit's
    largest |x| per state). progress(branch, point): optional callback after every accepted point.
    """
    if not lam_end != lam_start:
        raise ValueError("lam_end must differ from lam_start")
    if not 0 < ds_min <= ds <= ds_max:
        raise ValueError(f"need 0 < ds_min <= ds <= ds_max, got {ds_min}, {ds}, {ds_max}")
    prob0 = factory(lam_start)
    orb = shoot(prob0, x0, period=period, steps_per_period=steps_per_period, tol=tol, warmup_periods=warmup_periods)
    if x_scale is None:
        x_scale = np.maximum(np.max(np.abs(orb.trajectory), axis=0), 100.0 * prob0.atol)
    lam_scale = abs(lam_end - lam_start)
    todo = [(period, orb.x0, lam_start, None, None)]
    branches: list[Branch] = []
    while todo and len(branches) < max_branches:
        n, x, lam, parent, t_switch = todo.pop(0)
        br = _follow(factory, n, x, lam, lam_start, lam_end, steps_per_period, ds, ds_min, ds_max, max_steps, tol,
                     max_corrector, x_scale, lam_scale, parameter_name, t_switch, progress)
        br.parent = parent
        branches.append(br)
        if switch_period_doubling:
            for bif in br.bifurcations:
                if bif.kind == "period_doubling" and 2 * n <= max_period:
                    todo.append((2 * n, bif.x0, bif.parameter, len(branches) - 1, bif))
    return branches


def _follow(factory, n, x, lam, lam_lo, lam_hi, steps, ds, ds_min, ds_max, max_steps, tol, max_corrector,
            xs, ls, name, switch, progress) -> Branch:
    t_start = time.perf_counter()
    dlam = 1e-6 * ls
    cor = _Corrector(factory, n, steps, xs, ls, tol, max_corrector, dlam)
    br = Branch(parameter_name=name, period=n)
    sgn = np.sign(lam_hi - lam_lo)
    lo, hi = min(lam_lo, lam_hi), max(lam_lo, lam_hi)
    if switch is None:
        e = np.zeros(x.size + 1)
        e[-1] = sgn
        t, m, prob = cor.tangent(x, lam, e)
        br.points.append(_point(prob, x, lam, m, n, steps, 0))
        u = np.concatenate([x / xs, [lam / ls]])
    else:
        # period doubling of the n/2 branch: its orbit is also a period-n orbit, at a branch point of this map
        prob = factory(switch.parameter)
        m = period_map(prob, switch.x0, n // 2, steps, sensitivities=True)
        mu, V = np.linalg.eig(m.monodromy)
        v = np.real(V[:, np.argmin(np.abs(mu + 1.0))])
        H, A, b, m2, prob = cor.jacobian(switch.x0, switch.parameter)
        e = np.zeros(x.size + 1)
        e[-1] = sgn
        t_old = cor.null_vector(A, b, e)          # tangent of the old branch inside the period-n system
        t = np.concatenate([v / xs, [0.0]])
        t -= (t @ t_old) * t_old
        t /= np.linalg.norm(t)
        u = np.concatenate([switch.x0 / xs, [switch.parameter / ls]])
        x, lam = switch.x0, switch.parameter
        br.points.append(_point(prob, x, lam, m2, n, steps, 0))
    tf_prev = test_functions(br.points[-1].multipliers)
    step = 0
    while step < max_steps:
        z_pred = u + ds * t
        try:
            x1, lam1, A, b, m, prob, it = cor.correct(z_pred, t)
        except (ShootingNotConverged, IntegrationDiverged, np.linalg.LinAlgError) as exc:
            ds *= 0.5
            if ds < ds_min:
                br.stop_reason = f"step below ds_min at {name} = {u[-1] * ls:.6g}: {exc}"
                break
            continue
        u1 = np.concatenate([x1 / xs, [lam1 / ls]])
        t1 = cor.null_vector(A, b, t)
        pt = _point(prob, x1, lam1, m, n, steps, it)
        tf = test_functions(pt.multipliers)
        for kind in _crossings(tf_prev, tf, t, t1):
            br.bifurcations.append(_locate(cor, kind, u, t, u1, t1, ls, xs, n, steps, len(br.points) - 1))
        br.points.append(pt)
        if progress is not None:
            progress(br, pt)
        u, t, tf_prev = u1, t1, tf
        step += 1
        ds = min(ds_max, ds * (1.5 if it <= 2 else 1.0 if it <= 4 else 0.6))
        if not lo <= lam1 <= hi:
            br.stop_reason = f"{name} left [{lo:g}, {hi:g}]"
            break
    else:
        br.stop_reason = f"max_steps = {max_steps} reached"
    br.seconds = time.perf_counter() - t_start
    br.corrector_maps = cor.n_maps
    return br


def _crossings(tf0, tf1, t0, t1):
    kinds = []
    if np.sign(t0[-1]) != np.sign(t1[-1]) and t0[-1] != 0:
        kinds.append("fold")
    elif np.sign(tf0["fold"]) != np.sign(tf1["fold"]):
        kinds.append("branch_point")
    if np.sign(tf0["period_doubling"]) != np.sign(tf1["period_doubling"]):
        kinds.append("period_doubling")
    # a complex pair through the unit circle (not two real multipliers meeting and leaving the real axis)
    if tf0["n_complex_pairs"] == tf1["n_complex_pairs"] > 0 and np.sign(tf0["neimark_sacker"]) != np.sign(tf1["neimark_sacker"]):
        kinds.append("neimark_sacker")
    return kinds


def _locate(cor, kind, u0, t0, u1, t1, ls, xs, n, steps, index, iters=12, s_tol=1e-7) -> Bifurcation:
    """Illinois regula falsi on the arclength s along the chord u0 -> u1 (corrector on the hyperplane normal to the
    chord at s) for the zero of the kind's test function; returns the best bracketed point."""
    def value(tt, mu):
        return float(tt[-1]) if kind == "fold" else test_functions(mu)["fold" if kind == "branch_point" else kind]

    L = float(np.linalg.norm(u1 - u0))
    d = (u1 - u0) / L
    s_lo, s_hi = 0.0, L
    f_lo, f_hi = value(t0, floquet_mu(cor, u0)), value(t1, floquet_mu(cor, u1))
    best, side = (u1, f_hi), 0
    for _ in range(iters):
        if f_hi == f_lo or s_hi - s_lo < s_tol * L:
            break
        s = s_lo - f_lo * (s_hi - s_lo) / (f_hi - f_lo)
        s = min(max(s, s_lo + 1e-3 * (s_hi - s_lo)), s_hi - 1e-3 * (s_hi - s_lo))
        try:
            x, lam, A, b, m, prob, _ = cor.correct(u0 + s * d, d)
        except (ShootingNotConverged, IntegrationDiverged, np.linalg.LinAlgError):
            break
        uu = np.concatenate([x / xs, [lam / ls]])
        fv = value(cor.null_vector(A, b, t0), np.linalg.eigvals(m.monodromy))
        if abs(fv) <= abs(best[1]):
            best = (uu, fv)
        if fv == 0.0:
            break
        if np.sign(fv) == np.sign(f_lo):
            s_lo, f_lo = s, fv
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            s_hi, f_hi = s, fv
            if side == 1:
                f_lo *= 0.5
            side = 1
    uu = best[0]
    x, lam = uu[:-1] * xs, uu[-1] * ls
    mu = floquet_mu(cor, uu)
    target = {"fold": 1.0, "branch_point": 1.0, "period_doubling": -1.0}.get(kind)
    if target is not None:
        crit = complex(mu[np.argmin(np.abs(mu - target))])
    else:
        cplx = mu[np.abs(mu.imag) > 1e-9]
        crit = complex(cplx[np.argmin(np.abs(np.abs(cplx) - 1.0))]) if cplx.size else complex(mu[0])
    return Bifurcation(kind=kind, parameter=float(lam), after_point=index, multiplier=crit, x0=x, period=n)


def floquet_mu(cor, u):
    x, lam = u[:-1] * cor.xs, u[-1] * cor.ls
    m = period_map(cor.factory(lam), x, cor.period, cor.steps, sensitivities=True)
    cor.n_maps += 1
    return np.linalg.eigvals(m.monodromy)


# ------------------------------------------------------------------------------------------ the rotor
def rotor_factory(system, parameter: str, fixed: float, basis_speed_rpm: float | None = None):
    """lam -> PeriodicProblem of the rotor model: parameter 'speed' (lam in rpm, m_e = fixed, one modal basis for
    the whole branch: that of basis_speed_rpm) or 'unbalance' (lam in kg m, speed = fixed, its own basis)."""
    from ..model.variational import rotor_problem
    if parameter == "speed":
        if basis_speed_rpm is None:
            raise ValueError("speed continuation needs basis_speed_rpm (one modal basis along the branch)")
        return lambda lam: rotor_problem(system, lam, fixed, basis_speed_rpm=basis_speed_rpm)
    if parameter == "unbalance":
        base = rotor_problem(system, fixed, 0.0)

        def factory(lam):
            from ..model import system_nb
            import copy
            prob = copy.copy(base)
            prob.p = base.p.copy()
            prob.p[system_nb.H_ME] = float(lam)
            prob.parameters = dict(base.parameters, unbalance=float(lam))
            return prob
        return factory
    raise ValueError(f"parameter must be 'speed' or 'unbalance', got {parameter!r}")


# ------------------------------------------------------------------------------------------ store, figure
def branches_to_dict(branches: list[Branch], meta: dict | None = None) -> dict:
    def c(z):
        return [float(np.real(z)), float(np.imag(z))]
    return {"meta": meta or {}, "branches": [{
        "parameter_name": b.parameter_name, "period": b.period, "parent": b.parent, "stop_reason": b.stop_reason,
        "seconds": b.seconds, "corrector_maps": b.corrector_maps,
        "points": [{"parameter": p.parameter, "stable": p.stable, "max_modulus": float(np.max(np.abs(p.multipliers))),
                    "multipliers": [c(z) for z in p.multipliers], "poincare": np.asarray(p.poincare).tolist(),
                    "x0": p.x0.tolist(), "corrector_iterations": p.corrector_iterations} for p in b.points],
        "bifurcations": [{"kind": f.kind, "parameter": f.parameter, "after_point": f.after_point,
                          "multiplier": c(f.multiplier), "period": f.period, "x0": f.x0.tolist()}
                         for f in b.bifurcations]} for b in branches]}


def save_branches(path, branches: list[Branch], meta: dict | None = None) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(branches_to_dict(branches, meta), indent=1))
    tmp.replace(path)
    return path


def load_branches(path) -> dict:
    return json.loads(Path(path).read_text())


def _touches(cat, flag):
    """Points next to a point of this category (so segments of different styles join)."""
    m = cat == flag
    return np.r_[m[1:], False] | np.r_[False, m[:-1]]


def bifurcation_diagram(data: dict, out, channel: int = 0, scale: float = 1e6, ylabel: str = "journal L X (um)",
                        xlabel: str | None = None, background=None) -> Path:
    """Section values of every branch against the parameter: stable solid, neutral dotted, unstable dashed; the
    largest multiplier modulus below; bifurcations marked.
    background: optional (lam array, value array) of brute-force Poincare points drawn underneath."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, axm) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    if background is not None and len(background[0]):
        ax.plot(background[0], np.asarray(background[1]) * scale, ".", color="0.7", ms=2, label="sweep (Poincare)")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, b in enumerate(data["branches"]):
        col = colors[i % len(colors)]
        lam = np.array([p["parameter"] for p in b["points"]])
        mx = np.array([p["max_modulus"] for p in b["points"]])
        # stable (solid), neutral |mu| = 1 within NEUTRAL_TOL (dotted: e.g. a free, fully cavitated pad), unstable (dashed)
        cat = np.where(np.abs(mx - 1.0) < NEUTRAL_TOL, 1, np.where([p["stable"] for p in b["points"]], 0, 2))
        sec = np.array([np.asarray(p["poincare"])[:, channel] for p in b["points"]]) * scale   # (points, n)
        for k in range(sec.shape[1]):
            for flag, ls_, word in ((0, "-", "stable"), (1, ":", "neutral"), (2, "--", "unstable")):
                y = np.where((cat == flag) | _touches(cat, flag), sec[:, k], np.nan)
                if np.all(np.isnan(y)):
                    continue
                ax.plot(lam, y, ls_, color=col, lw=1.4, label=(f"P{b['period']} {word}" if k == 0 else None))
        axm.plot(lam, [p["max_modulus"] for p in b["points"]], "-", color=col, lw=1.0)
        for f in b["bifurcations"]:
            ax.axvline(f["parameter"], color=col, lw=0.6, ls=":")
            ax.annotate(f["kind"].replace("_", " "), (f["parameter"], ax.get_ylim()[1]), rotation=90, fontsize=7,
                        va="top")
    axm.axhline(1.0, color="k", lw=0.6)
    axm.set_ylabel("max |Floquet multiplier|")
    axm.set_xlabel(xlabel or data["branches"][0]["parameter_name"])
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize=8)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
