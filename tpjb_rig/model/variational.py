"""The period map of a T-periodically forced system with its monodromy matrix (variational equations), and the
`PeriodicProblem` that shooting and continuation work on; `rotor_problem` builds one from RotorBearingSystem.

The kernel is variational_nb.period_map (fixed-step BDF2 + exact discrete sensitivities, see there). Across contact
onset and cavitation active-set changes the vector field is continuous (asperity pressure and film forces are
continuous in the film thickness), so no saltation matrix is needed: S is propagated with the Jacobian of the
converged step, a one-sided derivative within the step where contact starts or ends.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import IntegrationDiverged
from . import stiff_nb as snb
from . import variational_nb as vnb
from .integrate import RPM, SpeedSegment
from .stiff import _function_argument

DEFAULT_STEPS_PER_PERIOD = 200


@dataclass
class PeriodicProblem:
    """x' = f(t, x; p), f T-periodic in t from t0: what the period map, shooting and continuation need.

    rhs(t, y, p, out) and jac(t, y, p, f, J) are @njit (stiff_nb signatures; jac None: forward differences);
    check(t, y, p) -> int (0 fine). atol: per-state scale of the Newton and closure norms. outputs(ys) -> dict of
    physical channels (arrays, one row per state in ys) for orbit summaries. parameters: the values it was built at.
    """

    rhs: object
    p: np.ndarray
    period: float                          # s, forcing period T
    atol: np.ndarray
    jac: object = None
    check: object = None
    t0: float = 0.0
    outputs: object = None
    to_physical: object = None
    parameters: dict = field(default_factory=dict)
    describe_check: object = None          # (code, t, y) -> reason

    def __post_init__(self):
        self.p = np.ascontiguousarray(self.p, dtype=np.float64)
        self.atol = np.ascontiguousarray(self.atol, dtype=np.float64)
        self._rhs_arg = _function_argument("rhs", self.rhs, snb.RHS_SIG)
        self._jac_arg = _function_argument("jac", self.jac if self.jac is not None else snb.no_jac, snb.JAC_SIG)
        self._check_arg = _function_argument("check", self.check if self.check is not None else snb.no_check,
                                             snb.CHECK_SIG)

    @property
    def n(self) -> int:
        return self.atol.size


@dataclass
class MapResult:
    """x(t0 + n T) from x(t0), the states at every step and (if asked) the monodromy dx_end/dx0."""

    x_end: np.ndarray
    trajectory: np.ndarray           # (n_periods * steps + 1, n)
    monodromy: np.ndarray | None
    counters: dict


def period_map(prob: PeriodicProblem, x0, n_periods: int = 1, steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
               sensitivities: bool = True, newton_tol: float = 1e-4, max_newton: int = 30) -> MapResult:
    """Integrate n_periods forcing periods from x0 at t0 (BDF2, steps_per_period fixed steps each)."""
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    if x0.shape != (prob.n,):
        raise ValueError(f"x0 has shape {x0.shape}, expected ({prob.n},)")
    if not (isinstance(n_periods, (int, np.integer)) and n_periods >= 1):
        raise ValueError(f"n_periods = {n_periods!r}: must be an integer >= 1")
    if not (isinstance(steps_per_period, (int, np.integer)) and steps_per_period >= 8):
        raise ValueError(f"steps_per_period = {steps_per_period!r}: must be an integer >= 8")
    n_steps = int(n_periods * steps_per_period)
    h = prob.period / steps_per_period
    Y = np.empty((n_steps + 1, prob.n))
    S = np.empty((prob.n, prob.n))
    cnt = np.zeros(vnb.N_CNT, dtype=np.int64)
    st = vnb.period_map(prob._rhs_arg, prob._jac_arg, prob._check_arg, prob.jac is None, prob.p, float(prob.t0), h,
                        n_steps, x0, bool(sensitivities), prob.atol, float(newton_tol), int(max_newton), Y, S, cnt)
    counters = dict(rhs=int(cnt[vnb.C_RHS]), jac=int(cnt[vnb.C_JAC]), lu=int(cnt[vnb.C_LU]),
                    newton=int(cnt[vnb.C_NEWTON]), steps=n_steps,
                    substepped=int(cnt[vnb.C_SUBSTEPPED]))
    if st != vnb.OK:
        reason = {vnb.NEWTON_FAILED: "implicit step did not converge (BDF2 with Jacobian refreshes, then implicit-Euler substeps)",
                  vnb.NON_FINITE: "rhs not finite", vnb.SINGULAR: "singular iteration matrix"}.get(st)
        if st == vnb.CHECK_FAILED:
            code = int(cnt[vnb.C_CHECK])
            reason = prob.describe_check(code, 0.0, Y[-1]) if prob.describe_check else f"check failed (code {code})"
        rpm = prob.parameters.get("speed_rpm", float("nan"))
        raise IntegrationDiverged(f"period map: {reason}", prob.t0, rpm, x0)
    return MapResult(x_end=Y[-1].copy(), trajectory=Y, monodromy=S if sensitivities else None, counters=counters)


def integrate_periods(prob: PeriodicProblem, x0, n_periods: int, rtol: float = 1e-6, max_step: float | None = None):
    """x(t0 + n_periods T) by the adaptive numba NDF integrator (stiff.FastIntegrator): a robust warm-up towards
    the attractor before shooting (error-controlled steps through contact and large transients)."""
    from .stiff import FastIntegrator
    integ = FastIntegrator(prob.rhs, prob.p.copy(), prob.t0, np.asarray(x0, float), rtol, prob.atol,
                           max_step=max_step or prob.period / 50.0, check=prob.check,
                           check_reason=prob.describe_check, jac=prob.jac, t_bound=math.inf)
    ys, _ = integ.advance_to([prob.t0 + n_periods * prob.period])
    return ys[0]


# ------------------------------------------------------------------------------------------ the rotor
def rotor_problem(system, speed_rpm: float, unbalance: float, basis_speed_rpm: float | None = None) -> PeriodicProblem:
    """The rotor-bearing model at constant speed as a PeriodicProblem: T = one revolution, shaft angle 0 at t0 = 0.

    The state is the stepper's modal state (system.StateLayout). basis_speed_rpm: take the modal basis and the
    static expansion point of that speed (a fixed Ritz basis for continuation in speed; the film viscosity is
    still that of speed_rpm); None = the speed's own basis, exactly what `system.stepper` integrates.
    """
    from . import system_nb
    from .system import _Dynamics
    if not speed_rpm > 0:
        raise ValueError(f"speed_rpm must be > 0, got {speed_rpm}")
    if not unbalance >= 0:
        raise ValueError(f"unbalance must be >= 0 kg m, got {unbalance}")
    ref = float(speed_rpm if basis_speed_rpm is None else basis_speed_rpm)
    eq = system.equilibrium(ref)
    dyn = _Dynamics(system, system.basis(ref), system.viscosities(speed_rpm), eq)
    p = system_nb.pack(dyn)
    omega = speed_rpm * RPM
    system_nb.set_drive(p, SpeedSegment(0.0, math.inf, omega, 0.0, 0.0), float(unbalance))
    lay, Jr, Dr, J0, D0 = dyn.lay, dyn.Jr, dyn.Dr, dyn.J0, dyn.D0

    def outputs(ys):
        q = ys[:, lay.q]
        qd = ys[:, lay.qd]
        return dict(journal=J0 + np.einsum("bkq,nq->nbk", Jr, q), journal_vel=np.einsum("bkq,nq->nbk", Jr, qd),
                    disk=D0 + q @ Dr.T, disk_vel=qd @ Dr.T)

    prob = PeriodicProblem(rhs=system_nb.rhs, jac=system_nb.jac, check=system_nb.check, p=p, period=60.0 / speed_rpm,
                           atol=dyn.atol, outputs=outputs, to_physical=dyn.to_physical,
                           parameters=dict(speed_rpm=float(speed_rpm), unbalance=float(unbalance),
                                           basis_speed_rpm=ref),
                           describe_check=dyn.check_reason)
    prob.dynamics = dyn
    prob.initial_state = dyn.initial_state(eq)

    def section(rows):
        """Poincare coordinates (m): journal L X, Y and disk X, Y of states at shaft angle 0."""
        ch = outputs(rows)
        return np.column_stack([ch["journal"][:, 0, 0], ch["journal"][:, 0, 1], ch["disk"][:, 0], ch["disk"][:, 1]])

    prob.section = section
    return prob
