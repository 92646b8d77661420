"""Benchmark of FastIntegrator (numba NDF/BDF) against scipy BDF on a 28-state stiff rotor-on-pads stand-in.

The stand-in: 4 modal rotor coordinates (8 states, 40-400 Hz modes, unbalance forcing at the running speed)
coupled to 10 pad tilts (20 states, tilt poles at -1e3 and -1e6 1/s), at 10 000 rpm, 10 kHz samples in blocks of
100, one keyphasor event per revolution; rtol 1e-6 and max step 1/50 revolution as config/paper.yaml.
Run: python benchmarks/bench_stiff.py --json
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time

import numpy as np
from numba import njit
from scipy.integrate import BDF

from tpjb_rig.model import stiff_nb as nb
from tpjb_rig.model.stiff import FastIntegrator
from tpjb_rig.model.units import RPM


def stand_in(speed_rpm: float):
    """A (28 x 28), unbalance input vector b and atol of the linear stand-in; p = [A row-major, b, Omega, u]."""
    n_modes, n_pads = 4, 10
    wn = 2 * math.pi * np.array([40.0, 90.0, 250.0, 400.0])
    n = 2 * n_modes + 2 * n_pads
    A = np.zeros((n, n))
    A[:n_modes, n_modes:2 * n_modes] = np.eye(n_modes)
    A[n_modes:2 * n_modes, :n_modes] = -np.diag(wn ** 2)
    A[n_modes:2 * n_modes, n_modes:2 * n_modes] = -np.diag(2 * 0.05 * wn)
    rng = np.random.default_rng(3)
    for k in range(n_pads):
        i_d, i_dd = 2 * n_modes + k, 2 * n_modes + n_pads + k
        A[i_d, i_dd] = 1.0
        # delta'' = -(1e3 + 1e6) delta' - 1e9 (delta - c q): poles -1e3 and -1e6 1/s
        A[i_dd, i_dd] = -(1e3 + 1e6)
        A[i_dd, i_d] = -1e9
        A[i_dd, :n_modes] = 1e9 * rng.uniform(-50.0, 50.0, n_modes)
        A[n_modes:2 * n_modes, i_d] = rng.uniform(-1.0, 1.0, n_modes) * 1e3
    b = np.zeros(n)
    b[n_modes:2 * n_modes] = [1.0, 0.6, 0.3, 0.1]
    omega = speed_rpm * RPM
    p = np.concatenate([A.ravel(), b, [omega, 1e-3]])
    atol = np.concatenate([np.full(n_modes, 1e-10), np.full(n_modes, 1e-10 * omega),
                           np.full(n_pads, 1e-8), np.full(n_pads, 1e-8 * omega)])
    return A, b, omega, p, atol


@njit(nb.RHS_SIG, cache=True)
def rhs_linear(t, y, p, out):
    """dy/dt = A y + b u Omega^2 cos(Omega t) (the trivial rhs: one 28 x 28 product)."""
    n = y.size
    omega, u = p[n * n + n], p[n * n + n + 1]
    f = u * omega * omega * math.cos(omega * t)
    for i in range(n):
        s = p[n * n + i] * f
        for j in range(n):
            s += p[i * n + j] * y[j]
        out[i] = s


@njit(nb.RHS_SIG, cache=True)
def rhs_heavy(t, y, p, out):
    """rhs_linear plus ~30 us of transcendental work, standing in for the Reynolds/contact evaluation."""
    rhs_linear(t, y, p, out)
    acc = 0.0
    for k in range(int(p[p.size - 1])):
        acc += math.sin(t + k * 1e-3) * 1e-300
    out[0] += acc


@njit(cache=True)
def _time_rhs(rhs, p, y, n_calls):
    out = np.empty(y.size)
    for k in range(n_calls):
        rhs(k * 1e-7, y, p, out)
    return out[0]


@njit(cache=True)
def _time_lu(A, reps, which):
    n = A.shape[0]
    LU = A.copy()
    piv = np.zeros(n, np.int64)
    nb.lu_factor(LU, piv)
    x = np.ones(n)
    acc = 0.0
    for _ in range(reps):
        if which == 0:
            LU[:] = A
            nb.lu_factor(LU, piv)
        elif which == 1:
            nb.lu_solve(LU, piv, x)
        else:
            acc += np.linalg.solve(A, x)[0]
    return acc + LU[0, 0] + x[0]


def lu_seconds(A, reps=5000):
    """Seconds per own lu_factor, own lu_solve, and numba's np.linalg.solve (LAPACK getrf + getrs, no reuse)."""
    out = []
    M = np.eye(A.shape[0]) - 1e-6 * A
    for which in (0, 1, 2):
        _time_lu(M, 2, which)
        c0 = time.process_time()
        _time_lu(M, reps, which)
        out.append((time.process_time() - c0) / reps)
    return out


