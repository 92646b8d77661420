"""Test-only periodically forced systems as PeriodicProblems (numba rhs + analytic Jacobians) with known answers.

* isotropic Duffing rotor (the equations of tests/duffing_rotor.py): its unbalance whirl is exactly circular, so
  harmonic balance is exact and the frequency response and its two folds have a closed form;
* Mathieu-Duffing x'' + (a - 2 q cos 2t) x + beta x^3 = 0: the trivial period-pi orbit loses stability through
  -1 (period doubling) exactly at the Mathieu characteristic values b_1(q), a_1(q) (Abramowitz & Stegun Ch. 20);
* a linear system y' = A y + b_c cos(W t) + b_s sin(W t) + g (Jeffcott rotor): monodromy = expm(A T).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from tpjb_rig.model.variational import PeriodicProblem

TWO_PI = 2.0 * math.pi


# ------------------------------------------------------------------------------------------ Duffing rotor
@njit(cache=True)
def duffing_rotor_rhs(t, y, p, out):
    w0, zeta, k3, ecc, W = p[0], p[1], p[2], p[3], p[4]
    r2 = y[0] * y[0] + y[1] * y[1]
    stiff = w0 * w0 + k3 * r2
    damp = 2.0 * zeta * w0
    f = ecc * W * W
    out[0] = y[2]
    out[1] = y[3]
    out[2] = -damp * y[2] - stiff * y[0] + f * math.cos(W * t)
    out[3] = -damp * y[3] - stiff * y[1] + f * math.sin(W * t)


@njit(cache=True)
def duffing_rotor_jac(t, y, p, f, J):
    w0, zeta, k3 = p[0], p[1], p[2]
    x, yy = y[0], y[1]
    stiff = w0 * w0 + k3 * (x * x + yy * yy)
    for i in range(4):
        for j in range(4):
            J[i, j] = 0.0
    J[0, 2] = 1.0
    J[1, 3] = 1.0
    J[2, 0] = -stiff - 2.0 * k3 * x * x
    J[2, 1] = -2.0 * k3 * x * yy
    J[3, 0] = -2.0 * k3 * x * yy
    J[3, 1] = -stiff - 2.0 * k3 * yy * yy
    J[2, 2] = -2.0 * zeta * w0
    J[3, 3] = -2.0 * zeta * w0


def duffing_rotor_problem(W, w0=TWO_PI * 100.0, zeta=0.02, k3=4.0e9, ecc=2.0e-4) -> PeriodicProblem:
    """Isotropic Duffing rotor driven at W rad/s (same equations as tests/duffing_rotor.DuffingRotor)."""
    prob = PeriodicProblem(rhs=duffing_rotor_rhs, jac=duffing_rotor_jac, p=np.array([w0, zeta, k3, ecc, W]),
                           period=TWO_PI / W, atol=np.array([1e-10, 1e-10, 1e-10 * w0, 1e-10 * w0]),
                           parameters=dict(W=W))
    prob.initial_state = np.zeros(4)
    prob.section = lambda rows: rows[:, :2]
    return prob


def duffing_fold_speeds(w0, zeta, k3, ecc, W_lo, W_hi, n_grid=20001):
    """Closed-form folds of the frequency response: the drive frequencies where the harmonic-balance cubic in
    u = |A|^2,  k3^2 u^3 + 2 a k3 u^2 + (a^2 + b) u - (ecc W^2)^2 = 0  (a = w0^2 - W^2, b = (2 zeta w0 W)^2),
    has a double root (its discriminant vanishes); roots bracketed on a grid and polished by brentq."""
    from scipy.optimize import brentq

    def disc(W):
        a, b = w0 * w0 - W * W, (2.0 * zeta * w0 * W) ** 2
        A, B, C, D = k3 * k3, 2.0 * a * k3, a * a + b, -(ecc * W * W) ** 2
        return 18 * A * B * C * D - 4 * B ** 3 * D + B * B * C * C - 4 * A * C ** 3 - 27 * A * A * D * D

    Ws = np.linspace(W_lo, W_hi, n_grid)
    d = np.array([disc(W) for W in Ws])
    idx = np.where(np.sign(d[1:]) != np.sign(d[:-1]))[0]
    return np.array([brentq(disc, Ws[i], Ws[i + 1], xtol=1e-12 * w0) for i in idx])


# ------------------------------------------------------------------------------------------ Mathieu-Duffing
@njit(cache=True)
def mathieu_rhs(t, y, p, out):
    a, q, beta = p[0], p[1], p[2]
    out[0] = y[1]
    out[1] = -(a - 2.0 * q * math.cos(2.0 * t)) * y[0] - beta * y[0] ** 3


@njit(cache=True)
def mathieu_jac(t, y, p, f, J):
    a, q, beta = p[0], p[1], p[2]
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -(a - 2.0 * q * math.cos(2.0 * t)) - 3.0 * beta * y[0] ** 2
    J[1, 1] = 0.0


def mathieu_problem(a, q=0.5, beta=1.0) -> PeriodicProblem:
    prob = PeriodicProblem(rhs=mathieu_rhs, jac=mathieu_jac, p=np.array([a, q, beta]), period=math.pi,
                           atol=np.array([1e-10, 1e-10]), parameters=dict(a=a))
    prob.initial_state = np.zeros(2)
    prob.section = lambda rows: rows[:, :1]
    return prob


# ------------------------------------------------------------------------------------------ linear
@njit(cache=True)
def linear_rhs(t, y, p, out):
    n = y.size
    W = p[0]
    c, s = math.cos(W * t), math.sin(W * t)
    o = 1
    for i in range(n):
        acc = p[o + n * n + i] * c + p[o + n * n + n + i] * s + p[o + n * n + 2 * n + i]
        for j in range(n):
            acc += p[o + i * n + j] * y[j]
        out[i] = acc


@njit(cache=True)
def linear_jac(t, y, p, f, J):
    n = y.size
    for i in range(n):
        for j in range(n):
            J[i, j] = p[1 + i * n + j]


def linear_problem(A, b_cos, b_sin, g, W) -> PeriodicProblem:
    n = A.shape[0]
    p = np.concatenate([[W], np.ascontiguousarray(A).ravel(), b_cos, b_sin, g])
    prob = PeriodicProblem(rhs=linear_rhs, jac=linear_jac, p=p, period=TWO_PI / W, atol=np.full(n, 1e-12),
                           parameters=dict(W=W))
    prob.initial_state = np.zeros(n)
    return prob
