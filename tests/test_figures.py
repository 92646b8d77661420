"""`tpjb-rig figures`: every paper figure of Sec 3 is drawn from a small store, with the numbers it shows next to it."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from matplotlib.image import imread

from tpjb_rig.analysis.figures import fig4_points
from tpjb_rig.analysis.store import SweepStore
from tpjb_rig.analysis.sweeps import build_spec, grid, run_sweep
from tpjb_rig.cli import main

FACTORY = "tests.duffing_rotor:DuffingRotor.from_config"
# heavy rotor (small eccentricity) with a journal clearance that the 6000 rpm resonance exceeds
OVERRIDES = {"duffing.rotor_mass": 1.0e4, "duffing.clearance": 2.0e-5}
SPEED_FIGS = ["fig02_bifurcation_speed.csv", "fig03_impact_force_speed.csv", "fig15_waterfall_speed.npz",
              "fig04_orbits_6000rpm_smooth_vs_rough.npz"] + [
    f"fig{n:02d}_orbits_{v}rpm.npz" for n, v in zip(range(5, 15), (7800, 10000, 11200, 11400, 12100, 13200,
                                                                   14300, 15900, 17700, 19500))]
UNBALANCE_FIGS = ["fig16_bifurcation_unbalance.csv", "fig17_impact_force_unbalance.csv",
                  "fig21_waterfall_unbalance.npz", "fig18_orbits_0p011kgm.npz", "fig19_orbits_0p0285kgm.npz",
                  "fig20_orbits_0p05kgm.npz"]


def _spec(parameter, values, fixed, directions, overrides=OVERRIDES, transient=40):
    return build_spec(parameter, values, fixed, overrides=overrides, system_factory=FACTORY, directions=directions,
                      transient_revolutions=transient, sampled_revolutions=16, excerpt_revolutions=4,
                      sample_rate=3000.0)


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    root = tmp_path_factory.mktemp("stores")
    run_sweep(_spec("speed", grid(5000.0, 20000.0, 1000.0, "speed"), 0.0346, ("up", "down")), root / "speed",
              n_workers=0, progress=False)
    # near the resonance (6000 rpm) with a lighter rotor: P1 throughout, contact at the larger unbalances
    run_sweep(_spec("unbalance", grid(0.005, 0.06, 0.005, "unbalance"), 6500.0, ("up",),
                    {**OVERRIDES, "duffing.rotor_mass": 5.0e3}, transient=60), root / "unbalance",
              n_workers=0, progress=False)
    assert main(["figures", str(root)]) == 0
    return root


def h5_points(store: Path):
    """(direction, value, h5py attrs and datasets) of every point file, read with h5py directly."""
    out = []
    for p in sorted((store / "points").rglob("*.h5")):
        with h5py.File(p, "r") as f:
            out.append((f.attrs["direction"], float(f.attrs["value"]), dict(f.attrs),
                        {f"{g}/{k}": f[g][k][()] for g in ("poincare", "excerpt", "spectrum") for k in f[g]}))
    return out


def coloured_fraction(png: Path) -> float:
    img = imread(png)[..., :3]
    return float(np.mean(img.max(axis=2) - img.min(axis=2) > 0.25))


@pytest.mark.slow  # ~20 s: two small sweeps, then every figure
def test_every_section3_figure_is_a_png_with_plotted_colour_and_its_data_file(stores):
    for sub, names in (("speed", SPEED_FIGS), ("unbalance", UNBALANCE_FIGS)):
        for name in names:
            data = stores / "figures" / sub / name
            png = data.with_suffix(".png")
            assert data.stat().st_size > 0, data
            assert png.stat().st_size > 0, png
            assert coloured_fraction(png) > 3e-4, png  # plotted series, not only axes and text


def test_bifurcation_csv_holds_exactly_the_stored_poincare_points(stores):
    with open(stores / "figures" / "speed" / "fig02_bifurcation_speed.csv") as fh:
        rows = list(csv.DictReader(fh))
    n = 0
    for direction, value, _, data in h5_points(stores / "speed"):
        mine = [r for r in rows if r["direction"] == direction and float(r["speed"]) == value]
        assert [float(r["journal_x_m"]) for r in mine] == data["poincare/journal"][:, 0, 0].tolist()
        assert [float(r["disk_y_m"]) for r in mine] == data["poincare/disk"][:, 1].tolist()
        n += len(mine)
    assert n == len(rows) > 0


def test_impact_force_csv_and_orbit_npz_are_the_stored_numbers(stores):
    with open(stores / "figures" / "unbalance" / "fig17_impact_force_unbalance.csv") as fh:
        force = {float(r["unbalance"]): float(r["mean_impact_force_N"]) for r in csv.DictReader(fh)}
    points = h5_points(stores / "unbalance")
    assert force == {value: float(attrs["mean_impact_force"]) for _, value, attrs, _ in points}
    assert max(force.values()) > 0.0  # the figure really shows contact somewhere
    npz = np.load(stores / "figures" / "speed" / "fig06_orbits_10000rpm.npz")
    (_, _, attrs, data), = [p for p in h5_points(stores / "speed") if p[0] == "up" and p[1] == 10000.0]
    assert float(npz["speed_rpm"]) == 10000.0
    np.testing.assert_array_equal(npz["disk_y_orbit_m"], data["excerpt/disk"][:, 1])
    np.testing.assert_array_equal(npz["journal_x_poincare_vel_m_per_s"], data["poincare/journal_vel"][:, 0, 0])
    np.testing.assert_array_equal(npz["disk_y_spectrum_m"], data["spectrum/disk_y"])


def test_waterfall_peaks_at_the_running_speed_for_period_one_points(stores):
    w = np.load(stores / "figures" / "unbalance" / "fig21_waterfall_unbalance.npz")
    regimes = {v: a["regime"] for _, v, a, _ in h5_points(stores / "unbalance")}
    assert w["amplitude_m_per_s"].shape == (len(w["values"]), len(w["orders"]))
    p1 = [i for i, v in enumerate(w["values"]) if regimes[float(v)] == "P1"]
    assert p1
    # unbalance excitation: a period-1 response is synchronous, its velocity spectrum peaks at 1X
    for i in p1:
        assert w["orders"][np.argmax(w["amplitude_m_per_s"][i])] == pytest.approx(1.0, abs=0.05)


def test_fig4_smooth_and_rough_runs_are_computed_once_with_the_surface_model_set(stores):
    for model in ("smooth", "rough"):
        extra = stores / "speed" / "extra" / f"fig04_{model}"
        assert json.loads((extra / "spec.json").read_text())["overrides"]["surface.model"] == model
    stamp = {m: h5py.File(stores / "speed" / "extra" / f"fig04_{m}" / "points" / "up" / "00000.h5", "r")
             ["provenance"].attrs["written_at"] for m in ("smooth", "rough")}
    assert len(fig4_points(SweepStore.open(stores / "speed"), compute=True)) == 2  # what `figures` calls again
    for m in ("smooth", "rough"):
        path = stores / "speed" / "extra" / f"fig04_{m}"
        with h5py.File(path / "points" / "up" / "00000.h5", "r") as f:
            assert f["provenance"].attrs["written_at"] == stamp[m]
        assert len((path / "writes.jsonl").read_text().splitlines()) == 1
    npz = np.load(stores / "figures" / "speed" / "fig04_orbits_6000rpm_smooth_vs_rough.npz")
    assert float(npz["smooth_speed_rpm"]) == float(npz["rough_speed_rpm"]) == 6000.0
    # the test system has contact only with rough surfaces: the override reached the model
    with h5py.File(stores / "speed" / "extra" / "fig04_rough" / "points" / "up" / "00000.h5", "r") as f:
        assert f.attrs["mean_impact_force"] > 0.0
    with h5py.File(stores / "speed" / "extra" / "fig04_smooth" / "points" / "up" / "00000.h5", "r") as f:
        assert f.attrs["mean_impact_force"] == 0.0
