"""Track runout of a probe: a once-per-revolution pattern in shaft body angle (harmonics plus a localised scratch).

Reference: condition-monitoring.md Sec 1.4, x_meas(theta) = x_dyn + x_mech(theta) + x_elec(theta) + e: mechanical and
electrical runout are locked to the shaft angle, constant in amplitude and phase with speed, seen at slow roll.
"""
from __future__ import annotations

import numpy as np


def body_angle_under_probe(probe_angle: float, shaft_angle: np.ndarray) -> np.ndarray:
    """Body angle psi of the shaft point facing a probe at `probe_angle`: a point at psi sits at theta + psi."""
    return np.mod(probe_angle - shaft_angle, 2.0 * np.pi)


def harmonic_runout(psi: np.ndarray, amplitudes, phases) -> np.ndarray:
    """sum_k A_k cos(k psi + phi_k), k = 1, 2, ... (m, read as motion towards the probe)."""
    out = np.zeros_like(psi)
    for k, (a, phi) in enumerate(zip(amplitudes, phases), start=1):
        out = out + a * np.cos(k * psi + phi)
    return out


def scratch(psi: np.ndarray, centre: float, width: float, depth: float) -> np.ndarray:
    """A raised-cosine dip of `depth` (m) and total angular `width` at body angle `centre`: the gap grows there."""
    if width <= 0.0 or depth == 0.0:
        return np.zeros_like(psi)
    d = np.mod(psi - centre + np.pi, 2.0 * np.pi) - np.pi    # signed distance from the centre in (-pi, pi]
    inside = np.abs(d) < 0.5 * width
    return np.where(inside, -depth * 0.5 * (1.0 + np.cos(2.0 * np.pi * d / width)), 0.0)


class Runout:
    """Runout of one probe track (m, towards the probe) as a function of the shaft angle theta."""

    def __init__(self, amplitudes=(), phases=(), glitch_angle=0.0, glitch_width=0.0, glitch_depth=0.0):
        self.amplitudes = tuple(float(a) for a in amplitudes)
        self.phases = tuple(float(p) for p in phases)
        self.glitch = (float(glitch_angle), float(glitch_width), float(glitch_depth))

    @classmethod
    def from_config(cls, rc) -> "Runout":
        """From a params.RunoutConfig (degrees in the file, radians here)."""
        return cls(rc.amplitudes, np.radians(rc.phases_deg), np.radians(rc.glitch_angle_deg),
                   np.radians(rc.glitch_width_deg), rc.glitch_depth)

    def __call__(self, probe_angle: float, shaft_angle: np.ndarray) -> np.ndarray:
        psi = body_angle_under_probe(probe_angle, np.asarray(shaft_angle, dtype=float))
        return harmonic_runout(psi, self.amplitudes, self.phases) + scratch(psi, *self.glitch)
