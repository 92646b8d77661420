"""The one rule for numpy references and numba twins (model/kernels.py), checked on every pair."""
import ast
from pathlib import Path

import numpy as np
import pytest

from tpjb_rig.model import kernels

MODEL = Path(kernels.__file__).parent


def module_level(module: str):
    """(names assigned at module level, names imported from each model module) of model/<module>.py."""
    tree = ast.parse((MODEL / f"{module}.py").read_text())
    assigned, imported = set(), {}
    for node in tree.body:
        if isinstance(node, ast.Assign):
            for tgt in node.targets:
                for n in ast.walk(tgt):
                    if isinstance(n, ast.Name):
                        assigned.add(n.id)
        elif isinstance(node, ast.ImportFrom) and node.module:
            src = node.module.split(".")[-1]
            imported.setdefault(src, set()).update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            for a in node.names:
                imported.setdefault(a.name, set())
    return assigned, imported


@pytest.mark.parametrize("reference", sorted(kernels.PAIRS))
def test_twin_defines_no_constant_of_its_reference_and_imports_only_public_names(reference):
    twin = kernels.PAIRS[reference]
    ref_assigned, _ = module_level(reference)
    twin_assigned, twin_imports = module_level(twin)
    assert not (ref_assigned & twin_assigned), f"{twin} redefines {sorted(ref_assigned & twin_assigned)}"
    for src, names in twin_imports.items():
        assert not any(n.startswith("_") for n in names), f"{twin} imports private names from {src}"


@pytest.mark.parametrize("reference", sorted(kernels.PAIRS))
def test_reference_does_not_import_its_twin_at_import_time(reference):
    _, imports = module_level(reference)
    assert kernels.PAIRS[reference] not in imports
    assert all(kernels.PAIRS[reference] not in names for names in imports.values())


def test_cache_dependencies_follow_the_kernels_own_imports():
    deps = kernels.cache_dependencies()
    assert set(deps) == set(kernels.PAIRS.values())
    assert {"bearing_nb", "reynolds_nb", "film_nb", "contact_nb", "bearing", "contact"} <= set(deps["system_nb"])
    assert deps["contact_nb"] == ["contact"] and deps["film_nb"] == ["film"]


def test_use_numpy_runs_the_tpjb_reference_and_restores_the_kernel():
    from tpjb_rig.model.bearing import TPJB
    from tpjb_rig.model.params import load_config
    b = TPJB.from_config(load_config(None, ["thd.enabled=false"]))
    st = (1e-5, -3e-5, 1e-3, 0.0, np.full(b.n_pads, 1e-4), np.zeros(b.n_pads), 1000.0, 0.03)
    ref = b.evaluate_reference(*st)
    with kernels.use("numpy"):
        assert kernels.backend() == "numpy"
        got = b.evaluate(*st)
        Fpad, M = b.pad_forces(*st)
    assert kernels.backend() == "numba"
    assert got[:2] == ref[:2] and np.array_equal(got[2], ref[2]) and np.array_equal(got[3], ref[3])
    assert np.allclose(Fpad.sum(axis=0), ref[:2], rtol=1e-12) and np.array_equal(M, ref[2])
    fast = b.evaluate(*st)
    assert fast[1] == pytest.approx(ref[1], rel=1e-8)
    with pytest.raises(ValueError):
        with kernels.use("cuda"):
            pass
