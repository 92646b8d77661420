"""Film model, plain-numpy reference: Eq 11 film thickness, Eq 13 h_T and phi_c, Patir-Cheng flow and shear
factors, Eq 14 mean shear stress. The numba kernels (film_nb) are tested against these to 1e-10 relative."""
from __future__ import annotations

import numpy as np

from tpjb_rig.errors import ConfigError

# The Patir-Cheng flow/shear-factor fits are valid for H >~ 0.5: they are evaluated at max(H, H_FLOW_MIN) (config
# surface.H_flow_min; tribology.md 2.1, 9). Shared with film_nb.
H_FLOW_MIN = 0.5

# Patir-Cheng tables (tribology.md 2.1, 2.2, 4.2) keyed by the Peklenik number gamma.
_GAMMAS = (1.0 / 9.0, 1.0 / 6.0, 1.0 / 3.0, 1.0, 3.0, 6.0, 9.0)
_PRESSURE = {  # gamma: (C, r)
    1.0 / 9.0: (1.48, 0.42), 1.0 / 6.0: (1.38, 0.42), 1.0 / 3.0: (1.18, 0.42), 1.0: (0.90, 0.56),
    3.0: (0.225, 1.5), 6.0: (0.520, 1.5), 9.0: (0.870, 1.5)}
_SHEAR_FLOW = {  # gamma: (A1, a1, a2, a3, A2)
    1.0 / 9.0: (2.046, 1.12, 0.78, 0.03, 1.856), 1.0 / 6.0: (1.962, 1.08, 0.77, 0.03, 1.754),
    1.0 / 3.0: (1.858, 1.01, 0.76, 0.03, 1.561), 1.0: (1.899, 0.98, 0.92, 0.05, 1.126),
    3.0: (1.560, 0.85, 1.13, 0.08, 0.556), 6.0: (1.290, 0.62, 1.09, 0.08, 0.388),
    9.0: (1.011, 0.54, 1.07, 0.08, 0.295)}
_SHEAR_STRESS = {  # gamma: (A3, a4, a5, a6, D, s); only gamma = 1 is checked (tribology.md 4.2)
    1.0 / 9.0: (14.1, 2.45, 2.30, 0.10, 1.51, 0.52), 1.0 / 6.0: (13.4, 2.42, 2.30, 0.10, 1.51, 0.54),
    1.0 / 3.0: (12.3, 2.32, 2.30, 0.10, 1.47, 0.58), 1.0: (11.1, 2.31, 2.38, 0.11, 1.40, 0.66),
    3.0: (9.8, 2.25, 2.80, 0.18, 0.98, 0.79), 6.0: (10.1, 2.25, 2.90, 0.18, 0.97, 0.91),
    9.0: (8.7, 2.15, 2.97, 0.18, 0.73, 0.91)}


def _table_gamma(gamma, key="surface.gamma"):
    for g in _GAMMAS:
        if abs(gamma - g) <= 1e-6 * g:
            return g
    raise ConfigError(key, gamma, "Patir-Cheng fits exist only for gamma in {1/9, 1/6, 1/3, 1, 3, 6, 9}")


def patir_cheng_coefficients(gamma, key="surface.gamma"):
    """Every Patir-Cheng coefficient for one Peklenik number gamma, as plain floats for the njit kernels."""
    g = _table_gamma(float(gamma), key)
    gz = _table_gamma(1.0 / g, key)
    C_x, r_x = _PRESSURE[g]
    C_z, r_z = _PRESSURE[gz]
    A1, a1, a2, a3, A2 = _SHEAR_FLOW[g]
    A3, a4, a5, a6, D, s = _SHEAR_STRESS[g]
    return {"C_x": C_x, "r_x": r_x, "gt1_x": float(g > 1.0), "C_z": C_z, "r_z": r_z, "gt1_z": float(gz > 1.0),
            "A1": A1, "a1": a1, "a2": a2, "a3": a3, "A2": A2, "A3": A3, "a4": a4, "a5": a5, "a6": a6,
            "D": D, "s": s}


def film_thickness(theta, X, Y, delta, theta_p, C_p, C_b, R_p, t_p):
    """Film thickness h on a tilted pad (Eq 11; tribology.md 6.1)."""
    theta = np.asarray(theta, dtype=float)
    return (C_p - X * np.cos(theta) - Y * np.sin(theta) - (C_p - C_b) * np.cos(theta - theta_p)
            - delta * (R_p + t_p) * np.sin(theta - theta_p))


