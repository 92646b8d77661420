"""Sweeps: continuation finds the analytic Duffing bistability, resume never recomputes, Dask runs are bit-identical."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pytest

from tpjb_rig.analysis.store import SweepStore
from tpjb_rig.analysis.sweeps import build_spec, grid, run_sweep, split_chains
from tpjb_rig.errors import ConfigError
from tests.duffing_rotor import DuffingRotor, whirl_amplitudes

ROOT = Path(__file__).resolve().parents[1]
FACTORY = "tests.duffing_rotor:DuffingRotor.from_config"
K3 = 7.0e12
ME = 1.0e-4


def duffing_spec(values, log_dir=None, delay_s=0.0, transient=60, sampled=20, system_factory=FACTORY, **kw):
    overrides = {"duffing.k3": K3}
    if log_dir is not None:
        overrides["duffing.log_dir"] = str(log_dir)
    if delay_s:
        overrides["duffing.delay_s"] = delay_s
    return build_spec("speed", values, ME, overrides=overrides, system_factory=system_factory,
                      transient_revolutions=transient, sampled_revolutions=sampled, excerpt_revolutions=5,
                      sample_rate=2000.0, **kw)


def store_content(root) -> dict:
    """Every attribute and dataset of every point file as bytes, except the provenance group (h5py, not our reader)."""
    out = {}
    for p in sorted(Path(root, "points").rglob("*.h5")):
        rel = p.relative_to(root).as_posix()
        with h5py.File(p, "r") as f:
            for k, v in f.attrs.items():
                if k == "spec_sha256":   # integrity tag of the whole spec (which may name a run's own log dir)
                    continue
                out[(rel, "", k)] = np.asarray(v).tobytes()

            def visit(name, obj):
                if name.startswith("provenance"):
                    return
                for k, v in obj.attrs.items():
                    out[(rel, name, k)] = np.asarray(v).tobytes()
                if isinstance(obj, h5py.Dataset):
                    out[(rel, name, "<data>")] = obj[()].tobytes() + str(obj.dtype).encode() + str(obj.shape).encode()
            f.visititems(visit)
    return out


def starts(log_dir) -> list[tuple[float, float, int, float]]:
    """(speed_rpm, unbalance, pid, time) of every stepper the test system built, from its own side-channel log."""
    path = Path(log_dir, "starts.log")
    if not path.exists():
        return []
    return [(float(a), float(b), int(c), float(d)) for a, b, c, d in
            (line.split() for line in path.read_text().splitlines())]


def n_written(root) -> int:
    path = Path(root, "writes.jsonl")
    return len(path.read_text().splitlines()) if path.exists() else 0


def wait_for(cond, timeout, what):
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


# ------------------------------------------------------------------------------------------ grid / spec
def test_grid_is_inclusive_and_chains_partition_it():
    values = grid(2000.0, 20000.0, 100.0, "speed")
    assert len(values) == 181 and values[0] == 2000.0 and values[-1] == 20000.0
    assert len(grid(0.005, 0.06, 0.0005, "unbalance")) == 111
    chains = split_chains(181, 4)
    assert sorted(i for c in chains for i in c) == list(range(181))
    assert all(np.all(np.diff(c) == 1) for c in chains)


def test_bad_grid_and_changed_spec_are_refused_with_the_field_named(tmp_path):
    with pytest.raises(ConfigError, match="--step"):
        grid(1.0, 2.0, 0.0, "speed")
    with pytest.raises(ConfigError, match="--chains"):
        split_chains(5, 6)
    SweepStore.open(tmp_path, duffing_spec([6000.0, 7000.0]))
    with pytest.raises(ConfigError, match="values"):
        SweepStore.open(tmp_path, duffing_spec([6000.0, 7500.0]))


# ------------------------------------------------------------------------------------------ continuation
@pytest.mark.parametrize("factory", [FACTORY, "tests.duffing_rotor:DuffingRotorPhi0.from_config"],
                         ids=["phase-in-state", "phase-as-phi0"])
def test_up_down_continuation_reports_the_analytic_duffing_bistable_region(tmp_path, factory):
    values = grid(5000.0, 9000.0, 250.0, "speed")
    store = run_sweep(duffing_spec(values, system_factory=factory), tmp_path, n_workers=0, progress=False)
    rotor = DuffingRotor(k3=K3)
    bistable = {v for v in values if len(whirl_amplitudes(rotor, v, ME)) == 3}
    assert len(bistable) >= 5  # the test system really has a coexistence region on this grid
    report = json.loads((tmp_path / "hysteresis.json").read_text())
    assert {p["value"] for p in report["points"]} == bistable
    for i, v in enumerate(values):
        roots = whirl_amplitudes(rotor, v, ME)
        up, down = store.read_point("up", i), store.read_point("down", i)
        r_up = np.hypot(*up["poincare"]["disk"][-1])
        r_down = np.hypot(*down["poincare"]["disk"][-1])
        if up["regime"] == "P1":  # the up sweep rides the upper whirl until it ceases to exist
            assert r_up == pytest.approx(roots[-1], rel=2e-3)
        assert r_down == pytest.approx(roots[0], rel=2e-3)
    # the first point of each chain starts from the default state, all others from their neighbour
    rows = store.table()
    assert sorted((r["direction"], r["value"]) for r in rows if r["restarted"]) == [("down", 9000.0), ("up", 5000.0)]


# ------------------------------------------------------------------------------------------ resume
@pytest.mark.slow  # ~25 s: kills a client / a worker mid-sweep and resumes
def test_resume_after_killed_client_finishes_without_recomputing_stored_points(tmp_path):
    out, log, ref = tmp_path / "store", tmp_path / "log", tmp_path / "ref"
    log.mkdir()
    cmd = [sys.executable, "-m", "tpjb_rig.cli", "sweep", "speed", "--from", "6000", "--to", "8500",
           "--step", "500", "--unbalance", str(ME), "--out", str(out), "--system-factory", FACTORY,
           "--transient-revolutions", "60", "--sampled-revolutions", "20", "--excerpt-revolutions", "5",
           "--set", f"duffing.k3={K3}", "--set", f"duffing.log_dir={log}", "--set", "simulation.sample_rate=2000.0",
           "--json"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    first = subprocess.Popen(cmd + ["--workers", "1", "--set", "duffing.delay_s=0.01"], cwd=ROOT, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        wait_for(lambda: n_written(out) >= 3, 120, "three finished points")
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # the client and its LocalCluster, all in its own session
        first.wait()
    t_kill = time.time()
    done_before = {(p["direction"], p["index"]): p for p in map(json.loads, (out / "writes.jsonl").read_text().splitlines())}
    stamps = {k: SweepStore.open(out).read_point(*k)["provenance"]["written_at"] for k in done_before}
    assert 3 <= len(done_before) < 12
    # resume: the same command line (the spec must match), this time without Dask
    second = subprocess.run(cmd + ["--workers", "0", "--set", "duffing.delay_s=0.01"], cwd=ROOT, env=env,
                            capture_output=True, text=True, timeout=180)
    assert second.returncode == 0, second.stderr
    store = SweepStore.open(out)
    writes = [(w["direction"], w["index"]) for w in store.writes()]
    assert len(writes) == len(set(writes)) == 12  # every point written exactly once over both runs
    for key, stamp in stamps.items():
        assert store.read_point(*key)["provenance"]["written_at"] == stamp
    # independent of the store: run 2 built a stepper exactly for the points missing after the kill
    values = store.spec["values"]
    missing = Counter(values[i] for d, i in writes if (d, i) not in done_before)
    assert Counter(speed for speed, _, _, t in starts(log) if t > t_kill) == missing
    # continuation from the stored final states gives exactly the uninterrupted sweep
    run_sweep(duffing_spec(values, log_dir=log, delay_s=0.01), ref, n_workers=0, progress=False)
    assert store_content(out) == store_content(ref)


# ------------------------------------------------------------------------------------------ Dask
class ExplicitCluster:
    """`dask scheduler` + `dask worker` subprocesses on 127.0.0.1 (workers without nanny, so a kill is final)."""

    def __init__(self, tmp_path, n_workers=2):
        self.file = tmp_path / "scheduler.json"
        dask = str(Path(sys.executable).parent / "dask")
        env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
        self.scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                           "--no-dashboard", "--scheduler-file", str(self.file)], cwd=ROOT, env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wait_for(self.file.exists, 60, "the scheduler file")
        time.sleep(0.2)
        self.address = json.loads(self.file.read_text())["address"]
        self.workers = [subprocess.Popen([dask, "worker", "--scheduler-file", str(self.file), "--nthreads", "1",
                                          "--nworkers", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"],
                                         cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                        for _ in range(n_workers)]
        from distributed import Client
        with Client(self.address, timeout=30) as c:
            c.wait_for_workers(n_workers, timeout=60)
            self.worker_pids = sorted(c.run(os.getpid).values())

    def close(self):
        for p in self.workers + [self.scheduler]:
            if p.poll() is None:
                p.terminate()
        for p in self.workers + [self.scheduler]:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture
def explicit_cluster(tmp_path):
    cluster = ExplicitCluster(tmp_path)
    yield cluster
    cluster.close()


def test_localcluster_explicit_scheduler_and_in_process_give_bit_identical_stores(tmp_path, explicit_cluster):
    values = grid(6000.0, 8500.0, 500.0, "speed")
    spec = duffing_spec(values, n_chains=2)
    run_sweep(spec, tmp_path / "local", n_workers=2, progress=False)
    run_sweep(spec, tmp_path / "remote", scheduler=explicit_cluster.address, progress=False)
    run_sweep(spec, tmp_path / "serial", n_workers=0, progress=False)
    local = store_content(tmp_path / "local")
    assert len([k for k in local if k[2] == "status"]) == 2 * len(values)
    assert local == store_content(tmp_path / "remote") == store_content(tmp_path / "serial")
    workers = {SweepStore.open(tmp_path / "remote").read_point(d, i)["provenance"]["worker"].split(":")[1]
               for d, i in SweepStore.open(tmp_path / "remote").completed()}
    assert workers == {str(p) for p in explicit_cluster.worker_pids}  # both remote workers really took part


@pytest.mark.slow  # ~25 s: kills a client / a worker mid-sweep and resumes
def test_worker_killed_mid_sweep_loses_only_its_running_point(tmp_path, explicit_cluster):
    log = tmp_path / "log"
    log.mkdir()
    values = grid(6000.0, 8500.0, 500.0, "speed")
    spec = duffing_spec(values, log_dir=log, delay_s=0.01)
    errors = []

    def client():
        try:
            run_sweep(spec, tmp_path / "store", scheduler=explicit_cluster.address, progress=False)
        except BaseException as exc:  # surfaced in the main thread
            errors.append(exc)

    th = threading.Thread(target=client)
    th.start()
    wait_for(lambda: n_written(tmp_path / "store") >= 3, 120, "three finished points")
    victim = explicit_cluster.workers[0]
    victim_pid = victim.pid
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    th.join(timeout=180)
    assert not th.is_alive() and not errors, errors
    store = SweepStore.open(tmp_path / "store")
    writes = [(w["direction"], w["index"]) for w in store.writes()]
    assert len(writes) == len(set(writes)) == 2 * len(values)
    built = starts(log)
    assert len(built) - 2 * len(values) in (0, 1)   # at most the one point the victim was running ran twice
    assert victim_pid in {pid for _, _, pid, _ in built}  # the victim had been working
    ref = tmp_path / "ref"
    run_sweep(duffing_spec(values, log_dir=log, delay_s=0.01), ref, n_workers=0, progress=False)
    assert store_content(tmp_path / "store") == store_content(ref)


def test_diverged_point_is_stored_with_its_reason_and_the_chain_restarts_after_it(tmp_path):
    # e = m_e / M = 10 m at the middle point: the hardening spring makes RK4 unstable and the orbit leaves 1 m
    spec = build_spec("unbalance", [1.0e-4, 100.0, 2.0e-4], 7000.0, overrides={"duffing.k3": K3},
                      system_factory=FACTORY, directions=("up",), transient_revolutions=30, sampled_revolutions=10,
                      excerpt_revolutions=5, sample_rate=2000.0)
    store = run_sweep(spec, tmp_path, n_workers=0, progress=False)
    points = [store.read_point("up", i) for i in range(3)]
    assert [p["status"] for p in points] == ["ok", "diverged", "ok"]
    assert "1 m" in points[1]["message"] and points[1]["final_state"] is None
    assert [p["restarted"] for p in points] == [True, False, True]
