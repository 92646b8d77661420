"""Elasto-plastic asperity contact, numpy/scipy reference (Eqs 15-21): F_m integrals, d*, w_p*, P_e, P_p, P_a, tau_a.

The numba kernels in tpjb_rig.model.contact_nb are tested against these to 1e-10 relative.
"""
from __future__ import annotations

import numpy as np
from scipy import special

SQRT_2PI = np.sqrt(2.0 * np.pi)
# The asperity pressure is tapered to 0 over H in [H_contact_max - H_TAPER_WIDTH, H_contact_max] (C2 quintic step):
# at H ~ 3.5-4 it is ~1e-4 of the film pressure, and a jump there would upset the stiff integrator's Newton steps.
H_TAPER_WIDTH = 0.5


def F_m(m, u):
    """Gaussian integral F_m(u) (Eq 20) = Gamma(m+1)/sqrt(2 pi) exp(-u^2/4) D_{-m-1}(u), any real u."""
    u = np.asarray(u, dtype=float)
    D, _ = special.pbdv(-float(m) - 1.0, u)
    return special.gamma(m + 1.0) / SQRT_2PI * np.exp(-0.25 * u * u) * D


def F_0(u):
    """F_0(u) = erfc(u/sqrt 2)/2 (Eq 20, m = 0)."""
    return 0.5 * special.erfc(np.asarray(u, dtype=float) / np.sqrt(2.0))


def F_1(u):
    """F_1(u) = phi(u) - u F_0(u) (Eq 20, m = 1)."""
    u = np.asarray(u, dtype=float)
    return np.exp(-0.5 * u * u) / SQRT_2PI - u * F_0(u)


def F_2(u):
    """F_2(u) = (1 + u^2) F_0(u) - u phi(u) (Eq 20, m = 2)."""
    u = np.asarray(u, dtype=float)
    return (1.0 + u * u) * F_0(u) - u * np.exp(-0.5 * u * u) / SQRT_2PI


def _F_m_kummer(m, u):
    """F_m from D_{-m-1} in Kummer-function form; accurate for u <= 0, where its two terms add."""
    nu = -m - 1.0
    x = 0.5 * u * u
    D = 2.0 ** (0.5 * nu) * np.exp(-0.5 * x) * (
        np.sqrt(np.pi) / special.gamma(0.5 * (1.0 - nu)) * special.hyp1f1(-0.5 * nu, 0.5, x)
        - SQRT_2PI * u / special.gamma(-0.5 * nu) * special.hyp1f1(0.5 * (1.0 - nu), 1.5, x))
    return special.gamma(m + 1.0) / SQRT_2PI * np.exp(-0.25 * u * u) * D


def _F_half_bessel(u):
    """F_1/2 and F_3/2 for u > 0 from the Bessel-K forms of the parabolic-cylinder functions (x = u^2/4):
    D_{-3/2}(u) = u^1.5 (K_3/4(x) - K_1/4(x))/sqrt(2 pi),  D_{-1/2}(u) = sqrt(u/(2 pi)) K_1/4(x)."""
    x = 0.25 * u * u
    K14, K34 = special.kv(0.25, x), special.kv(0.75, x)
    c = np.exp(-x) * np.sqrt(u) / (4.0 * np.sqrt(np.pi))
    # F_3/2 = F_-1/2 / 2 - u F_1/2 (recurrence F_m = (m-1) F_{m-2} - u F_{m-1})
    return c * u * (K34 - K14), c * ((1.0 + u * u) * K14 - u * u * K34)


def F_half(u):
    """(F_1/2, F_3/2)(u) to ~1e-13 relative for any real u.

    scipy's pbdv is off by up to 2e-9 relative for u in [4.5, 7] (checked against quadrature and the Bessel form),
    so it is used only where it is accurate: u > 10 and u < -20."""
    u = np.asarray(u, dtype=float)
    F12, F32 = F_m(0.5, u), F_m(1.5, u)
    neg = (u <= 0.0) & (u > -20.0)
    if np.any(neg):
        F12 = np.where(neg, _F_m_kummer(0.5, np.where(neg, u, -1.0)), F12)
        F32 = np.where(neg, _F_m_kummer(1.5, np.where(neg, u, -1.0)), F32)
    pos = (u > 0.0) & (u <= 10.0)
    if np.any(pos):
        b12, b32 = _F_half_bessel(np.where(pos, u, 1.0))
        F12, F32 = np.where(pos, b12, F12), np.where(pos, b32, F32)
    return F12, F32


