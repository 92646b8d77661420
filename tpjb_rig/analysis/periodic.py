"""Periodic orbits by shooting and their Floquet multipliers (stability, type of the loss of stability).

Shooting: Newton on r(x0) = x(t0 + n T) - x0 = 0 for a period-n orbit of the T-periodically forced system, the
Jacobian M - I from the monodromy matrix M of the variational equations (model.variational.period_map).
Globalised by backtracking on the weighted residual norm; `ShootingNotConverged` carries the residual history.
Floquet (e.g. Seydel, Practical Bifurcation and Stability Analysis, 3rd ed. 2010, Ch. 7): the orbit is stable if
every eigenvalue of M lies inside the unit circle; it loses stability through +1 (fold or symmetry-breaking),
through -1 (period doubling) or with a complex pair (Neimark-Sacker, a torus: quasi-periodic motion).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import IntegrationDiverged, ShootingNotConverged
from ..model.variational import DEFAULT_STEPS_PER_PERIOD, PeriodicProblem, integrate_periods, period_map

UNIT_TOL = 1e-6          # |mu| < 1 + UNIT_TOL: not growing (stable)
NEUTRAL_TOL = 1e-4       # ||mu| - 1| < NEUTRAL_TOL: neutral (e.g. a pad with a fully cavitated film: no restoring moment)
REAL_TOL = 1e-7          # |Im mu| below this (relative to |mu|): a real multiplier


@dataclass
class Floquet:
    """Floquet multipliers of one orbit (sorted by modulus, largest first) and what they say."""

    multipliers: np.ndarray
    stable: bool
    max_modulus: float
    critical: complex                 # the multiplier of largest modulus
    kind: str                         # type of the critical multiplier: 'fold' (+1 side), 'period_doubling'
                                      # (-1 side), 'neimark_sacker' (complex pair)
    n_unstable: int
    n_neutral: int = 0                # multipliers within NEUTRAL_TOL of the unit circle: stability only marginal

    def as_dict(self) -> dict:
        return {"floquet_multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
                "floquet_max_modulus": self.max_modulus, "stable": self.stable, "critical_multiplier_type": self.kind,
                "n_unstable_multipliers": self.n_unstable, "n_neutral_multipliers": self.n_neutral}


def multiplier_kind(mu: complex) -> str:
    """Which bifurcation a multiplier leaving the unit circle here would be."""
    if abs(mu.imag) > REAL_TOL * max(abs(mu), 1e-300):
        return "neimark_sacker"
    return "fold" if mu.real > 0 else "period_doubling"


def floquet(M: np.ndarray, unit_tol: float = UNIT_TOL) -> Floquet:
    """Multipliers = eigenvalues of the monodromy matrix M; stable if all |mu| < 1 + unit_tol."""
    mu = np.linalg.eigvals(np.asarray(M))
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    mod = np.abs(mu)
    crit = complex(mu[0])
    return Floquet(multipliers=mu, stable=bool(mod[0] < 1.0 + unit_tol), max_modulus=float(mod[0]), critical=crit,
                   kind=multiplier_kind(crit), n_unstable=int(np.sum(mod > 1.0 + unit_tol)),
                   n_neutral=int(np.sum(np.abs(mod - 1.0) < NEUTRAL_TOL)))


def test_functions(mu: np.ndarray) -> dict:
    """Scalar functions whose sign change between two orbits brackets a bifurcation (real by conjugate symmetry):
    fold = prod(mu - 1) = det(M - I), period_doubling = prod(mu + 1) = det(M + I),
    neimark_sacker = prod over complex pairs (|mu|^2 - 1)."""
    mu = np.asarray(mu, complex)
    cplx = mu[mu.imag > REAL_TOL * np.maximum(np.abs(mu), 1e-300)]
    return {"fold": float(np.prod(mu - 1.0).real), "period_doubling": float(np.prod(mu + 1.0).real),
            "neimark_sacker": float(np.prod(np.abs(cplx) ** 2 - 1.0)) if cplx.size else 1.0,
            "n_complex_pairs": int(cplx.size)}


@dataclass
class PeriodicOrbit:
    """A converged period-n orbit: initial state at t0 (shaft angle 0), its trajectory, monodromy and multipliers."""

    x0: np.ndarray
    period: int                        # n: the orbit closes after n forcing periods
    T: float                           # s, forcing period
    trajectory: np.ndarray             # (n * steps + 1, n_state), states at the BDF2 steps over n T
    monodromy: np.ndarray
    floquet: Floquet
    residual_history: list
    iterations: int
    steps_per_period: int
    counters: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)

    @property
    def times(self) -> np.ndarray:
        return np.linspace(0.0, self.period * self.T, self.trajectory.shape[0])


def newton_step(A: np.ndarray, b: np.ndarray, max_cond: float = 1e12) -> np.ndarray:
    """Solve A dx = b; if A is (numerically) singular, the minimum-norm least-squares step (Gauss-Newton).

    M - I is singular when a multiplier is exactly +1: at a fold, or for a neutral direction such as a pad whose
    film is fully cavitated (no moment, free tilt: a double multiplier +1); the minimum-norm step leaves it alone."""
    try:
        if np.linalg.cond(A) < max_cond:
            return np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(A, b, rcond=1e-12)[0]


def weighted_norm(r: np.ndarray, atol: np.ndarray) -> float:
    return float(np.max(np.abs(r) / atol))


def shoot(prob: PeriodicProblem, x0=None, period: int = 1, steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
          tol: float = 1.0, max_iter: int = 25, warmup_periods: int = 0, min_damping: float = 1.0 / 64) -> PeriodicOrbit:
    """Period-`period` orbit of prob by damped Newton shooting from x0 (default prob.initial_state).

    Converged when max_i |x_i(nT) - x_i(0)| / atol_i <= tol (atol: the integrator's absolute tolerances).
    warmup_periods: integrate that many forcing periods first (adaptive NDF, model.variational.integrate_periods),
    to start nearer the attractor.
    Raises ShootingNotConverged (with the residual history) if max_iter Newton steps do not get there.
    """
    if not (isinstance(period, (int, np.integer)) and 1 <= period <= 12):
        raise ValueError(f"period = {period!r}: must be an integer 1..12")
    if not tol > 0:
        raise ValueError(f"tol = {tol!r}: must be > 0")
    x = np.array(getattr(prob, "initial_state", None) if x0 is None else x0, dtype=float)
    if x.shape != (prob.n,):
        raise ValueError(f"x0 has shape {x.shape}, expected ({prob.n},)")
    if warmup_periods:
        try:
            x = integrate_periods(prob, x, warmup_periods)
        except IntegrationDiverged as exc:
            raise ShootingNotConverged(f"the warm-up integration diverged: {exc.reason}", [], 0) from exc
    hist, counters = [], {"rhs": 0, "jac": 0, "maps": 0}

    def evaluate(xx):
        m = period_map(prob, xx, period, steps_per_period, sensitivities=True)
        counters["maps"] += 1
        for k in ("rhs", "jac"):
            counters[k] += m.counters[k]
        return m, m.x_end - xx

    try:
        m, r = evaluate(x)
    except IntegrationDiverged as exc:
        raise ShootingNotConverged(f"the first period map from x0 diverged: {exc.reason}", hist, 0) from exc
    nr = weighted_norm(r, prob.atol)
    hist.append(nr)
    it = 0
    while nr > tol:
        if it >= max_iter:
            raise ShootingNotConverged(f"no convergence in {max_iter} Newton steps (tol {tol:g})", hist, it)
        dx = newton_step(m.monodromy - np.eye(prob.n), -r)
        lam, accepted = 1.0, False
        while lam >= min_damping:
            try:
                m2, r2 = evaluate(x + lam * dx)
                nr2 = weighted_norm(r2, prob.atol)
                if np.isfinite(nr2) and nr2 < (1.0 - 0.25 * lam) * nr or nr2 <= tol:
                    accepted = True
                    break
            except IntegrationDiverged:
                pass
            lam *= 0.5
        it += 1
        if not accepted:
            hist.append(float("nan"))
            raise ShootingNotConverged(f"line search failed: no decrease of the residual down to damping "
                                       f"{min_damping:g}", hist, it)
        x, m, r, nr = x + lam * dx, m2, r2, nr2
        hist.append(nr)
    return PeriodicOrbit(x0=x, period=int(period), T=prob.period, trajectory=m.trajectory, monodromy=m.monodromy,
                         floquet=floquet(m.monodromy), residual_history=hist, iterations=it,
                         steps_per_period=int(steps_per_period), counters=counters, parameters=dict(prob.parameters))


def harmonic(signal: np.ndarray, order: int = 1, n_periods: int = 1) -> np.ndarray:
    """Complex amplitude of the order-X harmonic of samples over n_periods forcing periods (last sample = first
    of the next period, dropped): x(t) ~ Re(A exp(i order Omega t)); |A| is the amplitude (zero-to-peak)."""
    s = np.asarray(signal)[:-1]
    N = s.shape[0]
    k = order * n_periods
    e = np.exp(-2j * np.pi * k * np.arange(N) / N)
    return 2.0 * np.tensordot(e, s, axes=(0, 0)) / N


def orbit_summary(prob: PeriodicProblem, orb: PeriodicOrbit) -> dict:
    """Orbit pk-pk, 1X amplitudes and phases of the physical channels (um, deg), Floquet data; JSON-ready."""
    ch = prob.outputs(orb.trajectory)
    names = {"journal_L": ch["journal"][:, 0], "journal_R": ch["journal"][:, 1], "disk": ch["disk"]}
    pk, amp, ph = {}, {}, {}
    for name, xy in names.items():
        for c, axis in enumerate("xy"):
            key = f"{name}_{axis}"
            pk[key] = float(np.ptp(xy[:, c])) * 1e6
            A = harmonic(xy[:, c], 1, orb.period)
            amp[key] = float(abs(A)) * 1e6
            ph[key] = float(np.degrees(np.angle(A)))
    out = {"period": orb.period, "orbit_pk_pk_um": pk, "amplitude_1x_um": amp, "phase_1x_deg": ph,
           "newton_iterations": orb.iterations, "residual_history": orb.residual_history,
           "steps_per_period": orb.steps_per_period}
    out.update(orb.floquet.as_dict())
    return out