def film_velocity(theta, Xd, Yd, deltad, theta_p, R_p, t_p):
    """Squeeze velocity dh/dt of the Eq 11 film."""
    theta = np.asarray(theta, dtype=float)
    return -Xd * np.cos(theta) - Yd * np.sin(theta) - deltad * (R_p + t_p) * np.sin(theta - theta_p)


def h_T(h, sigma):
    """Average film thickness h_T (Eq 13): Christensen PDF; h for H >= 3, 0 for H <= -3, h if sigma <= 0."""
    h = np.asarray(h, dtype=float)
    if sigma <= 0.0:
        return h.copy()
    w = np.clip(h / (3.0 * sigma), -1.0, 1.0)
    # Eq 13's polynomial 35 + 128w + 140w^2 - 70w^4 + 28w^6 - 5w^8, factored (exact) for accuracy near H = -3
    poly = (3.0 * sigma / 256.0) * (1.0 + w) ** 5 * (35.0 - 47.0 * w + 25.0 * w ** 2 - 5.0 * w ** 3)
    return np.where(h >= 3.0 * sigma, h, np.where(w <= -1.0, 0.0, poly))


def phi_c(h, sigma):
    """Contact factor phi_c = dh_T/dh (tribology.md 3)."""
    h = np.asarray(h, dtype=float)
    if sigma <= 0.0:
        return np.ones_like(h)
    w = np.clip(h / (3.0 * sigma), -1.0, 1.0)
    return -(1.0 + w) ** 4 * (5.0 * w ** 3 - 20.0 * w ** 2 + 29.0 * w - 16.0) / 32.0


def _clamp(H, H_min):
    return np.maximum(np.asarray(H, dtype=float), H_min)


def phi_x(H, C, r, gt1, H_min=H_FLOW_MIN):
    """Pressure flow factor (Patir-Cheng 1978): 1 - C exp(-rH) for gamma <= 1, 1 + C H^-r for gamma > 1."""
    Hc = _clamp(H, H_min)
    return 1.0 + C * Hc ** (-r) if gt1 > 0.5 else 1.0 - C * np.exp(-r * Hc)


def phi_z(H, C, r, gt1, H_min=H_FLOW_MIN):
    """Axial pressure flow factor phi_z(gamma) = phi_x(1/gamma) (pass the 1/gamma coefficients)."""
    return phi_x(H, C, r, gt1, H_min)


def Phi_s(H, A1, a1, a2, a3, A2, H_min=H_FLOW_MIN):
    """One-surface shear flow factor Phi_s (Patir-Cheng 1979)."""
    Hc = _clamp(H, H_min)
    Hm = np.minimum(Hc, 5.0)  # the H <= 5 fit grows like exp(a3 H^2): never evaluate it beyond its branch
    return np.where(Hc <= 5.0, A1 * Hm ** a1 * np.exp(-a2 * Hm + a3 * Hm ** 2), A2 * np.exp(-0.25 * Hc))


def _two_surface(one, H, sigma_1, sigma_2, coeffs_1, coeffs_2):
    """Vr1 one(coeffs_1) - Vr2 one(coeffs_2), Vr_i = (sigma_i/sigma)^2: the two-surface weighting of a factor."""
    coeffs_2 = coeffs_1 if coeffs_2 is None else coeffs_2
    s2 = sigma_1 ** 2 + sigma_2 ** 2
    if s2 <= 0.0:
        return np.zeros_like(np.asarray(H, dtype=float))
    return (sigma_1 ** 2 / s2) * one(coeffs_1) - (sigma_2 ** 2 / s2) * one(coeffs_2)


def phi_s(H, sigma_1, sigma_2, coeffs_1, coeffs_2=None, H_min=H_FLOW_MIN):
    """Two-surface shear flow factor phi_s = Vr1 Phi_s(gamma1) - Vr2 Phi_s(gamma2); surface 1 = moving journal."""
    return _two_surface(lambda c: Phi_s(H, c["A1"], c["a1"], c["a2"], c["a3"], c["A2"], H_min),
                        H, sigma_1, sigma_2, coeffs_1, coeffs_2)


