"""Poincare sections and the motion classifier on systems with known answers.

Literature cases: logistic map windows (P2 at r = 3.2, P4 at 3.5, P3 at 3.83, chaos at r = 4 with exponent ln 2);
Ueda (1979) x'' + 0.05 x' + x^3 = 7.5 cos t, chaotic, largest exponent 0.0999 (Sprott, Chaos and Time-Series
Analysis, 2003, p. 429); Jordan & Smith, Nonlinear ODEs (4th ed., Sec 13.3) x'' + 0.3 x' - x + x^3 = G cos 1.2 t:
period 1 at G = 0.20, period 2 at G = 0.28; Lorenz (10, 28, 8/3) largest exponent 0.9056 (Sprott, p. 431).
"""
import math

import numpy as np
import pytest

from tpjb_rig.analysis.classify import classify_poincare, closed_curve_test, zero_one_test
from tpjb_rig.analysis.lyapunov import lyapunov_benettin
from tpjb_rig.analysis.poincare import detect_period, poincare_section, section_times


def logistic_orbit(r, n=2000, x0=0.3, skip=2000):
    x, out = x0, np.empty(n)
    for i in range(skip + n):
        x = r * x * (1.0 - x)
        if i >= skip:
            out[i - skip] = x
    return out


@pytest.mark.parametrize("r, period", [(3.2, 2), (3.5, 4), (3.83, 3)])
def test_logistic_map_windows_have_their_known_periods(r, period):
    c = classify_poincare(logistic_orbit(r)[:, None])
    assert c.regime == f"P{period}" and c.period == period


def test_logistic_map_at_r4_is_chaotic_with_K_near_1():
    pts = logistic_orbit(4.0)
    assert zero_one_test(pts) > 0.95
    c = classify_poincare(pts[:, None])
    assert c.regime == "chaotic" and c.k_01 > 0.95


def test_logistic_map_at_r4_lyapunov_exponent_is_ln2_by_benettin_and_by_the_derivative():
    res = lyapunov_benettin(lambda x, dt: 4.0 * x * (1.0 - x), np.array([0.3]), d0=1e-9, n_renorm=20000,
                            n_transient=100)
    assert res.lle == pytest.approx(math.log(2.0), rel=0.03)
    xs = logistic_orbit(4.0, n=20000)
    assert np.mean(np.log(np.abs(4.0 * (1.0 - 2.0 * xs)))) == pytest.approx(math.log(2.0), rel=0.03)


def test_zero_one_test_is_0_for_periodic_and_constant_and_1_for_iid_noise():
    assert zero_one_test(np.cos(2.0 * np.arange(1000))) < 0.1
    assert zero_one_test(np.full(500, 3.0)) == 0.0
    assert zero_one_test(np.random.default_rng(0).standard_normal(1000)) > 0.9


