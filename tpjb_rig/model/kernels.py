"""The one rule for numpy references and their numba twins, and the single switch between them.

Rule (every pair in PAIRS): `X.py` holds the plain-numpy reference (or the Python driver, for `stiff`) and every
constant the pair shares; `X_nb.py` holds the numba kernel and imports those constants from `X.py` (public names
only); `X.py` never imports `X_nb.py` at import time: it reaches its kernel through `twin("X")` when called, so
the two never form an import cycle. `use("numpy")` makes the model's public calls (TPJB.evaluate, pad_forces)
run the references; tests select an implementation with it instead of monkey-patching.
The numba cache-dependency lists (model/__init__.py) are derived here from the `_nb` modules' own imports.
"""
from __future__ import annotations

import ast
import importlib
from contextlib import contextmanager
from pathlib import Path

# reference module -> numba twin (both in tpjb_rig.model)
PAIRS = {"film": "film_nb", "contact": "contact_nb", "reynolds": "reynolds_nb", "bearing": "bearing_nb",
         "system": "system_nb", "stiff": "stiff_nb"}
BACKENDS = ("numba", "numpy")
_PACKAGE = __name__.rsplit(".", 1)[0]
_HERE = Path(__file__).parent
_backend = "numba"


def backend() -> str:
    """The implementation the model's public calls use now: 'numba' (default) or 'numpy' (the references)."""
    return _backend


@contextmanager
def use(name: str):
    """Run the enclosed block on one implementation: `with kernels.use("numpy"): ...` (restored on exit)."""
    global _backend
    if name not in BACKENDS:
        raise ValueError(f"backend {name!r}: one of {', '.join(BACKENDS)}")
    old, _backend = _backend, name
    try:
        yield
    finally:
        _backend = old


def twin(reference: str):
    """The numba module of a reference module name ('bearing' -> tpjb_rig.model.bearing_nb), imported on demand."""
    return importlib.import_module(f"{_PACKAGE}.{PAIRS[reference]}")


def _model_imports(module: str) -> set[str]:
    """Names of the tpjb_rig.model modules that `module` imports at module level (from its source, via ast)."""
    tree = ast.parse((_HERE / f"{module}.py").read_text())
    found = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level == 1 or base == _PACKAGE:        # from . import x / from .x import y / from pkg import x
                if base and node.level == 1:
                    found.add(base.split(".")[0])
                else:
                    found.update(a.name for a in node.names)
            elif base.startswith(_PACKAGE + "."):          # from tpjb_rig.model.x import y
                found.add(base[len(_PACKAGE) + 1:].split(".")[0])
    return {m for m in found if (_HERE / f"{m}.py").is_file()}


def cache_dependencies() -> dict[str, list[str]]:
    """For each `_nb` module: the model modules its cached machine code depends on.

    numba compiles called njit functions and frozen globals into the caller, so a kernel depends on every `_nb`
    module it reaches by imports and on the modules those import constants from (the references)."""
    out = {}
    for nb in sorted(PAIRS.values()):
        seen, todo = set(), [nb]
        while todo:
            for dep in _model_imports(todo.pop()):
                if dep not in seen and dep != nb:
                    seen.add(dep)
                    if dep.endswith("_nb"):
                        todo.append(dep)
        out[nb] = sorted(seen)
    return out
