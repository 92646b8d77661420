"""`tpjb-rig periodic` (one periodic orbit by shooting, Floquet stability) and `tpjb-rig continue speed|unbalance`
(branches by pseudo-arclength continuation, store + bifurcation diagram): argument parsing and printing only;
the work is in tpjb_rig.analysis.periodic / continuation and tpjb_rig.model.variational."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .common import add_common, emit

def add_parsers(sub) -> None:
    """The `periodic` and `continue` subcommands (--config/--set/--json on each)."""
    p = sub.add_parser("periodic", help="periodic orbit by shooting at one speed and unbalance, Floquet stability")
    add_common(p)
    p.add_argument("--speed", type=float, required=True, metavar="RPM")
    p.add_argument("--unbalance", type=float, required=True, metavar="ME_kg_m")
    p.add_argument("--period", type=int, default=1, metavar="N", help="orbit closes after N revolutions (1-12)")
    _numerics(p)
    p.add_argument("--max-iter", type=int, default=25, help="Newton iterations (default 25)")
    p.add_argument("--warmup-revolutions", type=int, default=10, metavar="N",
                   help="revolutions integrated from static equilibrium before Newton (default 10)")
    p.add_argument("--out", default=None, metavar="FILE.npz", help="also write the orbit (states, monodromy)")
    p.set_defaults(handler=cmd_periodic)

    p = sub.add_parser("continue", help="follow periodic orbits in speed or unbalance (pseudo-arclength), "
                                        "stability, bifurcations, branch switching at period doubling")
    sp = p.add_subparsers(dest="parameter", required=True)
    for name, unit in (("speed", "RPM"), ("unbalance", "KG_M")):
        q = sp.add_parser(name)
        add_common(q)
        q.add_argument("--from", dest="start", type=float, required=True, metavar=unit)
        q.add_argument("--to", dest="stop", type=float, required=True, metavar=unit)
        if name == "speed":
            q.add_argument("--unbalance", type=float, default=0.0346, metavar="KG_M", help="default 0.0346")
            q.add_argument("--basis-speed", type=float, default=None, metavar="RPM",
                           help="speed whose modal basis is used along the whole branch (default: --from)")
        else:
            q.add_argument("--speed", type=float, default=10000.0, metavar="RPM", help="default 10000")
        q.add_argument("--period", type=int, default=1, metavar="N", help="period of the starting orbit (1-12)")
        _numerics(q)
        q.add_argument("--ds", type=float, default=0.05, help="first arclength step (scaled units, default 0.05)")
        q.add_argument("--ds-min", type=float, default=1e-4, help="smallest step before giving up (default 1e-4)")
        q.add_argument("--ds-max", type=float, default=0.5, help="largest step (default 0.5)")
        q.add_argument("--max-steps", type=int, default=200, help="steps per branch (default 200)")
        q.add_argument("--max-branches", type=int, default=4, help="branches incl. switched ones (default 4)")
        q.add_argument("--no-switch", action="store_true", help="do not start period-2n branches at period doubling")
        q.add_argument("--warmup-revolutions", type=int, default=10, metavar="N")
        q.add_argument("--out", required=True, metavar="DIR", help="writes DIR/branches.json and DIR/bifurcation.png")
        q.add_argument("--sweep-store", default=None, metavar="DIR",
                       help="draw this sweep store's Poincare points under the branches")
        q.set_defaults(handler=cmd_continue)


def _numerics(p) -> None:
    p.add_argument("--steps-per-rev", type=int, default=200, metavar="N",
                   help="fixed BDF2 steps per revolution of the period map (default 200)")
    p.add_argument("--tol", type=float, default=1.0,
                   help="closure tolerance in units of the integrator's atol per state (default 1)")
    p.add_argument("--isoviscous", action="store_true", help="THD off, viscosity at the reference temperature")


# ------------------------------------------------------------------------------------------ validation
def _check(option: str, value, ok: bool, allowed: str) -> None:
    if not ok:
        raise ConfigError(option, value, allowed)


def _check_common(args) -> None:
    _check("--period", args.period, 1 <= args.period <= 12, "an integer 1..12")
    _check("--steps-per-rev", args.steps_per_rev, 8 <= args.steps_per_rev <= 100000, "an integer 8..100000")
    _check("--tol", args.tol, math.isfinite(args.tol) and args.tol > 0, "> 0")
    _check("--warmup-revolutions", args.warmup_revolutions, args.warmup_revolutions >= 0, "an integer >= 0")


def _system(args):
    from ..model.params import load_config
    from ..model.system import RotorBearingSystem
    overrides = list(args.overrides or [])
    if args.isoviscous:
        overrides.append("thd.enabled=false")
    return RotorBearingSystem(load_config(args.config, overrides))


# ------------------------------------------------------------------------------------------ periodic
def cmd_periodic(args) -> int:
    """Shoot for the period-n orbit at one speed and unbalance; print its summary and Floquet multipliers."""
    from ..analysis.periodic import orbit_summary, shoot
    from ..model.variational import rotor_problem
    _check("--speed", args.speed, math.isfinite(args.speed) and args.speed > 0, "> 0 rpm")
    _check("--unbalance", args.unbalance, math.isfinite(args.unbalance) and args.unbalance >= 0, ">= 0 kg m")
    _check("--max-iter", args.max_iter, args.max_iter >= 1, "an integer >= 1")
    _check_common(args)
    sysm = _system(args)
    t0 = time.perf_counter()
    prob = rotor_problem(sysm, args.speed, args.unbalance)
    orb = shoot(prob, period=args.period, steps_per_period=args.steps_per_rev, tol=args.tol, max_iter=args.max_iter,
                warmup_periods=args.warmup_revolutions)
    out = {"speed_rpm": args.speed, "unbalance_kg_m": args.unbalance}
    out.update(orbit_summary(prob, orb))
    ch = prob.outputs(orb.trajectory)
    out["poincare_journal_L_um"] = (ch["journal"][np.arange(orb.period) * orb.steps_per_period, 0, :] * 1e6).tolist()
    out["poincare_disk_um"] = (ch["disk"][np.arange(orb.period) * orb.steps_per_period] * 1e6).tolist()
    out["seconds"] = time.perf_counter() - t0
    if args.out:
        path = Path(args.out)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, x0=orb.x0, trajectory=orb.trajectory, monodromy=orb.monodromy,
                            multipliers=orb.floquet.multipliers, physical_x0=prob.to_physical(orb.x0),
                            meta=json.dumps({k: v for k, v in out.items() if k != "floquet_multipliers"}))
        out["out"] = str(path)
    fl = orb.floquet
    lines = [f"P{orb.period} orbit at {args.speed:g} rpm, m_e = {args.unbalance:g} kg m: "
             f"{'STABLE' if fl.stable else 'UNSTABLE'} (max |mu| = {fl.max_modulus:.6f}, "
             f"critical multiplier {fl.critical:.4f}: {fl.kind})",
             f"  Newton: {orb.iterations} steps, residual history {', '.join(f'{r:.3g}' for r in orb.residual_history)}",
             "  orbit pk-pk [um]: " + ", ".join(f"{k} {v:.2f}" for k, v in out["orbit_pk_pk_um"].items()),
             "  1X amplitude [um]: " + ", ".join(f"{k} {v:.2f}" for k, v in out["amplitude_1x_um"].items()),
             "  largest multipliers: " + ", ".join(f"{m:.4f}" for m in fl.multipliers[:6])]
    emit(args, out, lines)
    return 0


# ------------------------------------------------------------------------------------------ continue
def cmd_continue(args) -> int:
    """Continue the orbit from --from to --to; write DIR/branches.json and DIR/bifurcation.png; print a summary."""
    from ..analysis.continuation import bifurcation_diagram, continue_orbits, rotor_factory, save_branches
    speed = args.parameter == "speed"
    if speed:
        for opt, v in (("--from", args.start), ("--to", args.stop)):
            _check(opt, v, math.isfinite(v) and v > 0, "> 0 rpm")
        _check("--unbalance", args.unbalance, math.isfinite(args.unbalance) and args.unbalance >= 0, ">= 0 kg m")
        basis = args.start if args.basis_speed is None else args.basis_speed
        _check("--basis-speed", basis, math.isfinite(basis) and basis > 0, "> 0 rpm")
    else:
        for opt, v in (("--from", args.start), ("--to", args.stop)):
            _check(opt, v, math.isfinite(v) and v >= 0, ">= 0 kg m")
        _check("--speed", args.speed, math.isfinite(args.speed) and args.speed > 0, "> 0 rpm")
    _check("--to", args.stop, args.stop != args.start, "different from --from")
    _check_common(args)
    _check("--ds-min", args.ds_min, args.ds_min > 0, "> 0")
    _check("--ds", args.ds, args.ds_min <= args.ds <= args.ds_max, f"in [--ds-min, --ds-max] = [{args.ds_min}, {args.ds_max}]")
    _check("--max-steps", args.max_steps, args.max_steps >= 1, "an integer >= 1")
    _check("--max-branches", args.max_branches, args.max_branches >= 1, "an integer >= 1")
    sysm = _system(args)
    factory = rotor_factory(sysm, "speed", args.unbalance, basis) if speed else \
        rotor_factory(sysm, "unbalance", args.speed)
    t0 = time.perf_counter()
    branches = continue_orbits(factory, args.start, args.stop, period=args.period, steps_per_period=args.steps_per_rev,
                               ds=args.ds, ds_min=args.ds_min, ds_max=args.ds_max, max_steps=args.max_steps,
                               tol=args.tol, switch_period_doubling=not args.no_switch,
                               max_branches=args.max_branches, warmup_periods=args.warmup_revolutions,
                               parameter_name="speed_rpm" if speed else "unbalance_kg_m")
    seconds = time.perf_counter() - t0
    n_steps = sum(len(b.points) - 1 for b in branches)
    meta = {"parameter": args.parameter, "from": args.start, "to": args.stop,
            "fixed": {"unbalance_kg_m": args.unbalance} if speed else {"speed_rpm": args.speed},
            "basis_speed_rpm": basis if speed else args.speed, "period": args.period,
            "steps_per_rev": args.steps_per_rev, "tol": args.tol, "seconds": seconds,
            "seconds_per_step": seconds / max(n_steps, 1), "section_channels_m": ["journal_L_x", "journal_L_y",
                                                                                  "disk_x", "disk_y"],
            "config": args.config, "overrides": list(args.overrides or []), "isoviscous": args.isoviscous}
    out = Path(args.out)
    store = save_branches(out / "branches.json", branches, meta)
    background = _sweep_points(args.sweep_store) if args.sweep_store else None
    fig = bifurcation_diagram(json.loads(store.read_text()), out / "bifurcation.png",
                              xlabel="speed (rpm)" if speed else "unbalance m_e (kg m)", background=background)
    summary = {"branches": [_branch_summary(b) for b in branches], "store": str(store), "figure": str(fig),
               "seconds": seconds, "seconds_per_step": meta["seconds_per_step"]}
    lines = [f"{len(branches)} branch(es) in {seconds:.1f} s -> {store}, {fig}"]
    for i, b in enumerate(summary["branches"]):
        lines.append(f"  branch {i}: P{b['period']}, {b['points']} points, {args.parameter} {b['from']:.6g} -> "
                     f"{b['to']:.6g}, stable on {b['stable_fraction'] * 100:.0f} % ({b['stop_reason']})")
        for f in b["bifurcations"]:
            lines.append(f"    {f['kind']} at {f['parameter']:.6g} (multiplier {f['multiplier'][0]:+.4f}"
                         f"{f['multiplier'][1]:+.4f}i)")
    emit(args, summary, lines)
    return 0


def _branch_summary(b) -> dict:
    lam = [p.parameter for p in b.points]
    return {"period": b.period, "parent": b.parent, "points": len(b.points), "from": lam[0], "to": lam[-1],
            "min": min(lam), "max": max(lam),
            "stable_fraction": float(np.mean([p.stable for p in b.points])),
            "max_modulus_range": [float(min(np.abs(p.multipliers).max() for p in b.points)),
                                  float(max(np.abs(p.multipliers).max() for p in b.points))],
            "stop_reason": b.stop_reason,
            "bifurcations": [{"kind": f.kind, "parameter": f.parameter,
                              "multiplier": [float(np.real(f.multiplier)), float(np.imag(f.multiplier))]}
                             for f in b.bifurcations]}


def _sweep_points(root) -> tuple[np.ndarray, np.ndarray]:
    """(parameter, journal L X Poincare coordinate in m) of every finished point of a sweep store."""
    from ..analysis.store import SweepStore
    st = SweepStore.open(root)
    lam, val = [], []
    for r in st.table():
        if r["status"] != "ok":
            continue
        j = st.read_point(r["direction"], r["index"])["poincare"]["journal"]
        lam += [r["value"]] * len(j)
        val += list(np.asarray(j)[:, 0, 0])
    return np.array(lam), np.array(val)
