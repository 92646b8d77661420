"""The rotor-bearing system: modal flexible rotor on two TPJBs with rub (Eqs 1-10, 2-3), state layout and rhs.

`RotorBearingSystem` is the API the rig and the sweeps use: from_config, equilibrium, modes,
stepper, simulate. The modal basis (Eqs 4-10) is built per operating speed from the linearised TPJB
stiffness at static equilibrium; states handed out and taken in are physical (basis-independent).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, SolverError
from . import kernels
from .bearing import D_ASPERITY, D_FRICTION, D_HMIN, D_HYDRO, N_DIAG
from .blocks import SampleBlock
from .integrate import RPM, BlockStepper, FastStepper, Stepper
from .layout import StateLayout
from .params import Config, load_config


@dataclass
class SystemEquilibrium:
    """Static equilibrium of the whole rotor on both bearings at one speed (journal, disk, pads)."""

    speed_rpm: float
    journal: np.ndarray          # (2, 2) m, X/Y of journal L, R
    disk: np.ndarray             # (2,) m
    delta: np.ndarray            # (2, n_pads) rad
    U: np.ndarray                # (n_dof,) static deflection; the modal expansion is about it (U = U_eq + Phi q)
    K_bearing: np.ndarray        # (2, 2) N/m, Lund-reduced at the bearing's own equilibrium
    C_bearing: np.ndarray        # (2, 2) N s/m
    bearing_force: np.ndarray    # (2, 2) N, on each journal
    load_per_bearing: float      # N, static load used for the bearing/THD solution
    mu: np.ndarray | float       # viscosity field used (n_pads, n_theta) or scalar
    thd: object = None           # ThdResult or None (isoviscous)
    residual: float = 0.0


@dataclass
class Result:
    """A finished simulate() run: every sample, the steady part and its summary (paper Sec 3)."""

    speed_rpm: float
    unbalance: float
    blocks: SampleBlock
    steady: SampleBlock
    transient_revolutions: float
    mean_impact_force: float              # N, steady-state mean of the total asperity force, both bearings
    final_state: np.ndarray
    equilibrium: SystemEquilibrium
    info: dict = field(default_factory=dict)

    @property
    def keyphasor(self):
        return self.steady.keyphasor

    def orbit_size(self) -> dict:
        """Peak-to-peak steady displacement per channel (m)."""
        s = self.steady
        return {"journal_L_x": float(np.ptp(s.journal[:, 0, 0])), "journal_L_y": float(np.ptp(s.journal[:, 0, 1])),
                "journal_R_x": float(np.ptp(s.journal[:, 1, 0])), "journal_R_y": float(np.ptp(s.journal[:, 1, 1])),
                "disk_x": float(np.ptp(s.disk[:, 0])), "disk_y": float(np.ptp(s.disk[:, 1]))}


class RotorBearingSystem:
    """Flexible rotor (FE, modal) on two identical 5-pad TPJBs with mixed lubrication and rub (paper Sec 2)."""

    def __init__(self, cfg: Config):
        from .bearing import TPJB
        from .rotor import Rotor
        if cfg.rotor is None:
            raise ConfigError("rotor", None, "the system needs a rotor section (this file is bearing-only)")
        if cfg.bearing is None:
            raise ConfigError("bearing", None, "the system needs a bearing section (this file is rotor-only)")
        self.cfg = cfg
        self.rotor = Rotor.from_config(cfg)
        self.bearing = TPJB.from_config(cfg)
        self.n_pads = self.bearing.n_pads
        self.locked = bool(cfg.bearing.locked_pads)
        self.g = cfg.gravity
        self.F_gravity = self.rotor.gravity_force(self.g)      # (n_dof,) N
        # symmetric rotor, disk at midspan: each bearing carries half the weight (checked in tests)
        self.load_per_bearing = -0.5 * float(np.sum(self.F_gravity[self._dofs_Y()]))
        self._thd = None
        self._eq_cache: dict[float, SystemEquilibrium] = {}
        self._basis_cache: dict[float, object] = {}

    @classmethod
    def from_config(cls, path=None, overrides=None) -> "RotorBearingSystem":
        """Build from a YAML config path (default config/paper.yaml) and dotted overrides."""
        cfg = path if isinstance(path, Config) else load_config(path, overrides)
        return cls(cfg)

    # -------------------------------------------------------------------------- viscosity (THD)
    @property
    def thd(self):
        if self._thd is None and self.cfg.thd.enabled:
            from .thd import ThdCache
            self._thd = ThdCache(self.bearing, (0.0, -self.load_per_bearing), self.cfg.thd, self.cfg.lubricant,
                                 speed_step_rpm=self.cfg.thd.speed_step_rpm)
        return self._thd

    def viscosity(self, speed_rpm: float):
        """Per-pad circumferential viscosity field at this speed (THD) or mu_ref (isoviscous)."""
        if not self.cfg.thd.enabled:
            return self.cfg.lubricant.mu_ref
        return self.thd.mu(speed_rpm)

    # -------------------------------------------------------------------------- statics, modes
    def equilibrium(self, speed_rpm: float) -> SystemEquilibrium:
        """Static equilibrium of rotor + both TPJBs under gravity at a speed (journal, disk, pad tilts)."""
        key = round(float(speed_rpm), 6)
        if key in self._eq_cache:
            return self._eq_cache[key]
        if not speed_rpm > 0:
            raise ValueError(f"speed_rpm must be > 0, got {speed_rpm}")
        omega = speed_rpm * RPM
        mu = self.viscosity(speed_rpm)
        W = (0.0, -self.load_per_bearing)
        beq = self.bearing.static_equilibrium(W, omega, mu)
        K, C = self.bearing.reduced_coefficients(beq, omega, mu)
        self.basis(speed_rpm, K)          # the modal basis of this speed, cached for its stepper
        U_eq = self._static_deflection(beq.X, beq.Y)
        d = np.tile(np.asarray(beq.delta, float), (2, 1))
        journal = np.array([[U_eq[self.rotor.dof(n, "X")], U_eq[self.rotor.dof(n, "Y")]]
                            for n in self.rotor.journal_nodes])
        forces = np.array([self.bearing.evaluate(journal[b, 0], journal[b, 1], 0.0, 0.0, d[b],
                                                 np.zeros(self.n_pads), omega, mu)[:2] for b in range(2)])
        # full-model residual F_g - K U_eq + F_bearings (zero at every DOF if the statics are right)
        r = self.F_gravity - self.rotor.K() @ U_eq
        for b, n in enumerate(self.rotor.journal_nodes):
            r[self.rotor.dof(n, "X")] += forces[b, 0]
            r[self.rotor.dof(n, "Y")] += forces[b, 1]
        res = float(np.max(np.abs(r)) / self.load_per_bearing)
        if res > 1e-6:
            raise SolverError(f"system static equilibrium residual {res:.3g} (of the bearing load) at {speed_rpm} rpm")
        thd_res = None
        if self.cfg.thd.enabled:   # the cached solution at the nearest grid speed (no extra THD solve)
            step = self.cfg.thd.speed_step_rpm
            thd_res = self.thd.result(max(step, round(speed_rpm / step) * step))
        dn = self.rotor.disk_node
        disk = np.array([U_eq[self.rotor.dof(dn, "X")], U_eq[self.rotor.dof(dn, "Y")]])
        eq = SystemEquilibrium(speed_rpm=float(speed_rpm), journal=journal, disk=disk, delta=d, U=U_eq,
                               K_bearing=np.asarray(K), C_bearing=np.asarray(C), bearing_force=forces,
                               load_per_bearing=self.load_per_bearing, mu=mu, thd=thd_res, residual=res)
        self._eq_cache[key] = eq
        return eq

    def basis(self, speed_rpm: float, K_bearing=None):
        """Modal basis (Eqs 4-10) on the linearised TPJB stiffness at this speed's static equilibrium."""
        from .rotor import modal_basis
        key = round(float(speed_rpm), 6)
        if key not in self._basis_cache:
            if K_bearing is None:
                K_bearing = self.equilibrium(speed_rpm).K_bearing
            m = self.cfg.rotor.modes
            self._basis_cache[key] = modal_basis(self.rotor, K_bearing, K_bearing, selection=m.selection,
                                                 n_per_plane=m.n_per_plane)
        return self._basis_cache[key]

    def modes(self, speed_rpm: float | None = None, support_stiffness: float | None = None, n: int = 8):
        """Natural frequencies (Hz) on isotropic supports K, or on the linearised TPJBs at a speed."""
        from .rotor import natural_frequencies
        if speed_rpm is not None:
            eq = self.equilibrium(speed_rpm)
            return natural_frequencies(self.rotor, K_bearing=eq.K_bearing, n=n)
        return natural_frequencies(self.rotor, K_support=support_stiffness, n=n)

    def layout(self, basis) -> StateLayout:
        """Layout of the integrated modal state [q, q', delta, delta'] in this basis (no tilts if pads are locked)."""
        return StateLayout(n_q=basis.Phi.shape[1], n_pads=0 if self.locked else self.n_pads)

    @property
    def physical_layout(self) -> StateLayout:
        """Layout of the physical state [U, U', delta, delta'] that steppers hand out and take in."""
        return StateLayout.physical(self.rotor.n_dof, self.n_pads)

    def _dofs_Y(self):
        return self.rotor.dofs("Y")

    def _static_deflection(self, X_j: float, Y_j: float) -> np.ndarray:
        """Full-model static deflection under gravity with both journals held at (X_j, Y_j).

        The rotor is symmetric about midspan (disk at the middle node, equal journals), so each bearing
        carries exactly half the weight and the journals sit at the single-bearing equilibrium."""
        rot = self.rotor
        fixed = [rot.dof(n, c) for n in rot.journal_nodes for c in ("X", "Y")]
        free = np.setdiff1d(np.arange(rot.n_dof), fixed)
        U = np.zeros(rot.n_dof)
        U[fixed] = [X_j, Y_j, X_j, Y_j]
        K = np.asarray(rot.K())
        U[free] = np.linalg.solve(K[np.ix_(free, free)], self.F_gravity[free] - K[np.ix_(free, fixed)] @ U[fixed])
        return U

    # -------------------------------------------------------------------------- time stepping
    def stepper(self, speed_rpm: float, unbalance: float, sample_rate: float, initial_state=None,
                t0: float = 0.0, phi0: float = 0.0) -> BlockStepper:
        """A FastStepper (or scipy Stepper, by numerics.integrator.method) at this speed and unbalance; starts from
        static equilibrium or a physical state (integrate.StepperProtocol)."""
        if not speed_rpm > 0:
            raise ValueError(f"speed_rpm must be > 0, got {speed_rpm}")
        if not unbalance >= 0:
            raise ValueError(f"unbalance must be >= 0 kg m, got {unbalance}")
        eq = self.equilibrium(speed_rpm)
        dyn = _Dynamics(self, self.basis(speed_rpm), self.viscosity(speed_rpm), eq)
        y0 = dyn.initial_state(eq) if initial_state is None else dyn.from_physical(np.asarray(initial_state, float))
        method = self.cfg.numerics.integrator.method
        if method in ("auto", "fast"):
            st = FastStepper(dyn, y0, speed_rpm, unbalance, sample_rate, t0=t0, phi0=phi0)
        else:
            st = Stepper(dyn, y0, speed_rpm, unbalance, sample_rate, t0=t0, phi0=phi0, method=method)
        st.dynamics = dyn
        return st

    def simulate(self, speed_rpm: float, unbalance: float, duration_s: float | None = None,
                 revolutions: float | None = None, sample_rate: float | None = None,
                 transient_revolutions: float | None = None, initial_state=None, block_size: int = 1000) -> Result:
        """Run at constant speed; discard the transient; summarise the steady state (paper Sec 3)."""
        if (duration_s is None) == (revolutions is None):
            raise ValueError("give exactly one of duration_s or revolutions")
        fs = sample_rate or self.cfg.simulation.sample_rate
        T_rev = 60.0 / speed_rpm
        duration = duration_s if duration_s is not None else revolutions * T_rev
        n_total = int(round(duration * fs))
        if n_total < 2:
            raise ValueError(f"duration {duration} s at {fs} Hz gives fewer than 2 samples")
        n_tr = transient_revolutions if transient_revolutions is not None else self.cfg.simulation.transient_revolutions
        st = self.stepper(speed_rpm, unbalance, fs, initial_state=initial_state)
        blocks = []
        left = n_total
        while left > 0:
            n = min(block_size, left)
            blocks.append(st.advance(n))
            left -= n
        allb = SampleBlock.concatenate(blocks)
        t_cut = min(n_tr * T_rev, allb.t[-1] * 0.5) if n_tr > 0 else allb.t[0] - 1.0
        steady = _select(allb, allb.t >= t_cut)
        impact = float(np.mean(np.sum(steady.asperity_force, axis=(1, 2)))) if len(steady) else 0.0
        return Result(speed_rpm=float(speed_rpm), unbalance=float(unbalance), blocks=allb, steady=steady,
                      transient_revolutions=t_cut / T_rev, mean_impact_force=impact, final_state=st.state(),
                      equilibrium=self.equilibrium(speed_rpm), info={"n_steps": st.n_steps})


