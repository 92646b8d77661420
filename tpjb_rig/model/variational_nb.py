"""numba kernel: the period map x(t0) -> x(t0 + n T) and its exact discrete derivative (the monodromy matrix).

Fixed-step BDF2 (one BDF1 start step), N steps per forcing period, with the variational equations propagated
beside the state (the direct/staggered sensitivity method of Caracotsios & Stewart 1985): each step solves
    y1 - c f(t1, y1) = psi,   psi = y0 (BDF1, c = h)  or  (4 y0 - y_-1) / 3 (BDF2, c = 2 h / 3)
by modified Newton, then differentiates that equation at the converged y1 with the structured Jacobian J1 = df/dy:
    (I - c J1) S1 = dpsi/dx0,
the same linear system (iteration matrix) as the Newton step, so S is the exact derivative of the discrete map
(up to the finite differences inside J). Its LU is reused as the Newton matrix of the next step. Fixed steps keep
the map smooth in x0 (no step-size control that would switch with x0), which shooting's Newton needs.
Why BDF2: A-stable and stiffly decaying (pad modes, asperity contact), one Jacobian + LU per step.
A step whose Newton iteration fails (a contact onset or film spike too sharp for h) is redone as N_SUB
implicit-Euler substeps with fresh Jacobians, S carried through them; the map stays deterministic in x0.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from . import stiff_nb as snb

OK = 0
NEWTON_FAILED = -1      # the implicit step did not converge (Jacobian refreshed, still no convergence)
NON_FINITE = -2
CHECK_FAILED = -3
SINGULAR = -4

# counters (cnt): rhs calls, Jacobians, LU factorisations, Newton iterations, last check code
C_RHS, C_JAC, C_LU, C_NEWTON, C_CHECK, C_SUBSTEPPED = 0, 1, 2, 3, 4, 5
N_CNT = 6
N_SUB = 8               # implicit-Euler substeps of a step whose BDF2 Newton failed

f8, i8 = types.float64, types.int64
VEC, IVEC, MAT = snb.VEC, snb.IVEC, snb.MAT
MAT3 = types.float64[:, :, ::1]


@njit(cache=True)
def _jacobian(rhs, jac, use_fd, t, y, p, f, J, atol, tmp_y, tmp_f):
    """J = df/dy at (t, y): the system's structured Jacobian, or forward differences (test systems without one)."""
    if not use_fd:
        jac(t, y, p, f, J)
        return
    n = y.size
    for j in range(n):
        for i in range(n):
            tmp_y[i] = y[i]
        dj = max(1e-7 * abs(y[j]), 1e-3 * atol[j])
        tmp_y[j] += dj
        rhs(t, tmp_y, p, tmp_f)
        for i in range(n):
            J[i, j] = (tmp_f[i] - f[i]) / dj


@njit(cache=True)
def _iteration_matrix(J, c, A, piv):
    n = J.shape[0]
    for i in range(n):
        for j in range(n):
            A[i, j] = -c * J[i, j]
        A[i, i] += 1.0
    return snb.lu_factor(A, piv)


@njit(cache=True)
def _euler_substeps(rhs, jac, use_fd, p, t0, y0, h, m, want_s, S, atol, newton_tol, max_newton, J, A, piv, f, g, y,
                    tmp_y, tmp_f, col, cnt):
    """Fallback for a step whose BDF2 Newton failed (contact onset, a film spike): m implicit-Euler substeps of h/m
    from (t0, y0), each with a fresh Jacobian; S (n x n) is carried through them, (I - h_s J1) S1 = S0. Result in y."""
    n = y0.size
    hs = h / m
    for i in range(n):
        y[i] = y0[i]
    for k in range(m):
        t1 = t0 + (k + 1) * hs
        for i in range(n):
            tmp_y[i] = y[i]
        rhs(t1 - hs, tmp_y, p, f)
        cnt[C_RHS] += 1
        _jacobian(rhs, jac, use_fd, t1 - hs, tmp_y, p, f, J, atol, g, tmp_f)
        cnt[C_JAC] += 1
        if _iteration_matrix(J, hs, A, piv) != 0:
            return SINGULAR
        cnt[C_LU] += 1
        converged = False
        for it in range(max_newton):
            rhs(t1, y, p, f)
            cnt[C_RHS] += 1
            cnt[C_NEWTON] += 1
            for i in range(n):
                g[i] = tmp_y[i] - y[i] + hs * f[i]
            if not snb.all_finite(g):
                return NON_FINITE
            snb.lu_solve(A, piv, g)
            err = 0.0
            for i in range(n):
                y[i] += g[i]
                e = abs(g[i]) / atol[i]
                if e > err:
                    err = e
            if err < newton_tol:
                converged = True
                break
        if not converged:
            return NEWTON_FAILED
        if want_s:
            rhs(t1, y, p, f)
            cnt[C_RHS] += 1
            _jacobian(rhs, jac, use_fd, t1, y, p, f, J, atol, g, tmp_f)
            cnt[C_JAC] += 1
            if _iteration_matrix(J, hs, A, piv) != 0:
                return SINGULAR
            cnt[C_LU] += 1
            for j in range(n):
                for i in range(n):
                    col[i] = S[i, j]
                snb.lu_solve(A, piv, col)
                for i in range(n):
                    S[i, j] = col[i]
    cnt[C_SUBSTEPPED] += 1
    return OK


@njit(types.int64(snb.RHS_T, snb.JAC_T, snb.CHECK_T, types.boolean, VEC, f8, f8, i8, VEC, types.boolean, VEC,
                  f8, i8, MAT, MAT, IVEC), cache=True)
