"""Linear stand-in rotor: Jeffcott disk on a massless shaft between two journals on linear isotropic bearings.

Same stepper API and SampleBlock output as RotorBearingSystem (docs/INTERFACES.md); exact (matrix-exponential)
stepping, so its steady unbalance response equals the analytic one. Used for fast plumbing tests only.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ..errors import ConfigError, IntegrationDiverged
from .blocks import KeyphasorMarks, SampleBlock
from .params import Config, load_config
from .units import TWO_PI

N_DOF = 6  # q = [x_L, y_L, x_R, y_R, x_d, y_d]
# the config keys `from_config` reads (an override of any other key would not change this model's output)
CONFIG_KEYS = ("rotor.shaft.E", "rotor.shaft.rho", "rotor.shaft.diameter", "rotor.shaft.length", "rotor.journal.mass",
               "rotor.journal.diameter", "rotor.disk.mass", "bearing.diameter", "bearing.journal_diameter",
               "bearing.pivot_angles_deg", "gravity")


def shaft_midspan_stiffness(E: float, diameter: float, length: float) -> float:
    """k_s = 48 E I / L^3 of a simply supported uniform shaft loaded at midspan, I = pi d^4 / 64."""
    return 48.0 * E * (math.pi * diameter**4 / 64.0) / length**3


class LinearRotorSystem:
    """Jeffcott rotor (disk at midspan) with journal masses on linear isotropic bearings (k_b, c_b)."""

    def __init__(self, m_journal: float, m_disk: float, k_shaft: float, k_bearing: float, c_bearing: float,
                 c_shaft: float = 0.0, gravity: float = 9.81, clearance: float = 98e-6,
                 pivot_angles_deg=(18.0, 90.0, 162.0, 234.0, 306.0)):
        for key, value in (("m_journal", m_journal), ("m_disk", m_disk), ("k_shaft", k_shaft),
                           ("k_bearing", k_bearing), ("clearance", clearance)):
            if not value > 0.0:
                raise ConfigError(f"linear.{key}", value, "must be > 0")
        for key, value in (("c_bearing", c_bearing), ("c_shaft", c_shaft), ("gravity", gravity)):
            if not value >= 0.0:
                raise ConfigError(f"linear.{key}", value, "must be >= 0")
        self.m_journal, self.m_disk, self.k_shaft = m_journal, m_disk, k_shaft
        self.k_bearing, self.c_bearing, self.c_shaft, self.gravity = k_bearing, c_bearing, c_shaft, gravity
        self.clearance = clearance
        self.pivot_angles = np.radians(np.asarray(pivot_angles_deg, dtype=float))
        self.M, self.C, self.K = self._matrices()
        self.A = np.block([[np.zeros((N_DOF, N_DOF)), np.eye(N_DOF)],
                           [-np.linalg.solve(self.M, self.K), -np.linalg.solve(self.M, self.C)]])
        self.f_gravity = np.array([0.0, -gravity * m_journal, 0.0, -gravity * m_journal, 0.0, -gravity * m_disk])
        self.q_static = np.linalg.solve(self.K, self.f_gravity)

    @classmethod
    def from_config(cls, config=None, overrides=None, k_bearing: float = 2.0e8, c_bearing: float = 2.0e5,
                    c_shaft: float = 0.0) -> "LinearRotorSystem":
        """Lump the configured rotor: half the shaft mass to the disk, a quarter to each journal."""
        cfg = config if isinstance(config, Config) else load_config(config, overrides)
        shaft, journal, disk = cfg.rotor.shaft, cfg.rotor.journal, cfg.rotor.disk
        m_shaft = shaft.rho * math.pi * shaft.diameter**2 / 4.0 * shaft.length
        d_journal = cfg.bearing.journal_diameter or journal.diameter
        return cls(m_journal=journal.mass + m_shaft / 4.0, m_disk=disk.mass + m_shaft / 2.0,
                   k_shaft=shaft_midspan_stiffness(shaft.E, shaft.diameter, shaft.length),
                   k_bearing=k_bearing, c_bearing=c_bearing, c_shaft=c_shaft, gravity=cfg.gravity,
                   clearance=(cfg.bearing.diameter - d_journal) / 2.0,
                   pivot_angles_deg=cfg.bearing.pivot_angles_deg)

    def _matrices(self):
        """M, C, K of q; shaft spring between the disk and the mean journal position (Jeffcott)."""
        m = np.diag([self.m_journal] * 4 + [self.m_disk] * 2)
        # shaft potential 1/2 k_s (x_d - (x_L + x_R)/2)^2 per plane
        a = np.array([-0.5, -0.5, 1.0])
        shaft = np.outer(a, a)
        k = np.zeros((N_DOF, N_DOF))
        c = np.zeros((N_DOF, N_DOF))
        for plane in (0, 1):
            idx = [plane, 2 + plane, 4 + plane]
            k[np.ix_(idx, idx)] += self.k_shaft * shaft
            c[np.ix_(idx, idx)] += self.c_shaft * shaft
            for j in idx[:2]:
                k[j, j] += self.k_bearing
                c[j, j] += self.c_bearing
        return m, c, k

    def unbalance_force_amplitude(self, unbalance: float, omega: float) -> np.ndarray:
        """Complex force vector F with f(t) = Re(F e^{i phi}): m e omega^2 (cos phi, sin phi) at the disk."""
        f = np.zeros(N_DOF, dtype=complex)
        f[4], f[5] = unbalance * omega**2, -1j * unbalance * omega**2
        return f

    def steady_response(self, speed_rpm: float, unbalance: float) -> np.ndarray:
        """Complex amplitudes Q of q(t) = q_static + Re(Q e^{i phi}): (K - w^2 M + i w C) Q = F."""
        omega = speed_rpm * TWO_PI / 60.0
        dyn = self.K - omega**2 * self.M + 1j * omega * self.C
        return np.linalg.solve(dyn, self.unbalance_force_amplitude(unbalance, omega))

    def steady_state(self, speed_rpm: float, unbalance: float, shaft_angle: float = 0.0) -> np.ndarray:
        """State [q, q'] on the steady orbit at shaft angle phi."""
        omega = speed_rpm * TWO_PI / 60.0
        z = self.steady_response(speed_rpm, unbalance) * np.exp(1j * shaft_angle)
        return np.concatenate([self.q_static + z.real, (1j * omega * z).real])

    def stepper(self, speed_rpm: float, unbalance: float, sample_rate: float, initial_state=None,
                t0: float = 0.0, phi0: float = 0.0) -> "LinearStepper":
        """A stepper at time t0 and shaft angle phi0, on the steady orbit unless initial_state is given."""
        return LinearStepper(self, speed_rpm, unbalance, sample_rate, initial_state, t0, phi0)


class LinearStepper:
    """Exact sampled stepping of x' = A x + B f(t) with f = gravity + rotating unbalance (integrate.StepperProtocol)."""

    def __init__(self, system: LinearRotorSystem, speed_rpm: float, unbalance: float, sample_rate: float,
                 initial_state=None, t0: float = 0.0, phi0: float = 0.0):
        if not sample_rate > 0.0:
            raise ConfigError("sample_rate", sample_rate, "must be > 0 Hz")
        if not speed_rpm >= 0.0:
            raise ConfigError("speed_rpm", speed_rpm, "must be >= 0")
        self.sys = system
        self.sample_rate = float(sample_rate)
        self.h = 1.0 / self.sample_rate
        self.t = float(t0)
        self.phi = float(phi0) % TWO_PI  # shaft angle, unwrapped from here on
        self.revolution = 0
        self.speed_rpm = float(speed_rpm)
        self.speed_setpoint_rpm = float(speed_rpm)
        self.ramp_rpm_per_s = 0.0
        self.unbalance = float(unbalance)
        self.unbalance_phase = 0.0
        self.x = (system.steady_state(speed_rpm, unbalance, self.phi) if initial_state is None
                  else np.array(initial_state, dtype=float).copy())
        if self.x.shape != (2 * N_DOF,):
            raise ConfigError("initial_state", self.x.shape, f"must have {2 * N_DOF} entries")
        n = 2 * N_DOF
        self._Binv_m = np.vstack([np.zeros((N_DOF, N_DOF)), np.linalg.inv(system.M)])
        self._phi_h = expm(system.A * self.h)
        # gravity is constant: its exact step contribution is A^-1 (e^{Ah} - I) B f_g
        self._grav_h = np.linalg.solve(system.A, (self._phi_h - np.eye(n)) @ (self._Binv_m @ system.f_gravity))
        self._omega_cache = None
        self._lam, self._V = np.linalg.eig(system.A)   # e^{A tau} = V e^{lam tau} V^-1 for partial steps
        self._Vinv = np.linalg.inv(self._V)

    def _expm(self, tau: float) -> np.ndarray:
        """e^{A tau} from the eigen-decomposition (A is diagonalisable: distinct damped modes)."""
        return ((self._V * np.exp(self._lam * tau)) @ self._Vinv).real

    def set_speed(self, speed_rpm: float, ramp_rpm_per_s: float = 0.0) -> None:
        """New setpoint; ramp_rpm_per_s = 0 jumps at the next sample, otherwise ramp then hold."""
        if not speed_rpm >= 0.0:
            raise ConfigError("speed_rpm", speed_rpm, "must be >= 0")
        if not ramp_rpm_per_s >= 0.0:
            raise ConfigError("ramp_rpm_per_s", ramp_rpm_per_s, "must be >= 0")
        self.speed_setpoint_rpm, self.ramp_rpm_per_s = float(speed_rpm), float(ramp_rpm_per_s)
        if ramp_rpm_per_s == 0.0:
            self.speed_rpm = self.speed_setpoint_rpm

    def set_unbalance(self, unbalance: float, phase: float | None = None) -> None:
        """New unbalance m e (kg m) at angle `phase` (rad; None keeps the current one), from the next sample."""
        if not unbalance >= 0.0:
            raise ConfigError("unbalance", unbalance, "must be >= 0 kg m")
        self.unbalance = float(unbalance)
        if phase is not None:
            self.unbalance_phase = float(phase)

    def state(self) -> np.ndarray:
        """Copy of the state [q, q'] at the next sample time `t`."""
        return self.x.copy()

    @property
    def phase(self) -> float:
        """Shaft angle (rad, [0, 2 pi)) at the next sample time `t` (integrate.StepperProtocol)."""
        return float(self.phi % TWO_PI)

    def _unbalance_step(self, omega: float, tau: float, phi_mat: np.ndarray) -> np.ndarray:
        """Exact response over tau to f = Re(F e^{i(phi0 + omega s)}) for unit phase: (iwI - A)^-1 (e^{iw tau} - e^{A tau}) B F."""
        n = 2 * N_DOF
        bf = self._Binv_m @ self.sys.unbalance_force_amplitude(self.unbalance, omega)
        return np.linalg.solve(1j * omega * np.eye(n) - self.sys.A, (np.exp(1j * omega * tau) * np.eye(n) - phi_mat) @ bf)

    def _step(self, tau: float, phi_mat: np.ndarray, grav: np.ndarray, omega: float) -> np.ndarray:
        """State after tau at constant omega from the current state and shaft angle."""
        if tau == self.h:
            # a full sample step at a held speed reuses the same forced-response vector
            key = (omega, self.unbalance)
            if self._omega_cache is None or self._omega_cache[0] != key:
                self._omega_cache = (key, self._unbalance_step(omega, tau, phi_mat))
            unit = self._omega_cache[1]
        else:
            unit = self._unbalance_step(omega, tau, phi_mat)
        forced = unit * np.exp(1j * (self.phi + self.unbalance_phase))
        return phi_mat @ self.x + grav + forced.real

    def _advance_speed(self) -> float:
        """Speed over the next sample interval (ramp towards the setpoint)."""
        if self.speed_rpm != self.speed_setpoint_rpm:
            dv = self.ramp_rpm_per_s * self.h
            gap = self.speed_setpoint_rpm - self.speed_rpm
            self.speed_rpm = self.speed_setpoint_rpm if abs(gap) <= dv else self.speed_rpm + math.copysign(dv, gap)
        return self.speed_rpm

    def _mark(self, tau: float, omega: float, speed_rpm: float) -> tuple:
        """State at the keyphasor mark tau after the current sample (partial exact step)."""
        phi_tau = self._expm(tau)
        n = 2 * N_DOF
        grav = np.linalg.solve(self.sys.A, (phi_tau - np.eye(n)) @ (self._Binv_m @ self.sys.f_gravity))
        x = self._step(tau, phi_tau, grav, omega)
        return self.t + tau, x, speed_rpm

    def advance(self, n: int) -> SampleBlock:
        """n samples: the first at the current time, then the state steps 1/fs per sample."""
        if int(n) < 1:
            raise ConfigError("n", n, "must be >= 1 sample")
        n = int(n)
        q = np.empty((n, 2 * N_DOF))
        t = np.empty(n)
        ang = np.empty(n)
        rev = np.empty(n, dtype=np.int64)
        spd = np.empty(n)
        ub = np.empty(n)
        marks = []
        for k in range(n):
            q[k], t[k], ang[k], rev[k], spd[k], ub[k] = (self.x, self.t, self.phi % TWO_PI, self.revolution,
                                                          self.speed_rpm, self.unbalance)
            speed = self._advance_speed()
            omega = speed * TWO_PI / 60.0
            phi_next = self.phi + omega * self.h
            n_marks = int(math.floor(phi_next / TWO_PI)) - int(math.floor(self.phi / TWO_PI))
            for j in range(1, n_marks + 1):
                tau = ((math.floor(self.phi / TWO_PI) + j) * TWO_PI - self.phi) / omega
                marks.append((self.revolution + j,) + self._mark(tau, omega, speed))
            self.x = self._step(self.h, self._phi_h, self._grav_h, omega)
            self.phi, self.t = phi_next, self.t + self.h
            self.revolution += n_marks
            if not np.all(np.isfinite(self.x)):
                raise IntegrationDiverged("non-finite state", self.t, self.speed_rpm, self.x)
        return self._block(t, ang, rev, spd, ub, q, marks)

    def _block(self, t, ang, rev, spd, ub, q, marks) -> SampleBlock:
        """Pack samples into a SampleBlock; pads see the rigid circular-pad clearance, no contact."""
        sys_ = self.sys
        n = len(t)
        pos, vel = q[:, :N_DOF], q[:, N_DOF:]
        journal = pos[:, :4].reshape(n, 2, 2)
        journal_vel = vel[:, :4].reshape(n, 2, 2)
        bearing_force = -sys_.k_bearing * journal - sys_.c_bearing * journal_vel
        normals = np.stack([np.cos(sys_.pivot_angles), np.sin(sys_.pivot_angles)])  # (2, n_pads)
        h_min = sys_.clearance - journal @ normals                                 # (n, 2, n_pads)
        zeros = np.zeros_like(h_min)
        # no pad model here: the bearing-force component pressing towards each pad is a display proxy only
        hydro = np.clip(-(bearing_force @ normals), 0.0, None) * (2.0 / len(sys_.pivot_angles))
        if marks:
            rv, tm, xm, sm = zip(*marks)
            xm = np.array(xm)
            kp = KeyphasorMarks(t=np.array(tm), revolution=np.array(rv, dtype=np.int64), speed_rpm=np.array(sm),
                                journal=xm[:, :4].reshape(-1, 2, 2), journal_vel=xm[:, N_DOF:N_DOF + 4].reshape(-1, 2, 2),
                                disk=xm[:, 4:6], disk_vel=xm[:, N_DOF + 4:])
        else:
            kp = KeyphasorMarks.empty()
        return SampleBlock(t=t, shaft_angle=ang, revolution=rev, speed_rpm=spd, unbalance=ub, journal=journal,
                           journal_vel=journal_vel, disk=pos[:, 4:6].copy(), disk_vel=vel[:, 4:6].copy(),
                           pad_tilt=zeros.copy(), hydro_force=hydro, asperity_force=zeros.copy(),
                           friction_force=zeros.copy(), h_min=h_min, bearing_force=bearing_force, keyphasor=kp)