@pytest.mark.parametrize("n", range(1, 13))
def test_synthetic_period_n_sets_with_noise_below_tolerance_give_the_exact_period(n):
    rng = np.random.default_rng(n)
    base = rng.uniform(-1.0, 1.0, (n, 2))
    pts = np.tile(base, (240 // n + 1, 1))[:240]
    tol_rel, scale = 1e-3, 2.0
    eps = tol_rel * scale
    pts = pts + rng.uniform(-0.3, 0.3, pts.shape) * eps / np.sqrt(2)  # |noise difference| < eps
    c = classify_poincare(pts, tol_rel=tol_rel, scale=scale)
    assert c.regime == f"P{n}" and c.period == n


def test_noise_above_tolerance_is_not_called_periodic():
    rng = np.random.default_rng(3)
    pts = np.tile(rng.uniform(-1, 1, (2, 2)), (100, 1)) + rng.uniform(-1, 1, (200, 2)) * 5e-3
    assert detect_period(pts, tol_rel=1e-3, scale=2.0).period == 0


def test_period_13_is_reported_as_unknown_long_period_not_quasi_periodic():
    pts = np.tile(np.random.default_rng(4).uniform(-1, 1, (13, 2)), (20, 1))
    c = classify_poincare(pts)
    assert c.regime == "unknown" and c.details["long_period"] == 13


def test_two_tone_incommensurate_signal_sampled_and_sectioned_is_quasi_periodic():
    fs, f1 = 10000.0, 10000.0 / 60.0
    ratio = (math.sqrt(5.0) - 1.0) / 2.0  # golden mean: far from every rational
    t = np.arange(int(400 / f1 * fs)) / fs
    phase0 = 0.7
    w1, w2 = 2 * np.pi * f1 * t + phase0, 2 * np.pi * ratio * f1 * t
    xy = np.stack([30e-6 * np.cos(w1) + 8e-6 * np.cos(w2), 30e-6 * np.sin(w1) + 8e-6 * np.sin(w2)], axis=1)
    rev = np.arange(1, int((2 * np.pi * f1 * t[-1] + phase0) / (2 * np.pi)) + 1)
    t_m = (2 * np.pi * rev - phase0) / (2 * np.pi * f1)
    pts, used = poincare_section(t, xy, section_times(t_m, rev))
    tm = t_m[used]
    exact = np.stack([30e-6 * np.ones_like(tm) + 8e-6 * np.cos(2 * np.pi * ratio * f1 * tm),
                      8e-6 * np.sin(2 * np.pi * ratio * f1 * tm)], axis=1)
    assert np.max(np.abs(pts - exact)) < 1e-4 * 30e-6  # cubic interpolation at the exact keyphasor angle
    c = classify_poincare(pts, scale=float(np.ptp(xy[:, 0])))
    assert c.regime == "quasi-periodic"
    assert c.details["rotation_number"] == pytest.approx(ratio, abs=1e-3)


def test_random_cloud_is_not_a_closed_curve():
    assert not closed_curve_test(np.random.default_rng(5).standard_normal((400, 2)))["closed_curve"]


def duffing_step(delta, alpha, gamma, omega, steps_per_period=100):
    """RK4 propagator of x'' + delta x' + alpha x + x^3 = gamma cos(omega t); state (x, v, t)."""
    h_max = 2 * math.pi / omega / steps_per_period

    def f(x, v, t):
        return v, -delta * v - alpha * x - x * x * x + gamma * math.cos(omega * t)

    def step(s, dt):
        x, v, t = float(s[0]), float(s[1]), float(s[2])
        n_sub = max(1, int(math.ceil(dt / h_max - 1e-9)))
        h = dt / n_sub
        for _ in range(n_sub):
            k1 = f(x, v, t)
            k2 = f(x + 0.5 * h * k1[0], v + 0.5 * h * k1[1], t + 0.5 * h)
            k3 = f(x + 0.5 * h * k2[0], v + 0.5 * h * k2[1], t + 0.5 * h)
            k4 = f(x + h * k3[0], v + h * k3[1], t + h)
            x += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            t += h
        return np.array([x, v, t])
    return step


def strobe(step, x0, period, n_skip, n_keep, sub=8):
    """Stroboscopic (once per forcing period) points and the peak-to-peak of x along the way."""
    s = np.array([x0[0], x0[1], 0.0])
    for _ in range(n_skip):
        s = step(s, period)
    pts, xs = [], []
    for _ in range(n_keep):
        for _ in range(sub):
            s = step(s, period / sub)
            xs.append(s[0])
        pts.append(s[:2].copy())
    return np.array(pts), float(np.ptp(xs)), s


@pytest.mark.parametrize("gamma, period", [(0.20, 1), (0.28, 2)])
def test_jordan_smith_duffing_periodic_regimes_and_negative_exponent(gamma, period):
    step = duffing_step(0.3, -1.0, gamma, 1.2, steps_per_period=96)
    T = 2 * math.pi / 1.2
    pts, size, s = strobe(step, (1.0, 0.0), T, 300, 120)
    c = classify_poincare(pts, tol_rel=1e-4, scale=size)
    assert c.regime == f"P{period}"
    lle = lyapunov_benettin(step, s, d0=1e-8, n_renorm=150, dt_renorm=T, norm_indices=[0, 1]).lle
    assert lle < -0.05  # both exponents sum to -delta = -0.3


def test_ueda_duffing_is_chaotic_with_exponent_0_0999():
    step = duffing_step(0.05, 0.0, 7.5, 1.0, steps_per_period=100)
    T = 2 * math.pi
    pts, size, s = strobe(step, (2.5, 0.0), T, 100, 800, sub=1)
    c = classify_poincare(pts, scale=size)
    assert c.regime == "chaotic" and c.k_01 > 0.9
    lle = lyapunov_benettin(step, s, d0=1e-8, n_renorm=800, dt_renorm=T, norm_indices=[0, 1]).lle
    assert lle == pytest.approx(0.0999, rel=0.10)
    # the model-based exponent (per revolution) overrides the 0-1 test when given
    assert classify_poincare(pts, scale=size, lyapunov=lle * T).regime == "chaotic"
    assert classify_poincare(pts, scale=size, lyapunov=-0.5).regime == "quasi-periodic"


def lorenz_step(s, dt, h=0.005):
    x, y, z = (float(v) for v in s)
    for _ in range(int(round(dt / h))):
        def f(x, y, z):
            return 10.0 * (y - x), x * (28.0 - z) - y, x * y - 8.0 / 3.0 * z
        a = f(x, y, z)
        b = f(x + 0.5 * h * a[0], y + 0.5 * h * a[1], z + 0.5 * h * a[2])
        c = f(x + 0.5 * h * b[0], y + 0.5 * h * b[1], z + 0.5 * h * b[2])
        d = f(x + h * c[0], y + h * c[1], z + h * c[2])
        x += h / 6 * (a[0] + 2 * b[0] + 2 * c[0] + d[0])
        y += h / 6 * (a[1] + 2 * b[1] + 2 * c[1] + d[1])
        z += h / 6 * (a[2] + 2 * b[2] + 2 * c[2] + d[2])
    return np.array([x, y, z])


def test_lorenz_largest_exponent_is_0_906_within_10_percent():
    res = lyapunov_benettin(lorenz_step, np.array([1.0, 1.0, 20.0]), d0=1e-8, n_renorm=2000, dt_renorm=0.2,
                            n_transient=50)
    assert res.lle == pytest.approx(0.9056, rel=0.10)


def test_benettin_rejects_bad_arguments_by_name():
    with pytest.raises(ValueError, match="d0"):
        lyapunov_benettin(lambda s, dt: s, np.zeros(1), d0=0.0)
