"""Largest Lyapunov exponent: Benettin's two nearby trajectories with renormalisation, for any propagator and
for the rotor model itself (Benettin et al., Meccanica 15 (1980) 9).

The propagator is the model's stepper over whole revolutions at constant speed, so both trajectories are
compared at the same shaft angle (the once-per-revolution map of the forced system). Components are scaled
to comparable sizes (displacements, velocities, tilts, tilt rates) before distances are measured.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass
class LyapunovResult:
    lle: float               # largest Lyapunov exponent, 1 / (unit of dt)
    running: np.ndarray      # (n_renorm,) running estimate after each renormalisation (convergence check)
    n_renorm: int
    dt_renorm: float


def lyapunov_benettin(step: Callable[[np.ndarray, float], np.ndarray], x0, d0: float = 1e-8,
                      n_renorm: int = 1000, dt_renorm: float = 1.0, n_transient: int = 0,
                      norm_indices=None, seed: int = 0) -> LyapunovResult:
    """Largest Lyapunov exponent from two nearby trajectories with renormalisation (Benettin 1980).

    step(state, dt) -> state is any propagator (a map: dt = 1 per iteration; a flow: an integrator; the rotor
    model's stepper). After n_transient steps on the reference, a partner starts at distance d0 in a random
    direction; every dt_renorm the separation d is measured over `norm_indices` (default: all components;
    e.g. leave out a forcing-phase coordinate), ln(d/d0) is accumulated and the partner is pulled back to
    distance d0 along the separation. lle = sum ln(d/d0) / (n_renorm dt_renorm).
    d0 must be small against the attractor but large against the propagator's error (1e-8 relative suits
    double precision maps and integrators at rtol ~1e-10).
    """
    x = np.array(x0, dtype=float)
    if not d0 > 0 or not n_renorm >= 1 or not dt_renorm > 0 or n_transient < 0:
        raise ValueError(f"d0 = {d0}, n_renorm = {n_renorm}, dt_renorm = {dt_renorm}, n_transient = "
                         f"{n_transient}: need d0 > 0, n_renorm >= 1, dt_renorm > 0, n_transient >= 0")
    idx = np.arange(x.size) if norm_indices is None else np.asarray(norm_indices, dtype=int)
    for _ in range(n_transient):
        x = np.asarray(step(x, dt_renorm), dtype=float)
    u = np.random.default_rng(seed).standard_normal(len(idx))
    y = x.copy()
    y[idx] += d0 * u / np.linalg.norm(u)
    log_sum, running = 0.0, np.zeros(n_renorm)
    for k in range(n_renorm):
        x = np.asarray(step(x, dt_renorm), dtype=float)
        y = np.asarray(step(y, dt_renorm), dtype=float)
        sep = (y - x)[idx]
        d = float(np.linalg.norm(sep))
        if not np.isfinite(d) or not np.all(np.isfinite(x)):
            raise ValueError(f"Benettin: trajectory not finite after {k + 1} renormalisations")
        if d == 0.0:
            raise ValueError(f"Benettin: trajectories merged after {k + 1} renormalisations (d0 = {d0} too small "
                             "for the propagator's precision, or a superstable orbit)")
        log_sum += np.log(d / d0)
        running[k] = log_sum / ((k + 1) * dt_renorm)
        y = x.copy()
        y[idx] += sep * (d0 / d)
    return LyapunovResult(float(running[-1]), running, n_renorm, dt_renorm)


@dataclass
class ModelLyapunov:
    lle_per_rev: float       # largest exponent per revolution (ln of the growth per revolution)
    lle_per_s: float         # per second
    running: np.ndarray      # running estimate per revolution (convergence check)
    n_renorm: int
    revolutions_per_renorm: int


def state_scales(x: np.ndarray, layout, floor: float = 1e-12) -> np.ndarray:
    """Per-component scale of a physical state [U, U', delta, delta'] (block-wise RMS over layout.blocks, >= floor)."""
    s = np.ones_like(x)
    for b in layout.blocks:
        v = x[b]
        if v.size:
            s[b] = max(float(np.sqrt(np.mean(v * v))), floor)
    return s


def model_lyapunov(system, speed_rpm: float, unbalance: float, state, phase: float, n_renorm: int = 60,
                   revolutions_per_renorm: int = 1, d0: float = 1e-6, samples_per_rev: int = 64,
                   n_align: int = 5, seed: int = 0) -> ModelLyapunov:
    """LLE of the model at constant speed from a state on (or near) the attractor at shaft angle `phase`.

    d0 is the separation relative to the scaled state (1e-6: far above the integrator's error at rtol 1e-6's
    per-step level, far below the attractor). The first n_align renormalisations only turn the random initial
    separation into the most expanding direction and are not counted. Cost: 2 (n_align + n_renorm) short runs."""
    if not speed_rpm > 0 or n_renorm < 1 or revolutions_per_renorm < 1:
        raise ValueError(f"speed_rpm = {speed_rpm}, n_renorm = {n_renorm}, revolutions_per_renorm = "
                         f"{revolutions_per_renorm}: need speed > 0 and counts >= 1")
    T = 60.0 / speed_rpm
    fs = samples_per_rev / T
    n_samples = samples_per_rev * revolutions_per_renorm
    x0 = np.asarray(state, dtype=float)
    layout = getattr(system, "physical_layout", None)    # RotorBearingSystem: blocks of different units
    scale = state_scales(x0, layout) if layout is not None else np.ones_like(x0)

    def step(z, dt):
        st = system.stepper(speed_rpm, unbalance, fs, initial_state=z * scale, phi0=phase)
        st.advance(n_samples)
        return st.state() / scale

    dt = float(revolutions_per_renorm)
    res = lyapunov_benettin(step, x0 / scale, d0=d0, n_renorm=n_align + n_renorm, dt_renorm=dt, seed=seed)
    k = np.arange(1, n_align + n_renorm + 1)
    total = res.running * k * dt                     # accumulated ln(d/d0) after each renormalisation
    base = total[n_align - 1] if n_align > 0 else 0.0
    running = (total[n_align:] - base) / (k[n_align:] - n_align) / dt
    lle = float(running[-1])
    return ModelLyapunov(lle_per_rev=lle, lle_per_s=lle / T, running=running, n_renorm=n_renorm,
                         revolutions_per_renorm=revolutions_per_renorm)