def F_1_2(u):
    """F_1/2(u) (Eq 20), accurate piecewise closed forms (see F_half)."""
    return F_half(u)[0]


def F_3_2(u):
    """F_3/2(u) (Eq 20), accurate piecewise closed forms (see F_half)."""
    return F_half(u)[1]


def F_5_2(u):
    """Greenwood-Tripp F_5/2(u), Bessel-K closed form (Fauconnier), u > 0."""
    u = np.asarray(u, dtype=float)
    x = 0.25 * u * u
    return (np.exp(-x) * u ** 1.5 / (8.0 * np.sqrt(np.pi))
            * ((2.0 * u * u + 3.0) * special.kv(0.75, x) - (2.0 * u * u + 5.0) * special.kv(0.25, x)))


def E_prime(E1, nu1, E2, nu2):
    """Equivalent modulus E' (Eq 18): 1/E' = ((1-nu1^2)/E1 + (1-nu2^2)/E2)/2."""
    return 2.0 / ((1.0 - nu1 ** 2) / E1 + (1.0 - nu2 ** 2) / E2)


def d_star(H):
    """Non-dimensional separation d* (Eq 19): H for H >= 1.8, 1.5 H - 0.9 below."""
    H = np.asarray(H, dtype=float)
    return np.where(H >= 1.8, H, 1.5 * H - 0.9)


def w_p_star(sigma_over_beta, hardness, E_prime):
    """Plastic interference w_p* = (beta'/sigma*) (2 H_a/E')^2 (Eqs 16-17)."""
    return (2.0 * hardness / E_prime) ** 2 / sigma_over_beta


def P_e(H, E_prime, eta_beta_sigma, sigma_over_beta, w_p_star):
    """Elastic asperity pressure P_e (Eq 16)."""
    d = d_star(H)
    return ((2.0 / 3.0) * E_prime * eta_beta_sigma * np.sqrt(sigma_over_beta)
            * (F_3_2(d) - F_3_2(d + w_p_star)))


def P_p(H, hardness, eta_beta_sigma, w_p_star):
    """Plastic asperity pressure P_p (Eq 17)."""
    return np.pi * hardness * eta_beta_sigma * F_1(d_star(H) + w_p_star)


def P_a(H, E_prime, hardness, eta_beta_sigma, sigma_over_beta):
    """Total asperity pressure P_a = P_e + P_p (Eq 15)."""
    wp = w_p_star(sigma_over_beta, hardness, E_prime)
    return P_e(H, E_prime, eta_beta_sigma, sigma_over_beta, wp) + P_p(H, hardness, eta_beta_sigma, wp)


def contact_taper(H, H_contact_max, width=H_TAPER_WIDTH):
    """C2 weight of the asperity pressure: 1 below H_contact_max - width, 0 at and above H_contact_max."""
    x = np.clip((np.asarray(H, dtype=float) - (H_contact_max - width)) / width, 0.0, 1.0)
    return 1.0 - x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def asperity_pressure(H, E_prime, hardness, eta_beta_sigma, sigma_over_beta, H_contact_max, width=H_TAPER_WIDTH):
    """Asperity pressure applied by the model: P_a (Eq 15) tapered to 0 at H_contact_max."""
    H = np.asarray(H, dtype=float)
    w = contact_taper(H, H_contact_max, width)
    Hs = np.minimum(H, H_contact_max)  # keeps F_m away from underflow where the weight is 0 anyway
    return np.where(w > 0.0, w * P_a(Hs, E_prime, hardness, eta_beta_sigma, sigma_over_beta), 0.0)


def tau_a(p_a, f):
    """Asperity (boundary) shear stress tau_a = f P_a (Eq 21)."""
    return f * np.asarray(p_a, dtype=float)
