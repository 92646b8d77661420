"""Damped modes with the bearings: undamped limit, gyroscopic closed form, API 684 margins, and a free decay of the
nonlinear model against the linearised eigenvalue."""
import math

import numpy as np
import pytest

from tpjb_rig.model import eigen
from tpjb_rig.model.params import load_config
from tpjb_rig.model.rotor import Rotor, natural_frequencies
from tpjb_rig.model.system import RotorBearingSystem


@pytest.fixture(scope="module")
def system():
    return RotorBearingSystem.from_config()


def test_undamped_non_rotating_limit_equals_the_natural_frequencies():
    rot = Rotor.from_config(load_config())
    for K in (1e7, 1e8, 1e9):
        f = [m.frequency_hz for m in eigen.on_linear_supports(rot, K, 0.0).modes(8)]
        assert np.allclose(f, natural_frequencies(rot, K_support=K, n=8), rtol=1e-8)
        assert all(abs(m.damping_ratio) < 1e-9 for m in eigen.on_linear_supports(rot, K, 0.0).modes(8))


def test_disk_tilt_whirl_splits_as_the_gyroscopic_closed_form():
    """Light shaft (rho 100 kg/m^3), heavy disk at midspan, pinned ends: the conical mode obeys
    Id w^2 -/+ Ip Omega w - k_theta = 0 with k_theta = 12 E I / L (simply supported beam, moment at midspan)."""
    cfg = load_config(None, ["rotor.shaft.rho=100", "rotor.journal.mass=0"])
    rot = Rotor.from_config(cfg)
    disk = rot.disks[0]
    sh = cfg.rotor.shaft
    EI = sh.E * math.pi * sh.diameter ** 4 / 64
    k_theta, k_trans = 12 * EI / sh.length, 48 * EI / sh.length ** 3
    for rpm in (0.0, 5000.0, 15000.0):
        W = rpm * 2 * math.pi / 60
        modes = eigen.on_linear_supports(rot, 1e13, rpm).modes(6)
        w_fwd = (disk.Ip * W + math.sqrt((disk.Ip * W) ** 2 + 4 * disk.Id * k_theta)) / (2 * disk.Id)
        w_bwd = (-disk.Ip * W + math.sqrt((disk.Ip * W) ** 2 + 4 * disk.Id * k_theta)) / (2 * disk.Id)
        f = np.array([m.frequency_hz for m in modes]) * 2 * math.pi
        trans = math.sqrt(k_trans / disk.m)
        assert np.min(np.abs(f - trans)) / trans < 0.03                 # bending (translation) mode, any speed
        for target, whirl in ((w_fwd, "forward"), (w_bwd, "backward")):
            i = int(np.argmin(np.abs(f - target)))
            assert abs(f[i] - target) / target < 0.03, (rpm, f[i], target)
            if rpm > 0:
                assert modes[i].whirl == whirl


def test_tpjb_model_with_pads_reduces_to_the_integrated_model_at_the_first_bending_mode(system):
    """The full-FE pad model and the Jacobian of what the stepper integrates (4-mode basis) agree on the
    first bending pair: the same physics linearised two independent ways."""
    full = eigen.on_tpjbs(system, 10000.0).modes(12)
    st = system.stepper(10000.0, 0.0, 1000.0)
    lam, _ = eigen.of_integrated_model(st.dynamics, 10000.0)
    lam = lam[lam.imag > 2 * math.pi]
    for target in sorted(lam, key=lambda l: l.imag)[:2]:
        f, z = target.imag / (2 * math.pi), -target.real / abs(target)
        m = min(full, key=lambda m: abs(m.frequency_hz - f))
        assert abs(m.frequency_hz - f) / f < 0.01 and abs(m.damping_ratio - z) < 0.15 * z + 1e-4