def phi_f(H, H_min=H_FLOW_MIN):
    """Couette shear-stress factor phi_f (Patir-Cheng 1979, tribology.md 4.1), z = H/3.

    Above z = 3 the exact closed form is summed as z int f(x)/(z+x) dx = sum_k E[x^2k] z^-2k (no cancellation)."""
    z = _clamp(H, H_min) / 3.0
    c = 35.0 / 32.0
    q3 = (1.0 - z ** 2) ** 3
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = c * z * (q3 * np.log((z + 1.0) / (z - 1.0)) + (z / 15.0) * (66.0 + z ** 2 * (30.0 * z ** 2 - 80.0)))
    poly = -55.0 + 132.0 * z + 345.0 * z ** 2 - 160.0 * z ** 3 - 405.0 * z ** 4 + 60.0 * z ** 5 + 147.0 * z ** 6
    lower = c * z * (q3 * np.log(300.0 * (z + 1.0)) + poly / 60.0)
    k = np.arange(20)
    moments = np.cumprod(np.concatenate(([1.0], (k[:-1] + 0.5) / (k[:-1] + 4.5))))
    zs = np.maximum(z, 3.0)
    series = np.sum(moments[:, None] * zs.reshape(1, -1) ** (-2.0 * k[:, None]), axis=0).reshape(z.shape)
    return np.where(z >= 3.0, series, np.where(z > 1.0, upper, lower))


def Phi_fs(H, A3, a4, a5, a6, H_min=H_FLOW_MIN):
    """One-surface shear-stress factor Phi_fs (Patir-Cheng 1979): 0 above H = 7."""
    Hc = _clamp(H, H_min)
    Hm = np.minimum(Hc, 7.0)  # the fit grows like exp(a6 H^2): never evaluate it beyond its branch
    return np.where(Hc <= 7.0, A3 * Hm ** a4 * np.exp(-a5 * Hm + a6 * Hm ** 2), 0.0)


def phi_fs(H, sigma_1, sigma_2, coeffs_1, coeffs_2=None, H_min=H_FLOW_MIN):
    """Two-surface shear-stress factor phi_fs = Vr1 Phi_fs(gamma1) - Vr2 Phi_fs(gamma2) (tribology.md 4.2)."""
    return _two_surface(lambda c: Phi_fs(H, c["A3"], c["a4"], c["a5"], c["a6"], H_min),
                        H, sigma_1, sigma_2, coeffs_1, coeffs_2)


def phi_fp(H, D, s, H_min=H_FLOW_MIN):
    """Poiseuille shear-stress factor phi_fp = 1 - D exp(-s H) (Patir-Cheng 1979)."""
    return 1.0 - D * np.exp(-s * _clamp(H, H_min))


def tau_journal(h, mu, U, dpdx, sigma, phi_fs_value, coeffs, H_min=H_FLOW_MIN):
    """Mean viscous shear on the moving journal, positive along U (Eq 14, tribology.md 4.3).

    tau = -mu U/h (phi_f + phi_fs) - phi_fp (h/2) dp/dx; sigma <= 0 gives the smooth Couette-Poiseuille stress."""
    h = np.asarray(h, dtype=float)
    if sigma <= 0.0:
        return -mu * U / h - 0.5 * h * dpdx
    H = h / sigma
    return (-mu * U / h * (phi_f(H, H_min) + phi_fs_value)
            - phi_fp(H, coeffs["D"], coeffs["s"], H_min) * 0.5 * h * dpdx)


def tau_pad(h, mu, U, dpdx, sigma, phi_fs_value, coeffs, H_min=H_FLOW_MIN):
    """Mean viscous shear on the stationary pad, positive along U (Eq 14, tribology.md 4.3).

    tau = +mu U/h (phi_f - phi_fs) - phi_fp (h/2) dp/dx (phi_fs sign [derived]; it vanishes for equal roughness)."""
    h = np.asarray(h, dtype=float)
    if sigma <= 0.0:
        return mu * U / h - 0.5 * h * dpdx
    H = h / sigma
    return (mu * U / h * (phi_f(H, H_min) - phi_fs_value)
            - phi_fp(H, coeffs["D"], coeffs["s"], H_min) * 0.5 * h * dpdx)
