"""Analytic condition-monitoring cases: an isotropic Jeffcott rotor (two uncoupled 1-DOF axes) run up through its
balance resonance by unbalance, integrated by scipy.signal.lsim, and the textbook steady-state response."""
import numpy as np
from scipy import signal

M, ZETA, F_N = 10.0, 0.05, 40.0               # kg, damping ratio, natural frequency (Hz) -> 2400 rpm
K = M * (2 * np.pi * F_N) ** 2
C = 2 * ZETA * np.sqrt(K * M)
ME = 5.0e-5                                   # kg m unbalance: 0-pk at resonance = ME / (2 zeta M) = 50 um
RUNOUT_PP, RUNOUT_LAG = 6.0e-6, 30.0          # slow-roll (mechanical runout) vector, m pk-pk, deg
DC = (10.0e-6, -40.0e-6)                      # static journal position (m): sag under gravity, right of centre


def analytic_1x(speed_rpm):
    """Steady unbalance response of the X probe: (pk-pk m, Bently lag deg) = 2 me w^2 / |k - m w^2 + j c w|."""
    w = 2 * np.pi * np.asarray(speed_rpm, float) / 60.0
    h = ME * w ** 2 / (K - M * w ** 2 + 1j * C * w)
    return 2 * np.abs(h), np.mod(-np.degrees(np.angle(h)), 360.0)


def run_up(rpm0=600.0, rpm1=4800.0, rate_rpm_s=200.0, fs=2000.0, runout=True, dc=True, hold_s=0.0):
    """(t, x, y, t_marks, revolution, speed_at_marks): probe X/Y (m) of a linear run-up, then an optional hold."""
    T = (rpm1 - rpm0) / rate_rpm_s
    t = np.arange(int((T + hold_s) * fs)) / fs
    f0, a = rpm0 / 60.0, rate_rpm_s / 60.0     # Hz, Hz/s
    ramp = t < T
    theta = np.where(ramp, 2 * np.pi * (f0 * t + 0.5 * a * t ** 2),
                     2 * np.pi * (f0 * T + 0.5 * a * T ** 2 + rpm1 / 60.0 * (t - T)))
    w = np.where(ramp, 2 * np.pi * (f0 + a * t), 2 * np.pi * rpm1 / 60.0)
    wd = np.where(ramp, 2 * np.pi * a, 0.0)
    # unbalance at Theta = 0 (the keyphasor notch under the heavy spot): force on the rotor of a mass at radius e
    fx = ME * (w ** 2 * np.cos(theta) + wd * np.sin(theta))
    fy = ME * (w ** 2 * np.sin(theta) - wd * np.cos(theta))
    sysm = signal.lti([1.0 / M], [1.0, C / M, K / M])
    _, x, _ = signal.lsim(sysm, fx, t, interp=True)
    _, y, _ = signal.lsim(sysm, fy, t, interp=True)
    if runout:  # a runout vector turns with the shaft: the X and Y probes see it 90 deg apart (X -> Y rotation)
        x = x + 0.5 * RUNOUT_PP * np.cos(theta - np.radians(RUNOUT_LAG))
        y = y + 0.5 * RUNOUT_PP * np.sin(theta - np.radians(RUNOUT_LAG))
    if dc:
        x, y = x + DC[0], y + DC[1]
    n_rev = int(theta[-1] / (2 * np.pi))
    rev = np.arange(1, n_rev + 1)
    # invert Theta(t) = 2 pi rev
    t_marks = np.interp(2 * np.pi * rev, theta, t)
    speed = np.interp(t_marks, t, w) * 60 / (2 * np.pi)
    return t, x, y, t_marks, rev, speed
