"""numba scalar kernels of the asperity contact (Eqs 15-21); plain reference: tpjb_rig.model.contact.

F_3/2 has no closed form numba can evaluate. On U_LO <= u <= U_HI it is interpolated from a table of
log F_3/2 built at import from the scipy closed forms of contact.F_3_2 (Kummer / Bessel-K / pbdv, ~1e-13),
with cubic-Hermite interpolation using the exact slope d(log F_3/2)/du = -1.5 F_1/2 / F_3/2 (from
dF_m/du = -m F_{m-1}); step TABLE_STEP gives an interpolation error < 5e-12 relative. Outside the table the asymptotic series are used (error < 1e-14 there):
u > U_HI:  F_m = Gamma(m+1) phi(u) u^-(m+1) sum_k (-1)^k (m+1)_(2k) / (k! 2^k u^2k)
u < U_LO:  F_m = sum_k binom(m, 2k) (2k-1)!! |u|^(m-2k)    (moments of the Gaussian; tail below u ~ phi(u))
numba freezes the table into the compiled (cached) F_3_2; the cache is keyed on this file only, so a change of
the reference in contact.py needs this file touched (tests/test_contact.py would show the mismatch).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from tpjb_rig.model.contact import H_TAPER_WIDTH, F_half

U_LO = -8.0
U_HI = 10.0
TABLE_STEP = 0.005
N_ASYMPTOTIC = 20
_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_GAMMA_5_2 = math.gamma(2.5)


def _build_table():
    """Nodes, log F_3/2 and its exact slope on [U_LO, U_HI] from the scipy reference (Eq 20)."""
    n = int(round((U_HI - U_LO) / TABLE_STEP)) + 1
    u = np.linspace(U_LO, U_HI, n)
    F12, F32 = F_half(u)
    return np.log(F32), -1.5 * F12 / F32


_LOG_F32, _DLOG_F32 = _build_table()
_N_TABLE = _LOG_F32.shape[0]


@njit(cache=True)
def _F_m_upper(m, u):
    """Large-u asymptotic series of F_m (u >= U_HI)."""
    s = 0.0
    t = 1.0
    iu2 = 1.0 / (u * u)
    for k in range(N_ASYMPTOTIC):
        s += t
        t *= -(m + 1.0 + 2.0 * k) * (m + 2.0 + 2.0 * k) * iu2 / (2.0 * (k + 1.0))
    return math.gamma(m + 1.0) * _INV_SQRT_2PI * math.exp(-0.5 * u * u) * u ** (-m - 1.0) * s


@njit(cache=True)
def _F_m_lower(m, u):
    """Large negative-u series of F_m: Gaussian moments of (s - u)^m (u <= U_LO)."""
    a = -u
    s = 0.0
    e = 1.0
    ia2 = 1.0 / (a * a)
    ak = a ** m
    for k in range(N_ASYMPTOTIC):
        s += e * ak
        e *= (m - 2.0 * k) * (m - 2.0 * k - 1.0) / (2.0 * (k + 1.0))
        ak *= ia2
    return s


@njit(cache=True)
def F_0(u):
    """F_0(u) = erfc(u/sqrt 2)/2 (Eq 20)."""
    return 0.5 * math.erfc(u / math.sqrt(2.0))


@njit(cache=True)
def F_1(u):
    """F_1(u) = phi(u) - u F_0(u) (Eq 20); asymptotic series above U_HI (the difference cancels there)."""
    if u > U_HI:
        return _F_m_upper(1.0, u)
    return _INV_SQRT_2PI * math.exp(-0.5 * u * u) - u * F_0(u)


@njit(cache=True)
def F_3_2(u):
    """F_3/2(u) (Eq 20): Hermite table of log F_3/2 on [U_LO, U_HI], asymptotic series outside."""
    if u >= U_HI:
        return _F_m_upper(1.5, u)
    if u <= U_LO:
        return _F_m_lower(1.5, u)
    x = (u - U_LO) / TABLE_STEP
    i = int(x)
    if i > _N_TABLE - 2:
        i = _N_TABLE - 2
    t = x - i
    t2 = t * t
    t3 = t2 * t
    g = ((2.0 * t3 - 3.0 * t2 + 1.0) * _LOG_F32[i] + (t3 - 2.0 * t2 + t) * TABLE_STEP * _DLOG_F32[i]
         + (3.0 * t2 - 2.0 * t3) * _LOG_F32[i + 1] + (t3 - t2) * TABLE_STEP * _DLOG_F32[i + 1])
    return math.exp(g)


@njit(cache=True)
def d_star(H):
    """Non-dimensional separation d* (Eq 19)."""
    if H >= 1.8:
        return H
    return 1.5 * H - 0.9


@njit(cache=True)
def w_p_star(sigma_over_beta, hardness, E_prime):
    """Plastic interference w_p* = (beta'/sigma*) (2 H_a/E')^2 (Eqs 16-17)."""
    q = 2.0 * hardness / E_prime
    return q * q / sigma_over_beta


@njit(cache=True)
def P_e(H, E_prime, eta_beta_sigma, sigma_over_beta, w_p_star):
    """Elastic asperity pressure P_e (Eq 16)."""
    d = d_star(H)
    return ((2.0 / 3.0) * E_prime * eta_beta_sigma * math.sqrt(sigma_over_beta)
            * (F_3_2(d) - F_3_2(d + w_p_star)))


@njit(cache=True)
def P_p(H, hardness, eta_beta_sigma, w_p_star):
    """Plastic asperity pressure P_p (Eq 17)."""
    return math.pi * hardness * eta_beta_sigma * F_1(d_star(H) + w_p_star)


@njit(cache=True)
def P_a(H, E_prime, hardness, eta_beta_sigma, sigma_over_beta):
    """Total asperity pressure P_a = P_e + P_p (Eq 15)."""
    wp = w_p_star(sigma_over_beta, hardness, E_prime)
    return P_e(H, E_prime, eta_beta_sigma, sigma_over_beta, wp) + P_p(H, hardness, eta_beta_sigma, wp)


@njit(cache=True)
def contact_taper(H, H_contact_max, width=H_TAPER_WIDTH):
    """C2 quintic weight: 1 below H_contact_max - width, 0 at and above H_contact_max (see contact.py)."""
    x = (H - (H_contact_max - width)) / width
    if x <= 0.0:
        return 1.0
    if x >= 1.0:
        return 0.0
    return 1.0 - x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


@njit(cache=True)
def asperity_pressure(H, E_prime, hardness, eta_beta_sigma, sigma_over_beta, H_contact_max, width=H_TAPER_WIDTH):
    """Asperity pressure applied by the model: P_a (Eq 15) times the C2 taper, 0 for H >= H_contact_max."""
    w = contact_taper(H, H_contact_max, width)
    if w <= 0.0:
        return 0.0
    return w * P_a(H, E_prime, hardness, eta_beta_sigma, sigma_over_beta)