def test_free_decay_of_the_nonlinear_model_matches_the_linearised_log_decrement(system):
    """Start on the first forward bending mode of the integrated model's linearisation (1 um at the disk) and let
    the nonlinear model ring down: frequency and logarithmic decrement from the signal's peaks."""
    speed = 10000.0
    st0 = system.stepper(speed, 0.0, 4000.0)
    dyn = st0.dynamics
    lam, vec = eigen.of_integrated_model(dyn, speed)
    ok = np.nonzero(lam.imag > 2 * math.pi)[0]
    i = ok[np.argmin(lam.imag[ok])]
    # the forward member of the lowest pair: whirl sense at the disk
    pair = ok[np.argsort(lam.imag[ok])][:2]
    def forward(j):
        q = vec[dyn.lay.q, j]
        x, y = dyn.Dr @ q
        return -np.imag(np.conj(x) * y) > 0
    i = [j for j in pair if forward(j)][0]
    v = vec[:, i]
    disk = dyn.Dr @ v[dyn.lay.q]
    v = v / np.abs(disk).max() * 1e-6
    y0 = dyn.initial_state(dyn.eq) + np.real(v)
    st = system.stepper(speed, 0.0, 4000.0, initial_state=dyn.to_physical(y0))
    blk = st.advance(int(1.2 * 4000))
    x = blk.disk[:, 0] - dyn.D0[0]
    t = blk.t
    peaks = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] > x[2:]))[0] + 1
    peaks = peaks[t[peaks] > 0.05]
    n = len(peaks) - 1
    f_meas = n / (t[peaks[-1]] - t[peaks[0]])
    logdec_meas = math.log(x[peaks[0]] / x[peaks[-1]]) / n
    f_lin, logdec_lin = lam[i].imag / (2 * math.pi), -2 * math.pi * lam[i].real / lam[i].imag
    assert abs(f_meas - f_lin) / f_lin < 0.01, (f_meas, f_lin)
    assert abs(logdec_meas - logdec_lin) / logdec_lin < 0.10, (logdec_meas, logdec_lin)


def test_api684_margins_hand_computed():
    # zeta 0.1 -> AF 5: required 17 (1 - 1/3.5) = 12.14 % below, 10 + 12.14 = 22.14 % above
    below = eigen.api684_separation_margin(8000.0, 0.1, (10000.0, 12000.0))
    assert below["side"] == "below" and below["margin_percent"] == pytest.approx(20.0)
    assert below["required_percent"] == pytest.approx(17 * (1 - 1 / 3.5)) and below["ok"]
    above = eigen.api684_separation_margin(13000.0, 0.1, (10000.0, 12000.0))
    assert above["required_percent"] == pytest.approx(10 + 17 * (1 - 1 / 3.5))
    assert above["margin_percent"] == pytest.approx(100 / 12) and not above["ok"]
    assert eigen.api684_separation_margin(11000.0, 0.3, (10000.0, 12000.0))["ok"]       # AF 1.67 < 2.5
    assert not eigen.api684_separation_margin(11000.0, 0.05, (10000.0, 12000.0))["ok"]  # inside, AF 10
    light = eigen.api684_separation_margin(5000.0, 0.001, (10000.0, 12000.0))
    assert light["required_percent"] == 16.0                                          # capped


def test_critical_speed_is_where_a_branch_crosses_the_running_speed_line():
    rot = Rotor.from_config(load_config())
    res = eigen.campbell(lambda s: eigen.on_linear_supports(rot, 1e8, s), np.linspace(500, 4000, 15), 2)
    crit = eigen.critical_speeds(res)
    f0 = natural_frequencies(rot, K_support=1e8, n=1)[0]
    assert crit and abs(crit[0]["speed_rpm"] / 60 - f0) / f0 < 0.02


def _cli(*args):
    import json
    import subprocess
    import sys
    from pathlib import Path
    r = subprocess.run([sys.executable, "-m", "tpjb_rig.cli", *args], capture_output=True, text=True, timeout=600,
                       cwd=Path(__file__).resolve().parents[1])
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout) if "--json" in args else r.stdout


def test_modes_damped_cli_options_reach_the_model():
    pads = _cli("modes", "--speed", "10000", "--damped", "--n", "4", "--json")
    springs = _cli("modes", "--support-stiffness", "1e8", "--damped", "--n", "4", "--json")
    assert len(pads["modes"]) == 4 and pads["model"] == "TPJBs with pad tilt DOFs"
    assert all(abs(m["damping_ratio"]) < 1e-9 for m in springs["modes"])        # undamped springs
    assert 0 < pads["modes"][1]["damping_ratio"] < 0.05                          # lightly damped first bending


def test_campbell_cli_writes_the_figures_and_the_reduced_option_changes_the_damping(tmp_path):
    full = _cli("campbell", "--from", "2000", "--to", "4000", "--step", "500", "--n", "3", "--json",
                "--out", str(tmp_path / "c"))
    red = _cli("campbell", "--from", "2000", "--to", "4000", "--step", "500", "--n", "3", "--json", "--reduced")
    for name in ("campbell.png", "stability.png", "campbell.json"):
        assert (tmp_path / "c" / name).stat().st_size > 1000
    assert full["critical_speeds"] and 1800 < full["critical_speeds"][0]["speed_rpm"] < 2800
    z_full = [row[0]["damping_ratio"] for row in full["modes"]]
    z_red = [row[0]["damping_ratio"] for row in red["modes"]]
    assert not np.allclose(z_full, z_red, rtol=0.02)