def rhs_seconds(rhs, p, y, n_calls=20000):
    """Seconds per call of an njit rhs called from numba."""
    _time_rhs(rhs, p, y, 10)
    t0 = time.process_time()
    _time_rhs(rhs, p, y, n_calls)
    return (time.process_time() - t0) / n_calls


def run_fast(rhs, p, atol, omega, revs, sample_rate=10000.0, block=100):
    n = atol.size
    period = 2 * math.pi / omega
    fi = FastIntegrator(rhs, p, 0.0, np.zeros(n), 1e-6, atol, max_step=0.02 * period, t_bound=math.inf)
    fi.advance_to([2 * period])   # settle the start transient outside the timing
    s0, r0, j0, l0 = fi.n_steps, fi.n_rhs, fi.n_jac, fi.n_lu
    k0 = int(math.ceil(fi.t * sample_rate)) + 1
    n_samples = int(revs * period * sample_rate)
    t_start, c_start = time.perf_counter(), time.process_time()
    n_blocks = 0
    for k in range(k0, k0 + n_samples, block):
        ts = np.arange(k, k + block) / sample_rate
        te = (np.floor(ts[0] / period) + 1 + np.arange(int((ts[-1] - ts[0]) / period) + 1)) * period
        te = te[(te >= ts[0]) & (te <= ts[-1])]
        fi.advance_to(ts, te)
        n_blocks += 1
    wall, cpu = time.perf_counter() - t_start, time.process_time() - c_start
    return dict(cpu_s=cpu, wall_s=wall, sim_s=n_samples / sample_rate, steps=fi.n_steps - s0, rhs=fi.n_rhs - r0,
                jac=fi.n_jac - j0, lu=fi.n_lu - l0, blocks=n_blocks), fi


