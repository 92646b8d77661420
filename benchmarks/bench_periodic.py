"""Periodic-orbit benchmark: wall time to the converged P1 orbit by shooting against a 2400-revolution integration.

    python benchmarks/bench_periodic.py --json [--speed RPM] [--revolutions N] [--continuation-steps N]

Prints one JSON document: machine and load (os.getloadavg before/after), the one-off model set-up (statics, THD,
numba load; shared by both methods and excluded from both), the shooting time (warm-up revolutions + Newton, every
period map with its monodromy) and its Newton history, the plain time integration of the same number of
revolutions the sweeps' long runs use (numba NDF stepper, one sample per revolution, from static equilibrium),
their ratio (target <= 1/5), the 1X disk amplitude from both, and the cost per pseudo-arclength continuation step
(unbalance continuation at the same speed). Pinned to one core.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from tpjb_rig.analysis.continuation import continue_orbits, rotor_factory  # noqa: E402
from tpjb_rig.analysis.periodic import harmonic, shoot  # noqa: E402
from tpjb_rig.model.system import RotorBearingSystem  # noqa: E402
from tpjb_rig.model.variational import rotor_problem  # noqa: E402

UNBALANCE = 0.0346


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--speed", type=float, default=10000.0)
    ap.add_argument("--revolutions", type=int, default=2400)
    ap.add_argument("--continuation-steps", type=int, default=10)
    args = ap.parse_args(argv)
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    load0 = os.getloadavg()
    t = time.perf_counter()
    sysm = RotorBearingSystem.from_config()
    sysm.equilibrium(args.speed)
    warm = rotor_problem(sysm, args.speed, UNBALANCE)       # numba load/compile of both kernels
    shoot(warm, warmup_periods=1, max_iter=1, tol=1e30)
    setup = time.perf_counter() - t

    t = time.perf_counter()
    prob = rotor_problem(sysm, args.speed, UNBALANCE)
    orb = shoot(prob, warmup_periods=10)
    t_shoot = time.perf_counter() - t
    a_shoot = abs(harmonic(prob.outputs(orb.trajectory)["disk"][:, 0]))

    t = time.perf_counter()
    st = sysm.stepper(args.speed, UNBALANCE, sample_rate=200 * args.speed / 60.0)
    st.advance(200 * (args.revolutions - 1))
    blk = st.advance(201)
    t_int = time.perf_counter() - t
    a_int = abs(harmonic(blk.disk[:, 0]))

    br = continue_orbits(rotor_factory(sysm, "unbalance", args.speed), 0.03, 0.04, x0=orb.x0,
                         max_steps=args.continuation_steps, ds=0.05, ds_max=0.2, parameter_name="unbalance")[0]
    steps = len(br.points) - 1
    out = {
        "machine": {"cpu_count": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()},
        "loadavg_before": load0, "loadavg_after": os.getloadavg(),
        "speed_rpm": args.speed, "unbalance_kg_m": UNBALANCE,
        "setup_s_excluded": setup,
        "shooting": {"wall_s": t_shoot, "newton_iterations": orb.iterations, "residual_history": orb.residual_history,
                     "warmup_revolutions": 10, "period_maps": orb.counters["maps"], "steps_per_rev": orb.steps_per_period,
                     "max_multiplier_modulus": orb.floquet.max_modulus, "stable": orb.floquet.stable,
                     "disk_x_1x_um": a_shoot * 1e6},
        "integration": {"wall_s": t_int, "revolutions": args.revolutions, "integrator_steps": st.n_steps,
                        "disk_x_1x_um_last_rev": a_int * 1e6},
        "ratio_shooting_over_integration": t_shoot / t_int,
        "target_ratio": 0.2,
        "continuation": {"parameter": "unbalance", "steps": steps, "wall_s": br.seconds,
                         "s_per_step": br.seconds / max(steps, 1), "period_maps": br.corrector_maps,
                         "maps_per_step": br.corrector_maps / max(steps, 1)},
        "disk_1x_relative_difference": abs(a_shoot / a_int - 1.0),
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"shooting {t_shoot:.2f} s vs {args.revolutions}-rev integration {t_int:.2f} s: ratio {t_shoot / t_int:.3f}; "
              f"continuation {out['continuation']['s_per_step']:.2f} s/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