def period_map(rhs, jac, check, use_fd, p, t0, h, n_steps, y0, want_s, atol, newton_tol, max_newton, Y, S, cnt):
    """Integrate n_steps fixed BDF2 steps of size h from (t0, y0); Y[k] = state after k steps (Y[0] = y0).

    want_s: also propagate S = dY[n_steps]/dy0 (returned in S, n x n). Newton converges when the largest
    |correction_i| / atol_i < newton_tol. Returns OK or a negative status (cnt[C_CHECK] holds the check code)."""
    n = y0.size
    J = np.empty((n, n))
    A = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    f = np.empty(n)
    g = np.empty(n)
    psi = np.empty(n)
    y = np.empty(n)
    tmp_y = np.empty(n)
    tmp_f = np.empty(n)
    S0 = np.zeros((n, n))          # S of the step before (BDF2 history)
    S1 = np.zeros((n, n))
    R = np.empty((n, n))
    col = np.empty(n)
    for i in range(n):
        Y[0, i] = y0[i]
        S1[i, i] = 1.0
    rhs(t0, y0, p, f)
    cnt[C_RHS] += 1
    _jacobian(rhs, jac, use_fd, t0, y0, p, f, J, atol, tmp_y, tmp_f)
    cnt[C_JAC] += 1
    c_fac = h                      # BDF1 start
    if _iteration_matrix(J, c_fac, A, piv) != 0:
        return SINGULAR
    cnt[C_LU] += 1
    for k in range(n_steps):
        t1 = t0 + (k + 1) * h
        c_new = h if k == 0 else 2.0 * h / 3.0
        if c_new != c_fac:
            c_fac = c_new
            if _iteration_matrix(J, c_fac, A, piv) != 0:
                return SINGULAR
            cnt[C_LU] += 1
        for i in range(n):
            if k == 0:
                psi[i] = Y[0, i]
                y[i] = Y[0, i] + h * f[i]
            else:
                psi[i] = (4.0 * Y[k, i] - Y[k - 1, i]) / 3.0
                if k >= 2:
                    y[i] = 3.0 * Y[k, i] - 3.0 * Y[k - 1, i] + Y[k - 2, i]
                else:
                    y[i] = 2.0 * Y[k, i] - Y[k - 1, i]
        converged = False
        it = 0
        while it < min(max_newton, 10):
            rhs(t1, y, p, f)
            cnt[C_RHS] += 1
            cnt[C_NEWTON] += 1
            for i in range(n):
                g[i] = psi[i] - y[i] + c_fac * f[i]
            if not snb.all_finite(g):
                return NON_FINITE
            snb.lu_solve(A, piv, g)
            err = 0.0
            for i in range(n):
                y[i] += g[i]
                e = abs(g[i]) / atol[i]
                if e > err:
                    err = e
            it += 1
            if err < newton_tol:
                converged = True
                break
            if it % 6 == 4:                   # slow: the Jacobian is stale (contact onset, large step)
                rhs(t1, y, p, f)
                cnt[C_RHS] += 1
                _jacobian(rhs, jac, use_fd, t1, y, p, f, J, atol, tmp_y, tmp_f)
                cnt[C_JAC] += 1
                if _iteration_matrix(J, c_fac, A, piv) != 0:
                    return SINGULAR
                cnt[C_LU] += 1
        substepped = False
        if not converged:
            for i in range(n):
                for j in range(n):
                    R[i, j] = S1[i, j]
            st = _euler_substeps(rhs, jac, use_fd, p, t1 - h, Y[k], h, N_SUB, want_s, R, atol, newton_tol, max_newton,
                                 J, A, piv, f, g, y, tmp_y, tmp_f, col, cnt)
            if st != OK:
                return st
            substepped = True
        code = check(t1, y, p)
        if code != 0:
            cnt[C_CHECK] = code
            for i in range(n):
                Y[k + 1, i] = y[i]
            return CHECK_FAILED
        for i in range(n):
            Y[k + 1, i] = y[i]
        rhs(t1, y, p, f)               # f at the converged point: next predictor / Jacobian base
        cnt[C_RHS] += 1
        if substepped:
            # S already carried through the substeps (in R); the next BDF2 steps use the current J with 2h/3
            if want_s:
                for i in range(n):
                    for j in range(n):
                        S0[i, j] = S1[i, j]
                        S1[i, j] = R[i, j]
            else:
                _jacobian(rhs, jac, use_fd, t1, y, p, f, J, atol, tmp_y, tmp_f)
                cnt[C_JAC] += 1
            c_fac = 2.0 * h / 3.0
            if _iteration_matrix(J, c_fac, A, piv) != 0:
                return SINGULAR
            cnt[C_LU] += 1
        elif want_s:
            _jacobian(rhs, jac, use_fd, t1, y, p, f, J, atol, tmp_y, tmp_f)
            cnt[C_JAC] += 1
            if _iteration_matrix(J, c_fac, A, piv) != 0:
                return SINGULAR
            cnt[C_LU] += 1
            for i in range(n):
                for j in range(n):
                    R[i, j] = S1[i, j] if k == 0 else (4.0 * S1[i, j] - S0[i, j]) / 3.0
            for j in range(n):
                for i in range(n):
                    col[i] = R[i, j]
                snb.lu_solve(A, piv, col)
                for i in range(n):
                    S0[i, j] = S1[i, j]
                    S1[i, j] = col[i]
        if want_s and not substepped:
            if k == 0:                 # the next steps are BDF2: their matrix uses 2h/3 with this J
                c_fac = 2.0 * h / 3.0
                if _iteration_matrix(J, c_fac, A, piv) != 0:
                    return SINGULAR
                cnt[C_LU] += 1
    for i in range(n):
        for j in range(n):
            S[i, j] = S1[i, j]
    return OK
