"""A sweep store on resume trusts only point files that prove they belong to their slot; the rest are recomputed."""
import os
import shutil

import h5py
import pytest

from tpjb_rig.analysis.store import SweepStore
from tpjb_rig.analysis.sweeps import grid, run_sweep

from .test_sweeps import duffing_spec


@pytest.fixture
def store_dir(tmp_path):
    spec = duffing_spec(grid(6000.0, 7000.0, 500.0, "speed"), directions=("up", "down"))
    run_sweep(spec, tmp_path / "s", n_workers=0, progress=False)
    return spec, tmp_path / "s"


def rows(store):
    return sorted((r["direction"], r["index"]) for r in store.table())


def resume(spec, root, capsys):
    store = run_sweep(spec, root, n_workers=0, progress=False)
    return store, capsys.readouterr().err


def test_a_clean_store_resumes_without_recomputing(store_dir, capsys):
    spec, root = store_dir
    n = len(SweepStore.open(root).writes())
    store, err = resume(spec, root, capsys)
    assert len(store.writes()) == n and "recomputed" not in err


@pytest.mark.parametrize("damage", ["truncated", "random", "no_marker", "foreign", "misplaced"])
def test_a_damaged_or_misplaced_point_file_is_recomputed_with_a_line_saying_so(store_dir, capsys, damage, tmp_path):
    spec, root = store_dir
    store = SweepStore.open(root)
    before = rows(store)
    target = store.point_path("up", 0)
    if damage == "truncated":
        data = target.read_bytes()
        target.write_bytes(data[: len(data) // 3])
    elif damage == "random":
        target.write_bytes(os.urandom(4096))
    elif damage == "no_marker":
        with h5py.File(target, "r+") as f:
            del f.attrs["complete"]
    elif damage == "foreign":     # the same slot of another sweep (different grid, so a different spec)
        other = duffing_spec(grid(6000.0, 6500.0, 500.0, "speed"), directions=("up",))
        run_sweep(other, tmp_path / "other", n_workers=0, progress=False)
        shutil.copy(SweepStore.open(tmp_path / "other").point_path("up", 0), target)
    else:                         # a valid file of another point copied into the slot
        shutil.copy(store.point_path("down", 0), target)
    n = len(store.writes())
    store, err = resume(spec, root, capsys)
    assert "up/00000.h5" in err and "recomputed" in err
    assert rows(store) == before                                   # exactly one up,0 and one down,0
    assert [(w["direction"], w["index"]) for w in store.writes()[n:]] == [("up", 0)]   # only the bad one
    assert store.check_point("up", 0) is None
    assert (target.parent / "00000.h5.bad").exists()