def run_scipy(rhs, p, atol, omega, revs):
    n = atol.size
    period = 2 * math.pi / omega
    out = np.empty(n)
    calls = [0]

    def f(t, y):
        calls[0] += 1
        rhs(t, np.ascontiguousarray(y), p, out)
        return out.copy()
    s = BDF(f, 0.0, np.zeros(n), math.inf, rtol=1e-6, atol=atol, max_step=0.02 * period)
    while s.t < 2 * period:
        s.step()
    st0, fe0 = calls[0], s.njev
    n0 = 0
    t_start, c_start = time.perf_counter(), time.process_time()
    t_end = s.t + revs * period
    while s.t < t_end:
        s.step()
        s.dense_output()
        n0 += 1
    wall, cpu = time.perf_counter() - t_start, time.process_time() - c_start
    return dict(cpu_s=cpu, wall_s=wall, sim_s=revs * period, steps=n0, rhs=calls[0] - st0, jac=s.njev - fe0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--revs", type=float, default=200.0, help="revolutions timed for FastIntegrator")
    ap.add_argument("--scipy-revs", type=float, default=10.0, help="revolutions timed for scipy BDF")
    ap.add_argument("--speed-rpm", type=float, default=10000.0)
    args = ap.parse_args(argv)
    A, b, omega, p, atol = stand_in(args.speed_rpm)
    y = np.full(atol.size, 1e-6)
    # trivial rhs
    t_rhs = rhs_seconds(rhs_linear, p, y)
    fast, fi = run_fast(rhs_linear, p, atol, omega, 5.0)   # warm-up (compile/load)
    fast, fi = run_fast(rhs_linear, p, atol, omega, args.revs)
    per_step = fast["cpu_s"] / fast["steps"]
    overhead = (fast["cpu_s"] - fast["rhs"] * t_rhs) / fast["steps"]
    # heavy rhs ~30 us
    p_heavy = np.concatenate([p, [1000.0]])
    for _ in range(3):   # rescale the work loop until one call takes ~30 us
        t_h = rhs_seconds(rhs_heavy, p_heavy, y, 2000)
        p_heavy[-1] = max(1.0, round(p_heavy[-1] * (30e-6 - t_rhs) / max(t_h - t_rhs, 1e-12)))
    t_heavy = rhs_seconds(rhs_heavy, p_heavy, y, 2000)
    heavy, _ = run_fast(rhs_heavy, p_heavy, atol, omega, max(5.0, args.revs / 4))
    t_heavy = 0.5 * (t_heavy + rhs_seconds(rhs_heavy, p_heavy, y, 2000))   # before and after the run
    # Python cost of one advance_to call that needs no step (samples inside the current step)
    t0, t1w = fi.window
    ts_in = np.linspace(t0, t1w, 100)
    n_call = 2000
    c0 = time.process_time()
    for _ in range(n_call):
        fi.advance_to(ts_in)
    call_us = (time.process_time() - c0) / n_call * 1e6
    # scipy BDF, same problem, numba rhs wrapped for it
    sp = run_scipy(rhs_linear, p, atol, omega, args.scipy_revs)
    sp_step = sp["cpu_s"] / sp["steps"]
    t_rhs_py = _py_call_seconds(rhs_linear, p, y)
    sp_overhead = (sp["cpu_s"] - sp["rhs"] * t_rhs_py) / sp["steps"]
    lu_f, lu_s, la_s = lu_seconds(A)
    res = {
        "benchmark": "bench_stiff",
        "clock": "process CPU time (wall_s also given: the machine is shared)",
        "problem": f"28-state linear rotor+pads stand-in, {args.speed_rpm:.0f} rpm, rtol 1e-6, max_step T/50, "
                   "10 kHz samples in blocks of 100 + 1 keyphasor event/rev",
        "fast": {
            **fast,
            "steps_per_cpu_s": fast["steps"] / fast["cpu_s"],
            "steps_per_rev": fast["steps"] / (fast["sim_s"] * omega / (2 * math.pi)),
            "rhs_per_step": fast["rhs"] / fast["steps"],
            "us_per_step": per_step * 1e6,
            "rhs_us": t_rhs * 1e6,
            "overhead_us_per_step_excl_rhs": overhead * 1e6,
            "real_time_factor_cpu": fast["sim_s"] / fast["cpu_s"],
            "advance_to_call_us_no_step_100_samples": call_us,
        },
        "fast_heavy_rhs": {
            **heavy,
            "rhs_us": t_heavy * 1e6,
            "us_per_step": heavy["cpu_s"] / heavy["steps"] * 1e6,
            "overhead_us_per_step_excl_rhs": (heavy["cpu_s"] - heavy["rhs"] * t_heavy) / heavy["steps"] * 1e6,
            "rhs_per_step": heavy["rhs"] / heavy["steps"],
            "real_time_factor_cpu": heavy["sim_s"] / heavy["cpu_s"],
        },
        "scipy_bdf": {
            **sp,
            "us_per_step": sp_step * 1e6,
            "rhs_call_us_from_python": t_rhs_py * 1e6,
            "overhead_us_per_step_excl_rhs": sp_overhead * 1e6,
            "real_time_factor_cpu": sp["sim_s"] / sp["cpu_s"],
        },
        "speedup_per_step_trivial_rhs": sp_step / per_step,
        "linear_algebra_n28_us": {"own_lu_factor": lu_f * 1e6, "own_lu_solve": lu_s * 1e6,
                                  "numba_np_linalg_solve": la_s * 1e6},
        "machine": {"platform": platform.platform(), "processor": _cpu(), "python": platform.python_version(),
                    "numba": __import__("numba").__version__, "cpus": os.cpu_count(),
                    "loadavg_1min": os.getloadavg()[0]},
    }
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        f = res["fast"]
        print(f"FastIntegrator: {f['steps_per_cpu_s']:.0f} steps/s, {f['us_per_step']:.2f} us/step, overhead "
              f"{f['overhead_us_per_step_excl_rhs']:.2f} us/step excl. rhs; scipy BDF {sp_step * 1e6:.0f} us/step")


def _py_call_seconds(rhs, p, y, n=20000):
    out = np.empty(y.size)
    rhs(0.0, y, p, out)
    t0 = time.process_time()
    for _ in range(n):
        rhs(0.0, np.ascontiguousarray(y), p, out)
        out.copy()
    return (time.process_time() - t0) / n


def _cpu():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    main()