def _select(blk: SampleBlock, mask: np.ndarray) -> SampleBlock:
    """Samples of a block where mask holds (marks kept inside the same time span)."""
    from dataclasses import fields as dc_fields
    from .blocks import KeyphasorMarks
    out = {f.name: getattr(blk, f.name)[mask] for f in dc_fields(SampleBlock) if f.name != "keyphasor"}
    t0 = out["t"][0] if len(out["t"]) else np.inf
    km = blk.keyphasor.t >= t0
    kp = KeyphasorMarks(**{f.name: getattr(blk.keyphasor, f.name)[km] for f in dc_fields(KeyphasorMarks)})
    return SampleBlock(**out, keyphasor=kp)


class _Dynamics:
    """rhs and outputs of Eqs 5-7 in one modal basis (the object the Stepper integrates)."""

    def __init__(self, system: RotorBearingSystem, basis, mu, eq: SystemEquilibrium):
        self.s, self.basis, self.mu, self.eq = system, basis, mu, eq
        self.bearing = system.bearing
        self.lay = system.layout(basis)
        self.phys = system.physical_layout
        self.np = system.n_pads
        self.Jr = np.asarray(basis.journal_rows, float)          # (2, 2, n_q)
        self.Dr = np.asarray(basis.disk_rows, float)             # (2, n_q)
        self.Minv = np.linalg.inv(basis.M_star)
        self.G = np.asarray(basis.G_star, float)
        self.K = np.asarray(basis.K_star, float)
        self.Kst = np.asarray(basis.Kst_star, float)
        # expansion about the static equilibrium: U = U_eq + Phi q (gravity and the static film forces balance)
        self.U_eq = eq.U
        self.Qg = basis.Phi.T @ (system.F_gravity - system.rotor.K() @ eq.U)
        self.Qst = basis.Phi.T @ (system.rotor.Kst() @ eq.U)
        self.J0 = eq.journal.copy()                              # (2, 2) journal static positions
        self.D0 = eq.disk.copy()
        self.J_pad = system.bearing.J_p
        num = system.cfg.numerics
        self.rtol = num.integrator.rtol
        self.min_step = num.divergence.min_step
        self._max_frac = num.integrator.max_step_fraction
        self.limit = num.divergence.max_displacement_over_Cp * system.bearing.C_p
        # absolute tolerances per state: modal q scaled by the largest journal participation
        jscale = max(np.max(np.abs(self.Jr)), 1e-30)
        atol_q = num.integrator.atol_displacement / jscale
        w_ref = 1000.0 * RPM * 10  # velocity tolerances referred to ~10 000 rpm
        lay = self.lay
        atol = np.empty(lay.size)
        atol[lay.q] = atol_q
        atol[lay.qd] = atol_q * w_ref
        atol[lay.delta] = num.integrator.atol_tilt
        atol[lay.delta_dot] = num.integrator.atol_tilt * w_ref
        self.atol = atol

    def max_step(self, rpm: float) -> float:
        return self._max_frac * 60.0 / rpm

    # -- numba fast path (system_nb) ------------------------------------------------------------
    @property
    def nb_rhs(self):
        return kernels.twin("system").rhs

    @property
    def nb_jac(self):
        return kernels.twin("system").jac

    @property
    def nb_check(self):
        return kernels.twin("system").check

    def nb_pack(self) -> np.ndarray:
        return kernels.twin("system").pack(self)

    @staticmethod
    def nb_set_drive(p, seg, unbalance) -> None:
        kernels.twin("system").set_drive(p, seg, unbalance)

    def check_reason(self, code: int, t: float, y: np.ndarray) -> str:
        return self.check(y) or f"divergence check code {code}"

    # -- state conversions ---------------------------------------------------------------------
    def initial_state(self, eq: SystemEquilibrium) -> np.ndarray:
        y = np.zeros(self.lay.size)
        if self.lay.n_pads:
            y[self.lay.delta] = eq.delta.ravel()
        return y

    def to_physical(self, y: np.ndarray) -> np.ndarray:
        """[U (n_dof), U_dot (n_dof), delta (2 n_pads), delta_dot (2 n_pads)] from a modal state."""
        Phi, lay, phys = self.basis.Phi, self.lay, self.phys
        x = np.zeros(phys.size)
        x[phys.q] = self.U_eq + Phi @ y[lay.q]
        x[phys.qd] = Phi @ y[lay.qd]
        if lay.n_pads:
            x[phys.delta] = y[lay.delta]
            x[phys.delta_dot] = y[lay.delta_dot]
        return x

    def from_physical(self, x: np.ndarray) -> np.ndarray:
        """Mass-weighted projection of a physical state onto this basis (continuation across speeds)."""
        Phi, M = self.basis.Phi, self.s.rotor.M()
        lay, phys = self.lay, self.phys
        if x.shape != (phys.size,):
            raise ValueError(f"initial_state has shape {x.shape}, expected ({phys.size},) "
                             "[U, U_dot, delta, delta_dot] as returned by Stepper.state()")
        P = np.linalg.solve(Phi.T @ M @ Phi, Phi.T @ M)
        y = np.zeros(lay.size)
        y[lay.q] = P @ (x[phys.q] - self.U_eq)
        y[lay.qd] = P @ x[phys.qd]
        if lay.n_pads:
            y[lay.delta] = x[phys.delta]
            y[lay.delta_dot] = x[phys.delta_dot]
        return y

    # -- equations of motion (Eqs 5-7) ---------------------------------------------------------
    def rhs(self, t, y, drive):
        """dy/dt of the modal rotor + pad tilts (Eqs 5-7), unbalance and gravity at the disk/rotor."""
        lay = self.lay
        prof = drive.profile
        seg = prof.segment(t)
        w, wd, phi = seg.omega(t), seg.alpha, seg.phi(t)
        q, qd = y[lay.q], y[lay.qd]
        npd = self.np
        d = y[lay.delta].reshape(2, npd) if lay.n_pads else np.zeros((2, npd))
        dd = y[lay.delta_dot].reshape(2, npd) if lay.n_pads else np.zeros((2, npd))
        Q = self.Qg - self.K @ q - wd * (self.Kst @ q + self.Qst) - w * (self.G @ qd)
        me = drive.unbalance
        c, s = math.cos(phi), math.sin(phi)
        F_unb = me * np.array([w * w * c + wd * s, w * w * s - wd * c])
        Q += self.Dr.T @ F_unb
        out = np.empty(lay.size)
        if lay.n_pads:
            Mp = np.empty((2, npd))
        for b in range(2):
            X, Y = self.J0[b] + self.Jr[b] @ q
            Xd, Yd = self.Jr[b] @ qd
            F_X, F_Y, M, _ = self.bearing.evaluate(X, Y, Xd, Yd, d[b], dd[b], w, self.mu)
            Q += self.Jr[b].T @ np.array([F_X, F_Y])
            if lay.n_pads:
                Mp[b] = M
        out[lay.q] = qd
        out[lay.qd] = self.Minv @ Q
        if lay.n_pads:
            out[lay.delta] = dd.ravel()
            out[lay.delta_dot] = Mp.ravel() / self.J_pad
        return out

    def check(self, y):
        q = y[self.lay.q]
        for b in range(2):
            X, Y = self.J0[b] + self.Jr[b] @ q
            if math.hypot(X, Y) > self.limit:
                return (f"journal {'LR'[b]} at {math.hypot(X, Y) * 1e6:.1f} um from the bearing centre exceeds "
                        f"{self.limit * 1e6:.1f} um (numerics.divergence.max_displacement_over_Cp x C_p): film collapse")
        return None

    # -- outputs ---------------------------------------------------------------------------------
    def outputs(self, t, ys, drive):
        lay, npd = self.lay, self.np
        n = len(t)
        q, qd = ys[:, lay.q], ys[:, lay.qd]
        journal = self.J0 + np.einsum("bkq,nq->nbk", self.Jr, q)
        journal_vel = np.einsum("bkq,nq->nbk", self.Jr, qd)
        disk, disk_vel = self.D0 + q @ self.Dr.T, qd @ self.Dr.T
        if lay.n_pads:
            d = ys[:, lay.delta].reshape(n, 2, npd)
            dd = ys[:, lay.delta_dot].reshape(n, 2, npd)
        else:
            d = dd = np.zeros((n, 2, npd))
        diag = np.empty((n, 2, npd, N_DIAG))
        F = np.empty((n, 2, 2))
        for i in range(n):
            w = drive.profile.omega(t[i])
            for b in range(2):
                F_X, F_Y, _, dg = self.bearing.evaluate(journal[i, b, 0], journal[i, b, 1], journal_vel[i, b, 0],
                                                        journal_vel[i, b, 1], d[i, b], dd[i, b], w, self.mu)
                F[i, b] = (F_X, F_Y)
                diag[i, b] = dg
        return _sample_outputs(journal, journal_vel, disk, disk_vel, d, diag, F)

    def nb_outputs(self, t, ys, drive, p):
        """outputs() computed in numba (system_nb.outputs) with the stepper's packed vector p."""
        n, npd = len(t), self.np
        journal, journal_vel = np.empty((n, 2, 2)), np.empty((n, 2, 2))
        disk, disk_vel = np.empty((n, 2)), np.empty((n, 2))
        tilt, diag, F = np.empty((n, 2, npd)), np.empty((n, 2, npd, N_DIAG)), np.empty((n, 2, 2))
        omegas = np.array([drive.profile.omega(x) for x in t])
        kernels.twin("system").outputs(np.ascontiguousarray(ys), omegas, p, journal, journal_vel, disk, disk_vel, tilt,
                                       diag, F)
        return _sample_outputs(journal, journal_vel, disk, disk_vel, tilt, diag, F)

    def mark_outputs(self, t, ys, drive):
        lay = self.lay
        q, qd = ys[:, lay.q], ys[:, lay.qd]
        return dict(speed_rpm=np.array([drive.profile.omega(x) for x in t]) / RPM,
                    journal=self.J0 + np.einsum("bkq,nq->nbk", self.Jr, q),
                    journal_vel=np.einsum("bkq,nq->nbk", self.Jr, qd),
                    disk=self.D0 + q @ self.Dr.T, disk_vel=qd @ self.Dr.T)


def _sample_outputs(journal, journal_vel, disk, disk_vel, pad_tilt, diag, F) -> dict:
    """SampleBlock fields of one block from the per-pad diagnostics diag[..., bearing.D_HYDRO ... D_PMAX]."""
    return dict(journal=journal, journal_vel=journal_vel, disk=disk, disk_vel=disk_vel, pad_tilt=pad_tilt,
                hydro_force=diag[..., D_HYDRO], asperity_force=diag[..., D_ASPERITY],
                friction_force=diag[..., D_FRICTION], h_min=diag[..., D_HMIN], bearing_force=F)
